"""Motor–gear connection shaft and gear pair (paper Section 3.4.2, Eq. 8-10).

Equations (SI units)::

    J_1 d²θ1/dt² + b_1 dθ1/dt = T_1 - F r_1          (8)
    J_2 d²θ2/dt² + b_2 dθ2/dt = T_2 + F r_2          (9)
    F = k_g (θ1 r_1 - θ2 r_2)                         (10)  mesh force [N]

with ``T_1 = k_m (θ0 - θ1)`` from the connection shaft to the motor and
``T_2 = -k_z (θ2 - θ3)`` from the shaft to the screw (Eq. 12). Eq. (10) makes
``θ2 = (r_1/r_2) θ1`` at zero mesh force: reduction ratio ``r_2/r_1``.

The paper gives no damping for the connection shaft or the mesh. Undamped 5-60 kHz
modes are not physical (shafts and meshes have loss factors of a few per cent) and
they make any reference solver crawl, so each elastic element has a parallel
viscous damper, chosen for a 5 % damping ratio of its local mode (numbers below).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flutter_env.errors import check_nonnegative, check_positive
from flutter_env.model._fields import param
from flutter_env.model.elements import add_torsion


@dataclass(frozen=True)
class GearPairParams:
    """Connection stiffness ``k_m`` and gear pair parameters (Table 3 where given)."""

    km: float = param(1000.0, "N·m/rad", "motor–gear connection stiffness k_m", "Table 3")
    cm: float = param(3.3e-3, "N·m·s/rad", "connection damping parallel to k_m",
                      "chosen: 5 % of critical for the ~3e4 rad/s rotor-on-k_m mode (2ζk/ω)")
    J1: float = param(2.4e-8, "kg·m²", "gear 1 moment of inertia", "Table 3")
    r1: float = param(0.005, "m", "gear 1 radius", "Table 3")
    J2: float = param(4.0e-6, "kg·m²", "gear 2 moment of inertia", "Table 3")
    r2: float = param(0.0225, "m", "gear 2 radius", "Table 3")
    kg: float = param(1.0e8, "N/m", "mesh stiffness k_g",
                      "Table 3 (printed unit kg·s²/rad; N/m makes k_g r_1² = 2500 N·m/rad)")
    cg: float = param(26.0, "N·s/m", "mesh damping parallel to k_g",
                      "chosen: 5 % of critical for the ~3.8e5 rad/s gear-1 mesh mode")
    b1: float = param(1.0e-7, "N·m·s/rad", "gear 1 viscous damping", "chosen: bearing drag")
    b2: float = param(1.0e-6, "N·m·s/rad", "gear 2 viscous damping", "chosen: bearing drag")

    def __post_init__(self) -> None:
        for name in ("km", "J1", "r1", "J2", "r2", "kg"):
            check_positive(f"gears.{name}", getattr(self, name))
        for name in ("cm", "cg", "b1", "b2"):
            check_nonnegative(f"gears.{name}", getattr(self, name))

    @property
    def ratio(self) -> float:
        """Reduction ratio θ1/θ2 = r_2/r_1 [-]."""
        return self.r2 / self.r1


def mesh_force(p: GearPairParams, theta1: float, theta2: float) -> float:
    """Eq. (10): elastic mesh force [N]."""
    return p.kg * (theta1 * p.r1 - theta2 * p.r2)


def add_gear_terms(p: GearPairParams, M: np.ndarray, K: np.ndarray, C: np.ndarray, rotor: int, gear1: int,
                   gear2: int) -> None:
    """Matrix terms of the connection shaft ``k_m`` and the gear pair, Eq. (8)-(10).

    Inertias ``J_1, J_2``, the shaft ``k_m, c_m`` between the motor ``rotor`` and ``gear1``,
    the bearing drags ``b_1, b_2`` and the mesh ``F_g = k_g (r_1θ1 - r_2θ2) + c_g (…)``,
    whose generalized forces are ``-r_1 F_g`` on ``gear1`` and ``+r_2 F_g`` on ``gear2``.
    """
    M[gear1, gear1] += p.J1
    M[gear2, gear2] += p.J2
    add_torsion(K, rotor, gear1, p.km)
    add_torsion(C, rotor, gear1, p.cm)
    C[gear1, gear1] += p.b1
    C[gear2, gear2] += p.b2
    mesh = np.zeros(M.shape[0])
    mesh[gear1], mesh[gear2] = p.r1, -p.r2  # F_g = k_g mesh·θ
    K += p.kg * np.outer(mesh, mesh)
    C += p.cg * np.outer(mesh, mesh)
