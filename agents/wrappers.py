"""train.py's training-side env options (config section ``wrappers``), as SB3 ``VecEnv`` wrappers.

The env itself stays the registered id; these wrap the SB3 adapter
(:class:`~flutter_env.envs.sb3.SB3VecEnv`) in this order, each optional::

    SB3VecEnv(id) → TrainingRateNoise → ScoreAlignedReward → ResidualVecEnv → (VecMonitor, VecNormalize)

* ``rate_noise_deg_s`` (:class:`TrainingRateNoise`; a number, or ``protocol``): white noise
  on the observed sensor and fin rates, as protocol v2 adds it in its rollout (``RateNoise``;
  the env puts noise on the angles only); a frame keeps its noise while it stays in the stack;
  draws from the run's seed;
* ``aligned_reward`` (:class:`ScoreAlignedReward`): the reward replaced by
  :func:`flutter_env.envs.rewards.score_aligned_reward` (flutter-band oscillation late in
  the episode, friction + preload drive power, electrical power) minus
  :func:`~flutter_env.envs.rewards.linear_friction_charge` (``friction_linear`` > 0: the
  friction + preload power charged linearly, and on a divergence for the episode's remaining
  steps at the episode's mean), its terms one by one in ``info["aligned_terms"]``, the env's
  own reward kept in ``info["reward_env"]``;
* ``residual`` (:class:`ResidualVecEnv`): the policy's action added to a baseline's
  (:mod:`agents.residual`), the baseline's Kalman estimate in the observation;
* ``curriculum`` (:class:`SpeedCurriculum`, training env only): the training speeds
  widen linearly from ``start`` to ``end`` [m/s] over the first ``ramp_fraction`` of the
  step budget (``CurriculumCallback``; a resumed run continues from its step count), drawn by
  the env's own seeded generators.

A longer memory is the env's own ``frame_stack`` (``env_kwargs.frame_stack``; protocol v2
lets a controller choose it). The semi-active ids (2-D action) get their own vector env
(:func:`base_vec_env`). The evaluation env during training gets the same wrappers except the
curriculum, so the best model is chosen on the training objective.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnvWrapper

from agents.controllers import EnvInfo
from agents.residual import Residual, residual_settings
from agents.semi_active import highpass_gain

WRAPPER_KEYS = ("rate_noise_deg_s", "aligned_reward", "residual", "curriculum")
CURRICULUM_DEFAULTS = {"start": [600.0, 800.0], "end": [600.0, 1100.0], "ramp_fraction": 0.5}


def is_semi_active(env_id: str) -> bool:
    from flutter_env.envs.benchmark import SEMI_ACTIVE_IDS

    return str(env_id).split("/")[-1] in SEMI_ACTIVE_IDS


def base_vec_env(env_id: str, n_envs: int, env_kwargs: dict):
    """The SB3 adapter over the id's vector env (the semi-active one for the semi-active ids)."""
    from gymnasium.vector import AutoresetMode

    from flutter_env.envs import scenario_config
    from flutter_env.envs.sb3 import SB3VecEnv

    if not is_semi_active(env_id):
        return SB3VecEnv(env_id, n_envs, **env_kwargs)
    from flutter_env.envs.semi_active import SemiActiveVectorEnv

    venv = SemiActiveVectorEnv(n_envs, scenario_config(env_id), autoreset_mode=AutoresetMode.SAME_STEP,
                               **env_kwargs)
    return SB3VecEnv(vector_env=venv)


def check_wrappers(section: dict | None) -> dict:
    """The ``wrappers`` section with unknown keys refused (one-line ValueError)."""
    section = dict(section or {})
    unknown = sorted(set(section) - set(WRAPPER_KEYS))
    if unknown:
        raise ValueError(f"wrappers: unknown keys {unknown} (allowed: {', '.join(WRAPPER_KEYS)})")
    return section


class TrainingRateNoise(VecEnvWrapper):
    """Protocol v2's rate noise during training (module docstring)."""

    def __init__(self, venv, cfg, rate_noise_deg_s: float, seed: int):
        from agents.benchmark.rollout_v2 import rate_noise_layout

        super().__init__(venv)
        self.sigma, self.cols = rate_noise_layout(cfg, float(rate_noise_deg_s))
        self.fs, self.clip = cfg.frame_stack, cfg.obs_clip
        self.rng = np.random.default_rng([int(seed), 0x5EED])
        self.noise = np.zeros((self.num_envs, self.fs, 2))  # per env, per frame: (sensor rate, fin rate)

    def _apply(self, obs: np.ndarray, noise: np.ndarray) -> np.ndarray:
        from agents.benchmark.rollout_v2 import add_rate_noise

        at_age = lambda age: noise[..., self.fs - 1 - age, :]  # noqa: E731
        return add_rate_noise(obs, self.sigma, self.cols, at_age, self.clip).astype(np.float32)

    def _fresh(self, rows) -> None:
        """A new episode: every frame of its first observation carries the same draw (as RateNoise)."""
        self.noise[rows] = self.rng.standard_normal((len(rows), 1, 2))

    def reset(self):
        obs = self.venv.reset()
        self._fresh(np.arange(self.num_envs))
        return self._apply(obs, self.noise)

    def step_wait(self):
        obs, rew, done, infos = self.venv.step_wait()
        self.noise[:, :-1] = self.noise[:, 1:]
        self.noise[:, -1] = self.rng.standard_normal((self.num_envs, 2))
        rows = np.flatnonzero(done)
        for i in rows:
            if infos[i].get("terminal_observation") is not None:
                term_obs = infos[i]["terminal_observation"]
                infos[i]["terminal_observation"] = self._apply(term_obs, self.noise[i])
        if rows.size:
            self._fresh(rows)
        return self._apply(obs, self.noise), rew, done, infos


