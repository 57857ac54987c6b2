"""Dahl friction law (Dahl 1968), the rate-independent ancestor of LuGre (paper Section 3.4.3).

Equations, angular form on the fin shaft (SI units)::

    dz/dt = v (1 - σ0 z sgn(v) / F_c) = v - σ0 |v| z / F_c        [rad/s]
    T_f   = σ0 z + σ2 v                                             [N·m]

The bristle deflection ``z`` [rad] relaxes towards ``sgn(v) F_c/σ0`` exactly as in
LuGre, but with a constant level ``F_c`` (no Stribeck peak: ``F_s = F_c``) and no
bristle damping (``σ1 = 0``). It is therefore the LuGre bristle model with the
coefficients ``(σ0, 0, σ2, F_c, F_c, V_s)``; the simulators, their exact exponential
bristle update (:func:`flutter_env.model.friction.bristle_solution`) and the envs
take it unchanged. ``σ1``, ``F_s`` and ``V_s`` of the friction parameters are ignored.

Closed forms (tests/model/test_friction_dahl.py): steady sliding ``T_f = F_c sgn(v) + σ2 v``
whatever ``|v|``; pre-sliding stiffness ``σ0``; with ``v`` frozen over ``h``,
``z⁺ = z_ss + (z - z_ss) e^{-σ0|v|h/F_c}``, ``z_ss = sgn(v) F_c/σ0``.

Selected by ``friction.model = dahl`` (``--set friction.model=dahl``).
"""

from __future__ import annotations

from collections.abc import Mapping

from flutter_env.model import friction


def dahl_coefficients(values: Mapping[str, float]) -> dict[str, float]:
    """Dahl as bristle-model coefficients: ``σ1 = 0``, ``F_s = F_c`` (a projection; numbers or arrays)."""
    return {"sigma0": values["sigma0"], "sigma1": 0.0 * values["sigma1"], "sigma2": values["sigma2"],
            "Fc": values["Fc"], "Fs": values["Fc"], "Vs": values["Vs"]}


friction.register_friction_model("dahl", dahl_coefficients)
