"""V–g (Fig. 11 iteration) and p–k: a textbook typical section, the fin–actuator system against
the eigenvalue method (0.2 % bar), the describing-function LCO curve, and the CLI."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from flutter_env.analysis.dynamic_stiffness import frequency_grid
from flutter_env.analysis.flutter_eig import flutter_eig
from flutter_env.analysis.lco_prediction import lco_curve
from flutter_env.analysis.vg import (
    eig_flutter_generic,
    fin_actuator_model,
    pk_flutter,
    theodorsen,
    typical_section,
    vg_flutter,
)
from flutter_env.cli import main
from flutter_env.model.assembly import FinActuatorSystem

WT, B = 2 * math.pi * 10.0, 0.5  # typical section: ω_θ [rad/s], half chord [m]


def test_theodorsen_function_known_values():
    assert complex(theodorsen(1e-6)) == pytest.approx(1.0, abs=1e-4)
    assert complex(theodorsen(1e3)) == pytest.approx(0.5, abs=1e-3)
    assert complex(theodorsen(0.5)) == pytest.approx(0.5979 - 0.1507j, abs=1e-3)  # tables


def test_typical_section_quasi_steady_vg_pk_eig_agree():
    """C(k) = 1: exact state space, so V–g, p–k and the eigenvalues must coincide."""
    ts = typical_section(aero="quasi-steady", omega_theta=WT, b=B)
    model = ts.model()
    V_eig, f_eig = eig_flutter_generic(ts.state_matrix, 1e-6, 5 * B * WT)
    vg = vg_flutter(model, np.linspace(3.0, 12.0, 30), 0.0, 20 * B * WT)
    pk = pk_flutter(model, 0.0, 5 * B * WT, n_v=101)
    for V, f in ((vg.speed, vg.frequency_hz), (pk.speed, pk.frequency_hz)):
        assert V == pytest.approx(V_eig, rel=1e-6) and f == pytest.approx(f_eig, rel=1e-6)


def test_typical_section_theodorsen_literature_value():
    """Hodges & Pierce's section: U/(bω_θ) ≈ 2.18, ω/ω_θ ≈ 0.65 (k method, Theodorsen)."""
    ts = typical_section(omega_theta=WT, b=B)
    model = ts.model()
    vg = vg_flutter(model, np.linspace(3.0, 12.0, 30), 0.0, 20 * B * WT)
    pk = pk_flutter(model, 0.0, 5 * B * WT, n_v=101)
    assert vg.speed / (B * WT) == pytest.approx(2.18, rel=0.01)
    assert 2 * math.pi * vg.frequency_hz / WT == pytest.approx(0.65, rel=0.01)
    assert pk.speed == pytest.approx(vg.speed, rel=1e-6)  # measured 2.18391, 0.64898
    assert pk.frequency_hz == pytest.approx(vg.frequency_hz, rel=1e-6)


@pytest.fixture(scope="module")
def fin_model(linear_system):
    return fin_actuator_model(linear_system)


@pytest.fixture(scope="module")
def eig_point(linear_system):
    return flutter_eig(linear_system, xtol=1e-4)


def test_vg_with_dynamic_stiffness_matches_eig(fin_model, eig_point):
    """Acceptance: the paper's 82 points in 40–120 Hz; V–g within 0.2 % of eig (measured 2e-6)."""
    vg = vg_flutter(fin_model, frequency_grid(40.0, 120.0, 82), 0.0, 2000.0)
    assert vg.speed == pytest.approx(eig_point.speed, rel=2e-3)
    assert vg.frequency_hz == pytest.approx(eig_point.frequency_hz, rel=2e-3)
    assert vg.speed == pytest.approx(eig_point.speed, rel=1e-5)
    assert vg.frequency_hz == pytest.approx(eig_point.frequency_hz, rel=1e-5)
    raw = vg_flutter(fin_model, frequency_grid(40.0, 120.0, 82), 0.0, 2000.0, refine=False)
    assert raw.speed == pytest.approx(eig_point.speed, rel=2e-3)  # read off the slope-1 line
    assert raw.frequency_hz == pytest.approx(eig_point.frequency_hz, rel=2e-3)
    assert np.all(np.isfinite(vg.crossing_speed))  # a flutter point at every reference frequency


def test_pk_with_dynamic_stiffness_matches_eig(fin_model, eig_point):
    pk = pk_flutter(fin_model, 0.0, 2000.0, n_v=81)
    assert pk.speed == pytest.approx(eig_point.speed, rel=1e-5)
    assert pk.frequency_hz == pytest.approx(eig_point.frequency_hz, rel=1e-5)
    assert np.all(pk.g_tracks[0] < 0)  # stable at low speed


