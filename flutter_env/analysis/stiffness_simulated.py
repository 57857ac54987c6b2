"""Dynamic stiffness from simulated load tests: H1 swept sine (Eq. 17) and stepped sine.

H1 estimate (Eq. 17)
    Constant-amplitude swept sine: a periodic linear chirp ``T_ext = T0 + T_a sin φ(t)``
    sweeping ``f_a -> f_b`` (15 % beyond the band on each side) over each period ``T_p``.
    After ``n_settle`` periods the next ``n_avg`` periods are split into whole-period
    segments (``scipy.signal.csd``/``welch``, boxcar window, no overlap) and
    ``H1 = P_xy/P_xx`` with ``x = T_ext`` and ``y = δ``. Eq. 17 as printed calls this ratio the
    stiffness; it is the compliance ``δ/T``, so ``k = 1/H1 + ω² J_out``. Whole periods of a
    periodic steady state make the estimate free of leakage (bins at ``m/T_p``; the result
    is interpolated to the requested frequencies with a cubic spline of ``k``). The
    coherence (``scipy.signal.coherence``, same segments) flags what does not repeat from
    period to period (unsettled transients, subharmonic or chaotic response); a
    deterministic nonlinear response to the periodic sweep repeats and keeps it at 1, so
    for the nonlinear actuator H1 is its best linear approximation under that sweep.

Stepped sine with least squares
    For each frequency a separate run ``T_ext = T0 + T_a sin ωt`` from the static preload
    state; after a settling time the last ``n_cycles`` whole cycles of the input and of
    ``δ`` are fitted by least squares with ``{sin ωt, cos ωt, 1, t}`` (the constant and the
    trend absorb the slow integrator transient), ``H = Ŷ/X̂``. ``fit_coherence`` is the
    share of the response's AC power explained by the fitted first harmonic.

Time simulation backends (``integrator``)
    ``"reference"``: :func:`flutter_env.sim.reference.simulate_reference` (Radau with
    located switches; works for every nonlinearity). ``"exact"``: matrix exponentials of
    the linear actuator, allowed only when it is linear (``e = 0`` and friction off):
    first-order hold of the sampled chirp for H1 (amplitude error ``(ωh)²/12``, 5e-4 at
    120 Hz and 10 kHz sampling) and an exactly integrated sine (augmented oscillator) for
    the stepped sine. ``"auto"`` picks ``exact`` for a linear actuator, else ``reference``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.linalg import expm

from flutter_env.analysis.actuator_model import (
    DEFAULT_J_OUT,
    DELTA_LIMIT,
    ActuatorModel,
    StiffnessResult,
    actuator_model_of,
    check_frequencies,
    check_load_amplitude,
    resolve_integrator,
)
from flutter_env.errors import ParameterError, check_positive
from flutter_env.model.assembly import IN_TEXT


def _foh_matrices(A: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x⁺ = Φx + Γ1 u_k + Γ2 (u_{k+1} - u_k)`` for a piecewise-linear scalar input."""
    n = A.shape[0]
    F = np.zeros((n + 2, n + 2))
    F[:n, :n] = A * h
    F[:n, n] = b * h
    F[n, n + 1] = 1.0
    E = expm(F)
    return E[:n, :n], E[:n, n], E[:n, n + 1]


def _simulate_exact_samples(model: ActuatorModel, u: np.ndarray, h: float, x0: np.ndarray) -> np.ndarray:
    """Shaft angle at the sample instants for input samples ``u`` (first-order hold)."""
    A, B = model.system.linear_system(0.0, 1)
    Phi, G1, G2 = _foh_matrices(np.array(A), B[:, IN_TEXT], h)
    i_d = model.system.i_delta
    x = np.array(x0[: A.shape[0]], dtype=float)
    out = np.empty(u.size)
    out[0] = x[i_d]
    du = np.diff(u)
    for k in range(u.size - 1):
        x = Phi @ x + G1 * u[k] + G2 * du[k]
        out[k + 1] = x[i_d]
    return out


