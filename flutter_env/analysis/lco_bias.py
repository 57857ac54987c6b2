"""Limit cycles by the dual-input describing function: bias + first harmonic (paper Figs. 15, 18).

:func:`flutter_env.analysis.lco_prediction.lco_curve` assumes a cycle about zero. A cycle
of the freeplay model can also sit about a mean (one-sided cycles, which the stand-in fin v0
shows); this module looks for both, and says which are attractors.

The dead-zone argument is taken as ``s(t) = B + A sin ωt`` (bias ``B``, amplitude ``A``,
both [rad]). The model (:class:`~flutter_env.model.assembly.FinActuatorSystem`) is piecewise
affine: in the gap ``ẋ = A_g x``, in contact ``ẋ = A_± x + b_±`` with
``A_± - A_g = g_k r_s + g_c r_ṡ`` (the contact spring on ``s`` and the contact damper on
``ṡ``) and ``b_± = ∓ g_k e``, so that the contact terms are ``g_k f(s) + g_c ṡ 1_contact``
with the unit dead zone ``f``. Replacing each term by its bias and first harmonic
(:mod:`flutter_env.analysis.describing`):

* **first harmonic** — ``f`` and the switched damper both have the gain ``N1(A, B)``
  (:func:`~flutter_env.analysis.describing.freeplay_df`): the quasi-linear matrix
  ``A_g + N1 (A_+ - A_g)`` (plus the LuGre sheet's ``N_f(A, ω)`` as a spring ``Re N_f``
  and a damper ``Im N_f/ω`` on the shaft) is neutrally stable at ``(V, ω)``. This gives
  ``V(A, B)`` and the frequency, as ``lco_curve(method="eig")`` does for ``B = 0``.
* **bias** — the cycle average of ``ẋ`` vanishes: ``0 = A_g x̄ + g_k m(A, B)`` with the
  dead-zone mean ``m`` (:func:`~flutter_env.analysis.describing.freeplay_mean`; the
  switched damper's mean ``∮ṡ 1_contact dt`` is zero over a period, and so is the LuGre
  torque's, which depends on the velocity only). With ``β(V) = -r_s A_g⁻¹ g_k`` (the
  static compliance of the loop seen by the dead zone) the bias equation is
  ``B = β(V) m(A, B)``. ``B = 0`` always solves it (the symmetric branch); biased
  branches are the roots ``B > 0`` (and their mirror images ``-B``).

Stability of a branch point (both must hold for an attractor that a release can settle on):

* **amplitude** — along the branch ``dV/dA > 0`` (a slightly larger cycle meets a
  quasi-linear system below its flutter speed and decays back);
* **bias** — the slow (mean) motion about the cycle is the quasi-static system with the
  incremental mean gain ``N0 = ∂m/∂B(A, B)`` (the fraction of the period in contact):
  ``A_g + N0 (A_+ - A_g)`` must have no real root in the right half plane. On a fin whose
  shaft is statically divergent in the gap a symmetric cycle that spends long enough in the
  gap fails this test and the cycle moves onto one face.

Units: angles in rad internally, ``A/e`` and ``B/e`` in the results; speeds m/s; Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import brentq

from flutter_env.analysis.describing import freeplay_df, freeplay_mean
from flutter_env.errors import ParameterError
from flutter_env.model.assembly import IN_ONE, FinActuatorSystem

__all__ = ["BiasedLcoPoint", "BiasedLcoCurve", "biased_lco_curve", "QuasiLinear"]

#: Roots with |Im| below this [rad/s] count as non-oscillatory (divergence / mean motion).
_REAL_ROOT = 2 * math.pi * 1.0


class QuasiLinear:
    """The friction-free assembly's regime matrices and the quasi-linear problems built on them."""

    def __init__(self, system: FinActuatorSystem, lugre=None, band: tuple[float, float] = (30.0, 80.0)):
        p = system.params
        if system.e <= 0:
            raise ParameterError("a describing-function LCO needs a freeplay: screw.freeplay_deg must be > 0")
        no_sheet = replace(p, friction=replace(p.friction, enabled=False))
        self.plain = FinActuatorSystem(no_sheet, fin=system.fin, aero=system.aero)
        self.e = system.e
        self.lugre = lugre  # ω -> N_f(A, ω) for the current amplitude, or None
        self.band = band  # frequencies [Hz] of the flutter mode whose cycles are sought
        self.r = np.asarray(self.plain.switch_row)
        pl = self.plain
        self._shaft = pl.layout.n_mech - 1

    def regimes(self, V: float):
        """``(A_g, A_+, g_k)`` at speed ``V``."""
        Ag, Bg = self.plain.linear_system(V, 0)
        Ap, Bp = self.plain.linear_system(V, 1)
        _, Bm = self.plain.linear_system(V, -1)
        g_k = (Bm[:, IN_ONE] - Bp[:, IN_ONE]) / (2.0 * self.e)
        return Ag, Ap, g_k

    def matrix(self, V: float, N: float, kf: tuple[float, float] | None = None) -> np.ndarray:
        """Quasi-linear state matrix ``A_g + N (A_+ - A_g)`` (+ friction spring/damper ``kf``)."""
        Ag, Ap, _ = self.regimes(V)
        A = Ag + N * (Ap - Ag)
        if kf is not None:
            pl = self.plain
            M = pl.second_order(V, 1)[0]
            col = np.linalg.solve(M, np.eye(M.shape[0])[:, self._shaft])
            A = A.copy()
            A[pl.layout.vel, pl.i_delta] -= col * kf[0]
            A[pl.layout.vel, pl.i_delta_dot] -= col * kf[1]
        return A

    def bias_gain(self, V: float) -> float:
        """``β(V) = -r_s A_g⁻¹ g_k``: the mean of ``s`` per unit mean dead-zone output."""
        Ag, _, g_k = self.regimes(V)
        return float(-self.r @ np.linalg.solve(Ag, g_k))

    def mean_motion_stable(self, V: float, N0: float) -> bool:
        """No real root of ``A_g + N0 (A_+ - A_g)`` in the right half plane."""
        lam = np.linalg.eigvals(self.matrix(V, N0))
        real = lam[np.abs(lam.imag) < _REAL_ROOT]
        return bool(real.size == 0 or np.max(real.real) < 0)

    def _growth(self, V: float, N: float, kf) -> tuple[float, np.ndarray]:
        lam = np.linalg.eigvals(self.matrix(V, N, kf))
        osc = lam[np.abs(lam.imag) > _REAL_ROOT]
        return float(np.max(osc.real)), osc

    def flutter(self, N: float, v_min: float, v_max: float, f0: float = 50.0, n_grid: int = 41,
                n_iter: int = 20) -> tuple[float, float]:
        """Lowest neutral speed of the oscillatory roots and its frequency ``(V [m/s], f [Hz])``.

        With a friction DF the frequency is iterated to a fixed point (NaN if it does not settle,
        or if the neutral root lies outside ``band`` [Hz]: another mode than the flutter mode).
        """
        speeds = np.linspace(v_min, v_max, n_grid)
        f = f0
        for _ in range(n_iter if self.lugre is not None else 1):
            kf = None
            if self.lugre is not None:
                w = 2 * math.pi * f
                nf = complex(self.lugre(w))
                kf = (nf.real, nf.imag / w)
            g = np.array([self._growth(v, N, kf)[0] for v in speeds])
            if g[0] >= 0:
                return math.nan, math.nan  # unstable at the bottom of the range: no bracket
            up = np.nonzero((g[:-1] < 0) & (g[1:] >= 0))[0]
            if up.size == 0:
                return math.nan, math.nan
            k = int(up[0])
            Vn = float(brentq(lambda v, kf=kf: self._growth(v, N, kf)[0], speeds[k], speeds[k + 1],
                              xtol=1e-3))
            osc = self._growth(Vn, N, kf)[1]
            fn = float(abs(osc[np.argmax(osc.real)].imag) / (2 * math.pi))
            if not self.band[0] <= fn <= self.band[1]:
                return math.nan, math.nan
            if self.lugre is None or abs(fn - f) < 1e-6 * fn:
                return Vn, fn
            f = fn
        return math.nan, math.nan


