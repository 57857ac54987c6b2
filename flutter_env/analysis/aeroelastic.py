"""The generic frequency-domain aeroelastic model, its exact eigenvalue form, and the fin adapter.

Paper Section 4.1.2 (Eq. 18-20, Fig. 11, Fig. 13). The generic model
(:class:`AeroelasticModel`) is

    [-ω² M + K(ω)] x = q∞ Q(ik) x,     q∞ = ½ρV²,  k = ωb/V,

with ``M`` the (real) mass matrix, ``K(ω)`` a complex stiffness that may depend on the
frequency (it holds the structural damping as ``iωC`` and, for the fin–actuator system, the
actuator's dynamic stiffness ``k_δδ(ω)`` on the shaft DOF, Eq. A5-A7) and ``Q(ik)`` the
generalized aerodynamic forces (``f_aero = q∞ Q x``; units: force per unit coordinate per Pa).

Eigenvalue check for polynomial aerodynamics
    When ``Q(ik) = Q0 + ik Q1 + (ik)² Q2`` (quasi-steady aerodynamics, piston theory) the
    problem is exactly the state-space system ``(M - ½ρb²Q2) ẍ + (C - ½ρVb Q1) ẋ +
    (K - q∞Q0) x = 0`` (:func:`polynomial_state_matrix`, :func:`eig_flutter_generic`): the
    V–g, p–k and eigenvalue solutions must coincide.

The solvers: :mod:`~flutter_env.analysis.vg` (V–g), :mod:`~flutter_env.analysis.pk` (p–k);
the test case: :mod:`~flutter_env.analysis.typical_section`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from flutter_env.analysis.numerics import first_upcrossing
from flutter_env.errors import ParameterError


@dataclass(frozen=True)
class AeroelasticModel:
    """Generic frequency-domain aeroelastic model.

    Attributes:
        mass: (n, n) real mass matrix ``M``.
        stiffness: ``ω -> K(ω)``, complex (n, n), with structural damping as ``iωC``.
        gaf: ``k -> Q(ik)`` of shape (len(k), n, n); ``f_aero = ½ρV² Q x``.
        rho: air density [kg/m³]; half_chord: reference ``b`` of ``k = ωb/V`` [m].
        names: coordinate names.
    """

    mass: np.ndarray
    stiffness: Callable[[float], np.ndarray]
    gaf: Callable[[np.ndarray], np.ndarray]
    rho: float
    half_chord: float
    names: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return int(self.mass.shape[0])

    def Q(self, k: float) -> np.ndarray:
        return np.asarray(self.gaf(np.array([float(k)])), dtype=complex)[0]


def polynomial_state_matrix(M: np.ndarray, C: np.ndarray, K: np.ndarray, Q0: np.ndarray, Q1: np.ndarray,
                            Q2: np.ndarray, rho: float, b: float, V: float) -> np.ndarray:
    """State matrix of ``M ẍ + C ẋ + K x = q∞ [Q0 x + (b/V) Q1 ẋ + (b/V)² Q2 ẍ]``.

    (``Q(ik) = Q0 + ik Q1 + (ik)² Q2`` with ``ik ↔ (b/V) d/dt``.)
    """
    n = M.shape[0]
    Mt = M - 0.5 * rho * b * b * Q2
    Ct = C - 0.5 * rho * V * b * Q1
    Kt = K - 0.5 * rho * V * V * Q0
    Mi = np.linalg.inv(Mt)
    S = np.zeros((2 * n, 2 * n))
    S[:n, n:] = np.eye(n)
    S[n:, :n] = -Mi @ Kt
    S[n:, n:] = -Mi @ Ct
    return S


def eig_flutter_generic(state_matrix: Callable[[float], np.ndarray], v_min: float, v_max: float,
                        n_grid: int = 201, xtol: float = 1e-9) -> tuple[float | None, float | None]:
    """Lowest speed where the largest real part of ``eig(state_matrix(V))`` crosses zero -> (V, f Hz)."""
    speeds = np.linspace(v_min, v_max, n_grid)

    def growth(V):
        return float(np.max(np.linalg.eigvals(state_matrix(float(V))).real))

    Vf = first_upcrossing(growth, speeds, xtol=xtol, rtol=1e-13)
    if Vf is None:
        return None, None
    lam = np.linalg.eigvals(state_matrix(Vf))
    return float(Vf), float(abs(lam[np.argmax(lam.real)].imag) / (2 * math.pi))


def _gaf_of(aero) -> Callable[[np.ndarray], np.ndarray]:
    if hasattr(aero, "gaf"):
        return aero.gaf
    if hasattr(aero, "evaluate"):
        return aero.evaluate
    raise ParameterError(f"the aerodynamic model {type(aero).__name__} has no frequency-domain GAF Q(ik)")


def fin_actuator_model(system, actuator_stiffness: Callable[[float], complex] | None = None,
                       j_out: float | None = None) -> AeroelasticModel:
    """The fin of ``system`` on the actuator's dynamic stiffness (Eq. A5-A8, 18-20).

    ``K(ω) = K_fin + iω C_fin + e_δ e_δᵀ k_δδ(ω)``, ``M = M_fin`` (plus the aero model's added
    mass, which for a Roger fit is inside ``Q(ik)`` already), ``Q(ik)`` = the system's aero GAF.
    ``actuator_stiffness`` defaults to the exact transfer function of the system's actuator
    in the contact regime (the linear model of ``flutter --method eig``).
    """
    from flutter_env.analysis.actuator_model import DEFAULT_J_OUT, ActuatorModel

    fin = system.fin
    if actuator_stiffness is None:
        act = ActuatorModel(system, DEFAULT_J_OUT if j_out is None else j_out)
        actuator_stiffness = act.stiffness_function()
    K0 = np.array(fin.stiffness, dtype=complex)
    C0 = np.array(fin.damping, dtype=float)
    n = fin.n_dof

    def stiffness(w: float) -> np.ndarray:
        K = K0 + 1j * w * C0
        K[n - 1, n - 1] += actuator_stiffness(w)  # σ2, if on, is part of the actuator's k_δδ
        return K

    aero = system.aero
    rho = float(getattr(aero, "rho", system.params.aero.rho))
    return AeroelasticModel(np.array(fin.mass, dtype=float), stiffness, _gaf_of(aero), rho,
                            float(aero.half_chord), tuple(system.layout.names[5:5 + n]))
