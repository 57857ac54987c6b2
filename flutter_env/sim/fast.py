"""Fast fixed-step integrator: exact stiff dynamics, located switches, LuGre exponential update.

Public API: :func:`simulate_fast` (one trajectory → :class:`~flutter_env.sim.reference.Trajectory`),
:class:`FastStepper` (one trajectory stepped from Python, e.g. by a Gymnasium env),
:class:`flutter_env.sim.batch.BatchStepper` / :func:`~flutter_env.sim.batch.simulate_batch`
(many trajectories in one compiled call), :class:`~flutter_env.sim.matrices.MatrixSets`
(the per-speed cache of the hold maps, :mod:`flutter_env.sim.matrices`).

Method (kernels in :mod:`flutter_env.sim._kernels`). The model is linear between
switches: per freeplay regime (contact/gap; ±1 differ only by the affine offset
``k_c L e r``, fed through the ``dF`` input, so one matrix set serves every ``e``) and
per voltage-saturation mode (linear, supply limit, current limit: the clip
``u_m = bound`` is linear in the state, folded into ``A, B``). Two small nonlinear
inputs remain, ``w = (T_b, dF)``: the LuGre bristle torque and the ``tan δ_e`` correction.
One substep ``h`` (default :data:`DEFAULT_SUBSTEP`)::

    x*      = Φ x_n + Γ0 u_n                      u_n = (cmd, u_aug, T_ext, w(x_n), du_m)
    x_{n+1} = x* + Γ0_T (c0 - T_n) + Γ1_T c1 + Γ1_F (dF(x*) - dF_n)         (ETD2)
    Φ = e^{A h},  Γ0 = ∫_0^h e^{A(h-s)} ds B,  Γ1 = ∫_0^h e^{A(h-s)} (s/h) ds B

* **Stiff linear part exact.** ``Φ, Γ0, Γ1`` of each mode come from one ``expm`` of the
  block matrix ``[[A, B, 0], [0, 0, R/h], [0, 0, 0]]·h`` (balanced first: the raw matrix
  has a norm ~1e11 from the gear scales; a compiled Padé expm, not threaded BLAS; over
  the finest level ``h/2^K``, the coarser ones squared up, :mod:`flutter_env.sim.mode_sets`).
  The 60 kHz gear and 5 kHz motor modes are propagated exactly, whatever ``h``.
* **Switches located.** A freeplay corner (``s = switch_row·x = ±e``) or a saturation
  bound crossed inside a substep is found by bisection on the precomputed maps over
  ``h/2^k`` (``k = 1..K``, squared up from the finest) down to ``h/2^K``; there the
  fork-force jump of the corner is applied for the interpolated rest of the piece and
  the step completed in the new mode (several switches per step work). LCO amplitudes
  and onsets then do not drift with ``h``.
* **LuGre.** The fin rate over a step is the quadratic through the end velocities with
  the step's mean velocity ``vm`` (its displacement ``h vm``). Eq. (13) is solved exactly
  with the velocity frozen at the profile's mean over each half step (split at the
  velocity reversals instead where there are any), ``z⁺ = z e^{-ah} + v h φ1(ah)``,
  ``a = σ0|v|/g(v)``: exact in stick and steady sliding, stable for any σ0, and in stick
  ``Δz`` is the fin's displacement. The torque ``σ0 z + σ1 ż`` enters the corrector as the
  straight line ``c0 + c1 s/h`` with the exact mean and first moment of the bristle
  solution (second order), and the coupling is solved implicitly for both the end
  velocity and the mean velocity (a 2×2 Newton step, iterated where strongly nonlinear).
  Taking the mean velocity from the corrector's displacement, not ``(v0 + v1)/2``, is what
  keeps the two large ``σ1`` terms (``σ1 δ̇`` in ``A``, ``σ1 (ż - δ̇)`` in the input)
  cancelling: before, their mismatch ``σ1 (∫δ̇ - h (v0+v1)/2)`` acted as a damping error
  ``∝ σ1 (ωh)²`` that grew 1.1-1.3 % errors over diverging runs near V_f and cost the
  σ1 = 45.2 LCO at 1200 m/s a quarter of its frequency. The viscous ``σ1 + σ2`` of the
  system sit inside ``A`` (the fast ``σ1/J`` decay then exact); a trajectory with other
  LuGre values (batches) gets the difference through the friction input.
* **Per-speed cache.** :class:`MatrixSets` keeps the matrix sets of every speed seen
  (~280 kB each for ``K = 8``: 2 regimes × 3 saturation modes × 9 levels); a new speed
  costs ~0.4 ms of one core (the new speeds of a batch's reset computed in one parallel
  call), a cached one nothing.

Accuracy at the default step (tests/sim/test_fast_integrator.py, reference Radau rtol 1e-9;
relative differences of the oscillation amplitude / frequency of the last 0.25 s of
0.5 s runs): linear below/above flutter ~1e-8; freeplay LCO at δ0 = 0.5, 1, 2° ~1e-7;
freeplay with nominal friction, σ0 ×0.1, Fc ×10 ≤ 5e-4 / 1e-4 (second order: ÷4 at
``h/2``); σ1 ×10 (no oscillation: the fin sticks) trajectory within 7e-4; growth rate
at 1.02 V_f within 1e-4 of ``Re λ``.

* **Automatic refinement** (:func:`refinement_level`). The bristle spring σ0 is an input,
  not part of ``A``: with σ0 at the top of Table 4 the fin rings on it in stick at
  ``ω_b = √(σ0/J) ≈ 2.5e3`` rad/s and the creep it drives is resolved only for small
  ``ω_b τ`` (max|Δδ|/max|δ| at 0.9 V_f: 17 % at the default substep, 0.23 % at h/16).
  Each trajectory therefore takes every substep as ``2^k`` pieces of the matrix level
  ``k`` (``tp[TP_REF]``), ``k`` the smallest with ``ω_b h/2^k <= 0.05``, the Stribeck
  relaxation ``D a_S h/2^k <= 0.9`` and the bristle damping ``σ1 h/(J 2^k) <= 0.1``: 0 for
  the nominal sheet (the benchmark), 4 at σ0 = 6.5e4 or σ1 = 45.2. Control steps,
  recording and step counts stay per substep; single,
  batched and env paths share it bit for bit.
  ``scripts/table4_accuracy.py`` (docs/table4_accuracy.md) measures every corner.
* **Friction work** (:func:`flutter_env.sim._kernels.friction_work`): ``∫T_f δ̇ dt`` is summed
  per piece from the friction input the integrator applied (``friction_work`` of the
  trajectory, ``friction_energy_j`` of the summaries), not from sampled torques.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from flutter_env.errors import ParameterError
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.friction import COEFFICIENTS, model_coefficients
from flutter_env.model.motor import saturation_mode, terminal_voltage
from flutter_env.model.screw_fork import has_tan_correction, initial_regime
from flutter_env.sim import _kernels as kr
from flutter_env.sim.matrices import (  # noqa: F401 (re-exported: the fast integrator's public API)
    DEFAULT_LEVELS,
    DEFAULT_SUBSTEP,
    SHARED_CACHE_SPEEDS,
    MatrixSets,
    balanced_expm,
    discretise,
    hold_maps,
    kernel_rows,
    matrix_sets,
    mode_matrices,
    n_out,
    viscous_in_A,
)
from flutter_env.sim.reference import Trajectory


# ----------------------------------------------------------------------------- constants
def kernel_constants(system: FinActuatorSystem, substep: float, levels: int,
                     delta_limit: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integer and float constant vectors and the row table ``(ip, cp, rows)`` of the kernels."""
    p = system.params
    sc, mo = p.screw, p.motor
    _, du = system.u_cmd_row
    n = system.layout.n_lin
    ip = np.zeros(kr.N_IP, dtype=np.int64)
    ip[kr.IP_N] = n
    ip[kr.IP_NO] = n_out(n)
    ip[kr.IP_ID] = system.i_delta
    ip[kr.IP_IV] = system.i_delta_dot
    ip[kr.IP_IW0] = system.idx["omega0"]
    ip[kr.IP_K] = int(levels)
    ip[kr.IP_TAN] = 1 if has_tan_correction(sc) else 0
    cp = np.zeros(kr.N_CP)
    cp[kr.CP_H] = substep
    cp[kr.CP_KC_L] = sc.kc * sc.Lbc
    cp[kr.CP_CC_L] = sc.cc * sc.Lbc
    cp[kr.CP_UMAX] = mo.u_max
    cp[kr.CP_HEAD] = mo.current_headroom
    cp[kr.CP_CE] = mo.Ce
    cp[kr.CP_DCMD] = du[0]
    cp[kr.CP_DUAUG] = du[1]
    cp[kr.CP_VISC_IN_A] = viscous_in_A(system)
    cp[kr.CP_DELTA_LIMIT] = delta_limit
    return ip, cp, kernel_rows(system)


