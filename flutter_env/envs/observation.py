"""The observation layout of the fin-flutter environments, written once.

An observation is ``frame_stack`` frames of :data:`N_FRAME` signals, oldest first
(newest last), optionally followed by the normalised full state (``full_state_obs``).
One frame holds, in :data:`FRAME_NAMES` order: actuator-output sensor angle and rate,
fin-shaft angle and rate, motor current / i_max, command, PID error (command - sensor
angle), previous action, flight speed / ``speed_max``. Angles are in units of
``obs_angle_deg`` (:func:`angle_unit`), rates in units of that angle times
:data:`RATE_SCALE` (:func:`rate_unit`). :func:`flutter_env.envs.step_pass.push_frame` writes it;
controllers and training code read it back through the names here.
"""

from __future__ import annotations

import math

import numpy as np

from flutter_env.envs.core import N_FRAME, RATE_SCALE

FRAME_NAMES = ("sensor_angle", "sensor_rate", "fin_angle", "fin_rate", "current", "command", "error",
               "prev_action", "speed")
#: position of each signal in one frame
FRAME_INDEX = {name: i for i, name in enumerate(FRAME_NAMES)}
assert len(FRAME_NAMES) == N_FRAME

__all__ = ["FRAME_INDEX", "FRAME_NAMES", "N_FRAME", "RATE_SCALE", "angle_unit", "column", "newest_frame",
           "rate_unit"]


def angle_unit(obs_angle_deg: float) -> float:
    """Radians per observation unit of an angle entry."""
    return math.radians(obs_angle_deg)


def rate_unit(obs_angle_deg: float) -> float:
    """rad/s per observation unit of a rate entry."""
    return math.radians(obs_angle_deg) * RATE_SCALE


def column(name: str, frame_stack: int, frame: int = -1) -> int:
    """Column of signal ``name`` of frame ``frame`` (default -1: the newest) in the flat observation."""
    k = frame % frame_stack
    return k * N_FRAME + FRAME_INDEX[name]


def newest_frame(obs: np.ndarray, frame_stack: int) -> np.ndarray:
    """The newest frame of each observation row, ``(N, N_FRAME)``."""
    return obs[:, (frame_stack - 1) * N_FRAME : frame_stack * N_FRAME]
