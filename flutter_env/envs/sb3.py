"""Stable-Baselines3 ``VecEnv`` over the natively batched environment.

SB3 expects same-step autoreset: when a sub-environment's episode ends, ``step_wait``
returns the first observation of its next episode and puts the last one in
``infos[i]["terminal_observation"]`` (with ``"TimeLimit.truncated"`` for time limits).
This adapter does exactly that on :class:`~flutter_env.envs.vector.FinFlutterVectorEnv`
(one compiled call per step for all sub-environments), run with
``autoreset_mode=DISABLED``: the adapter resets the finished sub-environments itself with
``reset(options={"reset_mask": done})``.
"""

from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from flutter_env.envs.vector import REWARD_KEYS, FinFlutterVectorEnv
from flutter_env.errors import ParameterError


class SB3VecEnv(VecEnv):
    """``SB3VecEnv(env_id_or_config, num_envs, **overrides)`` or ``SB3VecEnv(vector_env=...)``."""

    def __init__(self, config=None, num_envs: int = 8, vector_env: FinFlutterVectorEnv | None = None,
                 **overrides):
        if vector_env is None:
            if isinstance(config, str):
                from flutter_env.envs import scenario_config

                config = scenario_config(config)
            vector_env = FinFlutterVectorEnv(num_envs, config, autoreset_mode=AutoresetMode.DISABLED,
                                             **overrides)
        elif vector_env.autoreset_mode != AutoresetMode.DISABLED:
            raise ParameterError("SB3VecEnv(vector_env=...) needs a FinFlutterVectorEnv made with "
                                 f"autoreset_mode=AutoresetMode.DISABLED (got {vector_env.autoreset_mode})")
        self.venv = vector_env
        super().__init__(vector_env.num_envs, vector_env.single_observation_space,
                         vector_env.single_action_space)
        self._actions = None
        self._seed = None
        self._options: dict = {}

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed, options=self._options or None)
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)

    def step_wait(self):
        v = self.venv
        obs, rew, term, trunc, info = v.step(self._actions)
        done = term | trunc
        infos = [{"friction_power_w": float(info["friction_power_w"][i]),
                  **{f"reward_{k}": float(info[f"reward_{k}"][i]) for k in REWARD_KEYS}}
                 for i in range(self.num_envs)]
        if done.any():
            idx = np.flatnonzero(done)
            for i in idx:
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                infos[i]["termination_reason"] = info["termination_reason"][i]
                infos[i]["friction_energy_j"] = float(info["friction_energy_j"][i])
            obs, _ = v.reset(options={"reset_mask": done})
        return obs, rew.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def seed(self, seed: int | None = None):
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [getattr(self.venv, method_name)(*args, **kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._indices(indices)]

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else indices
