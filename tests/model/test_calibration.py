"""The calibration targets: the paper's linear flutter point and a sane servo at V = 0."""

from __future__ import annotations

import importlib.util
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from flutter_env.analysis.flutter_eig import flutter_eig, max_growth, track_modes
from flutter_env.analysis.servo import freeplay_robustness, loop_metrics
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.parameters import CALIBRATION_FILE, _calibration

ROOT = Path(__file__).resolve().parents[2]


def _script(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_linear_flutter_matches_paper(linear_system):
    fp = flutter_eig(linear_system)
    # paper 5.2: 765 m/s (time domain), 769.2596 m/s and 55.1077 Hz (frequency domain)
    assert 765.0 <= fp.speed <= 769.26
    assert fp.frequency_hz == pytest.approx(55.1077, rel=0.01)
    assert max_growth(linear_system, fp.speed - 1.0) < 0 < max_growth(linear_system, fp.speed + 1.0)
    assert fp.growth_at_zero_speed < 0


def test_calibration_file_is_reproducible():
    """Re-running scripts/calibrate.py gives the committed gains and fin."""
    mod = _script("calibrate")
    fin, pid, _ = mod.calibrate(verbose=False)
    stored = _calibration()
    assert CALIBRATION_FILE.exists()
    for k, v in fin.items():
        assert stored["fin"][k] == pytest.approx(v, rel=1e-6), k
    assert stored["pid"] == {"kp": pid.kp, "ki": pid.ki, "kd": pid.kd}


def test_servo_loop_at_zero_speed(linear_system):
    m = loop_metrics(linear_system)
    assert 10.0 <= m["bandwidth_hz"] <= 30.0
    assert m["overshoot"] <= 0.10
    assert m["max_real"] < 0
    p = linear_system.params
    doubled = replace(p, pid=replace(p.pid, kp=2 * p.pid.kp, ki=2 * p.pid.ki, kd=2 * p.pid.kd))
    assert loop_metrics(FinActuatorSystem(doubled))["max_real"] < 0  # 6 dB gain margin
    assert freeplay_robustness(linear_system) < 0  # no servo limit cycle through the freeplay


def test_sensor_after_the_freeplay_makes_the_servo_hunt(linear_system):
    """Why the sensor reads the actuator output by default: read after the freeplay, the
    loop is unstable for softened contacts (a servo limit cycle at zero speed)."""
    p = linear_system.params
    fin_sensor = FinActuatorSystem(replace(p, sensor=replace(p.sensor, location="fin")))
    assert loop_metrics(fin_sensor)["max_real"] < 0  # fine without freeplay ...
    assert freeplay_robustness(fin_sensor) > 0  # ... but not with it


def test_mode_tracking_finds_the_coalescence(linear_system):
    speeds = np.linspace(600.0, 800.0, 21)
    tr = track_modes(linear_system, speeds, f_max_hz=200.0)
    zeta = tr["damping_ratio"]
    unstable = np.nanmin(zeta, axis=1) < 0
    assert not unstable[speeds < 765].any() and unstable[speeds > 770].all()
    k = np.nanargmin(zeta[-1])
    assert tr["frequency_hz"][-1, k] == pytest.approx(55.1, rel=0.05)


def test_v0_preset_is_the_first_calibration():
    """Model v0 stays reproducible: the preset file is what calibrate.py gives on the v0 planform."""
    from flutter_env.config import MODEL_PRESETS, resolve_params

    mod = _script("calibrate")
    fin, pid, _ = mod.calibrate(verbose=False, shape=mod.PLANFORM_V0)
    v0 = resolve_params(sets=["fin.preset=v0"])
    for k, v in fin.items():
        assert getattr(v0.fin, k) == pytest.approx(v, rel=1e-6), k
    assert (v0.pid.kp, v0.pid.ki, v0.pid.kd) == (pid.kp, pid.ki, pid.kd)
    fp = flutter_eig(FinActuatorSystem(mod.linear_params(v0)))
    assert fp.speed == pytest.approx(767.0, abs=0.5) and fp.frequency_hz == pytest.approx(55.1, rel=0.01)
    assert set(MODEL_PRESETS) == {"v0", "v1", "v2"}


def test_preset_is_applied_before_other_overrides(tmp_path):
    from flutter_env.config import resolve_params
    from flutter_env.errors import ParameterError

    a = resolve_params(sets=["fin.thickness=0.004", "fin.preset=v0"])
    assert a.fin.thickness == 0.004 and a.fin.root_chord == pytest.approx(0.36)
    cfg = tmp_path / "c.yaml"
    cfg.write_text("fin:\n  thickness: 0.004\n  preset: v0\n")
    b = resolve_params(config=cfg)
    assert b == a
    assert resolve_params(sets=["fin.preset=v1"]) == resolve_params()
    with pytest.raises(ParameterError, match="fin.preset must be one of v1, v0, v2"):
        resolve_params(sets=["fin.preset=v9"])


def test_v0_env_ids_run_on_the_v0_fin():
    from flutter_env.envs import SCENARIOS, env_ids
    from flutter_env.envs.fin_flutter import build_system, make_config

    ids = env_ids()
    for name in ("Linear", "Freeplay", "LightFriction", "Randomized"):
        assert f"flutter_env/FinFlutter-{name}-v0" in ids and f"flutter_env/FinFlutter-{name}-v1" in ids
    v0 = build_system(make_config(SCENARIOS["FinFlutter-LightFriction-v0"]))
    v1 = build_system(make_config(SCENARIOS["FinFlutter-LightFriction-v1"]))
    assert v0.params.fin.root_chord == pytest.approx(0.36)
    assert v1.params.fin == _calibration_fin()


def _calibration_fin():
    from flutter_env.model.parameters import calibrated_fin

    return calibrated_fin()


def test_v1_freeplay_is_subcritical_and_onset_falls_with_delta0():
    """Model v1's nonlinear targets (Sec. 5.3-5.4), measured by calibrate.py's checks:
    the first freeplay LCO below linear flutter, earlier for larger δ0, moving with e,
    A/e and frequency rising with speed, the friction sheet raising the onset, an LCO
    with the nominal sheet from δ0 = 1°, at a frequency below the freeplay-only one."""
    mod = _script("calibrate")
    stored = _calibration()
    pid = mod.PIDParams(**stored["pid"])
    sc = mod.nonlinear_scores(stored["fin"], pid, full=True)
    assert sc["checks"] == {f"S{i}": True for i in range(1, 9)}, sc
    on = sc["onset_m_s"]
    assert on["d2"] <= on["d1"] < on["d0.5"] < 767.0
    # the contact-regime flutter speed falls as the contact softens (the sub-critical mechanism)
    vf = sc["vf_softened_m_s"]
    assert vf[0.6] < vf[0.8] < vf[1.0]
    assert 600.0 < on["d1"] and on["fric"] < 767.0  # the LCO ranges lie below linear flutter


def test_v2_preset_is_reproducible():
    """Model v2 (a preset, not the default) is what calibrate.py gives on ``PLANFORM_V2``, and it
    keeps the paper's linear flutter point."""
    from flutter_env.config import resolve_params

    mod = _script("calibrate")
    fin, pid, _ = mod.calibrate(verbose=False, shape=mod.PLANFORM_V2)
    v2 = resolve_params(sets=["fin.preset=v2"])
    for k, v in fin.items():
        assert getattr(v2.fin, k) == pytest.approx(v, rel=1e-6), k
    assert v2.fin.modal_damping == mod.PLANFORM_V2[2] != resolve_params().fin.modal_damping
    assert (v2.pid.kp, v2.pid.ki, v2.pid.kd) == (pid.kp, pid.ki, pid.kd)
    fp = flutter_eig(FinActuatorSystem(mod.linear_params(v2)))
    assert 765.0 <= fp.speed <= 769.26 and fp.frequency_hz == pytest.approx(55.1077, rel=0.01)
    assert resolve_params() != v2  # v1 stays the default


def _onsets(preset: str, speeds) -> dict[float, float | None]:
    from flutter_env.analysis.studies import Variant, run_study
    from flutter_env.config import resolve_params

    base = resolve_params(sets=[f"fin.preset={preset}"])
    variants = [Variant(f"d{d:g}", delta0_deg=d, freeplay_deg=0.2, friction=False) for d in (0.5, 1.0, 2.0)]
    # `flutter-env reproduce`'s release: 3 s, classified on the last 0.5 s
    lines = run_study(base, variants, speeds, duration=3.0, window=0.5, progress=False, jobs=1)
    return {v.delta0_deg: line["onset_speed_m_s"] for v, line in zip(variants, lines, strict=True)}


def test_v2_onset_is_subcritical_and_falls_with_delta0():
    """Sec. 5.3.1 / Fig. 14b on model v2: the freeplay oscillation (e = 0.2°, no friction) starts
    below linear flutter and at a lower speed for a larger δ0, strictly on the 2 m/s grid of
    `flutter-env reproduce` (row D2). On v1 the same measurement ties δ0 = 0.5° and 1°. Only the
    0.5° separation is robust: 1° and 2° differ by ≤ 2 m/s on both fins, and a grid from 601 m/s
    swaps which fin is strict (`scripts/calibrate.py --d2-grid`, docs/model.md)."""
    speeds = [float(v) for v in np.arange(606.0, 650.1, 2.0)]
    on = _onsets("v2", speeds)
    assert None not in on.values(), on
    assert 606.0 < on[2.0] < on[1.0] < on[0.5] < 767.0, on
    v1 = _onsets("v1", speeds)
    assert not v1[2.0] < v1[1.0] < v1[0.5], v1  # on this grid v1 misses D2


def test_fc_onset_peak_is_set_by_the_bristle_damping():
    """Row P7 in the time domain (`calibrate.py --fc-map`, docs/model.md): with Table 3's σ1 the
    onset rises with F_c up to ×10 (the stuck sheet out-dissipates a slipping one); with σ1 ×0.1
    the same releases peak at an interior F_c."""
    from flutter_env.model.parameters import SystemParams

    mod = _script("calibrate")
    on = mod.fc_map(SystemParams())
    printed = [on[(1.0, f)] for f in mod.FC_MAP_FACTORS]
    light = [on[(0.1, f)] for f in mod.FC_MAP_FACTORS]
    assert None not in printed + light, on
    assert all(b >= a for a, b in zip(printed, printed[1:], strict=False)), printed
    peak = int(np.argmax(light))
    assert 0 < peak < len(light) - 1 and light[peak] > light[-1] > light[0], light