#: Columns of ``tp`` holding the friction coefficients, in the order of :data:`COEFFICIENTS`.
FRICTION_COLUMNS = [kr.TP_INDEX[k] for k in COEFFICIENTS]
#: Keys a friction override may carry: the six parameters, the switch, and the law.
FRICTION_KEYS = (*COEFFICIENTS, "enabled", "model")


def trajectory_params(system: FinActuatorSystem, *, freeplay=None, friction: dict | None = None,
                      base: np.ndarray | None = None) -> np.ndarray:
    """Per-trajectory parameter vector(s) ``tp`` (layout :data:`~flutter_env.sim._kernels.TRAJECTORY_PARAMS`).

    The one path from parameters to the kernels: ``base`` (a ``tp`` or a ``(m, N_TP)``
    stack; default the system's own freeplay and friction) with ``freeplay`` [rad] and
    ``friction`` overrides applied. ``friction`` may give any of ``sigma0 sigma1 sigma2
    Fc Fs Vs enabled`` (numbers or one per trajectory) and ``model`` (a friction law,
    default the system's); the parameters go through the law's map to the bristle-model
    coefficients (:func:`flutter_env.model.friction.model_coefficients`; a projection,
    so values already mapped may serve as ``base``).
    """
    if base is None:
        base = kr.params_vector(system.e, system.friction_coefficients, system.friction_on)
    tp = np.array(base, dtype=float)
    if freeplay is not None:
        e = np.asarray(freeplay, dtype=float)
        if np.any(e < 0) or not np.all(np.isfinite(e)):
            raise ParameterError("freeplay must be >= 0")
        tp[..., kr.TP_FREEPLAY] = e
    if friction:
        unknown = set(friction) - set(FRICTION_KEYS)
        if unknown:
            raise ParameterError(f"unknown friction parameters {sorted(unknown)} (allowed: {FRICTION_KEYS})")
        values = {k: tp[..., col] for k, col in zip(COEFFICIENTS, FRICTION_COLUMNS, strict=True)}
        for k in COEFFICIENTS:
            if k in friction:
                v = np.asarray(friction[k], dtype=float)
                if not np.all(v > 0):
                    raise ParameterError(f"friction {k} must be > 0")
                values[k] = np.broadcast_to(v, tp.shape[:-1])
        coeffs = model_coefficients(str(friction.get("model", system.params.friction.model)), values)
        for k, col in zip(COEFFICIENTS, FRICTION_COLUMNS, strict=True):
            tp[..., col] = coeffs[k]
        if "enabled" in friction:
            tp[..., kr.TP_ENABLED] = (np.asarray(friction["enabled"], dtype=float) != 0).astype(float)
    return tp


