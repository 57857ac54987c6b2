"""Describing functions of the actuator nonlinearities (paper Section 4.1.1, 5.3-5.4).

Convention (used by every frequency-domain tool of the package): a harmonic signal is
``x(t) = Re(x̂ e^{iωt})`` and a describing function ``N`` is the complex ratio of the
first harmonic of the nonlinear output to that of the input, so that for a linear
spring–damper ``T = k δ + c δ̇`` it is ``N = k + iωc`` (stiffness + i·damping) [units of
the output per unit input].

Freeplay (dead zone) of half-width ``e`` [rad] on a unit-slope spring, input
``δ = B + A sin φ`` (bias ``B``, amplitude ``A > 0``)::

    f(δ) = (|δ| - e) sgn δ  for |δ| > e,   0 inside the gap

    N(A, B) = 1 - ½[h((e - B)/A) + h((e + B)/A)],
    h(u) = (2/π)[asin u + u √(1 - u²)] for |u| <= 1,  h = sgn u otherwise.

(the first-harmonic integral ``(1/π)∫ 1_contact cos²φ dφ`` after one integration by
parts). Without bias it is the textbook ``N(A) = 1 - (2/π)[asin(e/A) + (e/A)√(1-(e/A)²)]``
for ``A > e`` and 0 for ``A <= e``. ``N`` is real (a symmetric, memoryless element has no
phase) and lies in ``[0, 1]``. A contact *damper* switched with the contact (``c δ̇``
acting only outside the gap) has the same describing gain ``N(A, B)`` on ``iωc``, because
its first-harmonic weight is the same ``cos²φ`` integral.

LuGre friction (Eq. 13, :mod:`flutter_env.model.friction`) has memory, so its describing
function is computed numerically: the shaft is driven with ``δ = A cos ωt``
(``v = -Aω sin ωt``), the bristle equation is integrated to its periodic steady state
with the exact frozen-velocity update (velocity taken at the step midpoint, second order,
stable for any σ0), and the first harmonic of ``T_f = σ0 z + σ1 ż + σ2 v`` gives
``N_f(A, ω) = T̂_f / A`` [N·m/rad]: its real part is the equivalent bristle stiffness,
its imaginary part ``ω c_eq`` the equivalent damping. The position bias does not enter
(LuGre depends on the velocity only). Limits used by the tests: Coulomb friction
(σ0 → ∞, σ1 = σ2 = 0, F_s = F_c) gives ``N_f = i·4F_c/(πA)``; pure pre-sliding (tiny
``A``) gives ``N_f → σ0 + iω(σ1 + σ2)``.
"""

from __future__ import annotations

import math

import numpy as np

from flutter_env.errors import ParameterError, check_nonnegative, check_positive
from flutter_env.model.friction import LuGreParams, bristle_affine_update, friction_torque, stribeck

__all__ = ["freeplay_df", "freeplay_df_numeric", "freeplay_mean", "freeplay_bias", "first_harmonic",
           "lugre_df", "coulomb_df"]


def _h(u: np.ndarray) -> np.ndarray:
    """``(2/π)[asin u + u√(1-u²)]`` clipped to ±1 outside ``|u| <= 1``."""
    uc = np.clip(u, -1.0, 1.0)
    return (2.0 / math.pi) * (np.arcsin(uc) + uc * np.sqrt(1.0 - uc * uc))


def freeplay_df(amplitude: float | np.ndarray, e: float, bias: float | np.ndarray = 0.0) -> np.ndarray:
    """Describing gain ``N(A, B)`` [-] of a unit-slope dead zone of half-width ``e`` [rad].

    Args:
        amplitude: input amplitude ``A`` [rad] (> 0; arrays broadcast with ``bias``).
        e: half-width of the gap [rad] (>= 0; ``e = 0`` gives ``N = 1``).
        bias: mean input ``B`` [rad].

    Returns:
        ``N`` in ``[0, 1]``, same broadcast shape as ``amplitude`` and ``bias``.
    """
    e = check_nonnegative("freeplay e", e)
    A = np.asarray(amplitude, dtype=float)
    if np.any(~np.isfinite(A)) or np.any(A <= 0):
        raise ParameterError("describing-function amplitude must be finite and > 0 rad")
    B = np.asarray(bias, dtype=float)
    if e == 0.0:
        return np.ones(np.broadcast(A, B).shape)
    return 1.0 - 0.5 * (_h((e - B) / A) + _h((e + B) / A))


