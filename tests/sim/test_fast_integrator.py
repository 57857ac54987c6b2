"""Accuracy of the fast integrator against the reference simulator (the issue's list).

Cases: linear below and above flutter; freeplay LCO released from δ0 = 0.5, 1, 2°;
freeplay with nominal friction; σ1 ×10; σ0 ×0.1; Fc ×10. Their speeds follow the
model: the flutter speed from the eigenvalues and, for the freeplay cases, the lowest
speed of a quick batched scan where an LCO develops (the calibration of the model may
move it). Where a variant has no LCO in the scanned band the comparison uses the
oscillation while it lasts (the window ends where the reference amplitude is still
``AMP_FLOOR`` of the freeplay), which compares the same dynamics.

Bars: LCO amplitude and frequency within 0.5 % of the reference, growth rate just
above flutter within 1 % of ``Re λ``, second-order convergence when the step is halved,
batched == single bit for bit, σ0 = 6.5e4 (top of Table 4) stable.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cache

import numpy as np
import pytest

from flutter_env.analysis.flutter_eig import eigenvalues, flutter_eig, linear_params
from flutter_env.config import apply_preset
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.friction import TABLE4_RANGES, bristle_update, exp_integrals, scaled
from flutter_env.model.parameters import default_params as _default_params
from flutter_env.sim import _kernels as kr
from flutter_env.sim.batch import BatchStepper, simulate_batch
from flutter_env.sim.fast import DEFAULT_SUBSTEP, FastStepper, MatrixSets, mode_matrices, simulate_fast
from flutter_env.sim.metrics import summarize
from flutter_env.sim.reference import simulate_reference

DUR = 0.5  # simulated time of the reference comparisons [s]
WINDOW = 0.25  # analysis window [s]
REF_RTOL = 1e-9
TOL = 5e-3  # the 0.5 %
AMP_FLOOR = 0.25  # minimum window amplitude, in freeplay half-widths (or δ0 without freeplay)


def default_params():
    """Model v0: the accuracy cases (speeds relative to V_f, tolerances) were chosen on it; on v1
    the freeplay LCOs lie below V_f and the rules that pick the speeds would need re-choosing."""
    return apply_preset(_default_params(), "v0")


# ----------------------------------------------------------------------------- systems and cases
@cache
def _system(freeplay_deg: float = 0.2, friction: bool = False, **factors) -> FinActuatorSystem:
    p = default_params()
    fr = replace(p.friction, enabled=friction)
    if factors:
        fr = scaled(fr, **factors)
    return FinActuatorSystem(replace(p, screw=replace(p.screw, freeplay_deg=freeplay_deg), friction=fr))


@cache
def _flutter_speed() -> float:
    fp = flutter_eig(FinActuatorSystem(linear_params(default_params())))
    assert fp.speed is not None
    return fp.speed


@cache
def _lco_speed(key: tuple, delta0s: tuple[float, ...]) -> float:
    """Lowest scanned speed with a developed freeplay oscillation for every release angle.

    One batched fast run per angle over ``0.97..1.3 V_f``, as long as the comparison:
    not diverged, amplitude between ``e`` and ``5e`` and steady within 15 % over the
    window (an LCO, or one still settling). Off the onset of the LCO on purpose: there
    the amplitude reacts to anything, the integrator's error included. Fallback 1.1 V_f.
    """
    system = _system(*key[:2], **dict(key[2]))
    vf = _flutter_speed()
    grid = np.arange(0.97 * vf, 1.3 * vf, 0.01 * vf)
    e_deg = math.degrees(system.e)
    ok = np.ones(grid.size, bool)
    for d0 in np.radians(delta0s):
        out = simulate_batch(system, grid, DUR, d0)
        for b in range(grid.size):
            sm = summarize(out["t"], out["delta"][b], freeplay=system.e, delta0=d0,
                           diverged=bool(out["diverged"][b]), window=WINDOW)
            ok[b] &= (sm.classification != "diverged" and e_deg <= sm.amplitude_deg <= 5 * e_deg
                      and 0.85 <= sm.amplitude_ratio <= 1.15)
    hit = np.flatnonzero(ok)
    return float(grid[hit[0]]) if hit.size else float(1.1 * vf)


FREEPLAY_D0 = (0.5, 1.0, 2.0)
CASES = {
    # name: (system key (freeplay_deg, friction, factors), speed rule, δ0 [deg])
    "linear_below_flutter": ((0.0, False, ()), ("flutter", 0.97), 0.5),
    "linear_above_flutter": ((0.0, False, ()), ("flutter", 1.01), 0.05),
    "freeplay_lco_d0_0.5": ((0.2, False, ()), ("lco", FREEPLAY_D0), 0.5),
    "freeplay_lco_d0_1": ((0.2, False, ()), ("lco", FREEPLAY_D0), 1.0),
    "freeplay_lco_d0_2": ((0.2, False, ()), ("lco", FREEPLAY_D0), 2.0),
    "freeplay_nominal_friction": ((0.2, True, ()), ("lco", (1.0,)), 1.0),
    "sigma1_x10": ((0.2, True, (("sigma1", 10.0),)), ("lco", (1.0,)), 1.0),
    "sigma0_x0.1": ((0.2, True, (("sigma0", 0.1),)), ("lco", (1.0,)), 1.0),
    "Fc_x10": ((0.2, True, (("Fc", 10.0),)), ("lco", (1.0,)), 1.0),
}


def _case(name: str) -> tuple[FinActuatorSystem, float, float]:
    key, (rule, arg), d0 = CASES[name]
    system = _system(key[0], key[1], **dict(key[2]))
    speed = arg * _flutter_speed() if rule == "flutter" else _lco_speed(key, arg)
    return system, speed, math.radians(d0)


@cache
def _reference(name: str):
    system, speed, d0 = _case(name)
    return simulate_reference(system, speed, DUR, d0, rtol=REF_RTOL, atol_scale=REF_RTOL,
                              output_dt=DEFAULT_SUBSTEP)


def _window_end(t: np.ndarray, delta: np.ndarray, floor: float) -> float:
    """Latest end of a ``WINDOW`` whose reference amplitude (half peak-to-peak) is at least ``floor``."""
    ends = np.arange(t[-1], WINDOW - 1e-12, -0.01)
    for t1 in ends:
        sel = (t >= t1 - WINDOW) & (t <= t1 + 1e-12)
        if 0.5 * np.ptp(delta[sel]) >= floor:
            return float(t1)
    return WINDOW


def _oscillation(system, tr, d0: float, t1: float):
    sel = tr.t <= t1 + 1e-12
    return summarize(tr.t[sel], tr.delta[sel], freeplay=system.e, delta0=d0, window=WINDOW)


def compare(name: str, substep: float = DEFAULT_SUBSTEP) -> dict:
    """Fast against reference on case ``name``: relative amplitude and frequency differences."""
    system, speed, d0 = _case(name)
    ref = _reference(name)
    fast = simulate_fast(system, speed, DUR, d0, substep=substep,
                         record_every=round(DEFAULT_SUBSTEP / substep))
    floor = AMP_FLOOR * (system.e if system.e > 0 else abs(d0))
    # stop before the linear flutter case leaves the angle limit (no finite amplitude after)
    t_ref = ref.t if not ref.diverged else ref.t[ref.t < ref.t_diverged - 0.02]
    t1 = _window_end(t_ref, ref.delta[: t_ref.size], floor)
    sr, sf = _oscillation(system, ref, d0, t1), _oscillation(system, fast, d0, t1)
    n = min(ref.t.size, fast.t.size)
    traj = float(np.max(np.abs(fast.delta[:n] - ref.delta[:n])) / np.max(np.abs(ref.delta[:n])))
    return {"speed": speed, "t1": t1, "class": sr.classification, "amp_ref": sr.amplitude_deg,
            "amp": sf.amplitude_deg / sr.amplitude_deg - 1.0,
            "freq": sf.frequency_hz / sr.frequency_hz - 1.0 if sr.frequency_hz else 0.0,
            "freq_ref": sr.frequency_hz, "traj": traj, "events": (fast.n_events, ref.n_events)}


# ----------------------------------------------------------------------------- the accuracy list
@pytest.mark.parametrize("name", list(CASES))
def test_lco_amplitude_and_frequency_match_reference(name):
    r = compare(name)
    if r["freq_ref"] == 0:
        # no oscillation at all (σ1 x10 overdamps the fin into stick): compare the motion itself
        assert r["traj"] <= TOL, r
        return
    assert abs(r["amp"]) <= TOL, r
    assert abs(r["freq"]) <= TOL, r


def test_growth_rate_just_above_flutter_is_the_eigenvalue():
    """Linear model at 1.02 V_f: fitted exponential growth of δ equals max Re λ within 1 %."""
    system = _system(0.0, False)
    speed = 1.02 * _flutter_speed()
    lam = eigenvalues(FinActuatorSystem(linear_params(default_params())), speed)
    sigma = float(np.max(lam.real))
    assert sigma > 0
    tr = simulate_fast(system, speed, 2.0, 1e-8)
    assert not tr.diverged
    t, d = tr.t, tr.delta
    k = np.flatnonzero((d[1:-1] > d[:-2]) & (d[1:-1] >= d[2:])) + 1  # local maxima
    k = k[t[k] > 0.8]
    # parabolic refinement of each peak value through its three samples
    a, b, c = d[k - 1], d[k], d[k + 1]
    peak = b - 0.125 * (c - a) ** 2 / (a - 2 * b + c)
    tp = t[k] + 0.5 * (a - c) / (a - 2 * b + c) * (t[1] - t[0])
    slope = np.polyfit(tp, np.log(peak), 1)[0]
    assert slope == pytest.approx(sigma, rel=1e-2)


def test_converges_when_the_step_is_halved():
    """Second order: successive differences shrink ~4x as the substep halves (friction + freeplay)."""
    system, speed, d0 = _case("freeplay_nominal_friction")
    hs = [4 * DEFAULT_SUBSTEP, 2 * DEFAULT_SUBSTEP, DEFAULT_SUBSTEP, DEFAULT_SUBSTEP / 2]
    runs = [simulate_fast(system, speed, 0.3, d0, substep=h, record_every=round(hs[0] / h), auto_refine=False)
            for h in hs]
    n = min(r.t.size for r in runs)
    diffs = [np.max(np.abs(runs[i].delta[:n] - runs[i + 1].delta[:n])) for i in range(len(runs) - 1)]
    assert diffs[0] / diffs[1] > 2.5 and diffs[1] / diffs[2] > 2.5, diffs
    ref = _reference("freeplay_nominal_friction")
    rd = ref.delta[:: round(hs[0] / DEFAULT_SUBSTEP)][:n]
    err = [np.max(np.abs(r.delta[:n] - rd)) for r in runs]
    assert err[-1] < err[0] / 4, err


# ----------------------------------------------------------------------------- batch, stiffness
def test_batched_results_equal_single_trajectory_results():
    system = _system(0.2, True)
    vf = _flutter_speed()
    speeds = np.array([0.8, 1.02, 1.1, 1.3, 1.1, 0.95]) * vf
    d0 = np.radians([1.0, 2.0, 0.5, 1.0, 1.5, 3.0])
    e = np.radians([0.2, 0.1, 0.3, 0.2, 0.0, 0.2])
    friction = {"sigma0": np.array([300.0, 30.0, 6.5e4, 300.0, 300.0, 300.0]),
                "sigma1": np.array([2.5, 25.0, 2.5, 2.5, 2.5, 0.25]),
                "Fc": np.array([1.2565, 12.565, 1.2565, 1.2565, 1.2565, 1.2565]),
                "enabled": np.array([1, 1, 1, 0, 1, 1])}
    out = simulate_batch(system, speeds, 0.4, d0, freeplay=e, friction=friction)
    assert out["diverged"].any() and not out["diverged"].all()
    for b in range(speeds.size):
        tr = simulate_fast(system, speeds[b], 0.4, d0[b], freeplay=e[b],
                           friction={k: v[b] for k, v in friction.items()})
        n_sub = round(1e-3 / DEFAULT_SUBSTEP)
        d = tr.delta[::n_sub]
        rec = out["delta"][b]
        assert np.array_equal(d, rec[: d.size]), b
        assert np.all(np.isnan(rec[d.size:])), b
        assert tr.diverged == bool(out["diverged"][b])
        assert tr.n_events == out["n_events"][b]
        if tr.diverged:
            assert tr.t_diverged == out["t_diverged"][b]


def test_parallel_batch_step_equals_serial_step_and_run(monkeypatch):
    """``step_batch`` over every core (chunks of trajectories, one scratch row each) = on one
    thread = ``run_batch``, bit for bit; 71 trajectories (uneven chunks), some diverging."""
    import flutter_env.sim.batch as batch

    system = _system(0.2, True)
    speeds = np.linspace(0.8, 1.3, 71) * _flutter_speed()
    out = simulate_batch(system, speeds, 0.2, np.radians(1.0))
    runs = []
    for serial_work in (0, 10**9):
        monkeypatch.setattr(batch, "SERIAL_WORK", serial_work)
        bs = BatchStepper(system, speeds)
        bs.reset(delta0=np.radians(1.0))
        assert bs.serial() == (serial_work > 0) and bs.SCR.shape[0] == batch.kr.scratch_rows()
        rec = [bs.delta.copy()]
        for _ in range(200):
            bs.step()
            rec.append(np.where(bs.diverged, np.nan, bs.delta))
        runs.append((np.array(rec).T, bs.states.copy()))
    assert out["diverged"].any() and not out["diverged"].all()
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    np.testing.assert_array_equal(runs[0][0], out["delta"])
    np.testing.assert_array_equal(runs[0][1], out["states"])


def test_stepper_api_matches_simulate_fast_and_batch():
    system = _system(0.2, True)
    speed = _flutter_speed()
    d0 = math.radians(1.0)
    tr = simulate_fast(system, speed, 0.05, d0)
    st = FastStepper(system, 500.0)
    st.set_speed(speed)
    st.reset(delta0=d0)
    bs = BatchStepper(system, [speed, 500.0])
    bs.reset(delta0=d0)
    for k in range(50):
        x, info = st.step(4)
        bs.step()
        assert np.array_equal(x, tr.states[4 * (k + 1)])
        assert np.array_equal(x, bs.states[0])
    assert info["t"] == pytest.approx(0.05) and not info["diverged"]
    n = bs.sets.n_computed
    bs.reset([1], speeds=[speed])  # a speed the batch already holds: nothing computed
    assert bs.sets.n_computed == n
    bs.reset([1], speeds=[speed + 1.0])
    assert bs.sets.n_computed == n + 1


def test_sigma0_at_the_top_of_table4_stays_stable():
    """σ0 = 6.5e4: bounded at 1, 2, 4x the default substep; within the bar of the reference.

    The automatic refinement (fast.refinement_level) takes every substep as 2^k pieces
    (ω_b h/2^k <= 0.05, the Stribeck relaxation and σ1; k = 4 here); the trajectory at the
    default substep must be within 1 % of max|δ| of the reference (sampled at the same
    instants, every 5e-4 s for all three substeps).
    """
    s0 = TABLE4_RANGES["sigma0"][1]
    system = _system(0.2, True, sigma0=s0 / 300.0)
    fr = system.params.friction
    speed = 0.9 * _flutter_speed()
    d0 = math.radians(1.0)
    dt = 4 * DEFAULT_SUBSTEP
    ref = simulate_reference(system, speed, 0.5, d0, rtol=REF_RTOL, atol_scale=REF_RTOL, output_dt=dt)
    for h in (DEFAULT_SUBSTEP, 2 * DEFAULT_SUBSTEP, 4 * DEFAULT_SUBSTEP):
        tr = simulate_fast(system, speed, 0.5, d0, substep=h, record_every=round(dt / h))
        assert not tr.diverged and np.all(np.isfinite(tr.states))
        assert np.max(np.abs(tr.delta)) <= d0 * (1 + 1e-9)
        assert np.max(np.abs(tr.states[:, -1])) <= max(fr.Fc, fr.Fs) / fr.sigma0 * (1 + 1e-6)
        assert tr.info["effective_substep"] * math.sqrt(s0 / 0.0105) <= 0.06
        assert tr.t.size == ref.t.size and np.allclose(tr.t, ref.t, rtol=0, atol=1e-12)
        err = np.max(np.abs(tr.delta - ref.delta)) / np.max(np.abs(ref.delta))
        if h == DEFAULT_SUBSTEP:
            assert tr.info["refinement"] == 4
            assert err <= 0.01, err
        else:
            assert err <= 0.02, (h, err)


def test_reference_survives_an_event_before_the_first_output():
    """A segment ended by an event before its first output time (scipy then returns lists).

    Output every 10 ms with friction on: the velocity reversals and freeplay corners
    (every few ms) end most segments before any output instant.
    """
    system = _system(0.2, True)
    tr = simulate_reference(system, 700.0, 0.05, math.radians(1.0), output_dt=0.01)
    assert tr.n_events > 5
    assert np.allclose(tr.t, np.arange(6) * 0.01)
    assert tr.states.shape == (6, system.layout.n_full) and np.all(np.isfinite(tr.states))


def test_relative_freeplay_model_and_batch_cache():
    """The switching function is the system's (relative backlash model); a batch reuses speeds."""
    p = default_params()
    system = FinActuatorSystem(replace(p, screw=replace(p.screw, freeplay_model="relative")))
    speed, d0 = 1.02 * _flutter_speed(), math.radians(1.0)
    ref = simulate_reference(system, speed, 0.3, d0, rtol=REF_RTOL, atol_scale=REF_RTOL,
                             output_dt=DEFAULT_SUBSTEP)
    fast = simulate_fast(system, speed, 0.3, d0)
    n = min(ref.t.size, fast.t.size)
    assert fast.info["freeplay_switches"] > 0
    assert np.max(np.abs(fast.delta[:n] - ref.delta[:n])) <= TOL * np.max(np.abs(ref.delta))
    bs = BatchStepper(system, np.full(8, speed))
    assert len(bs.sets) == 1
    bs.reset(np.arange(8) % 2 == 0, speeds=700.0, delta0=np.radians(0.5))
    assert len(bs.sets) == 2 and np.all(bs.speeds[::2] == 700.0) and np.all(bs.delta[::2] == np.radians(0.5))