# ----------------------------------------------------------------------------- automatic refinement
#: Largest ``ω_b τ`` of a piece ``τ`` (``ω_b = √(σ0/J)``, the bristle-spring frequency of the
#: fin) taken without refinement. Measured at σ0 = 6.5e4, 0.9 V_f (tests/sim/test_table4_accuracy.py):
#: max|Δδ|/max|δ| 17 % at ω_b τ = 0.62, 3.2 % at 0.16, 0.8 % at 0.078, 0.23 % at 0.039;
#: the nominal sheet (σ0 = 300) has 0.042 at the default substep.
REFINE_OMEGA_TAU = 0.05
#: Largest ``D a_S τ`` (``a_S`` the fastest bristle relaxation of the Stribeck region, see
#: :func:`stribeck_relaxation_rate`; ``D = ln(max(F_s, F_c)/min(F_s, F_c))`` the depth of the Stribeck
#: curve as the factor by which ``g``, hence ``z_ss`` and the relaxation rate ``σ0|v|/g``, vary across
#: it) taken without refinement. Measured (1 s releases, tests/sim/test_table4_accuracy.py):
#: F_s = 3.1e-3 (D = 6.0, D a_S h = 3.6) at 0.9 V_f: max|Δδ|/max|δ| 4.4 % at h and h/2, 0.009 % at h/4;
#: the "light" sheet of the envs (F_c, F_s x0.1, D a_S h = 0.58) and the nominal one (0.058) meet
#: the bar at h.
REFINE_RELAX_TAU = 0.9
#: Largest ``σ1 τ/J`` taken without refinement. The bristle damping σ1 is split: ``σ1 δ̇`` inside
#: ``A`` (exact), ``σ1 (ż - δ̇)`` through the friction input (coupled implicitly, one Newton step);
#: in sliding the two nearly cancel and the splitting error grows as ``(σ1 τ/J)²``. Measured at
#: σ1 = 45.2 (top of Table 4), 1200 m/s, model v0, 1 s: max|Δδ|/max|δ| 99 % at σ1 h/J = 1.08 (the
#: default substep), 8 % at 0.27, 0.76 % at 0.135, 0.08 % at 0.067; the nominal sheet has 0.06.
REFINE_DAMP_TAU = 0.1
#: Most refinement levels the policy asks for (at most the matrix levels, :data:`DEFAULT_LEVELS`).
MAX_REFINEMENT = 6


