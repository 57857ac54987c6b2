"""Friction of the friction sheet on the fork (paper Section 3.4.3, Eq. 13-14): LuGre, and its family.

LuGre equations, angular form on the fin shaft (SI units)::

    dz/dt = v - σ0 |v| z / g(v),          v = dδ/dt  [rad/s]           (13)
    g(v)  = F_c + (F_s - F_c) exp(-(v/V_s)²)                 [N·m]
    T_f   = σ0 z + σ1 dz/dt + σ2 v                           [N·m]
    T_fin = T_d - T_f                                                   (14)

``z`` is the mean bristle deflection [rad]. Closed forms used by the tests:

* steady sliding at constant ``v``: ``z_ss = sgn(v) g(v)/σ0`` and
  ``T_f = g(v) sgn(v) + σ2 v``;
* pre-sliding (small displacements from rest): ``T_f ≈ σ0 z``, stiffness σ0.

Table 3 prints ``F_c = 1.2565 > F_s = 0.774`` N·m (friction rising with speed, an
inverted Stribeck curve). The printed values are kept as defaults.

Numerics (see :func:`bristle_solution`): with ``v`` frozen over a step the bristle
equation is linear in ``z`` and is integrated exactly, which is stable for any σ0.

**One form for every path.** The equations are written once, as compiled (numba)
functions of plain numbers (:func:`stribeck_level`, :func:`bristle_rate_of`,
:func:`friction_torque_of`, :func:`bristle_solution`): the fast integrator's kernels
call them per substep, and the same functions take NumPy arrays (the env's friction
power, the recorded signals). The functions of a :class:`LuGreParams` below are thin
wrappers for readers and tests.

**Friction laws.** Every law of this family is the bristle model above with some
*coefficients* ``(σ0, σ1, σ2, F_c, F_s, V_s)`` (:data:`COEFFICIENTS`); a law maps its
parameters onto them (:func:`register_friction_model`; the map must be a projection,
applying it twice changes nothing). ``friction.model`` selects the law: ``lugre``
(this module, the identity) or ``dahl`` (:mod:`flutter_env.model.friction_dahl`).
The simulators, the envs and the studies see only the coefficients.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numba import njit

from flutter_env.errors import ParameterError, check_positive
from flutter_env.model._fields import param
from flutter_env.model.jit import FASTMATH

LUGRE_NAMES = ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "Vs")
#: The coefficients of the bristle model that the simulators take, in this order.
COEFFICIENTS = LUGRE_NAMES

#: Table 4 of the paper: approximate physical ranges of the six LuGre parameters.
TABLE4_RANGES: dict[str, tuple[float, float]] = {
    "sigma0": (10.23, 6.5e4),
    "sigma1": (2.719e-3, 45.2),
    "sigma2": (9.216e-6, 1.819),
    "Fc": (1.895e-3, 2646.856),
    "Fs": (3.124e-3, 8.558),
    "Vs": (6.109e-2, 88.1),
}

#: Registered friction laws: name -> map from the six parameters to the model's coefficients.
FRICTION_MODELS: dict[str, Callable[[Mapping[str, float]], dict[str, float]]] = {}


def register_friction_model(name: str, coefficients: Callable[[Mapping[str, float]], dict[str, float]]
                            ) -> None:
    """Make ``friction.model = name`` available: ``coefficients`` maps the parameters to the model's.

    ``coefficients`` takes a mapping with the keys of :data:`COEFFICIENTS` (numbers, or
    arrays with one value per trajectory) and returns one with the same keys, computed
    elementwise; it must be a projection (idempotent) so that partial
    per-trajectory overrides can be applied on top of already mapped values.
    """
    FRICTION_MODELS[name] = coefficients


def lugre_coefficients(values: Mapping[str, float]) -> dict[str, float]:
    """LuGre: the parameters are the coefficients (numbers or arrays, one per trajectory)."""
    return {k: values[k] for k in COEFFICIENTS}


register_friction_model("lugre", lugre_coefficients)


def model_coefficients(model: str, values: Mapping[str, float]) -> dict[str, float]:
    """The bristle-model coefficients of friction law ``model`` with parameters ``values``."""
    law = FRICTION_MODELS.get(model)
    if law is None:
        raise ParameterError(f"friction.model must be one of {tuple(FRICTION_MODELS)} (got {model!r})")
    return law(values)


@dataclass(frozen=True)
class LuGreParams:
    """Friction-sheet parameters (Table 3), the friction law and a switch."""

    enabled: bool = param(True, "-", "friction sheet present", "paper Section 2")
    sigma0: float = param(300.0, "N·m/rad", "bristle stiffness σ0", "Table 3")
    sigma1: float = param(2.5, "N·m·s/rad", "bristle damping σ1", "Table 3")
    sigma2: float = param(0.02, "N·m·s/rad", "viscous damping σ2", "Table 3")
    Fc: float = param(1.2565, "N·m", "Coulomb friction torque F_c", "Table 3 (printed F_c > F_s, kept)")
    Fs: float = param(0.774, "N·m", "maximum static friction torque F_s", "Table 3")
    Vs: float = param(1.0, "rad/s", "Stribeck velocity V_s", "Table 3")
    model: str = param("lugre", "-",
                       "friction law: 'lugre' (Eq. 13) or 'dahl' (σ0, F_c, σ2 only: "
                       "flutter_env.model.friction_dahl)", "paper Section 3.4.3 (LuGre); Dahl: chosen")

    def __post_init__(self) -> None:
        for name in LUGRE_NAMES:
            check_positive(f"friction.{name}", getattr(self, name))
        if self.model not in FRICTION_MODELS:
            raise ParameterError(f"friction.model must be one of {tuple(FRICTION_MODELS)} "
                                 f"(got {self.model!r})")

    def coefficients(self) -> dict[str, float]:
        """The bristle-model coefficients of the selected law (what the simulators use)."""
        values = model_coefficients(self.model, {k: getattr(self, k) for k in COEFFICIENTS})
        return {k: float(values[k]) for k in COEFFICIENTS}


#: The friction-sheet parameters under a name that does not presume the law.
FrictionParams = LuGreParams


# ----------------------------------------------------------------------------- compiled forms
# Written with np.exp / np.abs so that one function takes numbers (the kernels) and arrays (the env).
@njit(cache=True, fastmath=FASTMATH)
def stribeck_level(v, Fc, Fs, Vs):
    """``g(v) = F_c + (F_s - F_c) exp(-(v/V_s)²)`` [N·m] (Eq. 13)."""
    q = v / Vs
    return Fc + (Fs - Fc) * np.exp(-q * q)


@njit(cache=True, fastmath=FASTMATH)
def stribeck_level_slope(v: float, Fc: float, Fs: float, Vs: float):
    """``(g(v), dg/dv)`` [N·m, N·m·s/rad]."""
    q = v / Vs
    decay = (Fs - Fc) * math.exp(-q * q)
    return Fc + decay, decay * (-2.0 * v / (Vs * Vs))


@njit(cache=True, fastmath=FASTMATH)
def bristle_rate_branch(z, v, speed, sigma0, Fc, Fs, Vs):
    """Eq. (13) with ``|v|`` given as ``speed``: ``v - σ0 speed z / g(v)`` [rad/s].

    ``speed = |v|`` is Eq. (13); ``speed = ±v`` continues one smooth branch of ``|v|``
    through ``v = 0`` (the reference simulator's modes).
    """
    return v - sigma0 * speed * z / stribeck_level(v, Fc, Fs, Vs)


@njit(cache=True, fastmath=FASTMATH)
def bristle_rate_of(z, v, sigma0, Fc, Fs, Vs):
    """Eq. (13): ``dz/dt = v - σ0 |v| z / g(v)`` [rad/s]."""
    return bristle_rate_branch(z, v, np.abs(v), sigma0, Fc, Fs, Vs)


def bristle_rate_partials(z: float, v: float, sign: float, sigma0: float, Fc: float, Fs: float, Vs: float
                          ) -> tuple[float, float]:
    """``(∂ż/∂z, ∂ż/∂v)`` of Eq. (13) on the branch ``|v| = sign·v`` (the reference's Jacobian)."""
    g, dg = stribeck_level_slope(v, Fc, Fs, Vs)
    a = sigma0 * sign
    return -a * v / g, 1.0 - a * z * (g - v * dg) / (g * g)


@njit(cache=True, fastmath=FASTMATH)
def friction_torque_of(z, v, sigma0, sigma1, sigma2, Fc, Fs, Vs):
    """Eq. (13): ``T_f = σ0 z + σ1 ż + σ2 v`` [N·m]."""
    return sigma0 * z + sigma1 * bristle_rate_of(z, v, sigma0, Fc, Fs, Vs) + sigma2 * v


@njit(cache=True, fastmath=FASTMATH)
def exp_integrals(y: float):
    """``(e^{-y}, φ1, φ2, ψ1, ψ2)`` of ``y >= 0`` (Taylor polynomials near 0, where the closed forms cancel).

    ``φ1 = (1-e^{-y})/y``, ``φ2 = (y-1+e^{-y})/y²``, ``ψ1 = ∫_0^1 w e^{-yw} dw =
    (1-e^{-y}(1+y))/y²``, ``ψ2 = (1/2 - ψ1)/y``.
    """
    if y < 0.05:
        # degree-7 Taylor polynomials: truncation below 0.05^8/8! = 1e-15
        E = 1.0 + y * (-1.0 + y * (1 / 2 + y * (-1 / 6 + y * (1 / 24 + y * (-1 / 120 + y * (
            1 / 720 + y * (-1 / 5040 + y / 40320)))))))
        p1 = 1.0 + y * (-1 / 2 + y * (1 / 6 + y * (-1 / 24 + y * (1 / 120 + y * (-1 / 720 + y * (
            1 / 5040 + y * (-1 / 40320)))))))
        p2 = 1 / 2 + y * (-1 / 6 + y * (1 / 24 + y * (-1 / 120 + y * (1 / 720 + y * (-1 / 5040 + y * (
            1 / 40320 + y * (-1 / 362880)))))))
        q1 = 1 / 2 + y * (-1 / 3 + y * (1 / 8 + y * (-1 / 30 + y * (1 / 144 + y * (-1 / 840 + y * (
            1 / 5760 + y * (-1 / 45360)))))))
        q2 = 1 / 3 + y * (-1 / 8 + y * (1 / 30 + y * (-1 / 144 + y * (1 / 840 + y * (-1 / 5760 + y * (
            1 / 45360 + y * (-1 / 403200)))))))
        return E, p1, p2, q1, q2
    em = math.expm1(-y)
    E = 1.0 + em
    p1 = -em / y
    q1 = (1.0 - E * (1.0 + y)) / (y * y)
    return E, p1, (1.0 - p1) / y, q1, (0.5 - q1) / y


@njit(cache=True, fastmath=FASTMATH)
def bristle_solution(z: float, v: float, L: float, sigma0: float, Fc: float, Fs: float, Vs: float):
    """Exact bristle solution over ``L`` [s] with ``v`` frozen: ``(z(L), ∫z, ∫u z du)``.

    ``ż = v - a z``, ``a = σ0|v|/g(v)``: ``z(u) = z e^{-au} + v (1-e^{-au})/a``, so
    ``z(L) = z e^{-y} + v L φ1``, ``∫z = z L φ1 + v L² φ2``, ``∫u z = z L² ψ1 + v L³ ψ2``,
    ``y = aL`` (exact for any ``y``: stable for any σ0). For ``v = 0``, ``z(L) = z``.
    """
    if L <= 0.0:
        return z, 0.0, 0.0
    y = sigma0 * abs(v) * L / stribeck_level(v, Fc, Fs, Vs) if v != 0.0 else 0.0
    E, p1, p2, q1, q2 = exp_integrals(y)
    return z * E + v * L * p1, z * L * p1 + v * L * L * p2, z * L * L * q1 + v * L * L * L * q2


def bristle_affine_update(v: np.ndarray, L: float, sigma0, Fc, Fs, Vs) -> tuple[np.ndarray, np.ndarray]:
    """:func:`bristle_solution`'s ``z(L)`` as the affine map ``z -> z_ss + (z - z_ss)·decay`` (arrays).

    ``decay = e^{-σ0|v|L/g(v)}``, ``z_ss = sgn(v) g(v)/σ0`` (the same exact frozen-velocity
    solution, in the form a periodic sweep over many velocities iterates cheaply; at
    ``v = 0``, ``decay = 1`` and ``z_ss = 0``).
    """
    g = stribeck_level.py_func(v, Fc, Fs, Vs)
    return np.exp(-sigma0 * np.abs(v) / g * L), np.sign(v) * g / sigma0


# ----------------------------------------------------------------------------- parameter-set forms
def stribeck(p: LuGreParams, v: float | np.ndarray) -> float | np.ndarray:
    """``g(v)`` of Eq. (13) [N·m] for the coefficients of ``p`` (numbers or arrays)."""
    c = p.coefficients()
    # the compiled form's own source run by NumPy: no array specialisation to compile
    return stribeck_level.py_func(v, c["Fc"], c["Fs"], c["Vs"])


def bristle_rate(p: LuGreParams, z: float, v: float) -> float:
    """Eq. (13): ``dz/dt`` [rad/s]."""
    c = p.coefficients()
    return float(bristle_rate_of(z, v, c["sigma0"], c["Fc"], c["Fs"], c["Vs"]))


def friction_torque(p: LuGreParams, z: float | np.ndarray, v: float | np.ndarray) -> float | np.ndarray:
    """Eq. (13): ``T_f`` [N·m] from bristle state ``z`` and sliding speed ``v``."""
    return friction_torque_of(z, v, *p.coefficients().values())


def steady_friction(p: LuGreParams, v: float | np.ndarray) -> float | np.ndarray:
    """Steady-sliding friction torque ``g(v) sgn(v) + σ2 v`` [N·m]."""
    return stribeck(p, v) * np.sign(v) + p.coefficients()["sigma2"] * v


def bristle_update(p: LuGreParams, z: float, v: float, h: float) -> float:
    """Exact bristle update over ``h`` [s] with ``v`` frozen (:func:`bristle_solution`).

    ``z⁺ = z_ss + (z - z_ss) e^{-a h}``, ``z_ss = sgn(v) g(v)/σ0``; for ``v = 0``, ``z⁺ = z``.
    """
    c = p.coefficients()
    return float(bristle_solution(z, v, h, c["sigma0"], c["Fc"], c["Fs"], c["Vs"])[0])


def scaled(p: LuGreParams, **factors: float) -> LuGreParams:
    """A copy with LuGre parameters multiplied by factors (the paper's ×0.1 / ×10 study)."""
    from dataclasses import replace

    return replace(p, **{k: getattr(p, k) * float(f) for k, f in factors.items()})


# the other friction laws register themselves (one module each)
from flutter_env.model import friction_dahl  # noqa: E402, F401