# ----------------------------------------------------------------------------- building blocks
def test_matrix_exponentials_are_exact():
    """Kernel maps equal scipy's expm of each mode (Φ, and Γ0 by quadrature identity Γ0 = A⁻¹(Φ - I)B)."""
    import scipy.linalg as sla

    system = _system(0.2, True)
    sets = MatrixSets(system, DEFAULT_SUBSTEP, 8)
    s = sets.slot(700.0)
    n = system.layout.n_lin
    for c, row in enumerate(mode_matrices(system, 700.0)):
        for q, (A, B) in enumerate(row):
            M = sets.mat[s, c, q]
            for k in (0, 3, 8):
                tau = DEFAULT_SUBSTEP / 2**k
                Phi = sla.expm(A * tau)
                scale = np.abs(Phi).max(axis=1, keepdims=True)
                assert np.max(np.abs(M[k, :n, :n].T - Phi) / scale) < 1e-9
                G0 = np.linalg.solve(A, (Phi - np.eye(n)) @ B)
                assert np.allclose(M[k, n:n + 6, :n].T, G0, rtol=1e-7, atol=1e-12 * np.abs(G0).max())
            # output rows: switching value and PID part
            assert np.allclose(M[0, :, n], M[0, :, :n] @ system.switch_row, rtol=0, atol=1e-12)