def fin_inertia(system: FinActuatorSystem) -> float:
    """Pitch inertia of the fin about its shaft [kg·m²] (the partner of the bristle spring)."""
    return float(system.fin.mass[-1, -1])


def stribeck_relaxation_rate(sigma0, Fc, Fs, Vs):
    """``a_S = σ0 max_{0 < v <= 2V_s} v/g(v)`` [1/s]: the fastest bristle relaxation where ``g`` varies.

    Beyond ``2V_s`` ``g ≈ F_c`` is flat (``e^{-4} = 2 %``) and the frozen-``v`` bristle
    solution is exact whatever the rate; inside, ``g(v)`` changes within a step. The maximum
    is taken on 64 points of ``(0, 2V_s]`` (``v/g`` is smooth; enough for a step policy).
    Scalars or arrays (one value per trajectory).
    """
    s0, fc, fs, vs = (np.asarray(x, dtype=float)[..., None] for x in (sigma0, Fc, Fs, Vs))
    u = np.linspace(0.0, 2.0, 65)[1:]
    v = vs * u
    rate = s0[..., 0] * np.max(v / (fc + (fs - fc) * np.exp(-u * u)), axis=-1)
    return float(rate) if rate.ndim == 0 else rate


def refinement_levels(sigma0, enabled, substep: float, inertia: float, levels: int, Fc=0.0, Fs=0.0,
                      Vs=0.0, sigma1=0.0) -> np.ndarray:
    """Refinement ``k`` of the automatic substep ``h/2^k``, per trajectory (arrays or scalars).

    The bristle spring σ0 is the one stiff part the kernels treat as an input, not inside
    the exact ``e^{Ah}`` (the fork contact ``k_c L²`` is in ``A``): in stick the fin rings on
    it at ``ω_b = √(σ0/J)`` [rad/s], and the ETD2 step resolves that ringing, and the creep it
    drives, only for ``ω_b τ`` small. In the Stribeck region the bristle relaxes at up to
    ``a_S`` (:func:`stribeck_relaxation_rate`, given ``Fc, Fs, Vs``; skipped where ``Vs = 0``)
    while ``g(v)`` changes within the step, which the frozen-velocity bristle solution misses
    in proportion to the depth ``D = |ln(F_s/F_c)|`` of the curve (the factor by which the
    relaxation rate varies across it). The bristle damping σ1 damps the fin at the rate ``σ1/J`` [1/s], split
    between ``A`` and the friction input (:data:`REFINE_DAMP_TAU`). ``k`` is the smallest with
    ``ω_b h/2^k <= REFINE_OMEGA_TAU``, ``D a_S h/2^k <= REFINE_RELAX_TAU`` and
    ``σ1 h/(J 2^k) <= REFINE_DAMP_TAU``, i.e.
    ``k = max(0, ⌈log2(x/θ)⌉)`` of each ratio; 0 without friction; capped at
    ``min(MAX_REFINEMENT, levels)``.
    """
    s0 = np.asarray(sigma0, dtype=float)
    vs = np.asarray(Vs, dtype=float)
    wt = np.sqrt(s0 / inertia) * substep / REFINE_OMEGA_TAU
    on = vs > 0  # Stribeck criterion given (placeholders 1.0 elsewhere: no division by zero)
    a_s = stribeck_relaxation_rate(s0, np.where(on, Fc, 1.0), np.where(on, Fs, 1.0), np.where(on, vs, 1.0))
    fc, fs = np.asarray(Fc, dtype=float), np.asarray(Fs, dtype=float)
    depth = np.where(on, np.abs(np.log(np.maximum(fs, 1e-300) / np.maximum(fc, 1e-300))), 0.0)
    at = np.where(on, a_s, 0.0) * depth * substep / REFINE_RELAX_TAU
    dt = np.asarray(sigma1, dtype=float) / inertia * substep / REFINE_DAMP_TAU
    k = np.ceil(np.log2(np.maximum(np.maximum(np.maximum(wt, at), dt), 1.0)))
    k = np.minimum(k, min(MAX_REFINEMENT, int(levels)))
    return np.where(np.asarray(enabled, dtype=bool), k, 0.0)