def _mean_slope(A: float, e: float, B: float, h: float = 1e-6) -> float:
    """``∂m/∂B`` [-] by a central difference (the fraction of the period in contact)."""
    d = h * max(e, A)
    return float((freeplay_mean(A, e, B + d) - freeplay_mean(A, e, B - d)) / (2 * d))


@dataclass
class BiasedLcoPoint:
    """One solution of the dual-input balance (angles over ``e``)."""

    amplitude_over_e: float
    bias_over_e: float
    speed_m_s: float
    frequency_hz: float
    first_harmonic_gain: float
    mean_gain: float
    bias_stable: bool
    amplitude_stable: bool = False
    branch: str = "symmetric"

    @property
    def stable(self) -> bool:
        return self.bias_stable and self.amplitude_stable

    def to_dict(self) -> dict:
        return {"amplitude_over_e": self.amplitude_over_e, "bias_over_e": self.bias_over_e,
                "speed_m_s": self.speed_m_s, "frequency_hz": self.frequency_hz,
                "first_harmonic_gain": self.first_harmonic_gain, "mean_gain": self.mean_gain,
                "bias_stable": self.bias_stable, "amplitude_stable": self.amplitude_stable,
                "stable": self.stable, "branch": self.branch}


@dataclass
class BiasedLcoCurve:
    """The symmetric and biased branches; ``points`` sorted by branch, then amplitude."""

    points: list[BiasedLcoPoint]
    e: float
    friction: bool
    info: dict = field(default_factory=dict)

    def branch(self, name: str, stable_only: bool = False) -> list[BiasedLcoPoint]:
        return [p for p in self.points if p.branch == name and (p.stable or not stable_only)]

    def stable_points(self) -> list[BiasedLcoPoint]:
        return [p for p in self.points if p.stable]

    def to_dict(self) -> dict:
        return {"freeplay_deg": math.degrees(self.e), "friction": self.friction, **self.info,
                "points": [p.to_dict() for p in self.points]}