def test_bristle_solution_is_exact_for_frozen_velocity():
    fr = default_params().friction
    h = DEFAULT_SUBSTEP
    for v in (-3.0, -0.01, 0.2, 5.0):
        for z in (-4e-3, 0.0, 2e-3):
            zb, _, _, _ = kr.bristle_moments(z, v, v, h, fr.sigma0, fr.sigma1, 0.0, fr.Fc, fr.Fs, fr.Vs, v)
            assert zb == pytest.approx(bristle_update(fr, z, v, h), rel=1e-12, abs=1e-18)
    # moments: T linear in time is reproduced exactly (stick, tiny relaxation)
    z1, t1, c0, c1 = kr.bristle_moments(0.0, 0.0, 0.0, h, fr.sigma0, fr.sigma1, 0.3, fr.Fc, fr.Fs, fr.Vs, 0.0)
    assert (z1, t1, c0, c1) == (0.0, 0.0, 0.0, 0.0)


def test_bristle_moments_follow_the_displacement():
    """In stick (σ0 small against the motion) ``Δz`` is the fin's displacement ``h vm``, not ``h (v0+v1)/2``.

    The velocity profile is the quadratic through the end velocities with the step's mean
    velocity ``vm``; a viscous input ``d v`` then has the line with mean ``d vm`` and first
    moment ``d ((v1 - v0)/12 + vm/2)`` exactly. Reversals inside the step (the quadratic's roots)
    split it; the partials of ``bristle_moments_dv`` match finite differences.
    """
    h = DEFAULT_SUBSTEP
    s0, s1, fc, fs, vs = 1e-6, 0.0, 1.0, 1.0, 1.0  # no relaxation: ż = v exactly
    v0, v1, vm = 0.2, 0.3, 0.27
    z1, _, _, _ = kr.bristle_moments(0.0, v0, v1, h, s0, s1, 0.0, fc, fs, vs, vm)
    assert z1 == pytest.approx(h * vm, rel=1e-6)
    _, _, c0, c1 = kr.bristle_moments(0.0, v0, v1, h, 0.0, 0.0, 2.0, fc, fs, vs, vm)
    assert c0 + c1 / 2 == pytest.approx(2.0 * vm, rel=1e-12)  # the mean
    assert c0 / 2 + c1 / 3 == pytest.approx(2.0 * ((v1 - v0) / 12 + vm / 2), rel=1e-12)  # the first moment
    # a dip through zero inside the step: two reversals, and Δz still the displacement
    v0, v1, vm = 0.1, 0.1, -0.05
    assert kr._profile_roots(v0, v1, vm)[0] == 2
    z1, _, _, _ = kr.bristle_moments(0.0, v0, v1, h, s0, s1, 0.0, fc, fs, vs, vm)
    assert z1 == pytest.approx(h * vm, rel=1e-6)
    # partials against central differences (nominal sheet, sliding)
    fr = default_params().friction
    args = (h, fr.sigma0, fr.sigma1, -fr.sigma1, fr.Fc, fr.Fs, fr.Vs)
    z, v0, v1, vm = 1e-3, 2.0, 2.1, 2.06
    out = np.array(kr.bristle_moments_dv(z, v0, v1, *args, vm))
    assert np.allclose(out[:4], kr.bristle_moments(z, v0, v1, *args, vm), rtol=1e-9)
    e = 1e-6
    dv = (np.array(kr.bristle_moments(z, v0, v1 + e, *args, vm))
          - np.array(kr.bristle_moments(z, v0, v1 - e, *args, vm))) / (2 * e)
    dm = (np.array(kr.bristle_moments(z, v0, v1, *args, vm + e))
          - np.array(kr.bristle_moments(z, v0, v1, *args, vm - e))) / (2 * e)
    assert np.allclose(out[[4, 6, 8, 10]], dv, rtol=1e-5, atol=1e-9)
    assert np.allclose(out[[5, 7, 9, 11]], dm, rtol=1e-5, atol=1e-9)


