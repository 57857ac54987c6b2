"""Environment arithmetic shared by the single and the batched env, over ``N`` environments.

The scenario arrays, state positions, action mapping and friction power live here; the
per-step observations, rewards and flags are the compiled pass of
:mod:`flutter_env.envs.step_pass`. The single environment uses them with ``N = 1``, the
batched one with ``N`` = ``num_envs``, so both compute with the same code (the batched env
matches the single one step for step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from flutter_env.envs.config import FinFlutterConfig
from flutter_env.envs.guidance import hold_command
from flutter_env.envs.rewards import reference_angle
from flutter_env.envs.scenario import Scenario
from flutter_env.model.assembly import FinActuatorSystem

N_FRAME = 9  # entries of one observation frame (fin_flutter.OBS_NAMES)
RATE_SCALE = 2 * math.pi * 50.0  # rad/s per rad: rates normalised at a 50 Hz oscillation


@dataclass
class ScenarioArrays:
    """Scenario values of ``N`` environments as arrays (SI units)."""

    speed: np.ndarray
    freeplay: np.ndarray
    noise: np.ndarray
    ref_angle: np.ndarray
    guidance: np.ndarray  # bool: tracking term active
    command: np.ndarray  # (N, n_steps) δ_cmd [rad]
    zero_command: np.ndarray  # bool: the row of ``command`` is all zeros (nothing to write for ``hold``)

    @staticmethod
    def empty(n: int, n_steps: int) -> ScenarioArrays:
        z = lambda: np.zeros(n)  # noqa: E731
        return ScenarioArrays(z(), z(), z(), z(), np.zeros(n, bool), np.zeros((n, n_steps)), np.ones(n, bool))

    def put(self, idx, scenarios: list[Scenario], cfg: FinFlutterConfig) -> None:
        """Rows ``idx`` from their scenarios (their friction goes to the stepper's parameters, not here)."""
        idx = np.atleast_1d(idx)
        self.speed[idx] = [sc.speed for sc in scenarios]
        self.freeplay[idx] = [sc.freeplay for sc in scenarios]
        self.noise[idx] = [sc.noise for sc in scenarios]
        self.ref_angle[idx] = [reference_angle(sc.freeplay, cfg.reward) for sc in scenarios]
        self.guidance[idx] = [sc.guidance != "hold" for sc in scenarios]
        hold = hold_command(self.command.shape[1])
        for i, sc in zip(idx.tolist(), scenarios, strict=True):
            if sc.command is hold:
                if not self.zero_command[i]:
                    self.command[i] = 0.0
                    self.zero_command[i] = True
            else:
                self.command[i] = sc.command
                self.zero_command[i] = False


def friction_power(v: np.ndarray, z: np.ndarray, tp: np.ndarray) -> np.ndarray:
    """``T_f·δ̇`` [W] of the friction sheet (Eq. 13) for each environment; 0 without a sheet.

    ``tp`` holds the environments' trajectory parameters, one row each (the steppers'
    ``tp``/``TP``: the friction law's coefficients as the integrator uses them).
    """
    from flutter_env.sim.fast import friction_torques  # the integrator's own form (numba: imported late)

    v = np.ascontiguousarray(v, dtype=float)
    return friction_torques(np.ascontiguousarray(z, dtype=float), v, np.atleast_2d(tp)) * v


@njit(cache=True)
def action_input(a: float, cmd: float, voltage_mode: bool, scale: float) -> tuple[float, float]:
    """The actuator inputs ``(u_aug [V], δ_cmd [rad])`` of one normalised action ``a`` in [-1, 1].

    ``action_mode = "voltage"``: ``u_aug = a·max_voltage`` added to the PID output, the
    command ``cmd`` unchanged; ``"command"``: ``u_aug = 0`` and the PID command offset by
    ``a·max_offset`` [rad]. ``voltage_mode`` and ``scale`` (``max_voltage`` [V] or
    ``max_offset`` [rad]) come from :func:`action_scale`. Compiled: the batched env's step
    pass calls it per sub-env; :func:`action_inputs` is the same for numbers and arrays.
    """
    if voltage_mode:
        return a * scale, cmd
    return 0.0, cmd + a * scale


def action_scale(cfg: FinFlutterConfig) -> tuple[bool, float]:
    """``(voltage_mode, scale)`` of :func:`action_input`: ``max_voltage`` [V] or ``max_offset_deg`` in rad."""
    if cfg.action_mode == "voltage":
        return True, float(cfg.max_voltage)
    return False, math.radians(cfg.max_offset_deg)


@njit(cache=True)
def _action_inputs(action, cmd, voltage_mode: bool, scale: float, u_aug, cmd_eff) -> None:
    for b in range(action.size):
        u_aug[b], cmd_eff[b] = action_input(action[b], cmd[b], voltage_mode, scale)


def action_inputs(action, cmd, cfg: FinFlutterConfig):
    """:func:`action_input` of numbers, or of arrays (one action and command per environment)."""
    voltage_mode, scale = action_scale(cfg)
    if np.ndim(action) == 0 and np.ndim(cmd) == 0:
        return action_input(float(action), float(cmd), voltage_mode, scale)
    a, c = np.broadcast_arrays(np.asarray(action, dtype=np.float64), np.asarray(cmd, dtype=np.float64))
    shape = a.shape
    u_aug, cmd_eff = np.empty(a.size), np.empty(a.size)
    _action_inputs(np.ascontiguousarray(a).reshape(-1), np.ascontiguousarray(c).reshape(-1), voltage_mode,
                   scale, u_aug, cmd_eff)
    return u_aug.reshape(shape), cmd_eff.reshape(shape)


class Indexer:
    """State positions and normalisations used every step."""

    def __init__(self, system: FinActuatorSystem, cfg: FinFlutterConfig):
        ix = system.idx
        self.ys, self.ysd, self.i = ix["ys"], ix["ys_dot"], ix["i"]
        self.d, self.dd = ix["delta"], ix["delta_dot"]
        self.a_n = math.radians(cfg.obs_angle_deg)
        self.i_max = system.params.motor.i_max
        self.scales = system.state_scales(self.a_n)
