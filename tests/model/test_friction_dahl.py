"""The Dahl friction law (flutter_env.model.friction_dahl) through every path, and the one-home equations.

Closed forms: steady sliding ``T_f = F_c sgn(v) + σ2 v`` (no Stribeck peak), pre-sliding
stiffness σ0, the exact bristle update against Radau; then fast against reference on a
release, the CLI (``--set friction.model=dahl``), the envs (single, vector, custom design)
and the batched studies' path. Also the freeplay regime at ``e = 0`` (screw_fork and
assembly agree) and the balanced zero-order hold used by the LQG design.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flutter_env.errors import ParameterError
from flutter_env.model import friction as fr
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.parameters import default_params
from flutter_env.model.screw_fork import ScrewForkParams, contact_force, freeplay_regime
from flutter_env.sim.batch import BatchStepper
from flutter_env.sim.fast import simulate_fast, trajectory_params
from flutter_env.sim.reference import simulate_reference

DAHL = fr.LuGreParams(model="dahl")


def _dahl_system(**screw) -> FinActuatorSystem:
    p = default_params()
    return FinActuatorSystem(replace(p, friction=DAHL, screw=replace(p.screw, **screw)))


def test_dahl_is_registered_and_validated():
    assert set(fr.FRICTION_MODELS) >= {"lugre", "dahl"}
    c = DAHL.coefficients()
    assert c["sigma1"] == 0.0 and c["Fs"] == c["Fc"] == DAHL.Fc
    assert fr.LuGreParams().coefficients() == {k: getattr(fr.LuGreParams(), k) for k in fr.COEFFICIENTS}
    with pytest.raises(ParameterError, match="friction.model"):
        fr.LuGreParams(model="coulomb?")
    # a projection: mapping mapped coefficients again changes nothing
    assert fr.model_coefficients("dahl", c) == c


@pytest.mark.parametrize("v", [-20.0, -1.0, -0.01, 0.01, 0.5, 3.0])
def test_dahl_steady_sliding_torque_has_no_stribeck_peak(v):
    z = 0.0
    for _ in range(4000):
        z = fr.bristle_update(DAHL, z, v, 1e-2 / abs(v))
    assert z == pytest.approx(math.copysign(DAHL.Fc / DAHL.sigma0, v), rel=1e-12)
    assert fr.friction_torque(DAHL, z, v) == pytest.approx(math.copysign(DAHL.Fc, v) + DAHL.sigma2 * v,
                                                           rel=1e-12)
    assert fr.steady_friction(DAHL, v) == pytest.approx(math.copysign(DAHL.Fc, v) + DAHL.sigma2 * v)


def test_dahl_pre_sliding_stiffness_is_sigma0():
    # from rest, travel x at constant v: z = (F_c/σ0)(1 - exp(-σ0 x/F_c)) exactly (Dahl's curve),
    # so T_f = σ0 z has the stiffness σ0 at x = 0
    for x in (1e-8, 1e-6, 1e-3):
        z, n, v = 0.0, 1000, 1e-3
        for _ in range(n):
            z = fr.bristle_update(DAHL, z, v, x / v / n)
        exact = DAHL.Fc / DAHL.sigma0 * -math.expm1(-DAHL.sigma0 * x / DAHL.Fc)
        assert z == pytest.approx(exact, rel=1e-10)
    x = 1e-8
    z = fr.bristle_update(DAHL, 0.0, 1e-3, x / 1e-3)
    assert fr.friction_torque(DAHL, z, 0.0) / x == pytest.approx(DAHL.sigma0, rel=1e-5)


def test_dahl_exact_bristle_update_matches_radau():
    p = replace(DAHL, sigma0=6.5e4)
    for z0, v, h in ((0.0, 0.3, 1e-4), (2e-5, -1.5, 5e-5), (-1e-5, 0.02, 1e-3)):
        sol = solve_ivp(lambda t, z, v=v: [v - p.sigma0 * abs(v) * z[0] / p.Fc], (0, h), [z0],
                        method="Radau", rtol=1e-12, atol=1e-16)
        assert fr.bristle_update(p, z0, v, h) == pytest.approx(sol.y[0, -1], rel=1e-8, abs=1e-18)
        # and the generic rate is Dahl's right-hand side
        assert fr.bristle_rate(p, z0, v) == pytest.approx(v - p.sigma0 * abs(v) * z0 / p.Fc, rel=1e-14)


def test_dahl_fast_matches_reference_on_a_release():
    system = _dahl_system()
    speed, d0, dur = 720.0, math.radians(1.0), 0.15
    ref = simulate_reference(system, speed, dur, d0, rtol=1e-9, atol_scale=1e-9, output_dt=2.5e-4)
    fast = simulate_fast(system, speed, dur, d0)
    n = min(ref.t.size, fast.t.size)
    scale = np.max(np.abs(ref.delta[:n]))
    assert np.max(np.abs(fast.delta[:n] - ref.delta[:n])) <= 2e-3 * scale
    # the friction torque the signals report is Dahl's, σ0 z + σ2 v
    z, v = fast.states[:, -1], fast.delta_dot
    np.testing.assert_allclose(fast.friction_torque, DAHL.sigma0 * z + DAHL.sigma2 * v, rtol=1e-12,
                               atol=1e-14)
    # and it differs from the LuGre run (the law is really switched)
    lugre = simulate_fast(FinActuatorSystem(default_params()), speed, dur, d0)
    assert np.max(np.abs(lugre.delta - fast.delta)) > 1e-3 * scale


def test_dahl_through_the_batch_path_of_the_studies():
    system = _dahl_system()
    # the studies pass the raw parameters of each variant: the system's law maps them
    raw = {k: np.full(2, getattr(DAHL, k)) for k in fr.COEFFICIENTS}
    bs = BatchStepper(system, [700.0, 700.0], friction={**raw, "enabled": np.ones(2)})
    np.testing.assert_array_equal(bs.TP[0], trajectory_params(system))
    bs.set_params([1], friction={"Fc": 2.0})  # a partial override keeps F_s = F_c
    assert bs.TP[1, fr.COEFFICIENTS.index("Fs") + 1] == 2.0
    # one trajectory of a LuGre system switched to Dahl through the override's model key
    lug = BatchStepper(FinActuatorSystem(default_params()), [700.0], friction={"model": "dahl"})
    np.testing.assert_array_equal(lug.TP[0], trajectory_params(system))


def test_dahl_from_the_cli():
    out = subprocess.run([sys.executable, "-m", "flutter_env", "simulate", "--set", "friction.model=dahl",
                          "--duration", "0.3", "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    dahl = json.loads(out.stdout)
    out = subprocess.run([sys.executable, "-m", "flutter_env", "simulate", "--duration", "0.3", "--json"],
                         capture_output=True, text=True, timeout=300)
    lugre = json.loads(out.stdout)
    assert dahl != lugre
    bad = subprocess.run([sys.executable, "-m", "flutter_env", "simulate", "--set", "friction.model=stick",
                          "--json"], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "friction.model" in bad.stderr and "Traceback" not in bad.stderr


def test_dahl_in_the_envs():
    from flutter_env.envs.fin_flutter import FinFlutterEnv
    from flutter_env.envs.vector import FinFlutterVectorEnv

    kw = {"episode_duration": 0.03, "friction": "nominal", "params": {"friction.model": "dahl"}}
    env = FinFlutterEnv(**kw)
    env.reset(seed=3)
    st = env._stepper  # noqa: SLF001 (the test reads the integrator state it checks against)
    for _ in range(10):
        x_prev = st.x.copy()
        _, _, term, trunc, info = env.step(np.array([0.3], np.float32))
        z, v = st.x[-1], st.x[env.system.i_delta_dot]
        p1 = (DAHL.sigma0 * z + DAHL.sigma2 * v) * v
        p0 = (DAHL.sigma0 * x_prev[-1] + DAHL.sigma2 * x_prev[env.system.i_delta_dot]) * \
            x_prev[env.system.i_delta_dot]
        assert info["friction_power_w"] == pytest.approx(0.5 * (p0 + p1), rel=1e-9, abs=1e-15)
        assert not (term or trunc)
    # a custom design selects the law for an otherwise LuGre model, and the vector env agrees
    custom = {"episode_duration": 0.03, "friction": {"model": "dahl"}}
    single = FinFlutterEnv(**custom)
    venv = FinFlutterVectorEnv(num_envs=2, **custom)
    o1, _ = single.reset(seed=5)
    ov, _ = venv.reset(seed=[5, 6])
    np.testing.assert_array_equal(o1, ov[0])
    for _ in range(10):
        o1, r1, *_ , i1 = single.step(np.array([0.2], np.float32))
        ov, rv, *_, iv = venv.step(np.full((2, 1), 0.2, np.float32))
        np.testing.assert_array_equal(o1, ov[0])
        assert r1 == rv[0] and i1["friction_power_w"] == iv["friction_power_w"][0]
    assert single._stepper.tp[2] == 0.0  # noqa: SLF001 (σ1 = 0: Dahl's coefficients reached the kernel)


def test_freeplay_regime_without_freeplay_is_contact_everywhere():
    system = FinActuatorSystem(replace(default_params(), screw=replace(default_params().screw,
                                                                          freeplay_deg=0.0)))
    for s in (-1e-3, 0.0, 1e-3):
        assert freeplay_regime(s, 0.0) == system.regime_of(s) == 1
    assert freeplay_regime(0.0, 1e-3) == system.regime_of(0.0) * 0 == 0
    # at e = 0, δ = 0 the contact damper acts (it used to see the gap there)
    p = ScrewForkParams(freeplay_deg=0.0)
    assert contact_force(p, 0.0, 0.0, 0.0, 2.0) == pytest.approx(-p.cc * p.Lbc * 2.0)


def test_balanced_zero_order_hold_matches_the_unbalanced_one():
    from scipy.linalg import expm

    from agents.controllers import discretise
    from flutter_env.model.assembly import IN_CMD, IN_UAUG

    system = FinActuatorSystem(default_params())
    A, B = system.linear_system(700.0, 1)
    B = np.asarray(B)[:, [IN_CMD, IN_UAUG]]
    dt = 1e-3
    Ad, Bd = discretise(np.asarray(A), B, dt)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * dt)
    # the same maps to the accuracy the state scales allow (the raw matrix spans ~1e11)
    sc = system.state_scales()[:n]
    np.testing.assert_allclose(Ad / sc[:, None] * sc[None, :], E[:n, :n] / sc[:, None] * sc[None, :],
                               atol=1e-8)
    np.testing.assert_allclose(Bd / sc[:, None], E[:n, n:] / sc[:, None], rtol=1e-6, atol=1e-6 * np.max(
        np.abs(Bd / sc[:, None])))


def test_dahl_in_a_study_matches_run_release():
    from flutter_env.analysis.studies import Variant, run_study
    from flutter_env.sim.release import ReleaseCase, run_release

    base = default_params()
    common = {"delta0_deg": 1.0, "freeplay_deg": 0.2, "friction": True}
    dahl = Variant("dahl", sets=(("friction.model", "dahl"),), **common)
    lugre = Variant("lugre", **common)
    speed = 700.0  # Dahl (no bristle damping σ1) keeps a freeplay LCO here, LuGre damps it out
    lines = run_study(base, [dahl, lugre], [speed], duration=1.0, progress=False)
    ref, _ = run_release(dahl.params(base), ReleaseCase(speed=speed, duration=1.0, delta0_deg=1.0,
                                                        integrator="fast"))
    assert dahl.params(base).friction.model == "dahl"
    assert lines[0]["classification"][0] == ref["classification"]
    assert lines[0]["amplitude_deg"][0] == pytest.approx(ref["amplitude_deg"], rel=1e-9, abs=1e-12)
    assert lines[0]["frequency_hz"][0] == pytest.approx(ref["frequency_hz"], rel=1e-9, abs=1e-12)
    # (classification labels are left to sim.metrics: compare amplitudes, measured 1.25 deg against
    # 3e-6 deg with the stand-in fin v2)
    assert lines[0]["amplitude_deg"][0] > 0.1 > 100 * lines[1]["amplitude_deg"][0]