def test_exp_integrals_are_continuous_at_the_series_switch():
    lo = np.array(exp_integrals(0.05 * (1 - 1e-12)))
    hi = np.array(exp_integrals(0.05))
    assert np.allclose(lo, hi, rtol=1e-11)
    lo2 = np.array(kr._exp_integrals_d(0.05 * (1 - 1e-12)))
    hi2 = np.array(kr._exp_integrals_d(0.05))
    assert np.allclose(lo2, hi2, rtol=1e-9)


def test_batch_reset_bookkeeping_equals_the_single_trajectory_one():
    """The compiled reset loop of a batch gives each row what ``init_bookkeeping`` gives it alone."""
    from flutter_env.sim.fast import init_bookkeeping

    system = FinActuatorSystem(default_params())
    rng = np.random.default_rng(5)
    n = 40
    bs = BatchStepper(system, rng.uniform(600.0, 1000.0, n), freeplay=np.radians(rng.uniform(0.0, 0.5, n)))
    x0 = rng.standard_normal((n, bs.X.shape[1])) * 1e-3
    cmd, u_aug = rng.uniform(-0.2, 0.2, n), rng.uniform(-40.0, 40.0, n)
    bs.reset(x0=x0, cmd=cmd, u_aug=u_aug)
    for i in range(n):
        fs, is_ = init_bookkeeping(bs.X[i], bs.TP[i], bs.ip, bs.cp, bs.rows, cmd[i], u_aug[i])
        assert np.array_equal(bs.FS[i], fs, equal_nan=True) and np.array_equal(bs.IS[i], is_)
    assert set(bs.IS[:, kr.IS_M].tolist()) - {0}  # some rows start saturated (the mode is exercised)