def refinement_level(sigma0: float, enabled: bool, substep: float, inertia: float, levels: int,
                     Fc: float = 0.0, Fs: float = 0.0, Vs: float = 0.0, sigma1: float = 0.0) -> int:
    """:func:`refinement_levels` of one trajectory."""
    return int(refinement_levels(sigma0, enabled, substep, inertia, levels, Fc, Fs, Vs, sigma1))


def set_refinement(tp: np.ndarray, system: FinActuatorSystem, substep: float, levels: int) -> np.ndarray:
    """Write :func:`refinement_levels` into ``tp[TP_REF]`` (one vector or rows of many); returns ``tp``."""
    rows = tp.reshape(-1, kr.N_TP)
    rows[:, kr.TP_REF] = refinement_levels(rows[:, kr.TP_SIGMA0], rows[:, kr.TP_ENABLED] != 0, substep,
                                           fin_inertia(system), levels, rows[:, kr.TP_FC], rows[:, kr.TP_FS],
                                           rows[:, kr.TP_VS], rows[:, kr.TP_SIGMA1])
    return tp


def init_bookkeeping(x: np.ndarray, params: np.ndarray, sizes: np.ndarray, consts: np.ndarray,
                     rows: np.ndarray, cmd: float = 0.0, u_aug: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Float and int bookkeeping ``(floats, ints)`` of a trajectory starting at full state ``x``.

    ``params`` its trajectory parameters, ``sizes``/``consts``/``rows`` the kernel constants
    (:func:`kernel_constants`); ``cmd``/``u_aug`` set the initial saturation mode.
    """
    floats = np.zeros(kr.N_FS)
    ints = np.zeros(kr.N_IS, dtype=np.int64)
    _init_row(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(params, dtype=float), sizes, consts,
              rows, float(cmd), float(u_aug), floats, ints)
    return floats, ints


@njit(cache=True)
def _init_row(x, params, sizes, consts, rows, cmd: float, u_aug: float, floats, ints) -> None:
    """:func:`init_bookkeeping` into ``floats``/``ints`` (the dot products are BLAS's, as NumPy's ``@``)."""
    n = sizes[kr.IP_N]
    floats[:] = 0.0
    ints[:] = 0
    floats[kr.FS_TB] = kr.bristle_input(x[n], x[sizes[kr.IP_IV]], params, consts[kr.CP_VISC_IN_A])
    floats[kr.FS_U] = np.dot(rows[3], x[:n])
    floats[kr.FS_TDIV] = np.nan
    ints[kr.IS_R] = initial_regime(np.dot(rows[2], x[:n]), params[kr.TP_FREEPLAY])
    u = floats[kr.FS_U] + consts[kr.CP_DCMD] * cmd + consts[kr.CP_DUAUG] * u_aug
    ints[kr.IS_M] = saturation_mode(u, x[sizes[kr.IP_IW0]], consts[kr.CP_UMAX], consts[kr.CP_HEAD],
                                    consts[kr.CP_CE])


@njit(cache=True)
def init_bookkeeping_rows(idx, X, TP, sizes, consts, rows, cmds, u_augs, FS, IS) -> None:
    """:func:`init_bookkeeping` of batch rows ``idx`` (``cmds[j]``, ``u_augs[j]`` those of row ``idx[j]``)."""
    for j in range(idx.size):
        i = idx[j]
        _init_row(X[i], TP[i], sizes, consts, rows, cmds[j], u_augs[j], FS[i], IS[i])


def substeps_per_control(control_dt: float, substep: float) -> int:
    """Whole number of substeps in one control step (error if ``control_dt/substep`` is not whole)."""
    m = round(control_dt / substep)
    if m < 1 or abs(m * substep - control_dt) > 1e-9 * control_dt:
        raise ParameterError(f"control_dt ({control_dt}) must be a whole multiple of substep ({substep})")
    return int(m)


# ----------------------------------------------------------------------------- one trajectory
class FastStepper:
    """One trajectory advanced control step by control step (for a Gymnasium env).

    ``reset(x0 | delta0)`` then ``step(n_substeps, cmd, u_aug, T_ext)`` repeatedly; one
    compiled call per step (~2.5 µs for a 1 ms control step, Python call included).
    :meth:`set_speed` switches the flight speed (matrix sets cached per system, so a
    speed seen before costs nothing), :meth:`set_params` the freeplay and LuGre values
    (``tp``, the vector of :func:`trajectory_params`, may also be assigned directly);
    call :meth:`reset` after either.
    """

    def __init__(self, system: FinActuatorSystem, speed: float, substep: float = DEFAULT_SUBSTEP, *,
                 levels: int = DEFAULT_LEVELS, delta_limit: float = math.radians(10.0),
                 freeplay: float | None = None, friction: dict | None = None, auto_refine: bool = True):
        self.system = system
        self.substep = float(substep)
        self.auto_refine = bool(auto_refine)  # False: pieces = substeps (step-halving studies)
        self.sets = matrix_sets(system, self.substep, levels)
        self.ip, self.cp, self.rows = kernel_constants(system, self.substep, levels, delta_limit)
        self.tp = trajectory_params(system, freeplay=freeplay, friction=friction)
        self.n = system.layout.n_lin
        self._scr = np.empty((6, max(self.n + kr.NXI, n_out(self.n))))  # kernel scratch
        self._norec = np.empty((0, self.n + 1))
        self.set_speed(speed)
        self.reset()

    @property
    def tp(self) -> np.ndarray:
        """Per-trajectory parameters (:func:`trajectory_params`); assigning one sets its refinement."""
        return self._tp

    @tp.setter
    def tp(self, value: np.ndarray) -> None:
        levels = int(self.ip[kr.IP_K]) if self.auto_refine else 0
        self._tp = set_refinement(np.array(value, dtype=float), self.system, self.substep, levels)

    @property
    def refinement(self) -> int:
        """Automatic refinement ``k``: the substep is taken as ``2^k`` pieces (:func:`refinement_level`)."""
        return int(self._tp[kr.TP_REF])

    @property
    def effective_substep(self) -> float:
        """Integration step actually taken [s]: ``substep / 2^refinement``."""
        return self.substep / (1 << self.refinement)

    def set_speed(self, speed: float) -> None:
        """Flight speed [m/s] for the following steps (takes effect immediately)."""
        self.speed = float(speed)
        s = self.sets.slot(self.speed)  # may grow the store: index it afterwards
        self.matrices = self.sets.mat[s]  # the current speed's matrix set (what the kernel takes)

    def set_params(self, freeplay: float | None = None, friction: dict | None = None) -> None:
        """Freeplay half-width [rad] and LuGre overrides (see :func:`trajectory_params`)."""
        self.tp = trajectory_params(self.system, freeplay=freeplay, friction=friction)

    def reset(self, x0: np.ndarray | None = None, delta0: float = 0.0, cmd: float = 0.0,
              u_aug: float = 0.0) -> np.ndarray:
        """Start from full state ``x0`` or from release at ``delta0`` [rad]; returns the state."""
        self.x = (self.system.initial_state(delta0) if x0 is None else np.array(x0, dtype=float)).copy()
        if self.x.shape != (self.n + 1,):
            raise ParameterError(f"x0 must have {self.n + 1} entries")
        self.fs, self.is_ = init_bookkeeping(self.x, self.tp, self.ip, self.cp, self.rows, cmd, u_aug)
        return self.x

    @property
    def t(self) -> float:
        """Time since reset [s]."""
        return float(self.fs[kr.FS_T])

    @property
    def diverged(self) -> bool:
        """True once |δ| passed ``delta_limit`` or the state turned non-finite (steps then do nothing)."""
        return bool(self.is_[kr.IS_DIV])

    @property
    def t_diverged(self) -> float | None:
        """Time of divergence [s] (interpolated within the substep), or None."""
        return float(self.fs[kr.FS_TDIV]) if self.diverged else None

    @property
    def n_events(self) -> int:
        """Located switches (freeplay + voltage saturation) since reset."""
        return int(self.is_[kr.IS_NFP] + self.is_[kr.IS_NSAT])

    @property
    def regime(self) -> int:
        """Freeplay regime: +1, -1 in contact, 0 in the gap."""
        return int(self.is_[kr.IS_R])

    def step(self, n_substeps: int, cmd: float = 0.0, u_aug: float = 0.0, T_ext: float = 0.0
             ) -> tuple[np.ndarray, dict]:
        """Advance ``n_substeps`` substeps with ``cmd`` [rad], ``u_aug`` [V], ``T_ext`` [N·m] held.

        Returns ``(state, info)``; ``state`` is the stepper's own array (copy it to keep
        it), ``info`` has ``t``, ``diverged``, ``t_diverged``, ``n_events`` (located switches
        so far), ``regime`` (freeplay) and ``sat_mode``.
        """
        kr.advance(self.matrices, self.rows, self.x, self.fs, self.is_, self.tp, float(cmd), float(u_aug),
                   float(T_ext), int(n_substeps), self.ip, self.cp, self._scr, self._norec, 1)
        div = bool(self.is_[kr.IS_DIV])
        return self.x, {"t": float(self.fs[kr.FS_T]), "diverged": div,
                        "t_diverged": float(self.fs[kr.FS_TDIV]) if div else None,
                        "n_events": int(self.is_[kr.IS_NFP] + self.is_[kr.IS_NSAT]),
                        "regime": int(self.is_[kr.IS_R]), "sat_mode": int(self.is_[kr.IS_M])}


def _held(value, n_ctrl: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n_ctrl, float(arr))
    if arr.shape != (n_ctrl,):
        raise ParameterError(f"{name} must be a scalar or have one value per control step ({n_ctrl})")
    return np.ascontiguousarray(arr)


def signals(system: FinActuatorSystem, states: np.ndarray, cmd: np.ndarray, u_aug: np.ndarray,
            tp: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Derived signals of recorded states, as :func:`flutter_env.sim.reference.output_signals`.

    Vectorised (the reference's version loops over rows in Python, which would
    dominate a fast run) and aware of per-trajectory LuGre overrides ``tp``.
    """
    idx = system.idx
    mo = system.params.motor
    cu, du = system.u_cmd_row
    nl = system.layout.n_lin
    u_cmd = states[:, :nl] @ cu + du[0] * cmd + du[1] * u_aug
    volt = terminal_voltage(np.ascontiguousarray(u_cmd), np.ascontiguousarray(states[:, idx["omega0"]]),
                            mo.u_max, mo.current_headroom, mo.Ce)
    v = states[:, idx["delta_dot"]]
    tp = trajectory_params(system) if tp is None else tp
    tf = friction_torques(states[:, -1], v, tp)
    return {"delta": states[:, idx["delta"]], "delta_dot": v, "current": states[:, idx["i"]],
            "voltage": volt, "friction_torque": tf, "friction_power": tf * v}


