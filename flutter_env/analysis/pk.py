"""Frequency-domain flutter by the p–k method (paper Section 4.1.2).

The model: :class:`~flutter_env.analysis.aeroelastic.AeroelasticModel`.

p–k (Hassig, J. Aircraft 8(11), 1971)
    For each speed, each mode iterates ``p`` with the frequency-dependent terms taken at
    ``ω = Im p``: with ``Z(ω) = K(ω) - q∞ Q(iωb/V)``, its real part acts as stiffness and
    ``Im Z/ω`` as viscous damping::

        [p² M + p Im Z(ω)/ω + Re Z(ω)] x = 0,     iterate until Im p = ω.

    ``Re p`` is the p–k damping estimate (exact where it is zero); the flutter speed is
    the lowest speed where a mode's ``Re p`` crosses zero, refined by Brent's method in ``V``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from flutter_env.analysis.aeroelastic import AeroelasticModel
from flutter_env.analysis.numerics import mac, refine_crossing, upcrossings
from flutter_env.errors import ParameterError, check_positive

_NAN_C = complex(math.nan, math.nan)


class _NoRoot(ArithmeticError):
    """The followed mode has no oscillatory root (it turned into a real, divergence root)."""


def pk_solve(model: AeroelasticModel, V: float, omega: float, ref: np.ndarray | None = None,
             tol: float = 1e-11, max_iter: int = 200,
             exclude: tuple[complex, ...] = ()) -> tuple[complex, np.ndarray, int]:
    """Converged p–k root ``p`` [1/s] of the mode near ``omega`` [rad/s] at speed ``V`` [m/s].

    Returns ``(p, displacement eigenvector, iterations)``. The mode is the eigenvalue best
    correlated with ``ref`` (or nearest in frequency when ``ref`` is None); roots within
    1e-6 (relative) of ``exclude`` (other modes' converged roots) are not candidates. The
    fixed point ``ω <- Im p`` switches to secant steps when it converges slowly.
    """
    V = check_positive("p-k speed", V)
    n = model.n
    Minv = np.linalg.inv(model.mass)
    b, q = model.half_chord, 0.5 * model.rho * V * V

    def step(w, ref):
        Z = np.asarray(model.stiffness(w), dtype=complex) - q * model.Q(w * b / V)
        S = np.zeros((2 * n, 2 * n))
        S[:n, n:] = np.eye(n)
        S[n:, :n] = -Minv @ Z.real
        S[n:, n:] = -Minv @ (Z.imag / w)
        lam, vec = np.linalg.eig(S)
        up = lam.imag > 1e-9 * max(w, 1.0)
        for pe in exclude:
            up &= np.abs(lam - pe) > 1e-6 * abs(pe)
        lam, vec = lam[up], vec[:n, up]
        if lam.size == 0:
            raise _NoRoot(f"p-k found no oscillatory root at V = {V:g} m/s")
        if ref is None:
            j = int(np.argmin(np.abs(lam.imag - w)))
        else:
            j = int(np.argmax(mac(ref[:, None], vec)[0] - 1e-3 * np.abs(lam.imag - w) / w))
        return lam[j], vec[:, j]

    w = float(omega)
    r = ref
    hist: list[tuple[float, float]] = []
    for it in range(1, max_iter + 1):
        p, x = step(w, r)
        r = x
        res = p.imag - w
        if abs(res) <= tol * max(w, 1.0):
            return complex(p), x, it
        hist.append((w, res))
        if len(hist) >= 3 and abs(hist[-1][1]) > 0.5 * abs(hist[-2][1]):
            (w0, r0), (w1, r1) = hist[-2], hist[-1]
            w_new = w1 - r1 * (w1 - w0) / (r1 - r0) if r1 != r0 else p.imag
        else:
            w_new = p.imag
        w = max(float(w_new), 1e-6 * max(omega, 1.0))
    return complex(p), x, max_iter


@dataclass
class PkResult:
    """p–k flutter solution and the mode tracks over the speed grid.

    Attributes:
        speed: flutter speed [m/s] (None if none in range); frequency_hz [Hz].
        speeds: (nv,) speed grid [m/s]; frequency_hz_tracks, damping_ratio_tracks, g_tracks:
            (nv, n_modes) ``Im p/2π``, ``-Re p/|p|`` and ``2 Re p/Im p``.
    """

    speed: float | None
    frequency_hz: float | None
    speeds: np.ndarray
    frequency_hz_tracks: np.ndarray
    damping_ratio_tracks: np.ndarray
    g_tracks: np.ndarray
    v_min: float
    v_max: float
    info: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"method": "pk", "flutter_speed_m_s": self.speed, "flutter_frequency_hz": self.frequency_hz,
                "v_min_m_s": self.v_min, "v_max_m_s": self.v_max, "n_speeds": int(self.speeds.size)}


def _pk_track(model: AeroelasticModel, speeds: np.ndarray, state: list, alive: list,
              max_jump: float) -> tuple[np.ndarray, list]:
    """Follow the modes ``state = [(ω, shape)]`` over ``speeds`` (updated in place) -> ``(P, shapes)``."""
    nm = len(state)
    P = np.full((speeds.size, nm), _NAN_C, dtype=complex)
    shapes: list[list[np.ndarray]] = []
    for i, V in enumerate(speeds):
        row = [x for _, x in state]
        for m in range(nm):
            if alive[m]:
                try:
                    P[i, m], row[m], _ = pk_solve(model, float(V), *state[m])
                except _NoRoot:
                    alive[m] = False  # the mode became a real root: stop following it
        # a mode whose root jumped (it turned into a real root and the solver fell onto a
        # neighbour), or that landed on another mode's root, is no longer followed
        for m in range(nm):
            w_prev = state[m][0]
            if alive[m] and abs(P[i, m].imag - w_prev) > max_jump * w_prev:
                alive[m], P[i, m] = False, _NAN_C
        for m in range(nm):
            for o in range(m):
                if alive[m] and alive[o] and abs(P[i, m] - P[i, o]) <= 1e-6 * abs(P[i, o]):
                    lose = m if abs(P[i, m].imag - state[m][0]) >= abs(P[i, o].imag - state[o][0]) else o
                    alive[lose], P[i, lose] = False, _NAN_C
        for m in range(nm):
            if alive[m]:
                state[m] = (max(P[i, m].imag, 1e-6), row[m])
        shapes.append(row)
    return P, shapes


def _vacuum_modes(model: AeroelasticModel, omega0: float, n_iter: int = 50) -> list[tuple[float, np.ndarray]]:
    """Natural frequencies [rad/s] and shapes of ``[K(ω) - ω²M] x = 0`` (each iterated on its own ω)."""
    K0 = np.asarray(model.stiffness(omega0), dtype=complex).real
    lam, vec = scipy.linalg.eig(K0, model.mass)
    out = []
    for j in np.argsort(lam.real):
        if not (np.isfinite(lam[j]) and lam[j].real > 0):
            continue
        w, x = math.sqrt(lam[j].real), vec[:, j]
        for _ in range(n_iter):
            Kw = np.asarray(model.stiffness(w), dtype=complex).real
            l2, v2 = scipy.linalg.eig(Kw, model.mass)
            ok = np.isfinite(l2) & (l2.real > 0)
            if not ok.any():
                break
            corr = np.where(ok, mac(x[:, None], v2)[0], -1)
            i = int(np.argmax(corr))
            w_new, x = math.sqrt(l2[i].real), v2[:, i]
            if abs(w_new - w) < 1e-12 * w:
                w = w_new
                break
            w = w_new
        out.append((w, x))
    return out


def pk_flutter(model: AeroelasticModel, v_min: float = 0.0, v_max: float = 2000.0, n_v: int = 81,
               omega0: float | None = None, xtol: float = 1e-6, max_jump: float = 0.25) -> PkResult:
    """Lowest speed in ``[v_min, v_max]`` where a p–k mode's ``Re p`` crosses zero.

    Modes start from the in-vacuo modes of ``K(ω)`` (iterated to their own frequency; the
    first guess uses ``K(omega0)``, default a trace-based estimate) at the first grid speed
    and are followed over the speed grid by their eigenvectors. A mode whose frequency jumps
    by more than ``max_jump`` (relative) between grid speeds, or that lands on another mode's
    root, has become a real (divergence) root and is no longer followed (NaN in the tracks).
    """
    if not 0 <= v_min < v_max:
        raise ParameterError(f"speed range must satisfy 0 <= v_min < v_max (got {v_min}, {v_max})")
    speeds = np.linspace(v_min, v_max, int(n_v))
    speeds[0] = max(speeds[0], 1e-3 * (v_max - v_min))  # p–k needs V > 0 (k = ωb/V)
    if omega0 is None:
        K = np.asarray(model.stiffness(1.0), dtype=complex).real
        omega0 = math.sqrt(max(np.trace(K) / np.trace(model.mass), 1.0))
    modes = _vacuum_modes(model, float(omega0))
    state = [(w, x) for w, x in modes]
    alive = [True] * len(modes)
    if speeds[0] > 0.02 * v_max:  # seed the modes by a coarse sweep from (almost) still air
        _pk_track(model, np.linspace(1e-3 * v_max, speeds[0], 25)[:-1], state, alive, max_jump)
    P, shapes = _pk_track(model, speeds, state, alive, max_jump)
    nm = len(modes)
    freq = P.imag / (2 * math.pi)
    zeta = -P.real / np.abs(P)
    g = 2.0 * P.real / P.imag
    best: tuple[float, float] | None = None
    for m in range(nm):
        re = np.where(np.isfinite(P[:, m]), P[:, m].real, -np.inf)
        if re[0] >= 0:
            cand = (float(speeds[0]), float(freq[0, m]))
        else:
            up = upcrossings(re)
            if up.size == 0:
                continue
            j = int(up[0])
            w_j, x_j = float(P[j, m].imag), shapes[j][m]

            def re_p(V, w_j=w_j, x_j=x_j):
                return pk_solve(model, float(V), w_j, x_j)[0].real

            try:
                Vf = refine_crossing(re_p, speeds, j, xtol=xtol, rtol=1e-12)
            except (ValueError, _NoRoot):
                continue
            p = pk_solve(model, Vf, w_j, x_j)[0]
            cand = (float(Vf), float(p.imag / (2 * math.pi)))
        if best is None or cand[0] < best[0]:
            best = cand
    speed, frequency = best if best is not None else (None, None)
    return PkResult(speed, frequency, speeds, freq, zeta, g, float(v_min), float(v_max))
