"""Natively batched environment on the fast integrator's batch kernel.

:class:`FinFlutterVectorEnv` advances ``num_envs`` fin–actuator systems with one
compiled call per control step: the batch kernel's substeps
(:class:`~flutter_env.sim.batch.BatchStepper`) fused with the per-step arithmetic that the
single env runs too (observations, rewards, flags, info values:
:func:`flutter_env.envs.step_pass.step_envs`). Sub-environment ``i`` reset with seed ``s`` draws its
scenarios from the same generator as ``FinFlutterEnv`` reset with seed ``s + i``, so
the two match step for step (``SyncVectorEnv`` of the single env, in every autoreset mode).

Autoreset (``autoreset_mode``, a ``make_vec`` kwarg, stated in ``metadata["autoreset_mode"]``),
as Gymnasium defines it (https://farama.org/Vector-Autoreset-Mode):

* ``NEXT_STEP`` (default): the step after an episode ends resets that sub-environment (its
  action is ignored, reward 0, its info is the reset info);
* ``SAME_STEP``: the step that ends an episode resets it at once and returns the new
  episode's first observation; the last one is in ``info["final_obs"]``, that step's info
  in ``info["final_info"]`` (what CleanRL-style loops and SB3 read);
* ``DISABLED``: :meth:`step` never resets; the caller resets finished sub-environments with
  ``reset(options={"reset_mask": mask})`` (how the evaluation protocol drives it).

Info is in Gymnasium's vector layout (:mod:`flutter_env.envs.vector_info`): the single env's
keys (``reward_terms`` {lco, friction, effort, tracking}, ``friction_power_w``,
``friction_energy_j``, ``fin_angle_deg``, ``command_deg``, ``voltage_aug_v``,
``n_clipped_actions``, ``t``, ``substep_s``, ``termination_reason``; ``scenario`` on a reset), each an
array over the sub-envs with its ``_key`` mask, and the same values. The arrays are new at each
step, except ``n_clipped_actions`` (read-only, shared by the steps until a count changes) and
the all-true ``_key`` masks of a step where every sub-env reports (one read-only array).

Public API beyond Gymnasium's ``VectorEnv``:

* ``reset(seed=..., options=...)``: ``seed`` is an int (sub-env ``i`` gets ``seed + i``)
  or a list of ``num_envs`` seeds; ``options`` holds pinned scenario values shared by
  every sub-env (``flutter_env.envs.scenario.PINNABLE``: ``speed``, ``delta0_deg``, …),
  plus ``"reset_mask"`` (bool array of shape ``(num_envs,)``: reset only these; the
  others keep their episode) and ``"per_env"`` (a list of ``num_envs`` dicts or ``None``:
  pinned values of each sub-env, over the shared ones). Sub-env ``i`` reset with seed
  ``s`` and options ``o`` is exactly ``FinFlutterEnv.reset(seed=s, options=o)``.
* :attr:`dt` (the control step [s], as on the single env) and ``render_mode``
  (``"rgb_array"``: :meth:`render` gives one frame per sub-env among the first
  :data:`RENDER_ENVS`).
* :attr:`states` (the physical state of each sub-env, SI), :attr:`command` (the guidance
  command δ_cmd [rad] each sub-env applies at its next step) and :attr:`scenarios` (each
  sub-env's episode scenario, ``Scenario.to_info()`` as in the single env's reset info).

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

from flutter_env.envs import core, step_pass, vector_info
from flutter_env.envs.config import FinFlutterConfig, make_config
from flutter_env.envs.fin_flutter import (
    action_batch,
    action_value,
    build_system,
    observation_space,
    shape,
    termination_reason,
)
from flutter_env.envs.noise import NormalStreams
from flutter_env.envs.scenario import ScenarioDrawer, check_options, drawer_for, info_columns
from flutter_env.errors import ParameterError
from flutter_env.model.friction import LUGRE_NAMES

AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)
#: sub-envs whose traces are kept for render() (the first ones)
RENDER_ENVS = 4

REWARD_KEYS = ("lco", "friction", "effort", "tracking")


class FinFlutterVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`~flutter_env.envs.fin_flutter.FinFlutterEnv`, batched."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, num_envs: int = 1, config: FinFlutterConfig | dict | None = None, *,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, **overrides):
        overrides.pop("max_episode_steps", None)
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ParameterError(f"num_envs must be an integer >= 1 (got {num_envs!r})")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParameterError(f"render_mode must be None or 'rgb_array' (got {render_mode!r})")
        self.render_mode = render_mode
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        self.cfg = make_config(config, **overrides)
        self.num_envs = num_envs
        self.system = build_system(self.cfg)
        self._drawer: ScenarioDrawer | None = None
        self.single_observation_space = observation_space(self.cfg, self.system)
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._ix = core.Indexer(self.system, self.cfg)
        self._n_steps = self.cfg.n_steps
        N = num_envs
        self._arr = core.ScenarioArrays.empty(N, self._n_steps)
        self._rngs = [seeding.np_random(None)[0] for _ in range(N)]
        # the noise draws of each sub-env, an episode's worth per call (same values, same order)
        self._normals = NormalStreams(self._rngs, 2 * (self.cfg.n_steps + self.cfg.frame_stack))
        self._stepper = None
        # frames, friction power and energy, previous action, step counts: the step pass's arrays
        self._buf = step_pass.Buffers(N, self.cfg, self._ix, self.system.layout.n_full)
        self._k = self._buf.k
        self._n_clipped = np.zeros(N, np.int64)
        self._clipped_info: np.ndarray | None = None  # (its read-only copy in the steps' infos)
        self._autoreset = np.zeros(N, bool)  # NEXT_STEP: the sub-envs that the next step resets
        self._resetting = False  # whether any does
        self._skip_noise = np.zeros(N, bool)
        self._scenarios = [None] * N
        self._history: list[list[np.ndarray]] = [[] for _ in range(min(N, RENDER_ENVS))]
        self._rows = np.arange(N)
        self._every = np.ones(N, bool)  # the ``_key`` mask of a step's info when every sub-env reports
        self._every.flags.writeable = False  # (shared by the steps' infos: nobody may change it)
        self._noisy = False

    @property
    def dt(self) -> float:
        """Control step [s] (``cfg.control_dt``), as ``FinFlutterEnv.dt``."""
        return self.cfg.control_dt

    # ------------------------------------------------------------ internals
    def _batch(self):
        from flutter_env.sim.batch import BatchStepper

        if self._stepper is None:
            self._stepper = BatchStepper(self.system, np.full(self.num_envs, self.cfg.speed),
                                         substep=self.cfg.substep, control_dt=self.cfg.control_dt,
                                         delta_limit=math.radians(self.cfg.delta_limit_deg))
        return self._stepper

    @property
    def _fric_prev(self) -> np.ndarray:
        """``T_f·δ̇`` [W] of each sub-env at its last step end (a view: writable by index)."""
        return self._buf.st[:, step_pass.ST_FRIC_PREV]

    def _draw_noise(self, idx: np.ndarray) -> None:
        """The angle-noise draws [rad] of the next frame of sub-envs ``idx``, into the step pass's arrays."""
        st, noise = self._buf.st, self._arr.noise
        st[idx, step_pass.ST_NOISE_YS] = 0.0
        st[idx, step_pass.ST_NOISE_D] = 0.0
        # same draws, in the same order, as the single env (ys then δ); none for an env whose
        # finished episode is being stepped only to be reset (its frame is discarded)
        sel = idx[(noise[idx] > 0) & ~self._skip_noise[idx]]
        if sel.size:
            draws = self._normals.pairs(sel)
            st[sel, step_pass.ST_NOISE_YS] = noise[sel] * draws[:, 0]
            st[sel, step_pass.ST_NOISE_D] = noise[sel] * draws[:, 1]

    def _reset_indices(self, idx: np.ndarray, options: dict | None = None,
                       per_env: list[dict | None] | None = None) -> None:
        bs = self._batch()
        shared = check_options(options) if per_env is None else None  # the same for every sub-env: once
        self._drawer = drawer = drawer_for(self._drawer, self.cfg, self.system.params.friction)
        scenarios = []
        for i in idx:
            self._normals.sync(i)  # the generator as one-at-a-time noise draws left it
            if shared is not None:
                scenarios.append(drawer.draw(self._rngs[i], shared, checked=True))
            else:
                scenarios.append(drawer.draw(self._rngs[i], {**(options or {}), **(per_env[i] or {})}))
        for i, sc in zip(idx.tolist(), scenarios, strict=True):
            self._scenarios[i] = sc
        self._arr.put(idx, scenarios, self.cfg)
        a = self._arr
        bs.load_params(idx, self._trajectory_params(idx))
        bs.reset(idx, speeds=a.speed[idx], delta0=np.array([self._scenarios[i].delta0 for i in idx]))
        X = bs.states[idx]
        buf = self._buf
        self._k[idx] = 0
        self._n_clipped[idx] = 0
        self._clipped_info = None
        buf.st[idx] = 0.0
        buf.st[idx, step_pass.ST_CMD] = a.command[idx, 0]
        self._noisy = bool(a.noise.any())
        self._fric_prev[idx] = core.friction_power(X[:, self._ix.dd], X[:, -1], bs.TP[idx])
        noisy = bool(a.noise[idx].any())
        for _ in range(self.cfg.frame_stack):
            if noisy:
                self._draw_noise(idx)
            step_pass.push_frames(idx, X, buf.pos, buf.c, buf.frames, buf.st, a.command, self._k, a.speed,
                                  buf.n_steps)
        if self.render_mode is not None:
            for i in idx[idx < len(self._history)]:
                self._history[i] = []
            self._record(np.zeros(self.num_envs))

    def _trajectory_params(self, idx: np.ndarray) -> np.ndarray:
        """``(len(idx), N_TP)`` kernel parameters of the sub-envs' scenarios: one call per friction law."""
        from flutter_env.sim.fast import trajectory_params

        scs = [self._scenarios[i] for i in idx]
        out = np.empty((len(scs), self._batch().TP.shape[1]))
        base = trajectory_params(self.system)
        for model in {sc.friction["model"] for sc in scs}:
            rows = np.array([j for j, sc in enumerate(scs) if sc.friction["model"] == model])
            fr = {k: np.array([scs[j].friction[k] for j in rows], dtype=float)
                  for k in (*LUGRE_NAMES, "enabled")}
            out[rows] = trajectory_params(self.system, freeplay=np.array([scs[j].freeplay for j in rows]),
                                          friction={**fr, "model": model}, base=np.tile(base, (rows.size, 1)))
        return out

    def _record(self, u_aug: np.ndarray) -> None:
        """Keep the render traces of the first sub-envs (as ``FinFlutterEnv._record``)."""
        X, ix = self._stepper.states, self._ix
        for i, hist in enumerate(self._history):
            k = min(self._k[i], self._n_steps - 1)
            hist.append(np.array([self._k[i] * self.cfg.control_dt, math.degrees(X[i, ix.d]),
                                  math.degrees(self._arr.command[i, k]), math.degrees(X[i, ix.ys]),
                                  X[i, ix.i], u_aug[i]]))
            if len(hist) > 1000:
                hist.pop(0)

    def render(self):
        """``rgb_array`` frames of the first :data:`RENDER_ENVS` sub-envs (a tuple), or None."""
        if self.render_mode != "rgb_array" or self._stepper is None:
            return None
        from flutter_env.envs.render import render_frame

        return tuple(render_frame(np.array(h) if h else np.zeros((1, 6)), self._scenarios[i])
                     for i, h in enumerate(self._history))

    def _reset_info(self, idx: np.ndarray) -> dict:
        """The vector reset info of sub-envs ``idx`` (``scenario``, as the single env's reset info)."""
        return vector_info.from_columns({"scenario": info_columns([self._scenarios[i] for i in idx])},
                                        self.num_envs, idx)

    def _obs(self, X: np.ndarray) -> np.ndarray:
        """The observations of every sub-env from its frames and its state ``X`` (as it is)."""
        buf = self._buf
        out = np.empty((self.num_envs, buf.n_obs), np.float32)
        step_pass.observe(buf.frames, X, buf.scales, buf.c, out)
        return self._extend_obs(out)

    def _extend_obs(self, obs: np.ndarray) -> np.ndarray:
        """Hook for subclasses that append observation columns (the semi-active env); identity here."""
        return obs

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
                self._normals.replace(i, seeding.np_random(seeds[i])[0])
        self._reset_indices(idx, opts, per_env)
        self._autoreset[idx] = False
        self._resetting = bool(self._autoreset.any())
        return self._obs(self._stepper.states), self._reset_info(idx)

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
        """One control step of every env, without autoreset: (obs, reward, term, trunc, values)."""
        cfg, a_arr, N, buf = self.cfg, self._arr, self.num_envs, self._buf
        if type(actions) is np.ndarray and actions.shape == (N, 1) and actions.dtype.kind == "f":
            act = actions.reshape(N).astype(np.float64, copy=False)  # (the common call: one conversion)
        else:
            act = action_batch(actions, N)[:, 0]
        if not step_pass.in_unit_interval(act):  # some actions need a look
            act = act.copy()  # (float64 actions come as the caller's own array: never changed)
            bad = ~np.isfinite(act) | (act < -1.0) | (act > 1.0)
            for i in np.flatnonzero(bad):
                act[i], clipped = action_value(float(act[i]), cfg.clip_actions)
                self._n_clipped[i] += clipped
                self._clipped_info = None
        if self._noisy:
            self._draw_noise(self._rows)
        bs = self._stepper
        obs, reward, flags, vals = buf.outputs(N)
        kernel = step_pass.step_envs_serial if bs.serial() else step_pass.step_envs
        # (the pass computes the actuator inputs into ``st`` and the batch's input buffers)
        n_ended = kernel(*bs.fused_args(), act, buf.pos, buf.c, buf.scales, buf.frames, buf.st, self._k,
                         buf.n_steps, a_arr.speed, a_arr.ref_angle, a_arr.guidance, a_arr.command, obs,
                         reward, flags, vals, buf.ended)
        terminated, truncated = flags[step_pass.F_TERMINATED], flags[step_pass.F_TRUNCATED]
        if self.render_mode is not None:
            self._record(buf.st[:, step_pass.ST_UAUG])
        if self._clipped_info is None:  # (a read-only copy, replaced when a count changes)
            self._clipped_info = self._n_clipped.copy()
            self._clipped_info.flags.writeable = False
        row = list(vals)  # (its rows as views, in one call)
        info = {"reward_terms": {k: row[step_pass.V_LCO + j] for j, k in enumerate(step_pass.TERM_ROWS)},
                "friction_power_w": row[step_pass.V_POWER], "friction_energy_j": row[step_pass.V_ENERGY],
                "fin_angle_deg": row[step_pass.V_FIN_DEG], "command_deg": row[step_pass.V_CMD_DEG],
                "voltage_aug_v": row[step_pass.V_UAUG], "n_clipped_actions": self._clipped_info,
                "t": row[step_pass.V_T], "substep_s": row[step_pass.V_SUBSTEP]}
        reasons = None  # (set below exactly when some sub-env ended: _StepValues.ended)
        if n_ended:
            finite = flags[step_pass.F_FINITE]
            done = terminated | truncated
            reasons = np.full(N, None, dtype=object)
            t_div = bs.t_diverged
            for i in np.flatnonzero(done):
                reasons[i] = ("time limit" if truncated[i] else
                              termination_reason(cfg, bool(finite[i]), float(t_div[i]) if math.isfinite(
                                  t_div[i]) else float(bs.t[i])))
        obs = self._extend_obs(obs)
        if cfg.shaping.mode != "none":
            info["reward_unshaped"] = reward
            reward = shape(cfg, reward, obs, terminated, truncated, self._k)
        return obs, reward, terminated, truncated, _StepValues(info, reasons, self._every)

    def step(self, actions):
        if self._stepper is None:
            raise RuntimeError("call reset() before step()")
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED:
            obs, reward, term, trunc, vals = self._advance(actions)
            return obs, reward, term, trunc, vals.info()
        if mode == AutoresetMode.SAME_STEP:
            return self._step_same(actions)
        was = self._autoreset  # (replaced, not changed, below)
        resetting = self._resetting
        if resetting:
            self._skip_noise[:] = was
        obs, reward, term, trunc, vals = self._advance(actions)
        if not resetting:
            info = vals.info()
            if vals.ended:  # (else nothing ended: the flags stay all false)
                self._autoreset, self._resetting = term | trunc, True
            return obs, reward, term, trunc, info
        # NEXT_STEP autoreset: these envs start a new episode instead
        self._skip_noise[:] = False
        idx = np.flatnonzero(was)
        self._reset_indices(idx)
        obs = self._obs(self._stepper.states)
        reward[idx], term[idx], trunc[idx] = 0.0, False, False
        info = vector_info.merge(vals.info(~was), self._reset_info(idx))
        self._autoreset = term | trunc
        self._resetting = bool(self._autoreset.any())
        return obs, reward, term, trunc, info

    def _step_same(self, actions):
        """SAME_STEP autoreset: finished sub-envs reset now; their last obs/info in final_obs/final_info."""
        obs, reward, term, trunc, vals = self._advance(actions)
        if not vals.ended:
            return obs, reward, term, trunc, vals.info()
        done = term | trunc
        idx = np.flatnonzero(done)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in idx:
            final_obs[i] = obs[i].copy()
        final = {"final_obs": final_obs, "_final_obs": done.copy(), "final_info": vals.copy().info(done),
                 "_final_info": done.copy()}
        self._reset_indices(idx)
        obs = self._obs(self._stepper.states)
        info = vector_info.merge(vals.info(~done), self._reset_info(idx))
        return obs, reward, term, trunc, {**final, **info}

    def close_extras(self, **kwargs):
        self._stepper = None


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    try:
        m = AutoresetMode(mode)
    except ValueError:
        m = None
    if m not in AUTORESET_MODES:
        raise ParameterError(f"autoreset_mode must be one of {[x.value for x in AUTORESET_MODES]} "
                             f"(got {mode!r})")
    return m


