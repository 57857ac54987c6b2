"""Lead screw–nut pair, fork and freeplay dead zone (paper Section 3.4.3, Eq. 11-12).

Equations (SI units)::

    J_sg d²θ3/dt² + b_3 dθ3/dt = T_3 - F tanλ r_sg / η        screw
    F   = k_c Δx,   Δx = x_n - x_f                              contact force [N]
    x_n = θ3 r_sg tanλ                                          nut travel [m]
    x_f = L_bc tan δ_e                                          fork travel [m]
    δ_e = (|δ| - e) sgn δ   if |δ| > e,   0 otherwise           dead zone [rad]
    T_d = L_bc F                                                fork torque on the fin [N·m]
    T_3 = -T_2 = k_z (θ2 - θ3)                                  (12)

Notes on the paper's form, kept as printed:

* the dead zone acts on the absolute fin angle δ (the gap is centred on δ = 0);
* the reaction on the screw is divided by η whatever the direction of power flow,
  so when the fin back-drives the screw the term ``F tanλ r_sg (1/η - 1) ω3``
  *injects* power. The energy-balance test accounts for it explicitly.

Additions the paper leaves open (documented choices): a contact damper ``c_c`` in
parallel with ``k_c`` acting on ``dΔx/dt`` (it damps the ~67 Hz fin-on-fork mode
that a non-collocated position loop otherwise destabilises), a damper ``c_z`` in
parallel with ``k_z``, and ``fork_kinematics = "linear"`` to replace ``tan δ_e`` by
``δ_e`` (the default ``"tan"`` is Eq. 11).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from flutter_env.errors import ParameterError, check_nonnegative, check_positive, check_range
from flutter_env.model._fields import param
from flutter_env.model.elements import add_torsion
from flutter_env.model.jit import FASTMATH

FORK_KINEMATICS = ("tan", "linear")
FREEPLAY_MODELS = ("paper", "relative")


@dataclass(frozen=True)
class ScrewForkParams:
    """Screw–nut pair, fork and freeplay parameters (Table 3 where given)."""

    kz: float = param(1000.0, "N·m/rad", "gear–screw connection stiffness k_z", "Table 3")
    cz: float = param(1.4e-3, "N·m·s/rad", "connection damping parallel to k_z",
                      "chosen: 5 % of critical for the ~7e4 rad/s gear-pair-on-k_z mode")
    Jsg: float = param(3.98e-5, "kg·m²", "screw moment of inertia J_sg", "Table 3")
    rsg: float = param(0.006, "m", "screw radius r_sg", "Table 3")
    b3: float = param(1.0e-5, "N·m·s/rad", "screw viscous damping b_3",
                      "chosen: ball-screw bearing and seal drag")
    eta: float = param(0.85, "-", "screw efficiency η", "Table 3")
    helix_angle_deg: float = param(3.0368, "deg", "lead-screw helix angle λ",
                                   "chosen: 2 mm lead on the 12 mm screw, atan(2e-3/(2π·0.006))")
    Lbc: float = param(0.0285, "m", "fork length L_bc", "Table 3")
    kc: float = param(2.27e6, "N/m", "screw–nut/fork comprehensive stiffness k_c",
                      "Table 3 (printed unit kg/s²)")
    cc: float = param(540.0, "N·s/m", "contact damping parallel to k_c",
                      "chosen: 5 % of critical for the fin-on-fork mode, 2ζ·sqrt(k_c L² J_fin)/L²")
    freeplay_deg: float = param(0.2, "deg", "freeplay half-width e at the fin shaft (0: linear)",
                                "paper Sections 5.3-5.4 (0.2 deg baseline; 0.1, 0.5 deg studied)")
    fork_kinematics: str = param("tan", "-", "'tan' (Eq. 11: x_f = L tan δ_e) or 'linear' (x_f = L δ_e)",
                                 "Eq. 11")
    freeplay_model: str = param("paper", "-",
                                "'paper': Eq. 11 dead zone on the absolute fin angle δ; 'relative': "
                                "nut-fork backlash, dead zone on δ - x_n/L_bc, no force in the gap",
                                "Eq. 11 (paper); relative: chosen, energy-consistent alternative")

    def __post_init__(self) -> None:
        for name in ("kz", "Jsg", "rsg", "Lbc", "kc"):
            check_positive(f"screw.{name}", getattr(self, name))
        for name in ("cz", "b3", "cc", "freeplay_deg"):
            check_nonnegative(f"screw.{name}", getattr(self, name))
        check_range("screw.eta", self.eta, 0.0, 1.0, lo_open=True)
        check_range("screw.helix_angle_deg", self.helix_angle_deg, 0.0, 45.0, lo_open=True, hi_open=True)
        check_range("screw.freeplay_deg", self.freeplay_deg, 0.0, 10.0)
        if self.freeplay_model not in FREEPLAY_MODELS:
            raise ParameterError(f"screw.freeplay_model must be one of {FREEPLAY_MODELS} "
                                 f"(got {self.freeplay_model!r})")
        if self.fork_kinematics not in FORK_KINEMATICS:
            raise ParameterError(f"screw.fork_kinematics must be one of {FORK_KINEMATICS} "
                                 f"(got {self.fork_kinematics!r})")

    @property
    def lead_ratio(self) -> float:
        """``ρ = r_sg tanλ``: nut travel per screw radian [m/rad]."""
        return self.rsg * math.tan(math.radians(self.helix_angle_deg))

    @property
    def freeplay(self) -> float:
        """Freeplay half-width e [rad]."""
        return math.radians(self.freeplay_deg)

    @property
    def fin_ratio(self) -> float:
        """Screw radians per fin radian at small angles, ``L_bc / ρ`` [-]."""
        return self.Lbc / self.lead_ratio


def dead_zone(delta: float | np.ndarray, e: float) -> float | np.ndarray:
    """Eq. (11) dead zone: ``(|δ| - e) sgn δ`` outside ``±e``, 0 inside [rad]."""
    return np.sign(delta) * np.maximum(np.abs(delta) - e, 0.0)


#: Returned by :func:`regime_change` when the regime holds.
NO_CHANGE = 9


@njit(cache=True, fastmath=FASTMATH)
def freeplay_regime(s: float, e: float) -> int:
    """Contact regime of the dead zone at argument ``s`` [rad]: +1 (s > e), 0 (gap), -1 (s < -e).

    Without freeplay (``e = 0``) there is no gap and one contact regime, +1 for every ``s``
    (the regimes ±1 differ only by the offset ``k_c L e r``, zero then; the dead zone is
    the identity).
    """
    if e <= 0.0:
        return 1
    if s > e:
        return 1
    if s < -e:
        return -1
    return 0


@njit(cache=True, fastmath=FASTMATH)
def initial_regime(s: float, e: float) -> int:
    """Regime at the start of a run: :func:`freeplay_regime`, but the gap when ``s`` sits on a corner.

    Released exactly on a corner ``|s| = e`` the contact force is zero either way; the gap
    is the regime that the motion leaves through an event in both directions.
    """
    if e > 0.0 and abs(abs(s) - e) < 1e-15:
        return 0
    return freeplay_regime(s, e)


@njit(cache=True, fastmath=FASTMATH)
def regime_change(s: float, r: int, e: float) -> int:
    """The new regime if ``s`` has left regime ``r``'s interval (a corner crossed), else :data:`NO_CHANGE`.

    Leaving contact (``r = ±1``) happens on reaching the corner; entering contact from the
    gap on passing it (the intervals of :func:`freeplay_regime`).
    """
    if r == 1:
        return 0 if s <= e else NO_CHANGE
    if r == -1:
        return 0 if s >= -e else NO_CHANGE
    if s > e:
        return 1
    if s < -e:
        return -1
    return NO_CHANGE


@njit(cache=True, fastmath=FASTMATH)
def tan_correction(delta: float, delta_dot: float, r: int, e: float, kc_L: float, cc_L: float,
                   tan_on: bool) -> float:
    """``dF`` [N]: Eq. (11) with ``tan δ_e`` minus its linear form, in contact; 0 in the gap.

    ``dF = -k_c L (tan δ_e - δ_e) - c_c L (sec²δ_e - 1) δ̇`` with ``δ_e = δ - e r``
    (``kc_L = k_c L_bc``, ``cc_L = c_c L_bc``); 0 without ``tan`` kinematics (``tan_on``).
    """
    if not tan_on or r == 0:
        return 0.0
    de = delta - e * r
    if abs(de) < 0.05:
        # tan x - x and tan² x by their series (relative error < 1e-16 for |x| < 0.05):
        # cheaper than tan() and free of the cancellation in tan x - x
        x2 = de * de
        tmx = de * x2 * (1 / 3 + x2 * (2 / 15 + x2 * (17 / 315 + x2 * (62 / 2835 + x2 * (
            1382 / 155925 + x2 * (21844 / 6081075))))))
        t = de + tmx
    else:
        t = math.tan(de)
        tmx = t - de
    return -kc_L * tmx - cc_L * t * t * delta_dot


def tan_correction_partials(delta: float, delta_dot: float, r: int, e: float, kc_L: float, cc_L: float
                            ) -> tuple[float, float]:
    """``(∂dF/∂δ, ∂dF/∂δ̇)`` of :func:`tan_correction` in contact regime ``r`` (the reference's Jacobian)."""
    de = delta - e * r
    t = math.tan(de)
    sec2 = 1.0 + t * t
    return -kc_L * (sec2 - 1.0) - cc_L * 2.0 * sec2 * t * delta_dot, -cc_L * (sec2 - 1.0)


def fork_force_vectors(p: ScrewForkParams, regime: int, n_mech: int) -> tuple[np.ndarray, np.ndarray]:
    """Matrix terms of the fork contact (Eq. 11) on the mechanical DOFs ``(θ0..θ3, fin..., δ)``.

    Returns ``(travel, reaction)``: ``Δx = travel·q`` is the linear part of the contact
    deflection (``ρθ3 - c L δ``, ``c = 1`` in contact, 0 in the gap; the relative model
    has no contact in the gap at all), and ``reaction`` the generalized forces per newton
    of contact force (``-ρ/η`` on the screw, ``+L`` on the fin). The stiffness and damping
    terms are ``-k_c reaction ⊗ travel`` and ``-c_c reaction ⊗ travel``; the affine
    offset of regime ``r`` is ``k_c L e r`` newtons.
    """
    rho_s, L = p.lead_ratio, p.Lbc
    i_delta = n_mech - 1
    travel = np.zeros(n_mech)
    travel[3], travel[i_delta] = rho_s, -(0.0 if regime == 0 else 1.0) * L
    if p.freeplay_model == "relative" and regime == 0:
        travel[3] = 0.0  # nut and fork apart: no contact force at all
    reaction = np.zeros(n_mech)
    reaction[3], reaction[i_delta] = -rho_s / p.eta, L
    return travel, reaction


def add_screw_terms(p: ScrewForkParams, M: np.ndarray, K: np.ndarray, C: np.ndarray, gear2: int,
                    screw: int) -> None:
    """Matrix terms of the gear-screw shaft ``k_z, c_z`` (Eq. 12) and the screw (``J_sg``, ``b_3``)."""
    M[screw, screw] += p.Jsg
    add_torsion(K, gear2, screw, p.kz)
    add_torsion(C, gear2, screw, p.cz)
    C[screw, screw] += p.b3


def add_fork_terms(p: ScrewForkParams, K: np.ndarray, C: np.ndarray, regime: int) -> np.ndarray:
    """Matrix terms of the fork contact in ``regime`` (Eq. 11); returns the reaction vector.

    ``K -= k_c reaction ⊗ travel``, ``C -= c_c reaction ⊗ travel`` (:func:`fork_force_vectors`);
    the returned reaction maps extra contact force (the ``tan`` correction, the regime's
    offset ``k_c L e r``) to generalized forces.
    """
    travel, reaction = fork_force_vectors(p, regime, K.shape[0])
    K -= p.kc * np.outer(reaction, travel)
    C -= p.cc * np.outer(reaction, travel)
    return reaction


def has_tan_correction(p: ScrewForkParams) -> bool:
    """Whether the ``tan δ_e`` correction applies: tan kinematics with the paper's dead zone."""
    return p.fork_kinematics == "tan" and p.freeplay_model != "relative"


def fork_travel(p: ScrewForkParams, delta_e: float | np.ndarray) -> float | np.ndarray:
    """Fork travel ``x_f`` [m] for effective angle ``δ_e`` (tan or linear kinematics)."""
    if p.fork_kinematics == "tan":
        return p.Lbc * np.tan(delta_e)
    return p.Lbc * delta_e


def contact_force(p: ScrewForkParams, theta3: float, delta: float, omega3: float = 0.0,
                  delta_dot: float = 0.0) -> float:
    """Fork contact force ``F`` [N] of Eq. (11) plus the contact damper.

    The damper acts on ``dΔx/dt = ρ ω3 - dx_f/dδ_e · dδ_e/dt``.
    """
    e = p.freeplay
    de = float(dead_zone(delta, e))
    regime = freeplay_regime(float(delta), e)
    dxf = p.Lbc / math.cos(de) ** 2 if p.fork_kinematics == "tan" else p.Lbc
    dde = delta_dot if regime != 0 else 0.0
    dx = p.lead_ratio * theta3 - float(fork_travel(p, de))
    return p.kc * dx + p.cc * (p.lead_ratio * omega3 - dxf * dde)
