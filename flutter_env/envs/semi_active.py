"""The semi-active friction-sheet environments: a 2-D action (voltage, preload).

:class:`SemiActiveVectorEnv` is :class:`~flutter_env.envs.vector.FinFlutterVectorEnv`
with a second action that commands the friction sheet's normal force through the piezo
preload actuator of :mod:`flutter_env.model.preload`:

* action ``[a_u, a_n]`` in ``[-1, 1]²``: ``a_u`` is the voltage-only env's action
  (``action_mode`` / ``max_voltage`` as there); ``a_n`` commands the preload ratio
  ``n_cmd = n_min (n_max/n_min)^((a_n+1)/2)`` (log-uniform: ``a_n = -1`` the light sheet,
  ``+1`` the heavy one, ``0`` the geometric mean);
* each control step the actuator is integrated once (``preload_step``) and the sheet's
  load-dependent LuGre values (``LoadScaling``: ``F_c, F_s, σ1``) are held over the step
  at the step's mean ratio, on top of the episode's drawn sheet (its randomised factors
  included); the bristle torque carried into the step is re-evaluated with them
  (``BatchStepper.hold_params``);
* observation: the voltage-only env's, plus one last entry, the measured preload ratio
  as an action value (``action_of(n)`` in ``[-1, 1]``; a force sensor on the stack);
* info: the voltage-only env's keys plus ``preload_ratio`` (n at the step's end, -),
  ``preload_power_w`` (the actuator's supply power over the step, W) and
  ``preload_normal_force_n`` (N);
* reward: the voltage-only env's minus ``reward.friction · preload_power / reference_power_w``
  (the drive power is charged as friction power is).

The semi-active ids need a friction sheet (``friction`` not ``none``) and the LuGre law.
:class:`SemiActiveEnv` is one sub-environment of the batch as a ``gymnasium.Env``
(identical to sub-env 0 of the vector env reset with the same seed).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from flutter_env.envs.vector import FinFlutterVectorEnv
from flutter_env.errors import ParameterError
from flutter_env.model.preload import LoadScaling, PreloadActuatorParams, drive_energy, preload_step

INFO_KEYS = ("preload_ratio", "preload_power_w", "preload_normal_force_n")


def _dataclass_of(cls, value, name: str):
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if isinstance(value, dict):
        try:
            return cls(**value)
        except TypeError as exc:
            raise ParameterError(f"{name}: {exc}") from None
    raise ParameterError(f"{name} must be a mapping (got {type(value).__name__})")


class SemiActiveVectorEnv(FinFlutterVectorEnv):
    """Batched fin–actuator envs with a semi-active friction sheet (module docstring).

    Args (beyond :class:`FinFlutterVectorEnv`'s):
        preload: :class:`~flutter_env.model.preload.PreloadActuatorParams` or a mapping of them.
        load_scaling: :class:`~flutter_env.model.preload.LoadScaling` or a mapping of them.
    """

    def __init__(
        self,
        num_envs: int = 1,
        config=None,
        *,
        preload=None,
        load_scaling=None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **overrides,
    ):
        self.preload = _dataclass_of(PreloadActuatorParams, preload, "preload")
        self.load_scaling = _dataclass_of(LoadScaling, load_scaling, "load_scaling")
        super().__init__(
            num_envs, config, autoreset_mode=autoreset_mode, render_mode=render_mode, **overrides
        )
        if self.cfg.friction == "none":
            raise ParameterError("the semi-active sheet needs a friction sheet (friction must not be 'none')")
        if self.system.params.friction.model != "lugre":
            raise ParameterError(
                "the semi-active sheet scales LuGre parameters: friction.model must be lugre"
            )
        base = self.single_observation_space
        hi = np.float32(self.cfg.obs_clip)
        self.single_observation_space = spaces.Box(-hi, hi, (base.shape[0] + 1,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        N = num_envs
        self._n = np.full(N, self.preload.n_initial)
        self._tp_base: np.ndarray | None = None
        self._p_drive = np.zeros(N)
        self._scaled_cols = None

    # ------------------------------------------------------------ preload
    @property
    def preload_ratio(self) -> np.ndarray:
        """``(num_envs,)`` preload ratio n = N/N_nom of each sub-env's sheet."""
        return self._n.copy()

    def _hold(self, idx: np.ndarray, n_hold: np.ndarray) -> None:
        """Load the drawn sheets of sub-envs ``idx`` scaled to ratios ``n_hold`` (held over the step)."""
        from flutter_env.envs import core
        from flutter_env.sim._kernels import TP_INDEX

        bs = self._stepper
        rows = self._tp_base[idx].copy()
        for k, f in self.load_scaling.factors(n_hold).items():
            if k in self.load_scaling.scaled:
                rows[:, TP_INDEX[k]] *= f
        bs.hold_params(idx, rows)
        X = bs.states[idx]
        # the step's friction power starts from the torque the held values give
        self._fric_prev[idx] = core.friction_power(X[:, self._ix.dd], X[:, -1], bs.TP[idx])

    def _reset_indices(self, idx, options=None, per_env=None) -> None:
        super()._reset_indices(idx, options, per_env)
        bs = self._stepper
        if self._tp_base is None:
            self._tp_base = bs.TP.copy()
        self._tp_base[idx] = bs.TP[idx]
        self._check_range(np.asarray(idx))
        self._n[idx] = self.preload.n_initial
        self._p_drive[idx] = 0.0
        self._hold(np.asarray(idx), self._n[idx])

    def _check_range(self, idx: np.ndarray) -> None:
        """Every load-dependent value of the drawn sheets stays in Table 4's range over [n_min, n_max]."""
        from flutter_env.model.friction import TABLE4_RANGES
        from flutter_env.sim._kernels import TP_ENABLED, TP_INDEX

        rows = self._tp_base[idx]
        on = rows[:, TP_ENABLED] != 0.0
        p = self.preload
        for k in self.load_scaling.scaled:
            a = getattr(self.load_scaling, k)
            lo_v, hi_v = rows[on, TP_INDEX[k]] * p.n_min**a, rows[on, TP_INDEX[k]] * p.n_max**a
            lo, hi = TABLE4_RANGES[k]
            if lo_v.size and (lo_v.min() < lo * (1 - 1e-9) or hi_v.max() > hi * (1 + 1e-9)):
                raise ParameterError(
                    f"semi-active sheet: {k} over preload ratios [{p.n_min:g}, {p.n_max:g}] spans "
                    f"[{lo_v.min():g}, {hi_v.max():g}], outside Table 4's range [{lo:g}, {hi:g}]; "
                    "narrow the sheet's randomised factors or the preload bounds"
                )

    def _extend_obs(self, base: np.ndarray) -> np.ndarray:
        extra = self.preload.action_of(self._n).astype(np.float32)[:, None]
        return np.concatenate([base, extra], axis=1)

    def _split(self, actions) -> tuple[np.ndarray, np.ndarray]:
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"actions must be numbers of shape ({self.num_envs}, 2)") from None
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2) (got {a.shape})")
        a_n = a[:, 1]
        bad = ~np.isfinite(a_n) | (np.abs(a_n) > 1.0)
        if bad.any():
            if not self.cfg.clip_actions:
                raise ValueError(
                    f"preload action must be finite and in [-1, 1] (got {a_n[bad][0]!r}); "
                    "set clip_actions=True to clip"
                )
            a_n = np.clip(np.nan_to_num(a_n, nan=0.0), -1.0, 1.0)
        return a[:, :1], a_n

    def step(self, actions):
        if self._stepper is None:
            raise RuntimeError("call reset() before step()")
        a_u, a_n = self._split(actions)
        dt = self.cfg.control_dt
        n0 = self._n.copy()
        n1 = preload_step(self.preload, n0, self.preload.command_ratio(a_n), dt)
        live = ~self._autoreset  # NEXT_STEP: sub-envs about to be reset ignore the action
        self._n[live] = n1[live]
        self._p_drive = np.where(live, drive_energy(self.preload, n0, n1, dt) / dt, 0.0)
        idx = np.flatnonzero(live & (n1 != n0))  # a sheet whose load does not move keeps its values
        if idx.size:
            self._hold(idx, 0.5 * (n0[idx] + n1[idx]))
        n_end = self._n.copy()  # this step's ratio (a SAME_STEP reset below restarts finished sheets)
        obs, reward, term, trunc, info = super().step(a_u)
        w = self.cfg.reward
        reward = reward - w.friction * self._p_drive / w.reference_power_w
        mask = info.get("_friction_power_w", np.ones(self.num_envs, bool))
        vals = {
            "preload_ratio": n_end,
            "preload_power_w": self._p_drive.copy(),
            "preload_normal_force_n": n_end * self.preload.normal_force_nom,
        }
        for k, v in vals.items():
            info[k], info["_" + k] = np.where(mask, v, 0.0), np.asarray(mask, bool).copy()
        if "final_info" in info:  # SAME_STEP: the finished episodes' last values
            for k, v in vals.items():
                info["final_info"][k], info["final_info"]["_" + k] = v.copy(), info["_final_info"].copy()
        return obs, reward, term, trunc, info