def _simulate_reference(model: ActuatorModel, torque: Callable[[float], float], duration: float, dt: float,
                        x0: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    from flutter_env.sim.reference import simulate_reference

    tr = simulate_reference(model.system, 0.0, duration, x0=x0, t_ext=torque, rtol=rtol, output_dt=dt,
                            delta_limit=DELTA_LIMIT)
    if tr.diverged:
        raise ParameterError(f"the actuator response left ±{math.degrees(DELTA_LIMIT):g} deg "
                             "(reduce --amplitude)")
    return tr.t, tr.delta


def h1_estimate(x: np.ndarray, y: np.ndarray, fs: float,
                nperseg: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """H1 frequency response ``P_xy/P_xx`` and coherence of input ``x`` and output ``y``.

    ``scipy.signal.csd``/``welch``/``coherence`` with the same segments: boxcar window of
    ``nperseg`` samples, no overlap, mean removed. With a periodic input whose period is
    ``nperseg`` samples and a periodic steady state this is leakage-free at the bins
    ``m·fs/nperseg``. Returns ``(f [Hz], H, coherence)``.
    """
    from scipy.signal import coherence, csd, welch

    kw = dict(fs=fs, window="boxcar", nperseg=int(nperseg), noverlap=0, detrend="constant")
    f, pxy = csd(x, y, **kw)
    _, pxx = welch(x, **kw)
    _, coh = coherence(x, y, **kw)
    with np.errstate(invalid="ignore", divide="ignore"):
        return f, pxy / pxx, coh


def h1_stiffness(source, freqs_hz, torque_amplitude: float, delta0: float = 0.0, *, period: float = 1.0,
                 n_settle: int = 1, n_avg: int = 2, fs: float = 10000.0, margin: float = 0.15,
                 integrator: str = "auto", rtol: float = 1e-6,
                 j_out: float = DEFAULT_J_OUT) -> StiffnessResult:
    """H1 estimate ``P_xy/P_xx`` from a periodic constant-amplitude swept sine (Eq. 17).

    Args:
        source: parameters, a system, or an :class:`ActuatorModel`.
        freqs_hz: frequencies [Hz] where the estimate is reported (interpolated between bins).
        torque_amplitude: sweep amplitude ``T_a`` [N·m]; delta0: mean shaft deflection [rad].
        period: sweep period ``T_p`` [s] (bin spacing 1/T_p); n_settle, n_avg: periods
            discarded and averaged; fs: sampling rate [Hz]; margin: sweep extension beyond
            the band, as a fraction of its width; integrator: ``auto|exact|reference``;
            rtol: reference-integrator tolerance; j_out: shaft inertia [kg·m²].
    """
    m = actuator_model_of(source, j_out)
    f = check_frequencies(freqs_hz)
    Ta = check_load_amplitude(torque_amplitude)
    Tp = check_positive("period", period)
    if int(n_avg) < 1 or int(n_settle) < 0:
        raise ParameterError("n_avg must be >= 1 and n_settle >= 0")
    integ = resolve_integrator(m, integrator)
    N = int(round(check_positive("fs", fs) * Tp))
    h = Tp / N
    span = f.max() - f.min()
    fa = max(f.min() - margin * span, 2.0 / Tp)
    fb = f.max() + margin * max(span, f.max() * 0.1)
    if fb >= 0.25 / h:
        raise ParameterError(f"fs must exceed 4x the highest swept frequency (got {fs:g} Hz)")
    # whole number of cycles per period: the periodic sweep is continuous in value
    cycles = math.ceil(0.5 * (fa + fb) * Tp)
    fb = 2.0 * cycles / Tp - fa
    T0, x0 = m.static_state(delta0)

    def chirp(t):
        tau = np.mod(t, Tp)
        return T0 + Ta * np.sin(2 * math.pi * (fa * tau + 0.5 * (fb - fa) * tau * tau / Tp))

    n_tot = (int(n_settle) + int(n_avg)) * N
    t = np.arange(n_tot + 1) * h
    if integ == "exact":
        y = _simulate_exact_samples(m, chirp(t), h, x0)
    else:
        ts, y = _simulate_reference(m, lambda s: float(chirp(s)), float(t[-1]), h, x0, rtol)
        if ts.size != t.size:
            y = np.interp(t, ts, y)
    x = chirp(t)
    sel = slice(int(n_settle) * N, n_tot)
    fb_bins, H, coh = h1_estimate(x[sel], y[sel], 1.0 / h, N)
    keep = (fb_bins >= f.min() - 3.0 / Tp) & (fb_bins <= f.max() + 3.0 / Tp) & (fb_bins > 0)
    fk = fb_bins[keep]
    Hk = H[keep]
    wk = 2 * math.pi * fk
    kk = 1.0 / Hk + wk * wk * m.j_out
    k = _interp_complex(fk, kk, f)
    Hf = _interp_complex(fk, Hk, f)
    return StiffnessResult("h1", f, k, np.abs(Hf) * Ta, np.interp(f, fk, coh[keep]), Ta, float(delta0), T0,
                           m.j_out, {"integrator": integ, "sweep_period_s": Tp, "sweep_f_start_hz": fa,
                                     "sweep_f_stop_hz": fb, "n_settle_periods": int(n_settle),
                                     "n_avg_periods": int(n_avg), "sample_rate_hz": 1.0 / h,
                                     "simulated_time_s": float(t[-1]), "bin_spacing_hz": 1.0 / Tp})


def _interp_complex(x: np.ndarray, y: np.ndarray, xi: np.ndarray) -> np.ndarray:
    if x.size < 2:
        raise ParameterError("too few frequency bins in the band: lengthen the sweep period")
    if x.size < 4:
        return np.interp(xi, x, y.real) + 1j * np.interp(xi, x, y.imag)
    return CubicSpline(x, y.real)(xi) + 1j * CubicSpline(x, y.imag)(xi)


def _sine_run_exact(model: ActuatorModel, w: float, T0: float, Ta: float, x0: np.ndarray, h: float,
                    n_steps: int) -> np.ndarray:
    """Exact response to ``T0 + Ta sin ωt`` sampled every ``h``: oscillator states appended to A."""
    A, B = model.system.linear_system(0.0, 1)
    n = A.shape[0]
    b = B[:, IN_TEXT]
    F = np.zeros((n + 3, n + 3))
    F[:n, :n] = A
    F[:n, n] = b * Ta      # sin state
    F[:n, n + 2] = b * T0  # constant state
    F[n, n + 1] = w        # d/dt sin = ω cos
    F[n + 1, n] = -w       # d/dt cos = -ω sin
    Phi = expm(F * h)
    z = np.zeros(n + 3)
    z[:n] = x0[:n]
    z[n + 1] = 1.0
    z[n + 2] = 1.0
    i_d = model.system.i_delta
    out = np.empty(n_steps + 1)
    out[0] = z[i_d]
    for k in range(n_steps):
        z = Phi @ z
        out[k + 1] = z[i_d]
    return out


def stepped_sine_stiffness(source, freqs_hz, torque_amplitude: float, delta0: float = 0.0, *,
                           n_cycles: int = 10, settle_time: float = 0.15, settle_cycles: int = 5,
                           samples_per_cycle: int = 64, integrator: str = "auto", rtol: float = 1e-6,
                           j_out: float = DEFAULT_J_OUT) -> StiffnessResult:
    """Stepped-sine FRF with least-squares first-harmonic estimation at each frequency.

    Args:
        n_cycles: whole cycles fitted; settle_time [s] / settle_cycles: settling before them
            (the longer of the two, rounded up to whole cycles); samples_per_cycle: output
            rate. Other arguments as :func:`h1_stiffness`.
    """
    m = actuator_model_of(source, j_out)
    f = check_frequencies(freqs_hz)
    Ta = check_load_amplitude(torque_amplitude)
    if int(n_cycles) < 1 or int(samples_per_cycle) < 8:
        raise ParameterError("n_cycles must be >= 1 and samples_per_cycle >= 8")
    integ = resolve_integrator(m, integrator)
    T0, x0 = m.static_state(delta0)
    spc, nc = int(samples_per_cycle), int(n_cycles)
    k = np.empty(f.size, dtype=complex)
    amp = np.empty(f.size)
    share = np.empty(f.size)
    sim_time = 0.0
    for j, fj in enumerate(f):
        w = 2 * math.pi * fj
        n_settle = max(int(settle_cycles), math.ceil(settle_time * fj))
        h = 1.0 / (fj * spc)
        n_steps = (n_settle + nc) * spc
        t = np.arange(n_steps + 1) * h
        if integ == "exact":
            y = _sine_run_exact(m, w, T0, Ta, x0, h, n_steps)
        else:
            load = lambda s, w=w: T0 + Ta * math.sin(w * s)  # noqa: E731
            ts, y = _simulate_reference(m, load, float(t[-1]), h, x0, rtol)
            if ts.size != t.size:
                y = np.interp(t, ts, y)
        sim_time += float(t[-1])
        sel = slice(n_settle * spc, n_steps)  # whole cycles, endpoint excluded
        ts_, ys = t[sel], y[sel]
        xs = T0 + Ta * np.sin(w * ts_)
        tm = ts_ - ts_.mean()
        R = np.column_stack([np.sin(w * ts_), np.cos(w * ts_), np.ones_like(ts_), tm])
        cy, *_ = np.linalg.lstsq(R, ys, rcond=None)
        cx, *_ = np.linalg.lstsq(R, xs, rcond=None)
        Y = cy[1] - 1j * cy[0]   # a sin + b cos = Re((b - ia) e^{iωt})
        X = cx[1] - 1j * cx[0]
        H = Y / X
        k[j] = 1.0 / H + w * w * m.j_out
        amp[j] = abs(Y)
        ac = ys - R[:, 2:] @ cy[2:]
        share[j] = float((0.5 * abs(Y) ** 2) / max(np.mean(ac * ac), 1e-300))
    return StiffnessResult("stepped-sine", f, k, amp, np.minimum(share, 1.0), Ta, float(delta0), T0, m.j_out,
                           {"integrator": integ, "n_cycles": nc, "settle_time_s": float(settle_time),
                            "samples_per_cycle": spc, "simulated_time_s": sim_time})


