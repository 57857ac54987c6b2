"""Frequency-domain flutter: V–g (k) method with frequency-dependent stiffness (paper Section 4.1.2).

Paper Eq. 18-20, Fig. 11, Fig. 13. The generic model ``[-ω² M + K(ω)] x = q∞ Q(ik) x`` is
:class:`~flutter_env.analysis.aeroelastic.AeroelasticModel`; the p–k method is in
:mod:`~flutter_env.analysis.pk`, the typical-section test case in
:mod:`~flutter_env.analysis.typical_section`. Their public names stay importable from here.

V–g (k method, Eq. 19-20)
    Artificial structural damping ``g`` makes harmonic motion possible at every ``k``::

        K(ω_i) x = λ [M + ρb²/(2k²) Q(ik)] x,     λ = ω²/(1 + ig)

    so ``ω² = |λ|²/Re λ`` and ``g = -Im λ/Re λ`` (``g > 0``: the structure would need negative
    damping, i.e. the system is unstable), ``V = ωb/k``. The stiffness is frozen at a
    reference frequency ``ω_i``; for each of the frequency points (the paper: 82 from 40 to
    120 Hz) the ``k`` sweep gives the speed ``V_i`` and frequency ``f_i`` where a branch's ``g``
    crosses zero upwards (branches are followed by eigenvector correlation, MAC, and the
    crossing is refined by Brent's method in ``k``). The consistent solution is the
    intersection of ``f_i(f_ref,i)`` with the slope-1 line ``f_i = f_ref,i`` (Fig. 11, 13):
    found between neighbouring points of the same branch, then refined by Brent's method in
    the reference frequency (the stiffness is re-evaluated there). At that point ``g = 0`` and
    ``ω = ω_ref``, so the equation is satisfied exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from scipy.optimize import brentq, linear_sum_assignment

from flutter_env.analysis.aeroelastic import (
    AeroelasticModel,
    eig_flutter_generic,
    fin_actuator_model,
    polynomial_state_matrix,
)
from flutter_env.analysis.numerics import mac, refine_crossing, upcrossings
from flutter_env.analysis.pk import PkResult, pk_flutter, pk_solve
from flutter_env.analysis.typical_section import TypicalSection, theodorsen, typical_section
from flutter_env.errors import ParameterError

__all__ = ["AeroelasticModel", "VgResult", "PkResult", "TypicalSection", "vg_branches", "vg_flutter",
           "pk_solve", "pk_flutter", "polynomial_state_matrix", "eig_flutter_generic", "theodorsen",
           "typical_section", "fin_actuator_model"]


def _kmethod_eig(model: AeroelasticModel, K: np.ndarray,
                 k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(ω [rad/s], g, vectors)`` of Eq. 20 at reduced frequency ``k`` (NaN where Re λ <= 0)."""
    b = model.half_chord
    Mbar = model.mass + (model.rho * b * b / (2.0 * k * k)) * model.Q(k)
    lam, vec = scipy.linalg.eig(K, Mbar)
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = np.isfinite(lam) & (lam.real > 0)
        w = np.where(ok, np.abs(lam) / np.sqrt(np.where(ok, lam.real, 1.0)), np.nan)
        g = np.where(ok, -lam.imag / np.where(ok, lam.real, 1.0), np.nan)
    return w, g, vec


