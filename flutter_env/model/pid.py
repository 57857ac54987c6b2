"""PID position controller (paper Section 3.4.4, Fig. 8) with saturation and anti-windup.

Continuous-time law on the error ``e = δ_cmd - y_s`` (SI units)::

    u_cmd = K_p e + K_i x_i + K_d d + u_aug                 [V]
    d     = -(y_s - x_d)/τ_d,   dx_d/dt = (y_s - x_d)/τ_d   filtered derivative of -y_s
    dx_i/dt = e + (u_m - u_cmd)/(K_i T_t)                   back-calculation anti-windup
    u_m   = clip(u_cmd, lo, hi)                             supply/current limits (motor.terminal_voltage)

The derivative acts on the measurement, not on the error, so command steps do not
kick the motor. ``u_aug`` is the agent's additive voltage (zero: PID alone).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flutter_env.errors import check_nonnegative, check_positive
from flutter_env.model._fields import param


@dataclass(frozen=True)
class PIDParams:
    """PID gains (not given in the paper; designed by scripts/calibrate.py)."""

    kp: float = param(1200.0, "V/rad", "proportional gain K_p", "chosen: scripts/calibrate.py")
    ki: float = param(1884.956, "V/(rad·s)", "integral gain K_i", "chosen: scripts/calibrate.py")
    kd: float = param(1.0, "V·s/rad", "derivative gain K_d", "chosen: scripts/calibrate.py")
    tau_d: float = param(5.0e-4, "s", "derivative filter time constant τ_d",
                         "chosen: 320 Hz filter corner, between the 55 Hz flutter and the 1 kHz sensor")
    t_aw: float = param(0.3, "s", "anti-windup tracking time constant T_t",
                        "chosen: half the integral time K_p/K_i = 0.64 s; a saturating 5 deg step then "
                        "overshoots 1.2 % and settles within 0.5 % in 0.2 s (tests/sim/test_reference.py)")

    def __post_init__(self) -> None:
        check_positive("pid.kp", self.kp)
        check_nonnegative("pid.ki", self.ki)
        check_nonnegative("pid.kd", self.kd)
        check_positive("pid.tau_d", self.tau_d)
        check_positive("pid.t_aw", self.t_aw)


def output_terms(p: PIDParams) -> dict[str, float]:
    """Coefficients of ``u_cmd = K_p e + K_i x_i + K_d d + u_aug`` on ``y_s, x_i, x_d, δ_cmd, u_aug``.

    In V per unit of each (V/rad for the angles, 1 for ``u_aug``).
    """
    return {"ys": -p.kp - p.kd / p.tau_d, "xi": p.ki, "xd": p.kd / p.tau_d, "cmd": p.kp, "u_aug": 1.0}


def add_pid_rows(p: PIDParams, A: np.ndarray, B: np.ndarray, ys: int, xi: int, xd: int, cmd_input: int,
                 clip_input: int) -> None:
    """The controller states' rows: ``x_i' = δ_cmd - y_s - du/(K_i T_t)``, ``x_d' = (y_s - x_d)/τ_d``.

    ``du`` (input ``clip_input``) is the clip excess ``u_cmd - u_m``: back-calculation anti-windup.
    """
    A[xi, ys] = -1.0
    B[xi, cmd_input] = 1.0
    if p.ki > 0:
        B[xi, clip_input] = -1.0 / (p.ki * p.t_aw)
    A[xd, ys] = 1.0 / p.tau_d
    A[xd, xd] = -1.0 / p.tau_d