def _ramp_mean(c: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Mean of ``max(c + A sin φ, 0)`` over a cycle: ``(A/π)[u(π/2 + asin u) + √(1-u²)]``, ``u = c/A``."""
    u = np.clip(c / A, -1.0, 1.0)
    return np.where(c >= A, c, (A / math.pi) * (u * (0.5 * math.pi + np.arcsin(u)) + np.sqrt(1.0 - u * u)))


def freeplay_mean(amplitude: float | np.ndarray, e: float, bias: float | np.ndarray) -> np.ndarray:
    """Mean output [rad] of the unit-slope dead zone for ``δ = B + A sin φ`` (the DC describing function).

    ``mean f = P(B - e) - P(-B - e)`` with ``P(c) = (A/π)[u(π/2 + asin u) + √(1-u²)]``, ``u = c/A``
    clipped to ±1. With a constant preload the mean *force* is fixed, so the mean angle ``B``
    under oscillation follows from this (:func:`freeplay_bias`), not from the static angle.
    """
    A = np.asarray(amplitude, dtype=float)
    B = np.asarray(bias, dtype=float)
    return _ramp_mean(B - e, A) - _ramp_mean(-B - e, A)


def freeplay_bias(amplitude: float, e: float, mean_output: float) -> float:
    """Bias ``B`` [rad] whose oscillation of amplitude ``A`` gives the dead-zone mean ``mean_output``.

    Solves :func:`freeplay_mean` ``(A, e, B) = mean_output`` (monotone in ``B``; inside a gap
    that the motion never leaves any root gives the same, zero, describing gain).
    """
    from scipy.optimize import brentq

    A = check_positive("describing-function amplitude", amplitude)
    if e == 0.0:
        return float(mean_output)
    target = float(mean_output)
    lo, hi = -abs(target) - e - A, abs(target) + e + A

    def f(B: float) -> float:
        return float(freeplay_mean(A, e, B)) - target

    if f(lo) >= 0.0:
        return lo
    if f(hi) <= 0.0:
        return hi
    return float(brentq(f, lo, hi, xtol=1e-15, rtol=1e-13))


def first_harmonic(samples: np.ndarray, axis: int = -1) -> np.ndarray:
    """Complex first-harmonic coefficient ``ĉ`` of one period sampled uniformly.

    ``samples[j] = y(t_j)``, ``t_j = j T/n`` (``j = 0..n-1``); returns ``ĉ`` with
    ``y ≈ Re(ĉ e^{iωt})`` (the rectangle rule, spectrally exact for smooth periodic ``y``).
    """
    y = np.asarray(samples, dtype=float)
    n = y.shape[axis]
    phase = np.exp(-2j * math.pi * np.arange(n) / n)
    shape = [1] * y.ndim
    shape[axis] = n
    return (2.0 / n) * np.sum(y * phase.reshape(shape), axis=axis)


def freeplay_df_numeric(amplitude: float, e: float, bias: float = 0.0, n: int = 1 << 14) -> complex:
    """``N(A, B)`` by the first harmonic of the sampled dead-zone output (check of the formula)."""
    A = check_positive("describing-function amplitude", amplitude)
    phi = 2.0 * math.pi * np.arange(n) / n
    x = bias + A * np.cos(phi)
    out = np.sign(x) * np.maximum(np.abs(x) - e, 0.0)
    return complex(first_harmonic(out) / A)


def coulomb_df(amplitude: float | np.ndarray, fc: float) -> np.ndarray:
    """Coulomb friction ``F_c sgn(δ̇)``: ``N = i·4F_c/(πA)`` [N·m/rad] (equivalent viscous damping)."""
    A = np.asarray(amplitude, dtype=float)
    return 1j * 4.0 * fc / (math.pi * A)


def lugre_df(params: LuGreParams, amplitude: float | np.ndarray, omega: float, *,
             steps_per_period: int = 2048, max_periods: int = 40, rtol: float = 1e-7) -> np.ndarray:
    """Numerical first-harmonic describing function ``N_f(A, ω)`` of LuGre friction.

    Args:
        params: LuGre parameters (``enabled`` is ignored: this is the friction element itself).
        amplitude: shaft amplitude(s) ``A`` [rad] (> 0); all are integrated together.
        omega: angular frequency ω [rad/s] (> 0).
        steps_per_period: integration steps per period (the update is exact for frozen
            velocity; the midpoint velocity makes it second order in the step).
        max_periods: most secant iterations (half-period sweeps) for the periodic state.
        rtol: convergence test on the periodic bristle state, relative to ``min(F_s/σ0, A)``.

    Returns:
        complex ``N_f`` [N·m/rad], shape of ``amplitude``; ``T_f ≈ Re(N_f A e^{iωt})``
        for ``δ = A cos ωt``.
    """
    w = check_positive("describing-function omega", omega)
    A = np.atleast_1d(np.asarray(amplitude, dtype=float))
    if np.any(~np.isfinite(A)) or np.any(A <= 0):
        raise ParameterError("describing-function amplitude must be finite and > 0 rad")
    n = int(steps_per_period)
    if n < 64:
        raise ParameterError(f"steps_per_period must be >= 64 (got {n})")
    p = params
    if n % 2:
        n += 1
    h = 2.0 * math.pi / (w * n)
    half = n // 2
    t_end = h * np.arange(1, half + 1)          # sample instants at step ends, first half period
    t_mid = t_end - 0.5 * h
    v_end = -np.outer(A, w * np.sin(w * t_end))  # (nA, n/2) velocities [rad/s]
    v_mid = -np.outer(A, w * np.sin(w * t_mid))
    c = p.coefficients()  # those of the selected friction law (LuGre, Dahl, ...)
    decay, zss = bristle_affine_update(v_mid, h, c["sigma0"], c["Fc"], c["Fs"], c["Vs"])

    def sweep(z0: np.ndarray) -> np.ndarray:
        z, zs = z0.copy(), np.empty_like(v_end)
        for j in range(half):
            z = zss[:, j] + (z - zss[:, j]) * decay[:, j]
            zs[:, j] = z
        return zs

    # The periodic cycle is odd-symmetric (v(t + T/2) = -v(t) and g is even, so
    # z(t + T/2) = -z(t)): solve the half-period map z0 = -z(T/2) by secant steps,
    # which converges in a few sweeps even in pre-sliding, where the plain iteration
    # forgets its start only at the slow rate σ0 A/g per period.
    scale = np.minimum(float(stribeck(p, 0.0)) / c["sigma0"], A)
    z0 = scale.copy()  # at δ = A after positive motion: bristles bent forward
    r0 = -sweep(z0)[:, -1] - z0
    z1 = z0 + r0
    for _ in range(max(2, int(max_periods))):
        r1 = -sweep(z1)[:, -1] - z1
        if np.all(np.abs(r1) <= rtol * scale):
            break
        dr = r1 - r0
        step = np.where(np.abs(dr) > 1e-300, -r1 * (z1 - z0) / np.where(dr == 0, 1.0, dr), r1)
        z0, r0 = z1, r1
        z1 = z1 + step
    zs = sweep(z1)
    tf_half = friction_torque(p, zs, v_end)
    # samples at t_j = (j+1)h over the whole period (second half by the odd symmetry),
    # then shift the phase reference back to t = 0
    tf = np.concatenate([tf_half, -tf_half], axis=1)
    c = first_harmonic(tf) * np.exp(-1j * w * h)
    out = c / A
    return out.reshape(np.shape(amplitude)) if np.ndim(amplitude) else out[:1].reshape(())