def vg_branches(model: AeroelasticModel, omega_ref: float, k_values: np.ndarray) -> dict[str, np.ndarray]:
    """V–g branches at frozen stiffness ``K(omega_ref)`` over the reduced frequencies ``k_values``.

    Branches are matched between neighbouring ``k`` by the MAC of their eigenvectors
    (optimal assignment). Returns ``k`` (nk,), ``speed`` [m/s], ``frequency_hz``, ``g`` (nk, n)
    and ``vectors`` (nk, n, n) (columns = branches).
    """
    K = np.asarray(model.stiffness(float(omega_ref)), dtype=complex)
    kv = np.asarray(k_values, dtype=float)
    n = model.n
    W = np.full((kv.size, n), np.nan)
    G = np.full((kv.size, n), np.nan)
    X = np.zeros((kv.size, n, n), dtype=complex)
    prev = None
    for j, k in enumerate(kv):
        w, g, vec = _kmethod_eig(model, K, float(k))
        if prev is None:
            order = np.argsort(np.where(np.isfinite(w), w, np.inf))
        else:
            cost = 1.0 - mac(prev, vec)
            wp = W[j - 1]
            with np.errstate(invalid="ignore"):
                jump = np.abs(w[None, :] - wp[:, None]) / np.where(wp > 0, wp, 1.0)[:, None]
            cost = cost + np.where(np.isfinite(jump), jump, 10.0)
            _, order = linear_sum_assignment(cost)
        W[j], G[j], X[j] = w[order], g[order], vec[:, order]
        prev = X[j]
    return {"k": kv, "speed": W * model.half_chord / kv[:, None], "frequency_hz": W / (2 * math.pi), "g": G,
            "vectors": X}


@dataclass
class _Crossing:
    speed: float
    frequency_hz: float
    k: float
    vector: np.ndarray


