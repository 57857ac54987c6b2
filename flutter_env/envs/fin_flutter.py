"""Gymnasium environment: augment the actuator's PID to suppress fin flutter and LCO.

The physics is :class:`~flutter_env.model.assembly.FinActuatorSystem` advanced by the
fast integrator (:class:`~flutter_env.sim.fast.FastStepper`); this module maps actions,
observations, rewards and episode logic onto it (the arithmetic is shared with the
batched env in :mod:`flutter_env.envs.core` and the compiled step pass
:mod:`flutter_env.envs.step_pass`).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from flutter_env.config import set_parameter
from flutter_env.envs import core, step_pass
from flutter_env.envs.config import FinFlutterConfig, make_config
from flutter_env.envs.observation import FRAME_NAMES, column, rate_unit
from flutter_env.envs.randomization import check_draws, parse_spec
from flutter_env.envs.rewards import shaped_reward
from flutter_env.envs.scenario import Scenario, ScenarioDrawer, drawer_for
from flutter_env.errors import ParameterError
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.parameters import default_params

OBS_NAMES = FRAME_NAMES  # one observation frame (flutter_env.envs.observation)


def build_system(cfg: FinFlutterConfig) -> FinActuatorSystem:
    """The model with the config's ``params`` overrides (scenario values are set per episode).

    Also checks, at make rather than at a random reset, that every scenario the config's
    randomisation can draw is valid (:func:`~flutter_env.envs.randomization.check_draws`).
    """
    p = default_params()
    for path, value in cfg.params.items():
        p = set_parameter(p, path, value)
    check_draws(parse_spec(cfg.randomize), cfg.friction, p.friction, cfg.delta_limit_deg)
    return FinActuatorSystem(p)


def action_batch(actions, n: int) -> np.ndarray:
    """``n`` normalised actions as an ``(n, 1)`` float array; ValueError for any other shape or type.

    ``(n, 1)`` and ``(n,)`` are accepted; a scalar or array of another shape (e.g. ``(2, 2)`` for
    4 environments) is refused rather than reshaped.
    """
    try:
        arr = np.asarray(actions, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"actions must be numbers of shape ({n}, 1) "
                         f"(got {type(actions).__name__})") from None
    if arr.shape not in ((n, 1), (n,)):
        raise ValueError(f"actions must have shape ({n}, 1) (got {arr.shape})")
    return arr.reshape(n, 1)


def observation_space(cfg: FinFlutterConfig, system: FinActuatorSystem) -> spaces.Box:
    n_obs = core.N_FRAME * cfg.frame_stack + (system.layout.n_full if cfg.full_state_obs else 0)
    hi = np.float32(cfg.obs_clip)
    return spaces.Box(-hi, hi, (n_obs,), np.float32)


def action_value(a: float, clip: bool) -> tuple[float, bool]:
    """Validate one normalised action: ``(value, clipped)``; ValueError when not allowed."""
    if not math.isfinite(a):
        if not clip:
            raise ValueError(f"action must be finite (got {a})")
        return 0.0, True
    if a < -1.0 or a > 1.0:
        if not clip:
            raise ValueError(f"action must lie in [-1, 1] (got {a:g}); set clip_actions=True to clip")
        return min(max(a, -1.0), 1.0), True
    return a, False


def shape(cfg: FinFlutterConfig, reward: np.ndarray, obs: np.ndarray, terminated: np.ndarray,
          truncated: np.ndarray, steps_taken: np.ndarray) -> np.ndarray:
    """The config's shaped reward (:func:`~flutter_env.envs.rewards.shaped_reward`) of ``N`` envs,
    from the step's own observations ``obs`` ``(N, n_obs)``."""
    return shaped_reward(reward, obs[:, column("fin_rate", cfg.frame_stack)], rate_unit(cfg.obs_angle_deg),
                         terminated, truncated, steps_taken, cfg.n_steps, cfg.shaping)


def termination_reason(cfg: FinFlutterConfig, finite: bool, t_div: float) -> str:
    if finite:
        return f"diverged: |fin angle| > {cfg.delta_limit_deg:g} deg at t = {t_div:.4f} s"
    return f"diverged: non-finite state at t = {t_div:.4f} s"


