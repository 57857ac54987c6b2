"""Configuration of the flutter-suppression environments (one frozen, validated dataclass).

Every field documents its unit; invalid values fail at construction with a one-line
:class:`~flutter_env.errors.ParameterError` naming the field and its allowed range.
``params`` holds model overrides by dotted path (the ``--set`` paths of the CLI, e.g.
``{"pid.kp": 1000}``); the scenario fields below override the model's freeplay,
friction sheet and flight speed per episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from flutter_env.envs.designs import friction_design
from flutter_env.envs.guidance import PROFILES
from flutter_env.envs.randomization import LIMITS, parse_spec
from flutter_env.envs.rewards import RewardWeights
from flutter_env.errors import ParameterError, check_positive, check_range
from flutter_env.model._fields import param, param_factory

ACTION_MODES = ("voltage", "command")
#: Longest episode [s]: 60 000 control steps (each env keeps its command profile in memory).
MAX_EPISODE_S = 60.0


@dataclass(frozen=True)
class FinFlutterConfig:
    """Scenario, action, timing, observation and reward settings."""

    speed: float = param(850.0, "m/s", "flight speed (when not randomised), in [0, 3000]")
    delta0_deg: float = param(1.0, "deg", "initial fin deflection at release")
    freeplay_deg: float = param(0.2, "deg", "freeplay half-width e")
    friction: str | dict = param("light", "-", "friction-sheet design: none|light|nominal|heavy or a "
                                 "mapping of LuGre values (flutter_env.envs.designs)")
    guidance: str = param("hold", "-", "guidance command profile: hold|steps|sines")
    guidance_amplitude_deg: float = param(2.0, "deg", "amplitude of the steps / sines profiles")
    sensor_noise_deg: float = param(0.0, "deg", "std of white noise on the measured angles")
    randomize: dict = param_factory(dict, "-", "domain-randomisation spec (flutter_env.envs.randomization)")
    action_mode: str = param("voltage", "-", "voltage: add to the PID output voltage; command: add "
                             "to the PID position command")
    max_voltage: float = param(10.0, "V", "voltage added at action = ±1 (action_mode voltage)")
    max_offset_deg: float = param(1.0, "deg", "command offset at action = ±1 (action_mode command)")
    clip_actions: bool = param(False, "-", "clip out-of-range actions (counted in info) instead of "
                               "raising")
    control_dt: float = param(1e-3, "s", "control (policy) step")
    substep: float = param(2.5e-4, "s", "physics substep of the fast integrator")
    episode_duration: float = param(1.0, "s", "episode length before truncation, at most 60 s")
    delta_limit_deg: float = param(10.0, "deg", "|fin angle| beyond which the episode terminates")
    frame_stack: int = param(1, "-", "number of stacked observation frames")
    full_state_obs: bool = param(False, "-", "append the full normalised model state (research)")
    obs_angle_deg: float = param(2.0, "deg", "angle that normalises observed angles to O(1)")
    obs_clip: float = param(10.0, "-", "normalised observations are clipped to ±obs_clip")
    speed_max: float = param(1200.0, "m/s", "speed normalising the flight-speed observation")
    reward: RewardWeights = param_factory(RewardWeights, "-", "reward weights")
    params: dict = param_factory(dict, "-", "model overrides by dotted path, e.g. {'pid.kp': 1000}")

    def __post_init__(self) -> None:
        check_range("speed", self.speed, *LIMITS["speed"])
        check_range("delta0_deg", self.delta0_deg, -self.delta_limit_deg, self.delta_limit_deg,
                    lo_open=True, hi_open=True)
        check_range("freeplay_deg", self.freeplay_deg, 0.0, 10.0)
        friction_design(self.friction)  # validates
        if self.guidance not in PROFILES:
            raise ParameterError(f"guidance must be one of {PROFILES} (got {self.guidance!r})")
        check_range("guidance_amplitude_deg", self.guidance_amplitude_deg, 0.0, 8.0)
        check_range("sensor_noise_deg", self.sensor_noise_deg, 0.0, 1.0)
        parse_spec(self.randomize)
        if self.action_mode not in ACTION_MODES:
            raise ParameterError(f"action_mode must be one of {ACTION_MODES} (got {self.action_mode!r})")
        check_range("max_voltage", self.max_voltage, 0.0, 100.0, lo_open=True)
        check_range("max_offset_deg", self.max_offset_deg, 0.0, 10.0, lo_open=True)
        check_range("control_dt", self.control_dt, 1e-5, 0.1)
        check_range("substep", self.substep, 1e-6, self.control_dt)
        m = round(self.control_dt / self.substep)
        if abs(m * self.substep - self.control_dt) > 1e-9 * self.control_dt:
            raise ParameterError(f"control_dt ({self.control_dt:g}) must be a whole multiple of substep "
                                 f"({self.substep:g})")
        check_range("episode_duration", self.episode_duration, 0.0, MAX_EPISODE_S, lo_open=True)
        check_range("delta_limit_deg", self.delta_limit_deg, 0.5, 45.0)
        if not isinstance(self.frame_stack, int) or not 1 <= self.frame_stack <= 64:
            raise ParameterError(f"frame_stack must be an integer in [1, 64] (got {self.frame_stack!r})")
        check_positive("obs_angle_deg", self.obs_angle_deg)
        check_positive("obs_clip", self.obs_clip)
        check_positive("speed_max", self.speed_max)
        if not isinstance(self.reward, RewardWeights):
            raise ParameterError("reward must be a RewardWeights (or a mapping when built by make_config)")
        if not isinstance(self.params, dict):
            raise ParameterError("params must be a mapping of dotted parameter paths to values")

    @property
    def substeps(self) -> int:
        """Physics substeps per control step."""
        return int(round(self.control_dt / self.substep))

    @property
    def n_steps(self) -> int:
        """Control steps per episode."""
        return int(math.ceil(self.episode_duration / self.control_dt - 1e-9))


def make_config(config: FinFlutterConfig | dict | None = None, **overrides) -> FinFlutterConfig:
    """A config from a dataclass, a mapping (YAML-like, ``reward`` as a mapping) and keywords."""
    if isinstance(config, FinFlutterConfig):
        base = config
        data: dict = {}
    else:
        base = FinFlutterConfig()
        data = dict(config or {})
    data.update(overrides)
    names = {f.name for f in fields(FinFlutterConfig)}
    unknown = set(data) - names
    if unknown:
        raise ParameterError(f"unknown env config keys {sorted(unknown)} (valid: {', '.join(sorted(names))})")
    if isinstance(data.get("reward"), dict):
        rw = data["reward"]
        rnames = {f.name for f in fields(RewardWeights)}
        bad = set(rw) - rnames
        if bad:
            raise ParameterError(f"unknown reward keys {sorted(bad)} (valid: {', '.join(sorted(rnames))})")
        data["reward"] = replace(base.reward, **rw)
    return replace(base, **data)
