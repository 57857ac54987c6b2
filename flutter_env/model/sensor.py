"""Angular position sensor (paper Section 3.4.4, Eq. 15).

Second-order transfer function from fin angle δ to measured angle y_s::

    G(s) = ω_s² / (s² + 2 ξ ω_s s + ω_s²)                                (15)

i.e. ``ÿ_s = ω_s² (δ - y_s) - 2 ξ ω_s ẏ_s``, unit DC gain. The paper gives neither
ω_s nor ξ; the defaults describe an RVDT with its conditioning filter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flutter_env.errors import ParameterError, check_positive, check_range
from flutter_env.model._fields import param


@dataclass(frozen=True)
class SensorParams:
    """Sensor natural frequency and damping ratio."""

    freq_hz: float = param(1000.0, "Hz", "sensor natural frequency ω_s/2π",
                           "chosen: RVDT + demodulation filter, 18x the 55 Hz flutter frequency "
                           "(4 deg phase lag there)")
    damping: float = param(0.7, "-", "sensor damping ratio ξ", "chosen: maximally flat response")
    location: str = param("fork", "-",
                          "'fork': the sensor reads the actuator output angle x_n/L_bc (before the "
                          "freeplay); 'fin': it reads the fin shaft angle δ (after the freeplay)",
                          "chosen: with the sensor after the freeplay every PID gain scanned limit-cycles "
                          "at zero flight speed (docs/model.md), unlike the paper's converged responses")

    def __post_init__(self) -> None:
        if self.location not in ("fin", "fork"):
            raise ParameterError(f"sensor.location must be 'fin' or 'fork' (got {self.location!r})")
        check_positive("sensor.freq_hz", self.freq_hz)
        check_range("sensor.damping", self.damping, 0.0, 10.0, lo_open=True)

    @property
    def omega(self) -> float:
        """Natural frequency ω_s [rad/s]."""
        return 2.0 * math.pi * self.freq_hz


def sensor_response(p: SensorParams, omega: float) -> complex:
    """Eq. (15) evaluated at ``s = iω``."""
    w = p.omega
    s = 1j * omega
    return w * w / (s * s + 2.0 * p.damping * w * s + w * w)


def add_sensor_rows(p: SensorParams, A: np.ndarray, ys: int, ys_dot: int, reads: int, gain: float = 1.0,
                    length: float = 1.0) -> None:
    """Eq. (15) as rows of ``A``: ``ÿ_s = ω_s² (θ - y_s) - 2 ξ ω_s ẏ_s``, ``θ = gain·x[reads]/length``.

    The read angle is a state (the fin angle δ) or an arc over a radius (the fork angle,
    nut travel ``ρ θ3`` over the fork length ``L_bc``).
    """
    w = p.omega
    A[ys, ys_dot] = 1.0
    A[ys_dot, ys] = -w * w
    A[ys_dot, ys_dot] = -2.0 * p.damping * w
    A[ys_dot, reads] = w * w * gain / length
