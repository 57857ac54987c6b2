"""Linear flutter from the eigenvalues of the coupled state matrix (``--method eig``).

The linear model is the assembly's linear part in the contact regime (``e`` taken
as 0, i.e. the actuator with no freeplay) with the PID holding zero. Friction is
either left out (``friction="none"``, the paper's Section 5.2 case; the LuGre
state then has no dynamics and is dropped, so its zero eigenvalue does not read
as marginal stability) or linearised in stick (``"stick"``: bristle spring σ0 and
damping σ1 + σ2 on the fin shaft).

The flutter speed is the lowest speed at which the largest real part of the
eigenvalues crosses zero, bracketed on a grid and refined by Brent's method to
``xtol`` m/s. Modes are tracked over a speed grid by eigenvector correlation (MAC).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from flutter_env.analysis.numerics import first_upcrossing, mac
from flutter_env.errors import ParameterError
from flutter_env.model.assembly import IN_TB, FinActuatorSystem
from flutter_env.model.parameters import SystemParams


def linear_params(params: SystemParams) -> SystemParams:
    """The paper's linear case: no freeplay, no friction sheet."""
    return replace(params, screw=replace(params.screw, freeplay_deg=0.0),
                   friction=replace(params.friction, enabled=False))


def state_matrix(system: FinActuatorSystem, V: float, friction: str = "none") -> np.ndarray:
    """Linear state matrix at speed ``V`` [m/s] (contact regime, saturation inactive)."""
    A, B = system.linear_system(V, 1)
    if friction == "none":
        return np.array(A)
    if friction != "stick":
        raise ParameterError(f"friction must be 'none' or 'stick' (got {friction!r})")
    fr = system.params.friction
    As = np.array(A)
    iv = system.i_delta_dot
    # In stick ż = δ̇, so z = δ − δ_s with δ_s the angle at which the sheet stuck: T_bristle =
    # σ0 (δ − δ_s) + σ1 δ̇. δ_s only shifts the equilibrium, so the bristles are a spring σ0 and a
    # damper σ1 (+ σ2, already in A when the sheet is on) on the shaft. Carrying z as a state
    # instead adds the conserved z − δ: an exact zero eigenvalue whose rounding reads as a
    # zero-frequency instability.
    As[:, system.i_delta] += B[:, IN_TB] * fr.sigma0
    As[:, iv] += B[:, IN_TB] * fr.sigma1
    if not system.friction_on:
        As[:, iv] += B[:, IN_TB] * fr.sigma2
    return As


def eigenvalues(system: FinActuatorSystem, V: float, friction: str = "none") -> np.ndarray:
    """Eigenvalues [1/s] of the linear model at speed ``V``, sorted by frequency."""
    lam = np.linalg.eigvals(state_matrix(system, V, friction))
    return lam[np.argsort(np.abs(lam.imag))]


def max_growth(system: FinActuatorSystem, V: float, friction: str = "none") -> float:
    """Largest real part of the eigenvalues [1/s]."""
    return float(np.max(eigenvalues(system, V, friction).real))


@dataclass(frozen=True)
class FlutterPoint:
    """Linear flutter onset: speed [m/s], frequency [Hz], found by ``method``."""

    speed: float | None
    frequency_hz: float | None
    method: str
    v_min: float
    v_max: float
    growth_at_zero_speed: float

    def to_dict(self) -> dict:
        return {"method": self.method, "flutter_speed_m_s": self.speed,
                "flutter_frequency_hz": self.frequency_hz, "v_min_m_s": self.v_min,
                "v_max_m_s": self.v_max, "max_real_eig_at_v0_per_s": self.growth_at_zero_speed}


def flutter_eig(system: FinActuatorSystem, v_min: float = 0.0, v_max: float = 2000.0, n_grid: int = 81,
                xtol: float = 0.01, friction: str = "none") -> FlutterPoint:
    """Lowest speed in ``[v_min, v_max]`` where the linear model loses stability."""
    if not 0 <= v_min < v_max:
        raise ParameterError(f"speed range must satisfy 0 <= v_min < v_max (got {v_min}, {v_max})")
    speeds = np.linspace(v_min, v_max, n_grid)
    g = np.array([max_growth(system, v, friction) for v in speeds])
    g0 = max_growth(system, 0.0, friction)
    if g[0] >= 0:
        return FlutterPoint(float(v_min), _freq_at(system, v_min, friction), "eig", v_min, v_max, g0)
    vf = first_upcrossing(lambda v: max_growth(system, v, friction), speeds, g, xtol=xtol)
    if vf is None:
        return FlutterPoint(None, None, "eig", v_min, v_max, g0)
    return FlutterPoint(float(vf), _freq_at(system, vf, friction), "eig", v_min, v_max, g0)


def _freq_at(system: FinActuatorSystem, V: float, friction: str) -> float:
    lam = eigenvalues(system, V, friction)
    return float(abs(lam[np.argmax(lam.real)].imag) / (2 * math.pi))


def track_modes(system: FinActuatorSystem, speeds: np.ndarray, f_max_hz: float = 400.0,
                friction: str = "none") -> dict[str, np.ndarray]:
    """Frequency [Hz] and damping ratio of the modes below ``f_max_hz`` over ``speeds``.

    Modes are matched between neighbouring speeds by the modal assurance criterion
    of their eigenvectors. Returns arrays of shape (len(speeds), n_modes).
    """
    def modes(V):
        lam, vec = np.linalg.eig(state_matrix(system, V, friction))
        keep = (lam.imag > 1e-6) & (lam.imag < 2 * math.pi * f_max_hz)
        order = np.argsort(lam.imag[keep])
        return lam[keep][order], vec[:, keep][:, order]

    lam0, vec0 = modes(speeds[0])
    nmod = lam0.size
    freq = np.full((len(speeds), nmod), np.nan)
    zeta = np.full((len(speeds), nmod), np.nan)
    for j, V in enumerate(speeds):
        lam, vec = modes(V)
        if j == 0:
            perm = np.arange(nmod)
        else:
            corr = mac(vec0, vec)
            perm = np.full(nmod, -1)
            for _ in range(min(nmod, lam.size)):
                a, b = np.unravel_index(np.argmax(corr), corr.shape)
                perm[a] = b
                corr[a, :] = -1
                corr[:, b] = -1
        ok = perm >= 0
        sel = lam[perm[ok]]
        freq[j, ok] = np.abs(sel) / (2 * math.pi)
        zeta[j, ok] = -sel.real / np.abs(sel)
        if ok.all():
            vec0 = vec[:, perm]
    return {"speed": np.asarray(speeds), "frequency_hz": freq, "damping_ratio": zeta}
