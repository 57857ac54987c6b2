"""The command line: JSON contracts, outputs, and one-line errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from flutter_env.cli import main, onset_speed, parse_speeds
from flutter_env.sim.metrics import CLASSES


def run_json(capsys, *argv):
    code = main([*argv, "--json"])
    out = capsys.readouterr().out
    assert code == 0
    return json.loads(out)


def test_config_json_has_units_and_sources(capsys):
    data = run_json(capsys, "config", "--set", "motor.R=1.3", "--scale", "sigma1=10")
    par = data["parameters"]
    assert par["motor.R"]["value"] == 1.3 and par["motor.R"]["unit"] == "Ohm"
    assert par["friction.sigma1"]["value"] == pytest.approx(25.0)
    assert all(v["unit"] for v in par.values())
    assert all(v["source"] for k, v in par.items() if not k.startswith(("fin.", "fin_file", "aero.gaf")))
    assert data["derived"]["fin_pitch_inertia"]["value"] == pytest.approx(0.0105)


def test_flutter_eig_json(capsys):
    data = run_json(capsys, "flutter", "--method", "eig")
    assert 765 <= data["flutter_speed_m_s"] <= 769.26
    assert data["flutter_frequency_hz"] == pytest.approx(55.1, rel=0.01)


def test_simulate_reference_json_and_files(capsys, tmp_path):
    data = run_json(capsys, "simulate", "--speed", "600", "--duration", "0.3", "--integrator", "reference",
                    "--friction", "none", "--out", str(tmp_path))
    assert data["classification"] in CLASSES
    assert data["freeplay_deg"] == pytest.approx(0.2) and data["friction"] == "none"
    for key in ("amplitude_deg", "amplitude_over_e", "frequency_hz", "mean_friction_power_w", "wall_time_s"):
        assert key in data
    assert data["mean_friction_power_w"] == 0.0
    z = np.load(tmp_path / "trajectory.npz")
    assert z["states"].shape[1] == len(z["state_names"])
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0]
    assert header.startswith("t_s,delta_deg")
    assert (tmp_path / "trajectory.png").stat().st_size > 1000


def test_simulate_diverged_reports_time(capsys):
    data = run_json(capsys, "simulate", "--speed", "900", "--duration", "3", "--freeplay-deg", "0",
                    "--friction", "none", "--integrator", "reference")
    assert data["classification"] == "diverged"
    assert data["t_diverged_s"] is not None and 0 < data["t_diverged_s"] < 3


def test_parse_speeds_and_onset():
    np.testing.assert_allclose(parse_speeds("500:600:50"), [500, 550, 600])
    np.testing.assert_allclose(parse_speeds("1,2.5"), [1, 2.5])
    pts = [{"speed_m_s": v, "classification": c} for v, c in
           [(500, "converged"), (550, "converged"), (600, "LCO"), (650, "diverged")]]
    assert onset_speed(pts) == (600, 550)


BAD = [
    (["simulate", "--set", "motor.Jm=-1"], "motor.Jm must be > 0"),
    (["simulate", "--set", "gears.kg=0"], "gears.kg must be > 0"),
    (["simulate", "--freeplay-deg", "-0.1"], "screw.freeplay_deg"),
    (["simulate", "--set", "motor.R=nan"], "motor.R must be a finite number"),
    (["simulate", "--set", "aero.mach=1.0"], "aero.mach must be in (1, 20]"),
    (["simulate", "--set", "motor.resistance=1"], "unknown parameter 'motor.resistance'"),
    (["simulate", "--scale", "sigma3=2"], "--scale name must be one of"),
    (["simulate", "--scale", "sigma1=-2"], "--scale sigma1 must be > 0"),
    (["simulate", "--config", "/nonexistent/file.yaml"], "does not exist"),
    (["simulate", "--duration", "0"], "--duration must be in (0, 100]"),
    (["simulate", "--duration", "-1"], "--duration must be in (0, 100]"),
    (["simulate", "--speed", "-5"], "--speed must be in [0, 3000]"),
    (["simulate", "--delta0-deg", "12"], "--delta0-deg must be in"),
    (["sweep", "--speeds", "600:500:10"], "--speeds must be"),
    (["config", "--set", "screw.eta=1.5"], "screw.eta must be in (0, 1]"),
]


@pytest.mark.parametrize("argv,msg", BAD)
def test_bad_input_one_line_exit_2(capsys, argv, msg):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and msg in err and err.startswith("flutter-env: error: ")


def test_malformed_yaml(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("motor: [1, 2\n  R: : 3\n")
    assert main(["config", "--config", str(bad)]) == 2
    assert "not valid YAML" in capsys.readouterr().err
    notmap = tmp_path / "list.yaml"
    notmap.write_text("- 1\n- 2\n")
    assert main(["config", "--config", str(notmap)]) == 2
    assert "must be a mapping" in capsys.readouterr().err
    good = tmp_path / "good.yaml"
    good.write_text("screw:\n  freeplay_deg: 0.5\nfriction:\n  sigma1: 25\n")
    code = main(["config", "--config", str(good), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["parameters"]["screw.freeplay_deg"]["value"] == 0.5


def test_no_traceback_from_console_entry_point():
    r = subprocess.run([sys.executable, "-m", "flutter_env", "simulate", "--set", "fin.thickness=-1"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1 and "fin.thickness" in r.stderr


def test_sweep_parallel_json(capsys, tmp_path):
    out = tmp_path / "sweep.json"
    data = run_json(capsys, "sweep", "--speeds", "300,650", "--duration", "0.25", "--integrator", "reference",
                    "--friction", "none", "--jobs", "2", "--out", str(out))
    assert [p["speed_m_s"] for p in data["points"]] == [300.0, 650.0]
    # 0.25 s: the slow release at 300 m/s may still be settling (drift) but does not oscillate
    assert data["points"][0]["classification"] in ("converged", "drift")
    assert data["onset_speed_m_s"] in (650.0, None)
    assert json.loads(out.read_text()) == data


def test_evaluate_is_wired_into_the_cli(capsys):
    from flutter_env.cli import plugin_commands

    assert "evaluate" in plugin_commands(), ("the flutter_env.commands entry point of pyproject.toml is not "
                                             "installed: run pip install -e .")
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--help"])
    assert exc.value.code == 0
    assert "--baselines" in capsys.readouterr().out


def test_the_library_never_imports_agents():
    """flutter_env finds ``evaluate`` through its entry point, never by importing the application."""
    import ast
    from pathlib import Path

    import flutter_env

    offenders = []
    for f in Path(flutter_env.__file__).parent.rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            offenders += [f"{f.name}: {n}" for n in names if n == "agents" or n.startswith("agents.")]
    assert offenders == []
