"""The two-DOF typical section with Theodorsen's aerodynamics: the solvers' exact test case.

Test case: the typical section of Hodges & Pierce (:func:`typical_section`), plunge ``h``
[m] (down) and pitch ``θ`` [rad] (nose up) about the elastic axis at ``ab`` aft of
mid-chord, c.g. ``x_θ b`` aft of it, with Theodorsen's function ``C(k)`` or the quasi-steady
``C = 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import hankel2

from flutter_env.analysis.aeroelastic import AeroelasticModel, polynomial_state_matrix
from flutter_env.errors import ParameterError


def theodorsen(k: np.ndarray | float) -> np.ndarray:
    """Theodorsen's function ``C(k) = H1⁽²⁾(k) / (H1⁽²⁾(k) + i H0⁽²⁾(k))``."""
    kk = np.asarray(k, dtype=float)
    h1, h0 = hankel2(1, kk), hankel2(0, kk)
    return h1 / (h1 + 1j * h0)


@dataclass(frozen=True)
class TypicalSection:
    """Two-DOF typical section (Hodges & Pierce, Sections 5.3-5.5), coordinates ``[h, θ]``.

    Dimensional with ``b`` [m], ``ω_θ`` [rad/s], mass per span ``m`` [kg/m] and density
    ``ρ = m/(μπb²)``. ``aero``: ``"theodorsen"`` or ``"quasi-steady"`` (``C(k) = 1``, an exact
    polynomial in ``ik``: :meth:`state_matrix` is then the exact eigenvalue model).
    """

    a: float = -0.2
    e: float = -0.1
    mu: float = 20.0
    r2: float = 0.24
    sigma: float = 0.4
    b: float = 1.0
    omega_theta: float = 1.0
    mass_per_span: float = 1.0
    aero: str = "theodorsen"

    @property
    def rho(self) -> float:
        return self.mass_per_span / (self.mu * math.pi * self.b**2)

    @property
    def x_theta(self) -> float:
        return self.e - self.a

    def structure(self) -> tuple[np.ndarray, np.ndarray]:
        m, b, wt = self.mass_per_span, self.b, self.omega_theta
        M = m * np.array([[1.0, self.x_theta * b], [self.x_theta * b, self.r2 * b * b]])
        K = m * np.diag([(self.sigma * wt) ** 2, self.r2 * b * b * wt * wt])
        return M, K

    def gaf(self, k: np.ndarray) -> np.ndarray:
        """``Q(ik)`` of Theodorsen's thin-airfoil theory: ``f = [-L, M_ea] = ½ρV² Q [h, θ]``."""
        kk = np.atleast_1d(np.asarray(k, dtype=float))
        Ck = np.ones_like(kk, dtype=complex) if self.aero == "quasi-steady" else theodorsen(kk)
        a, b, pi = self.a, self.b, math.pi
        ik = 1j * kk
        Q = np.empty((kk.size, 2, 2), dtype=complex)
        Q[:, 0, 0] = -2 * pi * ik**2 - 4 * pi * Ck * ik
        Q[:, 0, 1] = b * (-2 * pi * ik + 2 * pi * a * ik**2 - 4 * pi * Ck * (1 + (0.5 - a) * ik))
        Q[:, 1, 0] = b * (2 * pi * a * ik**2 + 4 * pi * (a + 0.5) * Ck * ik)
        Q[:, 1, 1] = b * b * (-2 * pi * (0.5 - a) * ik - 2 * pi * (0.125 + a * a) * ik**2
                              + 4 * pi * (a + 0.5) * Ck * (1 + (0.5 - a) * ik))
        return Q

    def polynomial(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``Q0, Q1, Q2`` of the quasi-steady ``Q(ik) = Q0 + ik Q1 + (ik)² Q2`` (C = 1)."""
        a, b, pi = self.a, self.b, math.pi
        Q0 = np.array([[0.0, -4 * pi * b], [0.0, 4 * pi * (a + 0.5) * b * b]])
        q1_aa = b * b * (-2 * pi * (0.5 - a) + 4 * pi * (a + 0.5) * (0.5 - a))
        Q1 = np.array([[-4 * pi, b * (-2 * pi - 4 * pi * (0.5 - a))], [4 * pi * (a + 0.5) * b, q1_aa]])
        Q2 = np.array([[-2 * pi, 2 * pi * a * b], [2 * pi * a * b, -2 * pi * (0.125 + a * a) * b * b]])
        return Q0, Q1, Q2

    def model(self) -> AeroelasticModel:
        M, K = self.structure()
        Kc = K.astype(complex)
        return AeroelasticModel(M, lambda w: Kc, self.gaf, self.rho, self.b, ("h", "theta"))

    def state_matrix(self, V: float) -> np.ndarray:
        """Exact state matrix of the quasi-steady model at speed ``V``."""
        if self.aero != "quasi-steady":
            raise ParameterError("the exact state matrix exists only for quasi-steady aerodynamics")
        M, K = self.structure()
        return polynomial_state_matrix(M, np.zeros_like(M), K, *self.polynomial(), self.rho, self.b, V)


def typical_section(**kwargs) -> TypicalSection:
    """Hodges & Pierce's example section (a = -0.2, e = -0.1, μ = 20, r² = 0.24, σ = 0.4) by default."""
    return TypicalSection(**kwargs)
