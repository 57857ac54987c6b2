"""Actuator dynamic stiffness ``k_δδ(ω)`` (paper Section 4.1.1, Eq. 16-17, Fig. 10, 14a, 16a, 17).

The methods, each in its module (their names stay importable from here):

* ``exact``: the transfer function of the linear actuator (below);
* ``h1``, ``stepped-sine``: simulated load tests, :mod:`~flutter_env.analysis.stiffness_simulated`;
* ``df``: the describing-function quasi-linear actuator, :mod:`~flutter_env.analysis.stiffness_df`.

The actuator alone (rigid output shaft, load torque, ``k_δδ = T̂_ext/δ̂ + ω² J_out``) and the
preload δ0 are described in :mod:`~flutter_env.analysis.actuator_model`; the results are
:class:`StiffnessResult`.
"""

from __future__ import annotations

import math

import numpy as np

from flutter_env.analysis.actuator_model import (
    DEFAULT_J_OUT,
    INTEGRATORS,
    METHODS,
    ActuatorModel,
    NoAero,
    StiffnessResult,
    actuator_model_of,
    check_frequencies,
    frequency_grid,
    rigid_shaft,
)
from flutter_env.analysis.stiffness_df import df_stiffness, quasi_linear_stiffness
from flutter_env.analysis.stiffness_simulated import h1_estimate, h1_stiffness, stepped_sine_stiffness
from flutter_env.errors import ParameterError

__all__ = ["DEFAULT_J_OUT", "INTEGRATORS", "METHODS", "NoAero", "rigid_shaft", "ActuatorModel",
           "StiffnessResult", "exact_stiffness", "h1_estimate", "h1_stiffness", "stepped_sine_stiffness",
           "df_stiffness", "quasi_linear_stiffness", "dynamic_stiffness", "frequency_grid"]


def exact_stiffness(source, freqs_hz, torque_amplitude: float | None = None,
                    j_out: float = DEFAULT_J_OUT) -> StiffnessResult:
    """Exact ``k_δδ(ω)`` of the linear actuator: freeplay removed (contact regime), no friction sheet."""
    m = actuator_model_of(source, j_out)
    f = check_frequencies(freqs_hz)
    w = 2 * math.pi * f
    k = m.stiffness(w, plain=True)
    amp = (np.abs(torque_amplitude / (k - w * w * m.j_out)) if torque_amplitude
           else np.full(f.size, np.nan))
    return StiffnessResult("exact", f, k, amp, None, torque_amplitude, 0.0, 0.0, m.j_out,
                           {"linear_model": True})


def dynamic_stiffness(source, method: str, freqs_hz, torque_amplitude: float | None = None,
                      delta0: float = 0.0, **kwargs) -> StiffnessResult:
    """Dispatch by ``method`` to the exact, H1, stepped-sine or describing-function estimate."""
    if method == "exact":
        return exact_stiffness(source, freqs_hz, torque_amplitude, **kwargs)
    if method == "h1":
        return h1_stiffness(source, freqs_hz, torque_amplitude, delta0, **kwargs)
    if method == "stepped-sine":
        return stepped_sine_stiffness(source, freqs_hz, torque_amplitude, delta0, **kwargs)
    if method == "df":
        return df_stiffness(source, freqs_hz, torque_amplitude, delta0, **kwargs)
    raise ParameterError(f"--method must be one of {METHODS} (got {method!r})")
