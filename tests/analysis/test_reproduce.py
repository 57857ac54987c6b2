"""Time-domain studies and the reproduction of the paper's Figs. 12–20 (reduced sizes)."""

from __future__ import annotations

import json
import math

import pytest

from flutter_env.analysis.reproduce import CLAIM_IDS
from flutter_env.analysis.studies import (
    Variant,
    delta0_variants,
    growth_zero_speed,
    onset,
    run_study,
    scale_variants,
)
from flutter_env.cli import main
from flutter_env.errors import ParameterError
from flutter_env.model.parameters import default_params
from flutter_env.sim.metrics import CLASSES
from flutter_env.sim.release import ReleaseCase, fast_available, run_release

pytestmark = pytest.mark.skipif(not fast_available(), reason="needs the compiled fast integrator")

FIGURES = ("fig12_time_response.png", "fig13_vg_flutter.png", "fig14a_delta0_stiffness.png",
           "fig14b_delta0_response.png", "fig15_time_vs_frequency.png", "fig16a_freeplay_stiffness.png",
           "fig16b_freeplay_response.png", "fig17_lugre_stiffness.png",
           "fig18_time_vs_frequency_friction.png", "fig19_lco_frequency_friction.png",
           "fig20_lugre_response.png")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["reproduce", "--out", str(out), "--quick", "--json"])
    assert code == 0
    return out, json.loads(buf.getvalue())


def test_reproduce_quick_writes_every_file(quick_run):
    out, data = quick_run
    assert data["schema"] == "flutter_env.reproduce/1" and data["quick"] is True
    assert data["wall_time_s"] > 0
    for name in (*FIGURES, "results.json", "report.md"):
        p = out / name
        assert p.is_file() and p.stat().st_size > (1000 if name.endswith(".png") else 100), name
    assert not list(out.glob(".*")), "temporary files left behind"


def test_report_table_is_complete(quick_run):
    out, data = quick_run
    text = (out / "report.md").read_text()
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("| id"):
            cells = [c.strip() for c in line.strip().strip("|").replace("\\|", "¦").split("|")]
            rows[cells[0]] = cells
    assert set(CLAIM_IDS) <= set(rows), set(CLAIM_IDS) - set(rows)
    for cid in CLAIM_IDS:
        cells = rows[cid]
        assert len(cells) == 6 and all(cells), cells
        assert cells[4] in ("yes", "partly", "no", "n/a")
    # the headline values of the paper are all quoted
    for value in ("765", "769.26", "55.11", "0.5 %", "1.2 %", "4.4 %"):
        assert value in text
    for sym in ("σ0", "σ1", "σ2", "Fc", "Fs", "Vs"):
        assert sym in text
    assert [c["id"] for c in data["claims"]] == list(CLAIM_IDS)


def test_results_json_has_measured_linear_point(quick_run):
    out, _ = quick_run
    def strict(c):
        raise AssertionError(f"non-finite number {c} in results.json")

    res = json.loads((out / "results.json").read_text(), parse_constant=strict)
    lin = res["linear"]
    assert lin["vg"]["flutter_speed_m_s"] == pytest.approx(lin["eig"]["flutter_speed_m_s"], rel=1e-4)
    assert 750 < lin["time_domain_flutter_m_s"] < 790
    assert set(res["studies"]) >= {"delta0=0.5deg", "delta0=1deg", "delta0=2deg", "e=0.1deg", "e=0.5deg",
                                   "nominal", "sigma1x0.1", "sigma1x10"}
    for line in res["studies"].values():
        assert len(line["classification"]) == len(line["speeds_m_s"]) == len(line["amplitude_deg"])
        assert set(line["classification"]) <= set(CLASSES)


@pytest.mark.parametrize("variant,speed", [
    (Variant("fp", delta0_deg=1.0, freeplay_deg=0.2, friction=False), 700.0),  # an LCO on the v1 fin
    (Variant("fric", delta0_deg=1.0, freeplay_deg=0.2, friction=True), 750.0),  # an LCO with the sheet
])
def test_batched_point_matches_run_release(variant, speed):
    base = default_params()
    line = run_study(base, [variant], [speed], duration=1.5, progress=False)[0]
    ref, _ = run_release(variant.params(base), ReleaseCase(speed=speed, duration=1.5, delta0_deg=1.0,
                                                           integrator="fast"))
    assert line["classification"][0] == ref["classification"]
    assert line["amplitude_deg"][0] == pytest.approx(ref["amplitude_deg"], rel=1e-9, abs=1e-12)
    assert line["frequency_hz"][0] == pytest.approx(ref["frequency_hz"], rel=1e-9, abs=1e-12)
    assert line["mean_deg"][0] == pytest.approx(ref["mean_deg"], rel=1e-9, abs=1e-12)


def test_study_groups_and_onset():
    base = default_params()
    vs = delta0_variants([1.0], freeplay_deg=0.0, friction=False) + scale_variants("sigma1", (0.1, 10.0))
    lines = run_study(base, vs, [700.0, 800.0], duration=1.0, progress=False)
    assert [ln["label"] for ln in lines] == ["delta0=1deg", "sigma1x0.1", "sigma1x10"]
    lin = lines[0]
    assert lin["classification"][0] == "converged" and lin["classification"][1] == "diverged"
    assert lin["onset_speed_m_s"] == 800.0 and lin["last_converged_speed_m_s"] == 700.0
    assert lines[2]["lugre"]["sigma1"] == pytest.approx(10 * base.friction.sigma1)
    assert growth_zero_speed(lin) is not None and 700 < growth_zero_speed(lin) <= 800
    assert onset([1.0, 2.0], ["converged", "converged"]) == (None, 2.0)


def test_variant_validation():
    with pytest.raises(ParameterError):
        Variant("bad", scales=(("mu", 2.0),))
    with pytest.raises(ParameterError):
        Variant("bad", freeplay_deg=-0.1)
    with pytest.raises(ParameterError):
        run_study(default_params(), [Variant("big", delta0_deg=12.0)], [700.0], progress=False)


def test_sweep_studies_field_is_additive(capsys):
    argv = ["sweep", "--speeds", "700,800", "--duration", "0.5", "--freeplay-deg", "0", "--friction", "none",
            "--json", "--jobs", "1"]
    assert main(argv) == 0
    plain = json.loads(capsys.readouterr().out)
    assert "studies" not in plain
    assert main([*argv, "--delta0-list", "0.5,2", "--friction-study"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) - set(plain) == {"studies"}
    assert data["onset_speed_m_s"] == plain["onset_speed_m_s"]
    assert [p["classification"] for p in data["points"]] == [p["classification"] for p in plain["points"]]
    assert [s["study"] for s in data["studies"]] == ["delta0", "friction"]
    d0 = data["studies"][0]["lines"]
    assert [ln["delta0_deg"] for ln in d0] == [0.5, 2.0]
    assert all(len(ln["classification"]) == 2 for ln in d0)
    assert math.isclose(d0[0]["speeds_m_s"][1], 800.0)


def test_sweep_study_flag_errors(capsys):
    assert main(["sweep", "--speeds", "700", "--friction", "none", "--scale-study", "sigma1"]) == 2
    assert "friction" in capsys.readouterr().err
    assert main(["sweep", "--speeds", "700", "--delta0-list", "a,b"]) == 2
    assert "--delta0-list" in capsys.readouterr().err