def friction_torques(z: np.ndarray, v: np.ndarray, tp: np.ndarray) -> np.ndarray:
    """Friction torque ``T_f`` [N·m] (Eq. 13) at bristle states ``z`` and rates ``v``, 0 where switched off.

    ``tp`` is one parameter vector or one row per entry of ``z``, ``v``.
    """
    z = np.ascontiguousarray(z, dtype=float).reshape(-1)
    v = np.ascontiguousarray(v, dtype=float).reshape(-1)
    return kr.friction_torques(z, v, np.ascontiguousarray(np.atleast_2d(tp), dtype=float))


def simulate_fast(system: FinActuatorSystem, speed: float, duration: float, delta0: float = 0.0, *,
                  cmd: float | np.ndarray = 0.0, u_aug: float | np.ndarray = 0.0,
                  t_ext: float | np.ndarray = 0.0, substep: float = DEFAULT_SUBSTEP,
                  control_dt: float = 1e-3, delta_limit: float = math.radians(10.0),
                  x0: np.ndarray | None = None, record_every: int = 1, levels: int = DEFAULT_LEVELS,
                  freeplay: float | None = None, friction: dict | None = None,
                  auto_refine: bool = True) -> Trajectory:
    """Fast counterpart of :func:`~flutter_env.sim.reference.simulate_reference`.

    Integrates from release at ``delta0`` [rad] (or full state ``x0``) for
    ``duration`` [s] (rounded up to whole substeps). ``cmd`` [rad], ``u_aug`` [V] and
    ``t_ext`` [N·m] are scalars or one value per control step ``control_dt`` (the
    last one may be partial), held over it. States are recorded every ``record_every`` substeps (from t = 0).
    ``freeplay`` [rad] and ``friction`` (LuGre overrides) replace the system's values
    without rebuilding it. ``n_events`` counts the located switches (freeplay and
    voltage saturation; ``info`` splits them). The substep is refined automatically
    where the friction sheet needs it (:func:`refinement_level`; ``info["refinement"]``,
    ``info["effective_substep"]``) unless ``auto_refine`` is False.
    ``friction_work`` is the friction sheet's work as the integrator applied it
    (:func:`flutter_env.sim._kernels.friction_work`).
    """
    t0 = time.perf_counter()
    if duration <= 0:
        raise ParameterError(f"duration must be positive (got {duration})")
    n_sub = substeps_per_control(control_dt, substep)
    n_total = int(math.ceil(duration / substep - 1e-9))
    n_ctrl = -(-n_total // n_sub)
    st = FastStepper(system, speed, substep, levels=levels, delta_limit=delta_limit, freeplay=freeplay,
                     friction=friction, auto_refine=auto_refine)
    c, ua, te = _held(cmd, n_ctrl, "cmd"), _held(u_aug, n_ctrl, "u_aug"), _held(t_ext, n_ctrl, "t_ext")
    st.reset(x0, delta0, float(c[0]), float(ua[0]))
    rec_every = max(1, int(record_every))
    n_rec = 1 + n_total // rec_every
    rec = np.empty((n_rec, st.n + 2))  # the state, then the friction work [J] (kr.friction_work)
    tk = time.perf_counter()
    nrec = kr.run_single(st.matrices, st.rows, st.x, st.fs, st.is_, st.tp, c, ua, te, n_sub, n_total, st.ip,
                         st.cp, rec_every, rec)
    kernel_time = time.perf_counter() - tk
    work = rec[:nrec, st.n + 1].copy()
    rec = rec[:nrec, :st.n + 1]
    dt_rec = rec_every * st.substep
    t = np.arange(nrec) * dt_rec
    ctrl = np.minimum((t / control_dt + 1e-9).astype(np.int64), n_ctrl - 1)
    sig = signals(system, rec, c[ctrl], ua[ctrl], st.tp)
    div = st.diverged
    n_ev = int(st.is_[kr.IS_NFP] + st.is_[kr.IS_NSAT])
    return Trajectory(t=t, states=rec, diverged=div, t_diverged=float(st.fs[kr.FS_TDIV]) if div else None,
                      n_events=n_ev, wall_time=time.perf_counter() - t0,
                      info={"method": "fast", "substep": st.substep, "levels": int(st.ip[kr.IP_K]),
                            "refinement": st.refinement, "effective_substep": st.effective_substep,
                            "speed": float(speed), "freeplay_switches": int(st.is_[kr.IS_NFP]),
                            "saturation_switches": int(st.is_[kr.IS_NSAT]), "kernel_time": kernel_time},
                      friction_work=work, **sig)
