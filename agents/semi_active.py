"""Controllers of the semi-active friction sheet (2-D action: voltage, preload).

Each returns ``(N, 2)`` actions for :class:`~flutter_env.envs.semi_active.SemiActiveVectorEnv`:
column 0 the voltage channel (a wrapped voltage controller, or 0: the PID alone), column 1
the preload command (``PreloadActuatorParams.action_of(n)``: ``-1`` the lightest sheet
``n_min``, ``+1`` the heaviest ``n_max``). Only the observation is used.

* :class:`SpeedScheduledSheet` — the preload from the flight speed (an air-data input, in
  the observation): ``n_low`` below ``switch_speed``, ``n_high`` from it on (default 640 m/s,
  where the light sheet's LCO starts on model v1: chosen, not tuned);
* :class:`LatchedSheet` — ``n_low`` until an oscillation detector fires, then ``n_high``
  for the rest of the episode (latched). The detector: the measured fin rate, high-passed
  at ``highpass_hz`` (first order: the guidance commands, below 5 Hz, and the servo's
  21 Hz band are attenuated), its mean square smoothed over ``window_s``; it fires when
  the RMS exceeds that of a sine of ``threshold_deg`` at ``flutter_hz``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from agents.controllers import Controller, EnvInfo, last_frame, physical
from flutter_env.model.preload import PreloadActuatorParams


def highpass_gain(corner_hz: float, dt: float) -> float:
    """``a`` of the backward-Euler first-order high-pass ``y_k = a·(y_{k-1} + x_k − x_{k-1})``."""
    return 1.0 / (1.0 + 2 * math.pi * corner_hz * dt)


class _SemiActive(Controller):
    """Shared parts: the wrapped voltage controller, the preload levels, the action column."""

    n_actions = 2

    def __init__(
        self,
        voltage: Controller | None,
        n_low: float,
        n_high: float,
        name: str,
        preload: PreloadActuatorParams | None = None,
    ):
        self.voltage = voltage
        self.preload = preload or PreloadActuatorParams()
        for nm, v in (("n_low", n_low), ("n_high", n_high)):
            if not self.preload.n_min <= v <= self.preload.n_max:
                raise ValueError(
                    f"{nm} must lie in [{self.preload.n_min:g}, {self.preload.n_max:g}] (got {v!r})"
                )
        self.n_low, self.n_high = float(n_low), float(n_high)
        self.name = name
        self.design = "nominal"  # the semi-active sheet: the nominal sheet at preload ratio 1
        self.env_overrides = dict(voltage.env_overrides) if voltage is not None else {}

    def reset(self, env_info: EnvInfo) -> None:
        super().reset(env_info)
        if self.voltage is not None:
            self.voltage.reset(env_info)

    def applied(self, actions: np.ndarray) -> None:
        if self.voltage is not None:
            self.voltage.applied(np.asarray(actions)[:, :1])

    def reset_rows(self, rows: np.ndarray) -> None:
        if self.voltage is not None:
            self.voltage.reset_rows(rows)

    def _voltage(self, obs: np.ndarray) -> np.ndarray:
        if self.voltage is None:
            return np.zeros(obs.shape[0])
        return np.asarray(self.voltage.act(obs), dtype=np.float64)[:, 0]

    def _signals(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        info = self.env_info
        return physical(last_frame(obs, info.config), info.config, info.system)

    def describe(self) -> dict[str, Any]:
        return {
            **super().describe(),
            "n_low": self.n_low,
            "n_high": self.n_high,
            "voltage": self.voltage.describe() if self.voltage is not None else None,
        }


class SpeedScheduledSheet(_SemiActive):
    """Preload ``n_low`` below ``switch_speed`` [m/s], ``n_high`` from it on; voltage from ``voltage``."""

    def __init__(
        self,
        switch_speed: float = 640.0,
        n_low: float = 0.1,
        n_high: float = 10.0,
        voltage: Controller | None = None,
        name: str | None = None,
    ):
        super().__init__(voltage, n_low, n_high, name or f"sheet-schedule@{switch_speed:g}")
        self.switch_speed = float(switch_speed)

    def act(self, obs: np.ndarray) -> np.ndarray:
        v = self._signals(obs)["speed"]  # float32 in the observation: compare within 0.5 m/s
        n = np.where(v >= self.switch_speed - 0.5, self.n_high, self.n_low)
        return np.stack([self._voltage(obs), self.preload.action_of(n)], axis=1)

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "switch_speed_m_s": self.switch_speed}


class LatchedSheet(_SemiActive):
    """Preload ``n_low`` until the fin-rate detector fires, then ``n_high`` (latched); see the module doc."""

    def __init__(
        self,
        voltage: Controller | None = None,
        n_low: float = 0.1,
        n_high: float = 10.0,
        threshold_deg: float = 0.05,
        flutter_hz: float = 55.0,
        highpass_hz: float = 20.0,
        window_s: float = 0.02,
        name: str | None = None,
    ):
        super().__init__(
            voltage, n_low, n_high, name or ("lqg+latched-sheet" if voltage else "pid+latched-sheet")
        )
        self.threshold_deg, self.flutter_hz = float(threshold_deg), float(flutter_hz)
        self.highpass_hz, self.window_s = float(highpass_hz), float(window_s)

    def reset(self, env_info: EnvInfo) -> None:
        super().reset(env_info)
        self._latched = None

    def reset_rows(self, rows: np.ndarray) -> None:
        super().reset_rows(rows)
        if self._latched is not None:
            self._fresh[np.asarray(rows, dtype=np.int64)] = True

    def act(self, obs: np.ndarray) -> np.ndarray:
        dt = self.env_info.config.control_dt
        rate = self._signals(obs)["delta_dot"]  # rad/s
        N = obs.shape[0]
        if self._latched is None or self._latched.shape[0] != N:
            self._latched = np.zeros(N, bool)
            self._fresh = np.ones(N, bool)
            self._hp = np.zeros(N)
            self._ms = np.zeros(N)
            self._prev = np.zeros(N)
        if self._fresh.any():  # a new episode: the detector starts at rest on its first observation
            f = self._fresh
            self._latched[f], self._hp[f], self._ms[f], self._prev[f] = False, 0.0, 0.0, rate[f]
            self._fresh[:] = False
        a_hp = highpass_gain(self.highpass_hz, dt)
        self._hp = a_hp * (self._hp + rate - self._prev)
        self._prev = rate.copy()
        a_ms = dt / self.window_s
        self._ms += a_ms * (self._hp**2 - self._ms)
        rms_fire = 2 * math.pi * self.flutter_hz * math.radians(self.threshold_deg) / math.sqrt(2.0)
        self._latched |= self._ms > rms_fire**2
        n = np.where(self._latched, self.n_high, self.n_low)
        return np.stack([self._voltage(obs), self.preload.action_of(n)], axis=1)

    def describe(self) -> dict[str, Any]:
        return {
            **super().describe(),
            "threshold_deg": self.threshold_deg,
            "flutter_hz": self.flutter_hz,
            "highpass_hz": self.highpass_hz,
            "window_s": self.window_s,
        }
