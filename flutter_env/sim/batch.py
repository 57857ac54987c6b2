"""Batched fast integrator: many trajectories with their own speed, freeplay, δ0 and LuGre parameters.

:class:`BatchStepper` holds ``N`` trajectories in flat arrays and advances all of them
with one compiled call (:func:`flutter_env.sim._kernels.step_batch`, ``numba.prange``
over trajectories, every core). The per-substep code is the one of
:class:`~flutter_env.sim.fast.FastStepper`, so a trajectory of a batch reproduces the
single-trajectory result exactly.

Per trajectory: flight speed (a slot in the batch's :class:`~flutter_env.sim.fast.MatrixSets`,
~280 kB per distinct speed, computed once, the new speeds of a reset in one compiled call:
trajectories with the same speed share one matrix set), freeplay ``e``, start (``δ0`` or a full state), LuGre
``σ0 σ1 σ2 F_c F_s V_s`` and the friction switch. The system's own σ1 + σ2 are inside
the matrices; a trajectory with other values gets the difference through its friction
input. Small batches (``N·substeps < SERIAL_WORK``) run on one thread.

Typical RL use (one call per 1 ms control step for the whole batch)::

    bs = BatchStepper(system, speeds)            # N = len(speeds)
    bs.reset(delta0=np.radians(1.0))
    for k in range(steps):
        x = bs.step(cmd, u_aug)                  # (N, n+1) view of the states
        done = bs.diverged
        bs.reset(np.flatnonzero(done), speeds=new_speeds)   # new episodes: cheap when cached
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from flutter_env.errors import ParameterError
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.sim import _kernels as kr
from flutter_env.sim.fast import (
    DEFAULT_LEVELS,
    DEFAULT_SUBSTEP,
    MatrixSets,
    init_bookkeeping_rows,
    kernel_constants,
    n_out,
    set_refinement,
    substeps_per_control,
    trajectory_params,
)

#: Distinct speeds a batch keeps at most (``2N + 64`` below that) before dropping those no
#: trajectory uses any more.
MAX_SPEEDS = 2048
#: Below this many trajectory-substeps per call the batch runs on one thread (no thread wake-up).
SERIAL_WORK = 256


def _per_traj(value, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise ParameterError(f"{name} must be a scalar or have {n} entries (got shape {arr.shape})")
    return arr


class BatchStepper:
    """``N`` independent trajectories advanced together, one compiled call per control step.

    Args:
        system: the model (structure, actuator, aero; its LuGre values are the defaults).
        speeds: flight speed of each trajectory [m/s] (``N`` = its length).
        substep: integrator step [s]; ``control_dt`` must be a whole multiple of it.
        control_dt: control step [s] of :meth:`step` (inputs held over it).
        freeplay: freeplay half-width per trajectory [rad] (scalar or ``(N,)``; default the system's).
        friction: LuGre overrides, each a scalar or ``(N,)``: ``sigma0 sigma1 sigma2 Fc Fs Vs enabled``.
        delta_limit: |δ| [rad] beyond which a trajectory is stopped as diverged.
        speed_resolution: if set [m/s], speeds are rounded to this grid so that nearby
            speeds share matrix sets (an approximation of the speed, stated by the caller).
        sets: a :class:`MatrixSets` to share between batches (default: a private one).
    """

    def __init__(self, system: FinActuatorSystem, speeds: Sequence[float] | np.ndarray, *,
                 substep: float = DEFAULT_SUBSTEP, control_dt: float = 1e-3, levels: int = DEFAULT_LEVELS,
                 freeplay: float | np.ndarray | None = None, friction: dict | None = None,
                 delta_limit: float = math.radians(10.0), speed_resolution: float | None = None,
                 sets: MatrixSets | None = None):
        self.system = system
        self.substep = float(substep)
        self.control_dt = float(control_dt)
        self.n_sub = substeps_per_control(self.control_dt, self.substep)
        self.speed_resolution = speed_resolution
        if sets is not None and (sets.system is not system or sets.substep != self.substep
                                 or sets.levels != int(levels)):
            raise ParameterError("sets belongs to another system, substep or level count")
        speeds = np.ravel(np.asarray(speeds, dtype=float))
        self.max_speeds = min(MAX_SPEEDS, 2 * speeds.size + 64)
        self._own_sets = sets is None
        self.sets = sets if sets is not None else MatrixSets(system, self.substep, levels, self.max_speeds)
        self.ip, self.cp, self.rows = kernel_constants(system, self.substep, levels, delta_limit)
        self.n = system.layout.n_lin
        N = speeds.size
        if N < 1:
            raise ParameterError("a batch needs at least one trajectory")
        self.N = N
        self.speeds = self._quantise(speeds)
        self.X = np.zeros((N, self.n + 1))
        self.FS = np.zeros((N, kr.N_FS))
        self.IS = np.zeros((N, kr.N_IS), dtype=np.int64)
        base = trajectory_params(system)
        self.TP = np.tile(base, (N, 1))
        self.set_params(freeplay=freeplay, friction=friction)
        self.SCR = np.empty((kr.scratch_rows(), 6, max(self.n + kr.NXI, n_out(self.n))))  # per thread
        self.slot = self.sets.slots(self.speeds)
        self._affine_init = None
        self._cmd = np.zeros(N)
        self._uaug = np.zeros(N)
        self._text = np.zeros(N)
        self._held: dict[str, float | None] = {}  # the scalar each input buffer holds, if one
        self._norec = np.empty((0, self.n + 1))  # the kernels' record array: nothing recorded
        self.reset()

    # ------------------------------------------------------------------ setup
    def _quantise(self, speeds: np.ndarray) -> np.ndarray:
        if self.speed_resolution:
            return np.round(speeds / self.speed_resolution) * self.speed_resolution
        return speeds

    def set_params(self, index=None, *, freeplay=None, friction: dict | None = None) -> None:
        """Change freeplay [rad] and/or LuGre parameters of trajectories ``index`` (default all)."""
        idx = np.arange(self.N) if index is None else np.atleast_1d(np.asarray(index))
        if idx.dtype == bool:
            idx = np.flatnonzero(idx)
        m = idx.size
        fp = None if freeplay is None else _per_traj(freeplay, m, "freeplay")
        fr = None
        if friction:
            fr = {k: (v if k == "model" else _per_traj(v, m, k)) for k, v in friction.items()}
        self.TP[idx] = trajectory_params(self.system, freeplay=fp, friction=fr, base=self.TP[idx])
        # automatic substep refinement from each trajectory's friction coefficients (fast.refinement_level)
        self.TP[idx] = set_refinement(self.TP[idx], self.system, self.substep, int(self.ip[kr.IP_K]))

    def load_params(self, index, params: np.ndarray) -> None:
        """Set the parameter vectors of trajectories ``index`` (rows of :func:`fast.trajectory_params`).

        One row per index (``(m, N_TP)``); their substep refinement is set here as in :meth:`set_params`.
        """
        idx = np.atleast_1d(np.asarray(index))
        rows = np.asarray(params, dtype=float).reshape(idx.size, kr.N_TP)
        self.TP[idx] = set_refinement(rows.copy(), self.system, self.substep, int(self.ip[kr.IP_K]))

    def hold_params(self, index, params: np.ndarray) -> None:
        """Change the parameter vectors of running trajectories ``index`` between control steps.

        As :meth:`load_params` (refinement included), and the bristle torque carried into the
        next step (``FS_TB``) is re-evaluated at the current state with the new values, so the
        next step starts from the torque the new parameters give (a zero-order hold of the
        parameters over the step; the semi-active sheet, ``flutter_env.envs.semi_active``).
        """
        idx = np.atleast_1d(np.asarray(index))
        self.load_params(idx, params)
        tp = self.TP[idx]
        z, v = self.X[idx, self.n], self.X[idx, int(self.ip[kr.IP_IV])]
        on = tp[:, kr.TP_ENABLED] != 0.0
        tb = kr.friction_torques(np.ascontiguousarray(z), np.ascontiguousarray(v), tp) \
            - self.cp[kr.CP_VISC_IN_A] * v
        self.FS[idx[on], kr.FS_TB] = tb[on]

    def reset(self, index=None, *, speeds=None, delta0=0.0, x0: np.ndarray | None = None,
              cmd=0.0, u_aug=0.0) -> None:
        """Restart trajectories ``index`` (indices or mask; default all) at rest or from ``x0``.

        ``speeds`` [m/s] changes their flight speed (matrix sets are computed once per new
        speed, all of them in one compiled call, and cached); ``delta0`` [rad] is the release angle (scalar or
        per trajectory), ``x0`` a full state per trajectory ``(m, n+1)``. ``cmd``/``u_aug``
        only set the initial saturation mode.
        """
        idx = np.arange(self.N) if index is None else np.atleast_1d(np.asarray(index))
        if idx.dtype == bool:
            idx = np.flatnonzero(idx)
        m = idx.size
        if m == 0:
            return
        if speeds is not None:
            sp = self._quantise(_per_traj(speeds, m, "speeds"))
            self.speeds[idx] = sp
            if len(self.sets) + np.unique(sp).size > self.max_speeds:
                if self._own_sets:  # the slots of speeds no trajectory uses are reused (no copy)
                    self.sets.release(self.speeds)
                else:
                    self.sets.compact(self.speeds)
                    self.slot = self.sets.slots(self.speeds)
            self.slot[idx] = self.sets.slots(sp)
        if x0 is not None:
            xs = np.asarray(x0, dtype=float).reshape(m, self.n + 1)
        else:
            xs = self._release_states(_per_traj(delta0, m, "delta0"))
        self.X[idx] = xs
        cmds, uaugs = _per_traj(cmd, m, "cmd"), _per_traj(u_aug, m, "u_aug")
        # the single trajectory's bookkeeping, row by row (one compiled call)
        init_bookkeeping_rows(idx.astype(np.int64), self.X, self.TP, self.ip, self.cp, self.rows, cmds, uaugs,
                              self.FS, self.IS)

    def _release_states(self, d0: np.ndarray) -> np.ndarray:
        """Initial states for release angles ``d0`` (``system.initial_state``, vectorised when affine)."""
        if self._affine_init is None:
            x0 = self.system.initial_state(0.0)
            x1 = self.system.initial_state(1.0) - x0
            ok = np.allclose(self.system.initial_state(-0.37), x0 - 0.37 * x1, rtol=0, atol=1e-15)
            self._affine_init = (x0, x1) if ok else False
        if self._affine_init is False:
            return np.array([self.system.initial_state(float(d)) for d in d0])
        x0, x1 = self._affine_init
        return x0[None, :] + d0[:, None] * x1[None, :]

    # ------------------------------------------------------------------ stepping
    def _inputs(self, cmd, u_aug, t_ext) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ``(N,)`` input arrays of a call: a float64 contiguous ``(N,)`` array as it is (the
        kernels only read it, during the call), anything else checked and copied to the batch's own."""
        return (self._input(self._cmd, cmd, "cmd"), self._input(self._uaug, u_aug, "u_aug"),
                self._input(self._text, t_ext, "t_ext"))

    def _input(self, buf: np.ndarray, val, name: str) -> np.ndarray:
        if type(val) is np.ndarray and val.dtype == np.float64 and val.shape == buf.shape \
                and val.flags.c_contiguous:
            return val
        if isinstance(val, (float, int)) or np.ndim(val) == 0:
            val = float(val)
            if self._held.get(name) != val:  # (the buffer already holds it: the common zero torque)
                buf.fill(val)
                self._held[name] = val
        else:
            buf[:] = _per_traj(val, self.N, name)
            self._held[name] = None
        return buf

    def step(self, cmd=0.0, u_aug=0.0, n_substeps: int | None = None, t_ext=0.0) -> np.ndarray:
        """Advance every live trajectory by one control step (or ``n_substeps`` substeps).

        ``cmd`` [rad], ``u_aug`` [V], ``t_ext`` [N·m]: scalars or ``(N,)``, held over the
        step. Returns the ``(N, n+1)`` state array (the batch's own; copy to keep).
        Diverged trajectories stay frozen until :meth:`reset`.
        """
        k = self.n_sub if n_substeps is None else int(n_substeps)
        kernel = kr.step_batch_serial if self.serial(k) else kr.step_batch
        kernel(*self.kernel_args(cmd, u_aug, t_ext, k))
        return self.X

    def serial(self, n_substeps: int | None = None) -> bool:
        """Whether a step of ``n_substeps`` (default: one control step) runs on one thread (small batch)."""
        return self.N * (self.n_sub if n_substeps is None else n_substeps) < SERIAL_WORK

    def kernel_args(self, cmd=0.0, u_aug=0.0, t_ext=0.0, n_substeps: int | None = None) -> tuple:
        """The arguments of :func:`kr.step_batch` for one step with these inputs (held over it).

        For a caller that fuses its own per-trajectory work with the substeps in one compiled
        call (the batched env, :func:`flutter_env.envs.step_pass.step_envs`).
        """
        cmd, u_aug, t_ext = self._inputs(cmd, u_aug, t_ext)
        k = self.n_sub if n_substeps is None else int(n_substeps)
        return (self.sets.mat, self.rows, self.slot, self.X, self.FS, self.IS, self.TP, cmd, u_aug, t_ext, k,
                self.ip, self.cp, self.SCR, self._norec)

    def fused_args(self, t_ext=0.0, n_substeps: int | None = None) -> tuple:
        """:meth:`kernel_args` whose ``cmd`` and ``u_aug`` (entries 7 and 8) are the batch's own input
        buffers, for a fused caller whose compiled code writes each trajectory's inputs there before
        it advances that trajectory (:func:`flutter_env.envs.step_pass.step_envs`)."""
        self._held["cmd"] = self._held["u_aug"] = None  # (the caller's values from now on)
        return self.kernel_args(self._cmd, self._uaug, t_ext, n_substeps)

    def run(self, n_ctrl: int, cmd=0.0, u_aug=0.0, t_ext=0.0, record: str = "delta") -> np.ndarray:
        """Advance ``n_ctrl`` control steps with held inputs in one call; returns ``(N, n_ctrl+1)``.

        ``record`` names the state recorded at every control step (NaN after divergence).
        """
        cmd, u_aug, t_ext = self._inputs(cmd, u_aug, t_ext)
        rec = np.empty((self.N, int(n_ctrl) + 1))
        kr.run_batch(self.sets.mat, self.rows, self.slot, self.X, self.FS, self.IS, self.TP, cmd, u_aug,
                     t_ext, self.n_sub, int(n_ctrl), self.ip, self.cp, self.SCR, self._norec,
                     self.system.idx[record], rec)
        return rec

    # ------------------------------------------------------------------ views
    @property
    def states(self) -> np.ndarray:
        """``(N, n+1)`` full states (the batch's own array)."""
        return self.X

    @property
    def t(self) -> np.ndarray:
        """Time since each trajectory's reset [s]."""
        return self.FS[:, kr.FS_T]

    @property
    def diverged(self) -> np.ndarray:
        """Divergence flags (|δ| > delta_limit or non-finite)."""
        return self.IS[:, kr.IS_DIV] != 0

    @property
    def t_diverged(self) -> np.ndarray:
        """Divergence times [s] (NaN where not diverged)."""
        return self.FS[:, kr.FS_TDIV]

    @property
    def effective_substep(self) -> np.ndarray:
        """Integration step of each trajectory [s]: ``substep / 2^k_ref`` (automatic refinement)."""
        return self.substep / 2.0 ** self.TP[:, kr.TP_REF]

    @property
    def friction_work(self) -> np.ndarray:
        """Work of the friction sheet since each reset [J], as integrated (:func:`kr.friction_work`)."""
        return self.FS[:, kr.FS_EW]

    @property
    def n_events(self) -> np.ndarray:
        """Located switches (freeplay + saturation) since reset."""
        return self.IS[:, kr.IS_NFP] + self.IS[:, kr.IS_NSAT]

    @property
    def regime(self) -> np.ndarray:
        """Freeplay regime (+1, 0, -1) of each trajectory."""
        return self.IS[:, kr.IS_R]

    @property
    def delta(self) -> np.ndarray:
        """Fin angles [rad] (a view)."""
        return self.X[:, self.system.i_delta]

    @property
    def delta_dot(self) -> np.ndarray:
        """Fin rates [rad/s] (a view)."""
        return self.X[:, self.system.i_delta_dot]


def simulate_batch(system: FinActuatorSystem, speeds: Sequence[float] | np.ndarray, duration: float,
                   delta0=0.0, *, freeplay=None, friction: dict | None = None, cmd=0.0, u_aug=0.0,
                   substep: float = DEFAULT_SUBSTEP, control_dt: float = 1e-3, record: str = "delta",
                   delta_limit: float = math.radians(10.0), sets: MatrixSets | None = None) -> dict:
    """Run a batch from release for ``duration`` [s]; ``record`` sampled every control step.

    Returns ``t (n_ctrl+1,)`` [s], ``<record> (N, n_ctrl+1)``, ``diverged``, ``t_diverged``
    [s], ``n_events``, ``states`` (final) and the :class:`BatchStepper`.
    """
    bs = BatchStepper(system, speeds, substep=substep, control_dt=control_dt, freeplay=freeplay,
                      friction=friction, delta_limit=delta_limit, sets=sets)
    bs.reset(delta0=delta0, cmd=cmd, u_aug=u_aug)
    n_ctrl = int(math.ceil(duration / control_dt - 1e-9))
    rec = bs.run(n_ctrl, cmd=cmd, u_aug=u_aug)
    return {"t": np.arange(n_ctrl + 1) * control_dt, record: rec, "diverged": bs.diverged.copy(),
            "t_diverged": bs.t_diverged.copy(), "n_events": bs.n_events.copy(), "states": bs.X.copy(),
            "stepper": bs}