class FinFlutterEnv(gym.Env):
    """Active flutter / LCO suppression of a missile fin–actuator system.

    ## Description
    The full nonlinear model of Li, Wan & Yang (Appl. Sci. 2021): DC motor, gear pair,
    lead screw and fork with a freeplay dead zone, a LuGre friction sheet, a
    second-order sensor and a PID position loop, driving a flexible fin in Mach 2.5
    piston-theory flow. The fin is released from ``delta0`` (or follows a guidance
    command) at a flight speed where the PID alone lets it flutter or oscillate in a
    limit cycle. At every control step (1 kHz, four physics substeps) the agent
    **augments the PID**: it adds a voltage to the PID output (``action_mode =
    "voltage"``) or an offset to the PID position command (``"command"``). Zero action
    is exactly the PID-only actuator, so passive friction-sheet designs are evaluated
    in the same environment with a zero policy.

    ## Action Space
    ``Box(-1, 1, (1,), float32)``, scaled by ``max_voltage`` [V] or ``max_offset_deg``
    [deg]; the motor voltage stays clipped to the supply and current limits. Actions
    outside the box or non-finite raise ``ValueError`` unless ``clip_actions`` is
    true (then they are clipped and counted in ``info["n_clipped_actions"]``).

    ## Observation Space
    ``Box(-obs_clip, obs_clip, (9·frame_stack [+ n_states],), float32)``, newest frame
    last: actuator-output sensor angle and rate, fin-shaft angle and rate (the fin
    measurement the suppression needs; white noise ``sensor_noise_deg`` on angles),
    motor current / i_max, command, PID error, previous action, flight speed /
    ``speed_max``. Angles are divided by ``obs_angle_deg``, rates by that angle times
    2π·50 Hz. ``full_state_obs`` appends the whole model state normalised by its
    characteristic scales (research use).

    ## Rewards
    ``-(w_lco·((δ-δ_cmd)/δ_ref)² + w_friction·P_f/P_ref + w_effort·a² +
    w_tracking·((y_s-δ_cmd)/δ_ref)²)`` per step (δ_ref = max(e, ``reference_angle_min_deg``),
    or ``reference_angle_deg`` when e = 0, see :mod:`flutter_env.envs.rewards`; P_f the power
    dissipated in the friction sheet, trapezoidal mean over the step), and
    ``-divergence_penalty`` on divergence. Each term is in ``info["reward_terms"]``. With
    ``shaping`` (the benchmark task ``FinFlutter-Benchmark-v0``) the reward is the shaped
    training reward made from that cost (:mod:`flutter_env.envs.rewards`), the weighted one in
    ``info["reward_unshaped"]``.

    ## Starting State
    Actuator at rest at zero, fin deflected by ``delta0``, bristles relaxed; scenario
    (speed, δ0, e, friction sheet, guidance, noise) from the config, randomised by
    ``randomize`` and pinned by ``reset(options={...})``.

    ## Episode End
    Terminated when ``|δ|`` exceeds ``delta_limit_deg`` or the state turns non-finite
    (``info["termination_reason"]``); truncated after ``episode_duration`` seconds.

    ## Arguments
    ``gymnasium.make("flutter_env/FinFlutter-LightFriction-v0", config=None,
    render_mode=None, **overrides)``: ``config`` a :class:`FinFlutterConfig` or a
    mapping, ``overrides`` any config field.
    ``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``
    gives the natively batched :class:`~flutter_env.envs.vector.FinFlutterVectorEnv`
    (``autoreset_mode`` NEXT_STEP | SAME_STEP | DISABLED, ``render_mode``). :attr:`dt` is the
    control step [s].

    ## Version History
    * v0: first version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, config: FinFlutterConfig | dict | None = None, render_mode: str | None = None,
                 **overrides):
        self.cfg = make_config(config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParameterError(f"render_mode must be None or 'rgb_array' (got {render_mode!r})")
        self.render_mode = render_mode
        self.system = build_system(self.cfg)
        self._drawer: ScenarioDrawer | None = None
        self.observation_space = observation_space(self.cfg, self.system)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self._ix = core.Indexer(self.system, self.cfg)
        self._stepper = None
        self._history: list[np.ndarray] = []
        self.scenario: Scenario | None = None
        self._n_steps = self.cfg.n_steps
        self._arr = core.ScenarioArrays.empty(1, self._n_steps)
        # frames, friction power and energy, previous action, step count: the step pass's arrays (N = 1)
        self._buf = step_pass.Buffers(1, self.cfg, self._ix, self.system.layout.n_full)
        self._row0 = np.zeros(1, np.int64)
        self._div, self._t = np.zeros(1, np.bool_), np.zeros(1)

    @property
    def dt(self) -> float:
        """Control step [s] (``cfg.control_dt``): the time one :meth:`step` advances."""
        return self.cfg.control_dt

    def _stepper_for(self, sc: Scenario):
        from flutter_env.sim.fast import FastStepper, trajectory_params

        if self._stepper is None:
            self._stepper = FastStepper(self.system, sc.speed, self.cfg.substep,
                                        delta_limit=math.radians(self.cfg.delta_limit_deg))
        st = self._stepper
        st.tp = trajectory_params(self.system, freeplay=sc.freeplay, friction=sc.friction)
        st.set_speed(sc.speed)
        return st

    @property
    def _k(self) -> int:
        """Control steps taken in this episode."""
        return int(self._buf.k[0])

    def _draw_noise(self) -> None:
        """The angle-noise draws [rad] of the next frame (y_s, then δ), into the step pass's arrays."""
        n = self.scenario.noise
        st = self._buf.st[0]
        if n <= 0:
            st[step_pass.ST_NOISE_YS] = st[step_pass.ST_NOISE_D] = 0.0
            return
        st[step_pass.ST_NOISE_YS] = n * self.np_random.standard_normal()
        st[step_pass.ST_NOISE_D] = n * self.np_random.standard_normal()

    # ---------------------------------------------------------------- API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._drawer = drawer_for(self._drawer, self.cfg, self.system.params.friction)
        self.scenario = self._drawer.draw(self.np_random, options)
        self._arr.put(0, [self.scenario], self.cfg)
        st = self._stepper_for(self.scenario)
        x = st.reset(delta0=self.scenario.delta0)
        buf, a = self._buf, self._arr
        buf.k[0] = 0
        buf.st[0] = 0.0
        buf.st[0, step_pass.ST_CMD] = a.command[0, 0]
        buf.frames[:] = 0.0
        self._n_clipped = 0
        X = x[None, :]
        buf.st[0, step_pass.ST_FRIC_PREV] = float(core.friction_power(X[:, self._ix.dd], X[:, -1], st.tp)[0])
        self._done = False
        for _ in range(self.cfg.frame_stack):
            self._draw_noise()
            step_pass.push_frames(self._row0, X, buf.pos, buf.c, buf.frames, buf.st, a.command, buf.k,
                                  a.speed, buf.n_steps)
        obs = np.empty((1, buf.n_obs), np.float32)
        step_pass.observe(buf.frames, X, buf.scales, buf.c, obs)
        obs = obs[0]
        self._history = []
        self._record(x, 0.0)
        return obs, {"scenario": self.scenario.to_info()}

    def step(self, action):
        if self.scenario is None or self._done:
            raise RuntimeError("call reset() before step() (and after an episode ended)")
        try:
            arr = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"action must be a number or an array of shape (1,) "
                             f"(got {type(action).__name__})") from None
        if arr.shape != (1,):
            raise ValueError(f"action must have shape (1,) (got {np.shape(action)})")
        a, clipped = action_value(float(arr[0]), self.cfg.clip_actions)
        self._n_clipped += clipped
        cfg, buf, arr_s = self.cfg, self._buf, self._arr
        st = buf.st[0]
        cmd = float(st[step_pass.ST_CMD])  # this step's command (the pass set it last step)
        u_aug, cmd_eff = core.action_inputs(a, cmd, cfg)
        x, sinfo = self._stepper.step(cfg.substeps, cmd_eff, u_aug, 0.0)
        st[step_pass.ST_ACT], st[step_pass.ST_UAUG] = a, u_aug
        self._draw_noise()
        self._div[0], self._t[0] = sinfo["diverged"], sinfo["t"]
        obs, reward, flags, vals = buf.outputs(1)
        step_pass.finish(x[None, :], self._div, self._t, self._stepper.tp[None, :], buf.pos, buf.c,
                         buf.scales, buf.frames, buf.st, buf.k, buf.n_steps, arr_s.speed, arr_s.ref_angle,
                         arr_s.guidance, arr_s.command, obs, reward, flags, vals)
        finite, terminated, truncated = (bool(f) for f in flags[:, 0])
        v = vals[:, 0].tolist()
        reward = float(reward[0])
        info = {"reward_terms": {k: v[step_pass.V_LCO + j] for j, k in enumerate(step_pass.TERM_ROWS)},
                "friction_power_w": v[step_pass.V_POWER], "friction_energy_j": v[step_pass.V_ENERGY],
                "fin_angle_deg": v[step_pass.V_FIN_DEG], "command_deg": v[step_pass.V_CMD_DEG],
                "voltage_aug_v": u_aug, "n_clipped_actions": self._n_clipped, "t": sinfo["t"],
                "substep_s": v[step_pass.V_SUBSTEP]}
        if terminated:
            t_d = sinfo["t_diverged"] if sinfo["t_diverged"] is not None else sinfo["t"]
            info["termination_reason"] = termination_reason(cfg, finite, t_d)
        if truncated:
            info["termination_reason"] = "time limit"
        self._done = terminated or truncated
        obs = obs[0]
        if cfg.shaping.mode != "none":
            info["reward_unshaped"] = reward
            reward = float(shape(cfg, np.array([reward]), obs[None, :], np.array([terminated]),
                                 np.array([truncated]), np.array([self._k]))[0])
        self._record(x if finite else np.zeros(x.size), u_aug)
        return obs, reward, terminated, truncated, info

    # ---------------------------------------------------------------- render
    def _record(self, x: np.ndarray, u_aug: float) -> None:
        if self.render_mode is None:
            return
        ix = self._ix
        cmd = self.scenario.command[min(self._k, self.cfg.n_steps - 1)]
        self._history.append(np.array([self._k * self.cfg.control_dt, math.degrees(x[ix.d]),
                                       math.degrees(cmd), math.degrees(x[ix.ys]), x[ix.i], u_aug]))
        if len(self._history) > 1000:
            self._history.pop(0)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from flutter_env.envs.render import render_frame

        return render_frame(np.array(self._history) if self._history else np.zeros((1, 6)), self.scenario)

    def close(self):
        self._stepper = None
