"""Natively batched environment on the fast integrator's batch kernel.

:class:`FinFlutterVectorEnv` advances ``num_envs`` fin–actuator systems with one
compiled call per control step (:class:`~flutter_env.sim.batch.BatchStepper`) and
computes observations and rewards with the same vectorised code as the single env
(:mod:`flutter_env.envs.core`). Sub-environment ``i`` reset with seed ``s`` draws its
scenarios from the same generator as ``FinFlutterEnv`` reset with seed ``s + i``, so
the two match step for step. Autoreset follows Gymnasium's ``NEXT_STEP`` mode by
default: the step after an episode ends resets that sub-environment (its action is
ignored, reward 0). With ``autoreset_mode=AutoresetMode.DISABLED`` :meth:`step` never
resets; the caller resets finished sub-environments with
``reset(options={"reset_mask": mask})`` (Gymnasium's convention), which is how
:class:`~flutter_env.envs.sb3.SB3VecEnv` (Stable-Baselines3, same-step autoreset) and
the evaluation protocol drive it.

Public API beyond Gymnasium's ``VectorEnv``:

* ``reset(seed=..., options=...)``: ``seed`` is an int (sub-env ``i`` gets ``seed + i``)
  or a list of ``num_envs`` seeds; ``options`` holds pinned scenario values shared by
  every sub-env (``flutter_env.envs.scenario.PINNABLE``: ``speed``, ``delta0_deg``, …),
  plus ``"reset_mask"`` (bool array of shape ``(num_envs,)``: reset only these; the
  others keep their episode) and ``"per_env"`` (a list of ``num_envs`` dicts or ``None``:
  pinned values of each sub-env, over the shared ones). Sub-env ``i`` reset with seed
  ``s`` and options ``o`` is exactly ``FinFlutterEnv.reset(seed=s, options=o)``.
* :attr:`states` (the physical state of each sub-env, SI), :attr:`command` (the guidance
  command δ_cmd [rad] each sub-env applies at its next step) and :attr:`scenarios` (each
  sub-env's episode scenario, as in the reset info, where a sub-env not reset by a masked
  reset has ``None``).

``gymnasium.make_vec("flutter_env/FinFlutter-LightFriction-v0", num_envs=1024,
vectorization_mode="vector_entry_point")``.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from flutter_env.envs import core
from flutter_env.envs.config import FinFlutterConfig, make_config
from flutter_env.envs.fin_flutter import (
    action_batch,
    action_value,
    build_system,
    observation_space,
    termination_reason,
)
from flutter_env.envs.scenario import draw_scenario
from flutter_env.errors import ParameterError

AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED)

REWARD_KEYS = ("lco", "friction", "effort", "tracking")


class FinFlutterVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`~flutter_env.envs.fin_flutter.FinFlutterEnv`, batched."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, config: FinFlutterConfig | dict | None = None, *,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, **overrides):
        overrides.pop("max_episode_steps", None)
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ParameterError(f"num_envs must be an integer >= 1 (got {num_envs!r})")
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        self.cfg = make_config(config, **overrides)
        self.num_envs = num_envs
        self.system = build_system(self.cfg)
        self.single_observation_space = observation_space(self.cfg, self.system)
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._ix = core.Indexer(self.system, self.cfg)
        self._n_steps = self.cfg.n_steps
        N = num_envs
        self._arr = core.ScenarioArrays.empty(N, self._n_steps)
        self._rngs = [seeding.np_random(None)[0] for _ in range(N)]
        self._stepper = None
        self._k = np.zeros(N, np.int64)
        self._prev = np.zeros(N)
        self._fric_prev = np.zeros(N)
        self._energy = np.zeros(N)
        self._n_clipped = np.zeros(N, np.int64)
        self._frames = np.zeros((N, self.cfg.frame_stack, core.N_FRAME))
        self._autoreset = np.zeros(N, bool)
        self._skip_noise = np.zeros(N, bool)
        self._scenarios = [None] * N

    # ------------------------------------------------------------ internals
    def _batch(self):
        from flutter_env.sim.batch import BatchStepper

        if self._stepper is None:
            self._stepper = BatchStepper(self.system, np.full(self.num_envs, self.cfg.speed),
                                         substep=self.cfg.substep, control_dt=self.cfg.control_dt,
                                         delta_limit=math.radians(self.cfg.delta_limit_deg))
        return self._stepper

    def _noise(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ny = np.zeros(idx.size)
        nd = np.zeros(idx.size)
        for j, i in enumerate(idx):
            n = self._arr.noise[i]
            # same draws, in the same order, as the single env; none for an env whose
            # finished episode is being stepped only to be reset (its frame is discarded)
            if n > 0 and not self._skip_noise[i]:
                ny[j] = n * self._rngs[i].standard_normal()
                nd[j] = n * self._rngs[i].standard_normal()
        return ny, nd

    def _push(self, idx: np.ndarray, X: np.ndarray, cmd: np.ndarray) -> None:
        sub = _Subset(self._arr, idx)
        ny, nd = self._noise(idx) if self._arr.noise[idx].any() else (0.0, 0.0)
        f = core.frames(X, self._ix, cmd, self._prev[idx], sub, self.cfg, ny, nd)
        if self.cfg.frame_stack > 1:
            self._frames[idx, :-1] = self._frames[idx, 1:]
        self._frames[idx, -1] = f

    def _reset_indices(self, idx: np.ndarray, options: dict | None = None,
                       per_env: list[dict | None] | None = None) -> None:
        from flutter_env.sim.fast import trajectory_params

        bs = self._batch()
        base_fr = self.system.params.friction
        for i in idx:
            opts = {**(options or {}), **((per_env[i] if per_env is not None else None) or {})}
            sc = draw_scenario(self.cfg, self._rngs[i], base_fr, opts)
            self._scenarios[i] = sc
            self._arr.put(int(i), sc, self.cfg)
        a = self._arr
        bs.load_params(idx, [trajectory_params(self.system, freeplay=self._scenarios[i].freeplay,
                                               friction=self._scenarios[i].friction) for i in idx])
        bs.reset(idx, speeds=a.speed[idx], delta0=np.array([self._scenarios[i].delta0 for i in idx]))
        X = bs.states[idx]
        self._k[idx] = 0
        self._prev[idx] = 0.0
        self._n_clipped[idx] = 0
        self._energy[idx] = 0.0
        self._fric_prev[idx] = core.friction_power(X[:, self._ix.dd], X[:, -1], bs.TP[idx])
        cmd0 = a.command[idx, 0]
        for _ in range(self.cfg.frame_stack):
            self._push(idx, X, cmd0)

    def _obs(self, X: np.ndarray) -> np.ndarray:
        return core.observation(self._frames, X, self._ix, self.cfg)

    def _seed_list(self, seed: int | list[int] | None) -> list[int] | None:
        if seed is None:
            return None
        n = self.num_envs
        seeds = list(seed) if isinstance(seed, (list, tuple)) else [int(seed) + i for i in range(n)]
        if len(seeds) != self.num_envs:
            raise ParameterError(f"seed list must have num_envs = {self.num_envs} entries")
        return seeds

    def _reset_mask(self, mask) -> np.ndarray:
        if mask is None:
            return np.ones(self.num_envs, bool)
        m = np.asarray(mask)
        if m.shape != (self.num_envs,) or m.dtype != np.bool_:
            raise ParameterError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) "
                                 f"(got dtype {m.dtype}, shape {m.shape})")
        return m

    def _per_env_options(self, per_env) -> list[dict | None] | None:
        if per_env is None:
            return None
        per_env = list(per_env)
        if len(per_env) != self.num_envs or not all(o is None or isinstance(o, dict) for o in per_env):
            raise ParameterError(f"options['per_env'] must be a list of num_envs = {self.num_envs} dicts "
                                 "or None")
        return per_env

    def _require_reset(self):
        if self._stepper is None:
            raise RuntimeError("call reset() first")
        return self._stepper

    # ------------------------------------------------------------ API
    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        """Reset the sub-envs (all, or those of ``options["reset_mask"]``); see the module doc."""
        opts = dict(options or {})
        mask = self._reset_mask(opts.pop("reset_mask", None))
        per_env = self._per_env_options(opts.pop("per_env", None))
        seeds = self._seed_list(seed)
        idx = np.flatnonzero(mask)
        if seeds is not None:
            for i in idx:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._reset_indices(idx, opts, per_env)
        self._autoreset[idx] = False
        # the reset info names the scenario of each sub-env reset now (None for the others)
        scen = [s.to_info() if m else None for s, m in zip(self._scenarios, mask, strict=True)]
        return self._obs(self._stepper.states), {"scenario": scen}

    @property
    def states(self) -> np.ndarray:
        """``(num_envs, n_state)`` physical state of every sub-env (SI; ``system.idx`` names the columns)."""
        return self._require_reset().states

    @property
    def command(self) -> np.ndarray:
        """``(num_envs,)`` guidance command δ_cmd [rad] each sub-env applies at its next step."""
        self._require_reset()
        return self._arr.command[np.arange(self.num_envs), np.minimum(self._k, self._n_steps - 1)]

    @property
    def scenarios(self) -> list[dict]:
        """Each sub-env's episode scenario (``Scenario.to_info()``: speed, δ0, e, guidance, friction)."""
        self._require_reset()
        return [s.to_info() for s in self._scenarios]

    def _advance(self, actions: np.ndarray):
        """One control step of every env, without autoreset: (obs, reward, term, trunc, info)."""
        cfg, a_arr, N = self.cfg, self._arr, self.num_envs
        acts = action_batch(actions, N)
        act = acts[:, 0]
        bad = ~np.isfinite(act) | (act < -1.0) | (act > 1.0)
        if bad.any():
            for i in np.flatnonzero(bad):
                act[i], clipped = action_value(float(act[i]), cfg.clip_actions)
                self._n_clipped[i] += clipped
        rows = np.arange(N)
        cmd = a_arr.command[rows, np.minimum(self._k, self._n_steps - 1)]
        u_aug, cmd_eff = core.action_inputs(act, cmd, cfg)
        bs = self._stepper
        X = bs.step(cmd_eff, u_aug)
        self._k += 1
        finite = np.isfinite(X).all(axis=1)
        Xc = np.where(finite[:, None], X, 0.0)
        p1 = core.friction_power(Xc[:, self._ix.dd], Xc[:, -1], bs.TP)
        p_f = 0.5 * (self._fric_prev + p1)
        self._fric_prev = p1
        self._energy += p_f * cfg.control_dt
        terms, reward = core.costs(Xc[:, self._ix.d], Xc[:, self._ix.ys], cmd, p_f, act * act, a_arr, cfg)
        terminated = bs.diverged | ~finite
        reward = np.where(terminated, reward - cfg.reward.divergence_penalty, reward)
        truncated = ~terminated & (self._k >= self._n_steps)
        self._prev = act.copy()
        self._push(rows, Xc, a_arr.command[rows, np.minimum(self._k, self._n_steps - 1)])
        info = {f"reward_{k}": terms[k] for k in REWARD_KEYS}
        info.update(friction_power_w=p_f, friction_energy_j=self._energy.copy(),
                    fin_angle_deg=np.degrees(Xc[:, self._ix.d]), n_clipped_actions=self._n_clipped.copy(),
                    substep_s=bs.effective_substep)
        done = terminated | truncated
        if done.any():
            reasons = np.full(N, "", dtype=object)
            t_div = bs.t_diverged
            for i in np.flatnonzero(done):
                reasons[i] = ("time limit" if truncated[i] else
                              termination_reason(cfg, bool(finite[i]), float(t_div[i]) if math.isfinite(
                                  t_div[i]) else float(bs.t[i])))
            info["termination_reason"] = reasons
            info["_termination_reason"] = done.copy()
        return self._obs(Xc), reward.astype(np.float64), terminated, truncated, info

    def step(self, actions):
        if self._stepper is None:
            raise RuntimeError("call reset() before step()")
        if self.autoreset_mode == AutoresetMode.DISABLED:
            return self._advance(actions)
        was = self._autoreset.copy()
        self._skip_noise[:] = was
        obs, reward, term, trunc, info = self._advance(actions)
        self._skip_noise[:] = False
        if was.any():  # NEXT_STEP autoreset: these envs start a new episode instead
            idx = np.flatnonzero(was)
            self._reset_indices(idx)
            obs = self._obs(self._stepper.states)
            reward[idx], term[idx], trunc[idx] = 0.0, False, False
            if "_termination_reason" in info:
                info["_termination_reason"][idx] = False
        self._autoreset = term | trunc
        return obs, reward, term, trunc, info

    def close_extras(self, **kwargs):
        self._stepper = None


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    try:
        m = AutoresetMode(mode)
    except ValueError:
        m = None
    if m not in AUTORESET_MODES:
        raise ParameterError(f"autoreset_mode must be one of {[x.value for x in AUTORESET_MODES]} "
                             f"(got {mode!r}; SB3VecEnv gives same-step autoreset)")
    return m


class _Subset:
    """Row view of :class:`~flutter_env.envs.core.ScenarioArrays` (attribute access by index)."""

    def __init__(self, arr: core.ScenarioArrays, idx: np.ndarray):
        self._a, self._i = arr, idx

    def __getattr__(self, name):
        return getattr(self._a, name)[self._i]
