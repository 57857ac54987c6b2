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


def action_inputs(action, cmd, cfg: FinFlutterConfig):
    """The actuator inputs ``(u_aug [V], δ_cmd [rad])`` of normalised actions in [-1, 1].

    ``action_mode = "voltage"``: ``u_aug = a·max_voltage`` added to the PID output, the
    command unchanged; ``"command"``: ``u_aug = 0`` and the PID command offset by
    ``a·max_offset_deg``. Numbers or arrays (one per environment).
    """
    if cfg.action_mode == "voltage":
        return action * cfg.max_voltage, cmd
    no_voltage = np.zeros(np.shape(action)) if np.ndim(action) else 0.0
    return no_voltage, cmd + action * math.radians(cfg.max_offset_deg)


class Indexer:
    """State positions and normalisations used every step."""

    def __init__(self, system: FinActuatorSystem, cfg: FinFlutterConfig):
        ix = system.idx
        self.ys, self.ysd, self.i = ix["ys"], ix["ys_dot"], ix["i"]
        self.d, self.dd = ix["delta"], ix["delta_dot"]
        self.a_n = math.radians(cfg.obs_angle_deg)
        self.i_max = system.params.motor.i_max
        self.scales = system.state_scales(self.a_n)