def _lugre_spline(system: FinActuatorSystem, A: float, f_lo: float, f_hi: float, n: int, steps: int):
    from scipy.interpolate import CubicSpline

    from flutter_env.analysis.describing import lugre_df

    w = 2 * math.pi * np.linspace(f_lo, f_hi, max(int(n), 4))
    vals = np.array([complex(lugre_df(system.params.friction, A, wi, steps_per_period=steps)) for wi in w])
    return CubicSpline(w, vals)


def _solve_point(ql: QuasiLinear, A: float, B: float, v_range: tuple[float, float], f0: float,
                 branch: str) -> BiasedLcoPoint | None:
    e = ql.e
    n1 = float(freeplay_df(A, e, B))
    V, f = ql.flutter(n1, *v_range, f0=f0)
    if not math.isfinite(V):
        return None
    n0 = _mean_slope(A, e, B)
    return BiasedLcoPoint(A / e, B / e, V, f, n1, n0, ql.mean_motion_stable(V, n0), branch=branch)


def _bias_roots(ql: QuasiLinear, A: float, v_range: tuple[float, float], f0: float,
                bias_grid: np.ndarray) -> list[float]:
    """Roots ``B > 0`` of ``B - β(V(A, B)) m(A, B)`` on ``bias_grid`` [rad] (refined by brentq)."""
    e = ql.e

    def resid(B: float) -> float:
        V, _ = ql.flutter(float(freeplay_df(A, e, B)), *v_range, f0=f0)
        if not math.isfinite(V):
            return math.nan
        return B - ql.bias_gain(V) * float(freeplay_mean(A, e, B))

    vals = np.array([resid(b) for b in bias_grid])
    roots = []
    for k in range(bias_grid.size - 1):
        a, b = vals[k], vals[k + 1]
        if np.isfinite(a) and np.isfinite(b) and a * b < 0:
            roots.append(float(brentq(resid, bias_grid[k], bias_grid[k + 1], xtol=1e-6 * e)))
    return roots