class _StepValues:
    """One step's info values of every sub-env, made into the vector layout under a mask."""

    def __init__(self, vals: dict, reasons: np.ndarray | None, every: np.ndarray):
        self.vals, self.reasons, self.every = vals, reasons, every

    @property
    def ended(self) -> bool:
        """Whether some sub-env terminated or was truncated in this step (it then has a reason)."""
        return self.reasons is not None

    def copy(self) -> _StepValues:
        vals = {k: ({kk: vv.copy() for kk, vv in v.items()} if isinstance(v, dict) else v.copy())
                for k, v in self.vals.items()}
        return _StepValues(vals, None if self.reasons is None else self.reasons.copy(), self.every)

    def info(self, mask: np.ndarray | None = None) -> dict:
        """The values in the vector layout under ``mask`` (None: every sub-env)."""
        every = mask is None
        if every:
            mask = self.every
        info = vector_info.masked(self.vals, mask, every)
        if self.reasons is not None:
            ended = mask & (self.reasons != None)  # noqa: E711 — elementwise on an object array
            if ended.any():
                self.reasons[~ended] = None
                info["termination_reason"], info["_termination_reason"] = self.reasons, ended
        return info

    def __getitem__(self, key):  # the unmasked arrays, for callers of _advance
        return self.vals[key]