class SemiActiveEnv(gym.Env):
    """One semi-active env as a ``gymnasium.Env`` (sub-env 0 of a :class:`SemiActiveVectorEnv`)."""

    metadata = {"render_modes": []}

    def __init__(self, config=None, *, preload=None, load_scaling=None, **overrides):
        overrides.pop("render_mode", None)
        self._venv = SemiActiveVectorEnv(
            1,
            config,
            preload=preload,
            load_scaling=load_scaling,
            autoreset_mode=AutoresetMode.DISABLED,
            **overrides,
        )
        self.cfg = self._venv.cfg
        self.system = self._venv.system
        self.observation_space = self._venv.single_observation_space
        self.action_space = self._venv.single_action_space

    @property
    def dt(self) -> float:
        return self._venv.dt

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs, info = self._venv.reset(seed=None if seed is None else [int(seed)], options=options)
        return obs[0], _unbatch(info)

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(1, 2)
        obs, reward, term, trunc, info = self._venv.step(a)
        return obs[0], float(reward[0]), bool(term[0]), bool(trunc[0]), _unbatch(info)

    def close(self):
        self._venv.close()


def _unbatch(info: dict) -> dict:
    """Sub-env 0's entries of a vector info dict."""
    out = {}
    for k, v in info.items():
        if k.startswith("_") or not info.get("_" + k, np.ones(1, bool))[0]:
            continue
        out[k] = _unbatch(v) if isinstance(v, dict) else (v[0].item() if hasattr(v[0], "item") else v[0])
    return out
