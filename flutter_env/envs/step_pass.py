"""The environments' per-step arithmetic as one compiled pass over the sub-envs.

After the physics of a control step, every env computes the same things from the new
state: whether it is finite, the friction power and energy, the reward terms and the
reward (:func:`flutter_env.envs.rewards.cost_terms`, :func:`~flutter_env.envs.rewards.weighted_reward`),
termination and truncation, the newest observation frame (frame stack shifted, angle
noise added) and the observation (scaled, NaN → 0, clipped to the box, float32), plus the
info values. :func:`finish_row` does all of it for one env; the single env
(:class:`~flutter_env.envs.fin_flutter.FinFlutterEnv`, ``N = 1``, :func:`finish`) and the
batched one (:class:`~flutter_env.envs.vector.FinFlutterVectorEnv`) call the same code, the
batched one fused with the batch kernel's substeps (:func:`step_envs`: one compiled call,
one thread wake-up, per control step). No fast-math: every result is the one the
equations give in IEEE double arithmetic, operation by operation (the NumPy forms these
replace gave the same numbers).

Per-env arrays (``N`` envs; :class:`Buffers` holds them):

* ``frames (N, frame_stack, N_FRAME)`` the observation frames, oldest first;
* ``st (N, N_ST)`` float state and per-step inputs, columns ``ST_*``: friction power at the
  last step end [W], friction energy [J], previous action, and this step's action,
  command δ_cmd [rad] (set by the pass and the reset: the caller only reads it),
  augmenting voltage [V], sensor-noise draws on ``y_s`` and ``δ`` [rad];
* ``k (N,)`` control steps taken; ``scen``: the :class:`~flutter_env.envs.core.ScenarioArrays`
  columns speed [m/s], δ_ref [rad], guidance (bool), command table ``(N, n_steps)`` [rad].

Outputs of a step: ``obs (N, n_obs)`` float32, ``reward (N,)``, ``flags (3, N)`` bool
(finite, terminated, truncated) and ``vals (N_VAL, N)``, the info values in rows ``V_*``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from flutter_env.envs.core import N_FRAME, RATE_SCALE, action_input, action_scale
from flutter_env.envs.rewards import cost_terms, weighted_reward
from flutter_env.model.jit import NO_REFCOUNTS, parallel_and_serial
from flutter_env.sim import _kernels as kr

RAD_TO_DEG = 180.0 / math.pi  # NumPy's np.degrees and math.degrees multiply by this constant

# ---- constants ``c``: angle unit a [rad], rate unit a·RATE_SCALE [rad/s], i_max [A], speed_max [m/s],
#      obs_clip, control_dt [s], divergence penalty, weights (lco, friction, effort, tracking), P_ref [W],
#      full-state observation (1/0), integrator substep h [s], action mode voltage (1/0) and action
#      scale (:func:`flutter_env.envs.core.action_scale`: [V] or [rad] per unit action)
(C_A, C_RATE, C_IMAX, C_SPEED_MAX, C_CLIP, C_DT, C_PENALTY, C_W_LCO, C_W_FRICTION, C_W_EFFORT,
 C_W_TRACKING, C_P_REF, C_FULL, C_SUBSTEP, C_VOLTAGE, C_ACTION_SCALE) = range(16)
N_C = 16
# ---- state positions ``pos``: y_s, ẏ_s, δ, δ̇, i (the last state entry is the bristle z)
P_YS, P_YSD, P_D, P_DD, P_I = range(5)
# ---- per-env float columns ``st``
ST_FRIC_PREV, ST_ENERGY, ST_PREV, ST_ACT, ST_CMD, ST_UAUG, ST_NOISE_YS, ST_NOISE_D = range(8)
N_ST = 8
# ---- info rows ``vals``
V_LCO, V_FRICTION, V_EFFORT, V_TRACKING, V_POWER, V_ENERGY, V_FIN_DEG, V_CMD_DEG, V_UAUG, V_T, V_SUBSTEP = \
    range(11)
N_VAL = 11
#: reward-term names in the order of rows V_LCO..V_TRACKING
TERM_ROWS = ("lco", "friction", "effort", "tracking")
# ---- flags rows
F_FINITE, F_TERMINATED, F_TRUNCATED = range(3)


def constants(cfg, ix) -> np.ndarray:
    """The ``c`` vector of a config and its :class:`~flutter_env.envs.core.Indexer`."""
    w = cfg.reward
    c = np.zeros(N_C)
    c[C_A], c[C_RATE], c[C_IMAX] = ix.a_n, ix.a_n * RATE_SCALE, ix.i_max
    c[C_SPEED_MAX], c[C_CLIP], c[C_DT], c[C_PENALTY] = cfg.speed_max, cfg.obs_clip, cfg.control_dt, \
        w.divergence_penalty
    c[C_W_LCO], c[C_W_FRICTION], c[C_W_EFFORT], c[C_W_TRACKING] = w.lco, w.friction, w.effort, w.tracking
    c[C_P_REF], c[C_FULL], c[C_SUBSTEP] = w.reference_power_w, float(cfg.full_state_obs), cfg.substep
    voltage_mode, c[C_ACTION_SCALE] = action_scale(cfg)
    c[C_VOLTAGE] = float(voltage_mode)
    return c


def positions(ix) -> np.ndarray:
    """The ``pos`` vector of an :class:`~flutter_env.envs.core.Indexer`."""
    return np.array([ix.ys, ix.ysd, ix.d, ix.dd, ix.i], dtype=np.int64)


class Buffers:
    """The per-env arrays of ``n`` envs and the constants the pass reads (module docstring)."""

    def __init__(self, n: int, cfg, ix, n_state: int):
        self.c, self.pos, self.scales = constants(cfg, ix), positions(ix), np.ascontiguousarray(ix.scales,
                                                                                               dtype=float)
        self.frames = np.zeros((n, cfg.frame_stack, N_FRAME))
        self.st = np.zeros((n, N_ST))
        self.k = np.zeros(n, np.int64)
        self.ended = np.zeros(kr.scratch_rows(), np.int64)  # (step_envs: envs ended per chunk)
        self.n_steps = int(cfg.n_steps)
        self.n_obs = N_FRAME * cfg.frame_stack + (n_state if cfg.full_state_obs else 0)

    def outputs(self, n: int):
        """Fresh ``(obs, reward, flags, vals)`` of one step (returned to the caller, so never reused)."""
        return (np.empty((n, self.n_obs), np.float32), np.empty(n), np.empty((3, n), np.bool_),
                np.empty((N_VAL, n)))


# ----------------------------------------------------------------------------- one env
# (the row functions index the 2-D arrays with the env's row ``b`` instead of taking row views,
# and are inlined into drivers compiled without reference counting, ``NO_REFCOUNTS``: with it, a
# view or an inlined call with array arguments costs atomic count updates per env, which
# measured more than the arithmetic here)
@njit(cache=True, inline="always")
def _entry(X, b: int, j: int, finite: bool) -> float:
    """State entry ``X[b, j]``, 0 for a non-finite state (the step's values are taken at a zero state)."""
    return X[b, j] if finite else 0.0


@njit(cache=True, inline="always")
def push_frame(frames, b: int, X, xb: int, finite: bool, pos, c, cmd: float, prev: float, speed: float,
               noise_ys: float, noise_d: float) -> None:
    """Shift env ``b``'s frame stack ``frames[b] (frame_stack, N_FRAME)``, newest frame from state ``X[xb]``.

    Frame (``flutter_env.envs.observation.FRAME_NAMES``): sensor angle and rate, fin angle and
    rate (angles with their noise draws), current / i_max, command, PID error, previous action,
    speed / speed_max; angles over ``a``, rates over ``a·RATE_SCALE``.
    """
    last = frames.shape[1] - 1
    for j in range(last):
        for q in range(N_FRAME):
            frames[b, j, q] = frames[b, j + 1, q]
    a = c[C_A]
    ys = _entry(X, xb, pos[P_YS], finite) + noise_ys
    d = _entry(X, xb, pos[P_D], finite) + noise_d
    frames[b, last, 0] = ys / a
    frames[b, last, 1] = _entry(X, xb, pos[P_YSD], finite) / c[C_RATE]
    frames[b, last, 2] = d / a
    frames[b, last, 3] = _entry(X, xb, pos[P_DD], finite) / c[C_RATE]
    frames[b, last, 4] = _entry(X, xb, pos[P_I], finite) / c[C_IMAX]
    frames[b, last, 5] = cmd / a
    frames[b, last, 6] = (cmd - ys) / a
    frames[b, last, 7] = prev
    frames[b, last, 8] = speed / c[C_SPEED_MAX]


@njit(cache=True, inline="always")
def _in_box(v: float, clip: float) -> float:
    """An observation entry in the box: NaN → 0, ±inf and beyond ±clip → ±clip."""
    if v != v:
        return 0.0
    if v > clip:
        return clip
    if v < -clip:
        return -clip
    return v


@njit(cache=True, inline="always")
def observe_row(frames, X, b: int, finite: bool, scales, c, out) -> None:
    """The flat observation ``out[b]`` (float32) of env ``b``: frames, then (full state) ``X[b] / scales``."""
    clip = c[C_CLIP]
    m = 0
    for j in range(frames.shape[1]):
        for q in range(N_FRAME):
            out[b, m] = _in_box(frames[b, j, q], clip)
            m += 1
    if c[C_FULL] != 0.0:
        for j in range(X.shape[1]):
            out[b, m] = _in_box(_entry(X, b, j, finite) / scales[j], clip)
            m += 1


@njit(cache=True, inline="always")
def finish_row(b: int, X, diverged: bool, t: float, TP, pos, c, scales, frames, st, k, n_steps: int,
               speed, ref_angle, guidance, command, obs, reward, flags, vals) -> None:
    """Everything env ``b`` computes from its new state ``X[b]`` after a control step (module docstring).

    ``st[b]`` holds the step's action, command, voltage and noise draws on entry; the
    friction power (trapezoidal mean over the step of ``T_f·δ̇``), energy, previous action,
    step count and frames are updated, and the command column set to the next step's;
    ``obs[b]``, ``reward[b]``, ``flags[:, b]`` and ``vals[:, b]`` written.
    """
    n_x = X.shape[1]
    total = 0.0
    for j in range(n_x):
        total += X[b, j]
    finite = math.isfinite(total)  # a row sums to a finite value only if all its entries are finite
    if not finite:  # (or the sum overflowed): decide exactly
        finite = True
        for j in range(n_x):
            finite = finite and math.isfinite(X[b, j])
    k[b] += 1
    v = _entry(X, b, pos[P_DD], finite)
    p1 = kr.friction_torque(_entry(X, b, n_x - 1, finite), v, TP, b) * v
    p_f = 0.5 * (st[b, ST_FRIC_PREV] + p1)
    st[b, ST_FRIC_PREV] = p1
    st[b, ST_ENERGY] += p_f * c[C_DT]
    act, cmd = st[b, ST_ACT], st[b, ST_CMD]
    delta = _entry(X, b, pos[P_D], finite)
    lco, fric, effort, tracking = cost_terms(delta, _entry(X, b, pos[P_YS], finite), cmd, p_f, act * act,
                                             ref_angle[b], guidance[b], c[C_P_REF])
    r = weighted_reward(lco, fric, effort, tracking, c[C_W_LCO], c[C_W_FRICTION], c[C_W_EFFORT],
                        c[C_W_TRACKING])
    terminated = diverged or not finite
    reward[b] = r - c[C_PENALTY] if terminated else r
    flags[F_FINITE, b] = finite
    flags[F_TERMINATED, b] = terminated
    flags[F_TRUNCATED, b] = not terminated and k[b] >= n_steps
    st[b, ST_PREV] = act
    st[b, ST_CMD] = command[b, min(k[b], n_steps - 1)]  # the next step's command (the newest frame's)
    push_frame(frames, b, X, b, finite, pos, c, st[b, ST_CMD], act, speed[b], st[b, ST_NOISE_YS],
               st[b, ST_NOISE_D])
    observe_row(frames, X, b, finite, scales, c, obs)
    vals[V_LCO, b], vals[V_FRICTION, b], vals[V_EFFORT, b], vals[V_TRACKING, b] = lco, fric, effort, tracking
    vals[V_POWER, b], vals[V_ENERGY, b] = p_f, st[b, ST_ENERGY]
    vals[V_FIN_DEG, b], vals[V_CMD_DEG, b] = delta * RAD_TO_DEG, cmd * RAD_TO_DEG
    vals[V_UAUG, b], vals[V_T, b] = st[b, ST_UAUG], t
    vals[V_SUBSTEP, b] = c[C_SUBSTEP] / (1 << int(TP[b, kr.TP_REF]))  # the step's integration step [s]


@njit(cache=True)
def in_unit_interval(act) -> bool:
    """Whether every action lies in [-1, 1] (False for NaN): one pass, no temporary."""
    for a in act:
        if not -1.0 <= a <= 1.0:
            return False
    return True


# ----------------------------------------------------------------------------- drivers
def _step_envs(MAT, rows, slot, X, FS, IS, TP, cmd_eff, uaug, text, n_sub, ip, cp, SCR, norec, act, pos, c,
               scales, frames, st, k, n_steps, speed, ref_angle, guidance, command, obs, reward, flags, vals,
               ended) -> int:
    for t in prange(SCR.shape[0]):  # chunks of envs, one scratch row each (kr.scratch_rows)
        lo, hi = kr.chunk(X.shape[0], SCR.shape[0], t)
        # the chunk's physics, then its envs' arithmetic: a loop of each (rather than both per env)
        # ran the step 3.5 % faster at 1024 distinct speeds and 1.5 % at one (medians of 25
        # alternating blocks); no env's finish_row reads what another env's advance writes
        for b in range(lo, hi):
            a = act[b]  # (float64: the env converts the actions)
            u, ce = action_input(a, st[b, ST_CMD], c[C_VOLTAGE] != 0.0, c[C_ACTION_SCALE])
            st[b, ST_ACT], st[b, ST_UAUG] = a, u
            cmd_eff[b], uaug[b] = ce, u
            kr.advance(MAT[slot[b]], rows, X[b], FS[b], IS[b], TP[b], ce, u, text[b], n_sub, ip, cp, SCR[t],
                       norec, 1)
        n_ended = 0
        for b in range(lo, hi):
            finish_row(b, X, IS[b, kr.IS_DIV] != 0, FS[b, kr.FS_T], TP, pos, c, scales, frames, st, k,
                       n_steps, speed, ref_angle, guidance, command, obs, reward, flags, vals)
            if flags[F_TERMINATED, b] or flags[F_TRUNCATED, b]:
                n_ended += 1
        ended[t] = n_ended
    total = 0
    for t in range(SCR.shape[0]):
        total += ended[t]
    return total


#: One control step of every sub-env from its action ``act`` (normalised, in [-1, 1]): the actuator
#: inputs (:func:`flutter_env.envs.core.action_input`, of this step's command ``st[:, ST_CMD]``) into
#: ``st`` and into the batch's input buffers ``cmd_eff``, ``uaug`` (the first 15 arguments being
#: :meth:`BatchStepper.fused_args`), physics (:func:`flutter_env.sim._kernels.advance`, as
#: :func:`~flutter_env.sim._kernels.step_batch`) then :func:`finish_row`, in parallel over the envs;
#: returns how many envs ended (terminated or truncated; ``ended`` holds the count of each chunk,
#: one entry per scratch row). And the same on one thread (small batches: no thread wake-up); no
#: reference counting in the loop (:data:`flutter_env.model.jit.NO_REFCOUNTS`: it would cost more
#: than the pass).
step_envs, step_envs_serial = parallel_and_serial(_step_envs, **NO_REFCOUNTS)


@njit(cache=True, **NO_REFCOUNTS)
def finish(X, diverged, t, TP, pos, c, scales, frames, st, k, n_steps, speed, ref_angle, guidance, command,
           obs, reward, flags, vals) -> None:
    """:func:`finish_row` of every row of ``X`` (already stepped: the single env's path)."""
    for b in range(X.shape[0]):
        finish_row(b, X, diverged[b], t[b], TP, pos, c, scales, frames, st, k, n_steps, speed,
                   ref_angle, guidance, command, obs, reward, flags, vals)


@njit(cache=True, **NO_REFCOUNTS)
def push_frames(idx, X, pos, c, frames, st, command, k, speed, n_steps: int) -> None:
    """Push one frame of the finite states ``X[j]`` of envs ``idx[j]`` (a reset), noise from ``st``."""
    for j in range(idx.shape[0]):
        b = idx[j]
        push_frame(frames, b, X, j, True, pos, c, command[b, min(k[b], n_steps - 1)], st[b, ST_PREV],
                   speed[b], st[b, ST_NOISE_YS], st[b, ST_NOISE_D])


@njit(cache=True, **NO_REFCOUNTS)
def observe(frames, X, scales, c, out) -> None:
    """The observations ``out (N, n_obs)`` of every env from its frames and state ``X`` (as it is)."""
    for b in range(X.shape[0]):
        observe_row(frames, X, b, True, scales, c, out)