def _mark_amplitude_stability(points: list[BiasedLcoPoint]) -> None:
    """``dV/dA > 0`` along each branch (one-sided differences at the ends)."""
    for name in {p.branch for p in points}:
        br = sorted((p for p in points if p.branch == name), key=lambda p: p.amplitude_over_e)
        if len(br) < 2:
            continue
        a = np.array([p.amplitude_over_e for p in br])
        v = np.array([p.speed_m_s for p in br])
        dv = np.gradient(v, a)
        for p, d in zip(br, dv, strict=True):
            p.amplitude_stable = bool(d > 0)


def biased_lco_curve(system: FinActuatorSystem, amplitude_over_e: np.ndarray | None = None, *,
                     friction: bool | None = None, biased: bool = True, v_min: float = 300.0,
                     v_max: float = 1200.0, bias_over_e: np.ndarray | None = None, f0: float = 50.0,
                     n_lugre_freq: int = 7, lugre_steps: int = 512, f_band: tuple[float, float] = (30.0, 80.0)
                     ) -> BiasedLcoCurve:
    """Symmetric and (``biased=True``) biased LCO branches with their stability.

    Args:
        system: the fin–actuator system (freeplay ``e > 0``).
        amplitude_over_e: first-harmonic amplitudes ``A/e`` (default 24 points, 0.3-40; the
            symmetric branch uses those > 1: a cycle about zero must reach the contacts).
        friction: include the LuGre sheet's DF (default: as ``system.params`` says).
        biased: also solve the bias equation for ``B > 0``.
        v_min, v_max: speed range of the quasi-linear flutter search [m/s].
        bias_over_e: grid of ``B/e`` bracketing biased roots (default 0.02-(A/e + 3)).
        f0: starting frequency of the friction iteration [Hz].
        n_lugre_freq, lugre_steps, f_band: LuGre DF table (frequencies in ``f_band`` [Hz]).
    """
    ratios = np.asarray(np.geomspace(0.3, 40.0, 24) if amplitude_over_e is None else amplitude_over_e,
                        dtype=float)
    if ratios.ndim != 1 or ratios.size == 0 or np.any(~np.isfinite(ratios)) or np.any(ratios <= 0):
        raise ParameterError("amplitude_over_e must be a list of finite values > 0")
    fric = system.friction_on if friction is None else bool(friction)
    ql = QuasiLinear(system, band=f_band)
    e = ql.e
    points: list[BiasedLcoPoint] = []
    for r in ratios:
        A = float(r * e)
        ql.lugre = _lugre_spline(system, A, *f_band, n_lugre_freq, lugre_steps) if fric else None
        if r > 1.0:
            p = _solve_point(ql, A, 0.0, (v_min, v_max), f0, "symmetric")
            if p is not None:
                points.append(p)
        if not biased:
            continue
        grid = e * (np.geomspace(0.02, r + 3.0, 16) if bias_over_e is None else np.asarray(bias_over_e))
        # the smallest bias whose cycle still enters the gap (B - A < e): one biased branch
        for B in [b for b in _bias_roots(ql, A, (v_min, v_max), f0, grid) if b - A < e][:1]:
            p = _solve_point(ql, A, B, (v_min, v_max), f0, "biased")
            if p is not None:
                points.append(p)
    _mark_amplitude_stability(points)
    points.sort(key=lambda p: (p.branch, p.amplitude_over_e))
    return BiasedLcoCurve(points, e, fric, {"v_min_m_s": v_min, "v_max_m_s": v_max})