class ScoreAlignedReward(VecEnvWrapper):
    """The score-aligned reward (module docstring); needs the unwrapped vector env ``core``."""

    def __init__(self, venv, core, weights: dict | None = None):
        from flutter_env.envs.rewards import ScoreAlignedWeights

        super().__init__(venv)
        self.core = core
        self.weights = ScoreAlignedWeights(**(weights or {}))
        self.a_hp = highpass_gain(self.weights.highpass_hz, core.cfg.control_dt)
        self.hp = np.zeros(self.num_envs)
        self.prev = np.zeros(self.num_envs)
        self.steps = np.zeros(self.num_envs, np.int64)  # live steps of the episode (linear friction charge)
        self.power_sum = np.zeros(self.num_envs)  # their summed friction + preload power [W]

    def _start(self, rows: np.ndarray) -> None:
        X = self.core.states
        self.hp[rows] = 0.0
        self.steps[rows], self.power_sum[rows] = 0, 0.0
        self.prev[rows] = np.degrees(X[rows, self.core.system.idx["delta"]] - self.core.command[rows])

    def reset(self):
        obs = self.venv.reset()
        self._start(np.arange(self.num_envs))
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._X0 = self.core.states.copy()
        self._cmd = self.core.command.copy()
        self._a = np.asarray(actions, np.float64).reshape(self.num_envs, -1)[:, 0]
        self.venv.step_async(actions)

    def step_wait(self):
        from agents.benchmark.rollout_v2 import drive_power
        from flutter_env.envs.rewards import (
            LINEAR_TERMS,
            SCORE_TERMS,
            linear_friction_charge,
            score_aligned_reward,
        )

        obs, rew, done, infos = self.venv.step_wait()
        core = self.core
        col = {k: np.array([inf.get(k, 0.0) for inf in infos], np.float64)
               for k in ("fin_angle_deg", "command_deg", "t", "friction_power_w", "preload_power_w")}
        trunc = np.array([bool(inf.get("TimeLimit.truncated", False)) for inf in infos])
        p_el = drive_power(core.system, core.cfg, self._X0, core.states, self._cmd, self._a)[-1]
        p_el = np.where(done | ~np.isfinite(p_el), 0.0, p_el)  # a reset row holds its next episode's state
        dev = col["fin_angle_deg"] - col["command_deg"]
        self.hp = self.a_hp * (self.hp + dev - self.prev)
        self.prev = dev
        p_f = col["friction_power_w"] + col["preload_power_w"]
        diverged = done & ~trunc
        reward, terms = score_aligned_reward(self.hp, col["t"], p_f, p_el, diverged, self.weights)
        self.steps += 1
        charge, lin, self.power_sum = linear_friction_charge(p_f, self.power_sum, self.steps,
                                                             core.cfg.n_steps, diverged, self.weights)
        reward = reward - charge
        terms.update(lin)
        for i, inf in enumerate(infos):
            inf["reward_env"] = float(rew[i])
            inf["reward_aligned"] = float(reward[i])
            inf["aligned_terms"] = {k: float(terms[k][i]) for k in SCORE_TERMS + LINEAR_TERMS}
        rows = np.flatnonzero(done)
        if rows.size:
            self._start(rows)
        return obs, reward.astype(np.float32), done, infos


class ResidualVecEnv(VecEnvWrapper):
    """The residual policy's env (:mod:`agents.residual`): observations with the baseline's features,
    actions added to the baseline's. The terminal observation of an episode carries the features of
    the step before (its baseline is not run on it)."""

    def __init__(self, venv, core, settings: dict):
        from gymnasium import spaces

        self.residual = Residual(settings)
        n_act = int(venv.action_space.shape[0])
        if self.residual.n_actions != n_act:
            raise ValueError(f"wrappers.residual.base {self.residual.settings['base']!r} has "
                             f"{self.residual.n_actions} action(s), the env {n_act}")
        self.n_obs = int(venv.observation_space.shape[0])
        n = self.n_obs + self.residual.n_features(core.system.layout.n_lin)
        hi = np.float32(core.cfg.obs_clip)
        act = spaces.Box(-1.0, 1.0, (self.residual.n_policy_actions,), np.float32)
        super().__init__(venv, observation_space=spaces.Box(-hi, hi, (n,), np.float32), action_space=act)
        self.core = core

    def reset(self):
        obs = self.venv.reset()
        self.residual.reset(EnvInfo(self.num_envs, self.core.cfg, self.core.system, []))
        o, self._a_base = self.residual.begin(obs)
        self._feats = o[:, self.n_obs:]
        return o

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(self.residual.finish(self._a_base, actions).astype(np.float32))

    def step_wait(self):
        obs, rew, done, infos = self.venv.step_wait()
        rows = np.flatnonzero(done)
        for i in rows:
            if infos[i].get("terminal_observation") is not None:
                infos[i]["terminal_observation"] = np.concatenate(
                    [infos[i]["terminal_observation"], self._feats[i]]).astype(np.float32)
        if rows.size:
            self.residual.reset_rows(rows)
        o, self._a_base = self.residual.begin(obs)
        self._feats = o[:, self.n_obs:]
        return o, rew, done, infos


