"""DC motor (paper Section 3.4.1, Eq. 5-7).

Equations (SI units)::

    T_m = K_m i                                         (5)  torque [N·m]
    L di/dt = u_m - R i - C_e dθ0/dt - K_i i            (6)  winding voltage balance [V]
    J_m d²θ0/dt² = T_m - b_m dθ0/dt + T_0               (7)  rotor [N·m]

``T_0 = k_m (θ1 - θ0)`` is the load torque of the motor–gear connection shaft
(positive in the sense of ``θ0``). ``K_i`` is the drive's current-feedback
coefficient [V/A]: it adds to the winding resistance in the voltage balance.

Supply limits: the drive clamps the terminal voltage to ``±u_max`` and limits the
current quasi-statically by clamping ``|u_m - C_e ω0| <= (R + K_i) i_max`` (the
resistive drop that a steady current ``i_max`` needs), see :func:`voltage_bounds`.

Table 3 prints ``K_m = 0.0238 N·m/A`` and ``C_e = 0.034 V·s/rad``; in SI units an
ideal DC machine has ``K_m = C_e``, so the printed pair converts
``(K_m - C_e) i ω0`` of power that no element accounts for (a loss while motoring).
The values are kept as printed; tests/model/test_energy.py accounts for the term.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from flutter_env.errors import check_nonnegative, check_positive
from flutter_env.model._fields import param
from flutter_env.model.jit import FASTMATH


@dataclass(frozen=True)
class DCMotorParams:
    """DC motor parameters (Table 3 where given)."""

    L: float = param(6.53e-4, "H", "winding inductance",
                     "Table 3 (printed as 6.53e-4 'mH'; 6.53e-4 H gives L/R = 0.59 ms, the plausible value)")
    R: float = param(1.1, "Ohm", "winding resistance", "Table 3")
    Jm: float = param(1.094e-6, "kg·m²", "rotor moment of inertia", "Table 3")
    Km: float = param(0.0238, "N·m/A", "torque coefficient", "Table 3")
    Ce: float = param(0.034, "V·s/rad", "back-EMF coefficient", "Table 3")
    bm: float = param(1.0e-6, "N·m·s/rad", "rotor viscous damping (bearings)",
                      "chosen: typical ball-bearing drag of a 30 mm servo motor; 0.1 % of the "
                      "back-EMF damping Km·Ce/R")
    Ki: float = param(0.5, "V/A", "current-feedback coefficient of the drive (Eq. 6)",
                      "chosen: shunt current feedback raising the effective resistance by 45 %, "
                      "which damps the electrical mode and limits stall current to 17.5 A at 28 V")
    u_max: float = param(28.0, "V", "supply voltage limit |u_m| <= u_max",
                         "chosen: the 28 V DC bus of tactical missiles")
    i_max: float = param(15.0, "A", "drive current limit (quasi-static)",
                         "chosen: below the 17.5 A stall current, a usual drive setting")

    def __post_init__(self) -> None:
        for name in ("L", "R", "Jm", "Km", "Ce", "u_max", "i_max"):
            check_positive(f"motor.{name}", getattr(self, name))
        check_nonnegative("motor.bm", self.bm)
        check_nonnegative("motor.Ki", self.Ki)

    @property
    def resistance_total(self) -> float:
        """Effective resistance ``R + K_i`` [Ω]."""
        return self.R + self.Ki

    @property
    def current_headroom(self) -> float:
        """``(R + K_i) i_max`` [V]: the resistive drop of the limit current (the current clamp's width)."""
        return self.resistance_total * self.i_max


def motor_torque(p: DCMotorParams, current: float) -> float:
    """Eq. (5): electromagnetic torque ``K_m i`` [N·m]."""
    return p.Km * current


def current_rate(p: DCMotorParams, current: float, voltage: float, speed: float) -> float:
    """Eq. (6) solved for ``di/dt`` [A/s]."""
    return (voltage - p.resistance_total * current - p.Ce * speed) / p.L


def steady_no_load_speed(p: DCMotorParams, voltage: float) -> float:
    """Steady rotor speed [rad/s] at constant ``voltage`` with no load (``T_0 = 0``).

    From Eq. (5)-(7) with d/dt = 0: ``K_m i = b_m ω`` and ``(R+K_i) i = u - C_e ω``.
    """
    return p.Km * voltage / (p.Km * p.Ce + p.bm * p.resistance_total)


def steady_stall_current(p: DCMotorParams, voltage: float) -> float:
    """Steady current [A] with the rotor locked: ``u / (R + K_i)``."""
    return voltage / p.resistance_total


# ----------------------------------------------------------------------------- compiled forms
# One form for the kernels (numbers) and the signals (arrays): np.minimum/np.maximum take both.
@njit(cache=True, fastmath=FASTMATH)
def voltage_limits(speed, u_max, headroom, Ce):
    """Admissible terminal voltage interval ``(lo, hi)`` [V] at rotor speed ``speed`` [rad/s].

    Intersection of the supply limit ``±u_max`` and the quasi-static current limit
    ``|u - C_e ω| <= headroom = (R + K_i) i_max``. When the two do not overlap
    (over-speed back-driving) the supply limit wins.
    """
    lo = np.minimum(np.maximum(-u_max, Ce * speed - headroom), u_max)
    hi = np.maximum(np.minimum(u_max, Ce * speed + headroom), -u_max)
    return lo, hi


@njit(cache=True, fastmath=FASTMATH)
def terminal_voltage(u_cmd, speed, u_max, headroom, Ce):
    """The drive's output ``u_m = clip(u_cmd, lo, hi)`` [V] (:func:`voltage_limits`)."""
    lo, hi = voltage_limits(speed, u_max, headroom, Ce)
    return np.minimum(np.maximum(u_cmd, lo), hi)


@njit(cache=True, fastmath=FASTMATH)
def saturation_mode(u_cmd: float, speed: float, u_max: float, headroom: float, Ce: float) -> int:
    """Which bound the clip of :func:`terminal_voltage` is on.

    0 linear; +1/-1 at the supply limit ``±u_max``; +2/-2 at the current limit
    ``C_e ω ± headroom``. On a bound counts as on it (the simulators' convention).
    """
    hi = Ce * speed + headroom
    lo = Ce * speed - headroom
    if u_cmd >= min(u_max, hi):
        return 1 if u_max <= hi else 2
    if u_cmd <= max(-u_max, lo):
        return -1 if -u_max >= lo else -2
    return 0


@njit(cache=True, fastmath=FASTMATH)
def mode_bound(mode: int, speed: float, u_max: float, headroom: float, Ce: float) -> float:
    """The voltage bound [V] that saturation ``mode`` clips to (:func:`saturation_mode`; 0 for mode 0).

    ``±u_max`` (modes ±1, the supply) or ``C_e ω ± headroom`` (modes ±2, the current limit).
    """
    if mode == 1:
        return u_max
    if mode == -1:
        return -u_max
    if mode == 2:
        return Ce * speed + headroom
    if mode == -2:
        return Ce * speed - headroom
    return 0.0


def voltage_bounds(p: DCMotorParams, speed: float) -> tuple[float, float]:
    """Admissible terminal voltage interval [V] at rotor speed ``speed`` [rad/s] (:func:`voltage_limits`)."""
    lo, hi = voltage_limits(float(speed), p.u_max, p.current_headroom, p.Ce)
    return float(lo), float(hi)


# ----------------------------------------------------------------------------- matrix terms (assembly)
def add_rotor_terms(p: DCMotorParams, M: np.ndarray, C: np.ndarray, torque_per_amp: np.ndarray,
                    rotor: int) -> None:
    """Eq. (5), (7): rotor inertia ``J_m``, drag ``b_m`` and the torque ``K_m i`` on DOF ``rotor``."""
    M[rotor, rotor] += p.Jm
    C[rotor, rotor] += p.bm
    torque_per_amp[rotor] = p.Km


def add_winding_row(p: DCMotorParams, a_row: np.ndarray, b_row: np.ndarray, voltage_state: np.ndarray,
                    voltage_input: np.ndarray, current: int, speed: int, clip_input: int) -> None:
    """Eq. (6) as the current's row of ``ẋ = A x + B u``: ``L di/dt = u_m - (R + K_i) i - C_e ω0``.

    The terminal voltage is ``u_m = voltage_state·x + voltage_input·u - du`` (the PID output
    less the clip excess ``du``, input ``clip_input``); ``current`` and ``speed`` are the
    positions of ``i`` and ``ω0`` in the state.
    """
    a_row += voltage_state / p.L
    b_row += voltage_input / p.L
    b_row[clip_input] -= 1.0 / p.L
    a_row[current] -= p.resistance_total / p.L
    a_row[speed] -= p.Ce / p.L