def test_lco_curve_freeplay_methods_agree_and_approach_linear_flutter(params, eig_point):
    s = FinActuatorSystem(replace(params, friction=replace(params.friction, enabled=False)))
    r = np.array([3.0, 10.0, 300.0])
    vg = lco_curve(s, r, method="vg", n_freq=21)
    eig = lco_curve(s, r, method="eig")
    pk = lco_curve(s, r, method="pk")
    assert np.allclose(vg.speed, eig.speed, rtol=2e-3) and np.allclose(pk.speed, eig.speed, rtol=2e-3)
    assert np.allclose(vg.frequency_hz, eig.frequency_hz, rtol=2e-3)
    assert vg.speed[-1] == pytest.approx(eig_point.speed, rel=5e-3)  # N -> 1: the linear actuator
    # model v1 flutters earlier on a softer contact (docs/model.md): V rises with A, a stable branch
    # below the linear flutter speed
    assert vg.speed[0] < vg.speed[1] < vg.speed[2] < eig_point.speed and vg.stable[1:].all()


def test_lco_curve_on_model_v0_falls_with_amplitude():
    """Model v0 flutters later on a softer contact: V falls with A, no stable symmetric cycle."""
    from flutter_env.config import resolve_params

    s = FinActuatorSystem(resolve_params(sets=["fin.preset=v0"], friction="none"))
    vg = lco_curve(s, np.array([3.0, 10.0, 300.0]), method="eig")
    assert vg.speed[0] > vg.speed[1] > vg.speed[2] > 767.0 and not vg.stable.any()


def test_lco_curve_with_friction(system):
    r = np.array([10.0, 20.0])  # the stable friction branch of model v1 (it turns near A/e = 6)
    vg = lco_curve(system, r, method="vg", n_freq=21, n_lugre_freq=5, lugre_steps=512)
    pk = lco_curve(system, r, method="pk", n_lugre_freq=5, lugre_steps=512)
    assert vg.friction and np.all(np.isfinite(vg.speed))
    assert np.allclose(vg.speed, pk.speed, rtol=2e-3)
    # the friction sheet's damping raises the onset: the lowest speed of any cycle (model v1:
    # at large amplitudes the sheet hardly matters and the two curves meet)
    grid = np.geomspace(2.0, 40.0, 10)
    fr = lco_curve(system, grid, method="eig", n_lugre_freq=5, lugre_steps=512)
    nofr = lco_curve(system, grid, friction=False, method="eig")
    assert np.nanmin(fr.speed) > np.nanmin(nofr.speed) + 30.0


def test_cli_flutter_vg_pk_json_keeps_eig_fields(capsys, tmp_path):
    eig_keys = {"schema", "method", "flutter_speed_m_s", "flutter_frequency_hz", "v_min_m_s", "v_max_m_s",
                "max_real_eig_at_v0_per_s"}
    for method in ("vg", "pk"):
        png = tmp_path / f"{method}.png"
        code = main(["flutter", "--method", method, "--n-freq", "21", "--plot", str(png), "--json"])
        data = json.loads(capsys.readouterr().out)
        assert code == 0 and eig_keys <= data.keys() and data["method"] == method
        assert abs(data["speed_difference_vs_eig_pct"]) < 0.2
        assert abs(data["frequency_difference_vs_eig_pct"]) < 0.2
        assert png.read_bytes()[:4] == b"\x89PNG"
        if method == "vg":
            assert len(data["crossing_speeds_m_s"]) == data["n_frequency_points"] == 21
        else:
            assert data["n_speeds"] == 81


def test_cli_flutter_errors_are_one_line(capsys):
    assert main(["flutter", "--method", "vg", "--n-freq", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--n-freq" in err
    assert main(["flutter", "--method", "pk", "--v-min", "100", "--v-max", "50"]) == 2
    assert "--v-min" in capsys.readouterr().err


@pytest.mark.slow
def test_study_lco_curves_of_figs_15_and_18(system, tmp_path):
    """Full DF LCO curves (82 frequency points, 24 amplitudes), freeplay and freeplay + friction."""
    from flutter_env.analysis.plots import lco_plot

    c1 = lco_curve(system, friction=False)
    c2 = lco_curve(system)
    assert np.isfinite(c1.speed).sum() > 10 and np.isfinite(c2.speed).sum() > 10
    lco_plot([c1, c2], tmp_path / "lco.png")


def test_shared_numerics_mac_and_first_upcrossing_closed_forms():
    """analysis.numerics: MAC of known shapes; the first upward crossing of cos(x) - 0.5 on a grid."""
    from flutter_env.analysis.numerics import first_upcrossing, mac, upcrossings

    a = np.array([[1.0, 0.0], [0.0, 1.0]])
    b = np.array([[2j, 1.0], [0.0, 1.0]])  # column 0 = 2i·a0, column 1 at 45° to both
    np.testing.assert_allclose(mac(a, b), [[1.0, 0.5], [0.0, 0.5]], atol=1e-15)
    assert mac(np.zeros((2, 1)), a).tolist() == [[0.0, 0.0]]  # a zero shape correlates with nothing
    grid = np.linspace(0.0, 10.0, 41)
    f = lambda x: 0.5 - math.cos(x)  # noqa: E731  upward through zero at π/3, 2π - π/3 is downward
    assert first_upcrossing(f, grid, xtol=1e-14) == pytest.approx(math.pi / 3, abs=1e-12)
    assert upcrossings(np.array([np.nan, -1.0, 1.0, -1.0, 0.0])).tolist() == [1, 3]
    assert first_upcrossing(lambda x: -1.0 - x, grid) is None