class SpeedCurriculum:
    """Training speeds widening from ``start`` to ``end`` (module docstring), on the vector env ``core``."""

    def __init__(self, core, start=(600.0, 800.0), end=(600.0, 1100.0), ramp_fraction: float = 0.5):
        spec = dict(core.cfg.randomize.get("speed") or {})
        if spec.get("dist") not in ("choice", "uniform"):
            raise ValueError("wrappers.curriculum needs the id to draw the speed (randomize.speed: choice or "
                             f"uniform; got {spec.get('dist')!r})")
        (lo0, hi0), (lo1, hi1) = (map(float, start), map(float, end))
        if not (lo0 <= hi0 and lo1 <= hi1 and 0 < float(ramp_fraction) <= 1):
            raise ValueError("wrappers.curriculum: start/end must be [low, high] with low <= high and "
                             f"0 < ramp_fraction <= 1 (got {start}, {end}, {ramp_fraction})")
        self.core, self.spec = core, spec
        self.start, self.end, self.ramp = (lo0, hi0), (lo1, hi1), float(ramp_fraction)
        self.range = self.set_progress(0.0)

    def speeds(self, progress: float) -> tuple[float, float]:
        p = min(max(float(progress) / self.ramp, 0.0), 1.0)
        return tuple(a + p * (b - a) for a, b in zip(self.start, self.end, strict=True))

    def set_progress(self, progress: float) -> tuple[float, float]:
        """Restrict the id's speed draw to the range at ``progress`` (fraction of the budget)."""
        lo, hi = self.speeds(progress)
        if self.spec["dist"] == "choice":
            vals = [v for v in self.spec["values"] if lo - 1e-9 <= float(v) <= hi + 1e-9]
            if not vals:  # the grid's nearest speed to the range
                vals = [min(self.spec["values"], key=lambda v: abs(float(v) - 0.5 * (lo + hi)))]
            new = {"dist": "choice", "values": vals}
        else:
            new = {"dist": "uniform", "low": max(lo, self.spec["low"]), "high": min(hi, self.spec["high"])}
        self.core.cfg = replace(self.core.cfg, randomize={**self.core.cfg.randomize, "speed": new})
        self.range = (lo, hi)
        return self.range


class CurriculumCallback(BaseCallback):
    """Moves a :class:`SpeedCurriculum` at each rollout start (progress = steps / planned total)."""

    def __init__(self, curriculum: SpeedCurriculum, total: int):
        super().__init__()
        self.curriculum, self.total = curriculum, max(int(total), 1)

    def _on_rollout_start(self) -> None:
        lo, hi = self.curriculum.set_progress(self.model.num_timesteps / self.total)
        self.logger.record("curriculum/speed_max_m_s", hi)

    def _on_step(self) -> bool:
        return True


def wrap_training_env(venv, wrappers: dict | None, seed: int, training: bool):
    """``venv`` (an :func:`base_vec_env`) with the configured wrappers; ``(venv, curriculum or None)``."""
    w = check_wrappers(wrappers)
    core = venv.venv
    if w.get("rate_noise_deg_s"):
        venv = TrainingRateNoise(venv, core.cfg, rate_noise_value(w["rate_noise_deg_s"]), seed)
    if w.get("aligned_reward") is not None and w.get("aligned_reward") is not False:
        venv = ScoreAlignedReward(venv, core, w["aligned_reward"] or {})
    res = residual_settings(w.get("residual"))
    if res is not None:
        venv = ResidualVecEnv(venv, core, res)
    curriculum = None
    if training and w.get("curriculum"):
        c = {**CURRICULUM_DEFAULTS, **w["curriculum"]}
        unknown = sorted(set(c) - set(CURRICULUM_DEFAULTS))
        if unknown:
            raise ValueError(f"wrappers.curriculum: unknown keys {unknown}")
        curriculum = SpeedCurriculum(core, c["start"], c["end"], c["ramp_fraction"])
    return venv, curriculum


def rate_noise_value(value) -> float:
    """``rate_noise_deg_s`` of the section [deg/s]: a number, or ``protocol`` (protocol v2's, 1.571)."""
    if value == "protocol":
        from agents.benchmark.protocol_v2 import ProtocolV2

        return float(ProtocolV2().rate_noise_deg_s)
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"wrappers.rate_noise_deg_s must be >= 0 deg/s or 'protocol' (got {value!r})")
    return v