def _match_cost(ref: np.ndarray, w_ref: float | None, vec: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Branch-matching cost: ``1 - MAC`` plus the relative frequency jump (NaN roots excluded)."""
    cost = 1.0 - mac(ref[:, None], vec)[0]
    if w_ref is not None and w_ref > 0:
        cost = cost + np.abs(w - w_ref) / w_ref
    return np.where(np.isfinite(w), cost, np.inf)


def _branch_g(model: AeroelasticModel, K: np.ndarray, k: float, ref: np.ndarray,
              w_ref: float | None = None) -> tuple[float, float, np.ndarray]:
    """``(g, ω, vector)`` of the eigenvalue that continues the branch ``(ref, w_ref)`` at ``k``."""
    w, g, vec = _kmethod_eig(model, K, k)
    j = int(np.argmin(_match_cost(ref, w_ref, vec, w)))
    return float(g[j]), float(w[j]), vec[:, j]


def _crossings(model: AeroelasticModel, omega_ref: float, k_values: np.ndarray, v_min: float,
               v_max: float) -> list[_Crossing]:
    """Upward zero crossings of ``g`` (as ``V`` increases, i.e. ``k`` decreases), refined in ``k``."""
    br = vg_branches(model, omega_ref, k_values)
    K = np.asarray(model.stiffness(float(omega_ref)), dtype=complex)
    out: list[_Crossing] = []
    kv, G = br["k"], br["g"]
    for m in range(model.n):
        g = G[:, m]
        for j in upcrossings(g):  # k decreases along the grid: V increases
            ref, wr = br["vectors"][j, :, m], 2 * math.pi * float(br["frequency_hz"][j, m])
            try:
                kc = refine_crossing(lambda k, ref=ref, wr=wr: _branch_g(model, K, k, ref, wr)[0], kv, j,
                                     xtol=1e-13, rtol=1e-12)
            except ValueError:
                kc = kv[j] - g[j] * (kv[j + 1] - kv[j]) / (g[j + 1] - g[j])
            _, w, vec = _branch_g(model, K, kc, ref, wr)
            V = w * model.half_chord / kc
            if v_min <= V <= v_max:
                out.append(_Crossing(V, w / (2 * math.pi), kc, vec))
    out.sort(key=lambda c: c.speed)
    return out


def _k_grid(omega_ref: float, b: float, v_min: float, v_max: float, n_k: int) -> np.ndarray:
    """Reduced frequencies, decreasing, whose nominal speeds ``ω_ref b/k`` span the range."""
    lo = max(v_min, 1e-3 * v_max) * 0.7
    hi = v_max * 1.4
    return omega_ref * b / np.geomspace(lo, hi, n_k)


@dataclass
class VgResult:
    """V–g flutter solution (paper Fig. 11, 13).

    Attributes:
        speed: flutter speed [m/s] (None if no intersection in range); frequency_hz [Hz].
        reference_hz: (n,) frequency points where the stiffness was evaluated [Hz].
        crossing_speed, crossing_hz: (n,) lowest-speed ``g = 0`` crossing at each point
            (NaN where none), the paper's "flutter frequency line".
        intersections: every consistent solution found ``(speed [m/s], frequency [Hz])``.
        branches: V–g branches at the reference point nearest the flutter frequency (plots).
        refined: whether the intersection was refined in the reference frequency (with
            refinement, a sign change of ``f_i - f_ref,i`` that does not refine to a solution
            is dropped and listed in ``info["unconfirmed_intersections"]``).
    """

    speed: float | None
    frequency_hz: float | None
    reference_hz: np.ndarray
    crossing_speed: np.ndarray
    crossing_hz: np.ndarray
    intersections: list[tuple[float, float]]
    branches: dict[str, np.ndarray] | None
    v_min: float
    v_max: float
    refined: bool = True
    info: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        def clean(a):
            return [None if not np.isfinite(v) else float(v) for v in a]

        return {"method": "vg", "flutter_speed_m_s": self.speed, "flutter_frequency_hz": self.frequency_hz,
                "v_min_m_s": self.v_min, "v_max_m_s": self.v_max,
                "n_frequency_points": int(self.reference_hz.size),
                "reference_frequencies_hz": self.reference_hz.tolist(),
                "crossing_speeds_m_s": clean(self.crossing_speed),
                "crossing_frequencies_hz": clean(self.crossing_hz),
                "intersections": [{"speed_m_s": v, "frequency_hz": f} for v, f in self.intersections]}


def _intersections(model: AeroelasticModel, fr: np.ndarray, per_point: list[list[_Crossing]], refine: bool,
                   v_min: float, v_max: float) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """Slope-1 intersections: ``f_cross - f_ref`` changes sign along a branch -> (found, rejected)."""
    found: list[tuple[float, float]] = []
    rejected: list[tuple[float, float]] = []
    for i in range(fr.size - 1):
        for ca in per_point[i]:
            if not per_point[i + 1]:
                continue
            macs = [float(mac(ca.vector[:, None], cb.vector[:, None])[0, 0]) for cb in per_point[i + 1]]
            jb = int(np.argmax(macs))
            if macs[jb] < 0.5:
                continue
            cb = per_point[i + 1][jb]
            ra, rb = ca.frequency_hz - fr[i], cb.frequency_hz - fr[i + 1]
            if ra == 0.0:
                found.append((ca.speed, ca.frequency_hz))
                continue
            if ra * rb >= 0:
                continue
            t = ra / (ra - rb)
            V_lin = ca.speed + t * (cb.speed - ca.speed)
            f_lin = fr[i] + t * (fr[i + 1] - fr[i])
            if not refine:
                found.append((V_lin, f_lin))
                continue
            ref = _refine_intersection(model, fr[i], fr[i + 1], ca, cb, v_min, v_max)
            if ref is not None:
                found.append(ref)
            else:  # a branch that only touches g = 0 between points, or a branch switch
                rejected.append((V_lin, f_lin))
    return found, rejected


def vg_flutter(model: AeroelasticModel, reference_hz: np.ndarray, v_min: float = 0.0, v_max: float = 2000.0,
               n_k: int = 120, refine: bool = True) -> VgResult:
    """Iterative V–g solution with frequency-dependent stiffness (Fig. 11).

    Args:
        model: the aeroelastic model.
        reference_hz: frequency points [Hz] at which ``K(ω)`` is frozen (the paper: 82 points
            in 40–120 Hz).
        v_min, v_max: speed range [m/s]; n_k: reduced frequencies per sweep.
        refine: refine the slope-1 intersection by root finding in the reference frequency
            (otherwise linear interpolation between the points, as read off Fig. 13).
    """
    if not 0 <= v_min < v_max:
        raise ParameterError(f"speed range must satisfy 0 <= v_min < v_max (got {v_min}, {v_max})")
    fr = np.asarray(reference_hz, dtype=float)
    if fr.ndim != 1 or fr.size < 2 or np.any(~np.isfinite(fr)) or np.any(fr <= 0):
        raise ParameterError("V–g needs at least 2 finite frequency points > 0 Hz")
    b = model.half_chord
    per_point = [_crossings(model, 2 * math.pi * f, _k_grid(2 * math.pi * f, b, v_min, v_max, n_k),
                            v_min, v_max) for f in fr]
    cs = np.array([c[0].speed if c else np.nan for c in per_point])
    cf = np.array([c[0].frequency_hz if c else np.nan for c in per_point])
    found, rejected = _intersections(model, fr, per_point, refine, v_min, v_max)
    found.sort()
    speed = freq = None
    branches = None
    if found:
        speed, freq = found[0]
        j = int(np.argmin(np.abs(fr - freq)))
        branches = vg_branches(model, 2 * math.pi * freq, _k_grid(2 * math.pi * freq, b, v_min, v_max, n_k))
        branches["reference_hz"] = np.array(freq if refine else fr[j])
    return VgResult(speed, freq, fr, cs, cf, found, branches, float(v_min), float(v_max), refine,
                    {"unconfirmed_intersections": rejected})


def _crossing_near(model: AeroelasticModel, omega_ref: float, k_guess: float, ref: np.ndarray,
                   w_guess: float, v_min: float, v_max: float) -> _Crossing | None:
    """The ``g = 0`` crossing of the branch ``(ref, w_guess)`` nearest ``k_guess``.

    The branch is identified at ``k_guess`` and followed outwards in growing steps (1 %, 2 %,
    4 % ... of ``k``) on each side until ``g`` changes sign; Brent's method finishes.
    """
    K = np.asarray(model.stiffness(float(omega_ref)), dtype=complex)
    g0, w0, v0 = _branch_g(model, K, float(k_guess), ref, w_guess)
    if not np.isfinite(g0):
        return None
    # g rises as k falls (speed rises) through an upward crossing
    direction = -1.0 if g0 < 0 else 1.0  # step k down if still stable, else up
    k_a, g_a, w_a, v_a = float(k_guess), g0, w0, v0
    step = 0.01
    for _ in range(12):
        k_b = k_a * (1.0 + direction * step) if direction > 0 else k_a / (1.0 + step)
        g_b, w_b, v_b = _branch_g(model, K, k_b, v_a, w_a)
        if not np.isfinite(g_b):
            return None
        if (g_a < 0) != (g_b < 0):
            lo, hi = sorted((k_a, k_b))
            ref_b, w_rb = v_a, w_a
            try:
                kc = brentq(lambda k, ref_b=ref_b, w_rb=w_rb: _branch_g(model, K, k, ref_b, w_rb)[0], lo, hi,
                            xtol=1e-14, rtol=1e-13)
            except ValueError:
                return None
            _, w, vec = _branch_g(model, K, kc, ref_b, w_rb)
            return _Crossing(w * model.half_chord / kc, w / (2 * math.pi), kc, vec)
        k_a, g_a, w_a, v_a = k_b, g_b, w_b, v_b
        step *= 2.0
    return None


def _refine_intersection(model, fa, fb, ca: _Crossing, cb: _Crossing, v_min, v_max):
    """Root of ``f_cross(f_ref) - f_ref`` between two points, following one branch."""
    def start(c: _Crossing) -> dict:
        return {"k": c.k, "vec": c.vector, "w": 2 * math.pi * c.frequency_hz}

    state = start(ca)

    def resid(f):
        c = _crossing_near(model, 2 * math.pi * f, state["k"], state["vec"], state["w"], v_min, v_max)
        if c is None:
            raise ValueError
        state.update(start(c))
        return c.frequency_hz - f

    try:
        ra = ca.frequency_hz - fa
        rb = cb.frequency_hz - fb
        if ra * rb > 0:
            return None
        fsol = brentq(resid, fa, fb, xtol=1e-12, rtol=1e-12)
        c = _crossing_near(model, 2 * math.pi * fsol, state["k"], state["vec"], state["w"], v_min, v_max)
    except ValueError:
        return None
    if c is None or abs(c.frequency_hz - fsol) > 1e-6 * fsol:
        return None
    return (c.speed, c.frequency_hz)
