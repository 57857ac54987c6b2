"""Compiled (numba) kernels of the fast integrator; see :mod:`flutter_env.sim.fast` for the method.

Everything works on flat arrays so that one trajectory and a batch run the very same
code (:func:`advance`): batched results equal single-trajectory results bit for bit.
The helpers called every substep take scalars only: a numba call with array
arguments pays atomic reference counting, which would cost more than the arithmetic.

Modes. The linear part depends on the freeplay regime ``r`` (+1, 0 gap, -1) through
``c = |r|`` (contact or not; ±1 differ by the affine offset ``k_c L e r`` only, fed
through the ``dF`` input), and on the voltage-saturation mode ``m`` (the reference's
modes): 0 linear, ±1 at the supply limit ``u_m = ±u_max``, ±2 at the current limit
``u_m = C_e ω0 ± (R+K_i) i_max``. In a saturated mode the clip is linear,
``du = u_cmd - bound = g_q·x + d·u - b_m`` with ``q = |m|``: ``g_q`` and ``d`` are
folded into ``A_q, B_q`` and the constant ``-b_m`` is the value of the ``du`` input.

Array conventions (``n`` = size of the linear state, ``K`` = bisection levels):

* ``MAT[c, q, k, j, i] = M[i, j]`` with ``M = [Φ | Γ0 | Γ1]`` over ``τ = h/2^k``:
  ``Φ = e^{A τ}``, ``Γ0 = ∫_0^τ e^{A(τ-s)} ds B`` for the six inputs :data:`U_NAMES`,
  ``Γ1 = ∫_0^τ e^{A(τ-s)} (s/τ) ds B`` (unit ramp) for ``T_b`` and ``dF``. Rows
  ``0..n-1`` give the next state, row ``n`` the freeplay switching function
  ``s = switch_row·x`` and row ``n+1`` the PID part ``u_lin = c_u·x`` of the voltage
  command at the piece end (so mode checks cost nothing); rows are padded with
  zeros to ``NO`` (a multiple of 4). Stored transposed so that ``M ξ = Σ_j M[:, j] ξ_j``
  runs over contiguous memory (the axpy form vectorises without re-associating sums);
* ``ξ = (x, cmd, u_aug, T_ext, T_b, dF + k_c L e r, -b_m, ΔT_b/2^k, ΔdF/2^k)``;
* ``rows[0]`` the fork force of the gap, ``rows[1]`` of contact, per unit state
  (``F = rows[c]·x + c k_c L e r``): their difference gives the force jump at a corner;
  ``rows[2]`` the switching row, ``rows[3]`` the PID row ``c_u``.

One substep of length ``h`` from ``x_n`` (ETD2, Cox & Matthews 2002)::

    x*      = Φ x_n + Γ0 u_n                            predictor, inputs frozen
    x_{n+1} = x* + Γ0_T (c0 - T_n) + Γ1_T c1 + Γ1_F (dF(x*) - dF_n)

with the friction input ``c0 + c1 s/h`` from the bristle solution
(:func:`bristle_moments`) solved implicitly for the end velocity and the mean velocity
(displacement over ``h``; :func:`implicit_friction`). A mode change
inside the step (predictor or corrector) sends the step to :func:`located_advance`.
"""

from __future__ import annotations

import math
import os

# libgomp (numba's OpenMP threading layer) spin-waits between parallel regions by default;
# on a machine whose cores are shared with other work that made the 2-thread batch 8x
# slower than one thread (measured: 0.15 against 1.2 M steps/s). Passive waiting costs
# little at the batch sizes used here. Set only when the user has not chosen, and only
# effective if the OpenMP runtime has not started yet.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
from numba import config, njit, prange  # noqa: E402

from flutter_env.model.friction import (  # noqa: E402
    COEFFICIENTS,
    bristle_rate_of,
    bristle_solution,
    exp_integrals,
    friction_torque_of,
    stribeck_level_slope,
)
from flutter_env.model.jit import FASTMATH, NO_REFCOUNTS, parallel_and_serial  # noqa: E402
from flutter_env.model.motor import mode_bound, saturation_mode  # noqa: E402
from flutter_env.model.screw_fork import NO_CHANGE, regime_change, tan_correction  # noqa: E402

#: Inputs of the discretised maps, in the order of the Γ0 columns.
U_NAMES = ("cmd", "u_aug", "T_ext", "T_bristle", "dF", "du")
#: Entries of ξ after the state: 6 inputs and 2 ramp slopes (T_b, dF).
NXI = 8

# ---- integer constants ``sizes``: linear state size, output rows, positions of δ, δ̇ and ω0 in the state,
#      bisection levels, tan δ_e correction on (1/0)
IP_N, IP_NO, IP_ID, IP_IV, IP_IW0, IP_K, IP_TAN = range(7)
N_IP = 7
# ---- float constants ``consts``: substep [s], k_c L_bc, u_max, current headroom (R+K_i) i_max, C_e,
#      PID gains of cmd and u_aug in u_cmd, viscous coefficient inside A, |δ| limit, c_c L_bc
CP_H, CP_KC_L, CP_UMAX, CP_HEAD, CP_CE, CP_DCMD, CP_DUAUG, CP_VISC_IN_A, CP_DELTA_LIMIT, CP_CC_L = range(10)
N_CP = 10
# ---- per-trajectory parameters ``params``: the one name -> index map of what a trajectory carries:
#: freeplay half-width e [rad], the friction law's bristle-model coefficients, friction switch (1/0),
#: substep refinement level ``k_ref`` (stored as a float: every substep ``h`` is taken as ``2^k_ref``
#: pieces ``h/2^k_ref``, the matrices of level ``k_ref``; chosen by
#: :func:`flutter_env.sim.fast.refinement_level` from the trajectory's friction coefficients).
TRAJECTORY_PARAMS = ("freeplay", *COEFFICIENTS, "enabled", "refinement")
TP_INDEX = {name: k for k, name in enumerate(TRAJECTORY_PARAMS)}
TP_FREEPLAY = TP_INDEX["freeplay"]
TP_SIGMA0, TP_SIGMA1, TP_SIGMA2 = TP_INDEX["sigma0"], TP_INDEX["sigma1"], TP_INDEX["sigma2"]
TP_FC, TP_FS, TP_VS = TP_INDEX["Fc"], TP_INDEX["Fs"], TP_INDEX["Vs"]
TP_ENABLED = TP_INDEX["enabled"]
TP_REF = TP_INDEX["refinement"]
N_TP = len(TRAJECTORY_PARAMS)


def params_vector(freeplay: float, coefficients: dict[str, float], enabled: bool) -> np.ndarray:
    """One trajectory's ``params`` in the layout of :data:`TRAJECTORY_PARAMS` (refinement 0)."""
    out = np.zeros(N_TP)
    out[TP_FREEPLAY] = freeplay
    for name in COEFFICIENTS:
        out[TP_INDEX[name]] = coefficients[name]
    out[TP_ENABLED] = 1.0 if enabled else 0.0
    return out

# ---- per-trajectory float state ``floats``: friction input, PID part of u_cmd, time, divergence time
FS_TB, FS_U, FS_T, FS_TDIV = range(4)
#: Work done by the friction sheet since reset [J] (:func:`friction_work`), recorded as column n+1.
FS_EW = 4
N_FS = 5
# ---- per-trajectory int state ``ints``
IS_R, IS_M, IS_DIV, IS_NFP, IS_NSAT, IS_NSTEP, IS_RCNT, IS_RROW = range(8)
N_IS = 8

_FM = FASTMATH
#: Newton correction (relative to the velocity) beyond which the friction solve iterates.
NEWTON_LINEAR = 0.05
NEWTON_MAX = 12


# ----------------------------------------------------------------------------- model pieces (scalars)
@njit(cache=True, fastmath=_FM)
def du_value(m: int, umax: float, head: float) -> float:
    """The ``du`` input of saturation mode ``m``: minus the bound's constant part [V] (its value at ω = 0)."""
    return -mode_bound(m, 0.0, umax, head, 0.0)


@njit(cache=True, fastmath=_FM)
def bristle_input(z: float, v: float, params, visc_in_A: float) -> float:
    """``T_bristle`` input value at a state: ``σ0 z + σ1 ż + σ2 v - σ2_A v`` (σ2_A: inside ``A``)."""
    visc_rest = params[TP_SIGMA2] * params[TP_ENABLED] - visc_in_A
    if params[TP_ENABLED] == 0.0:
        return visc_rest * v
    return friction_torque_of(z, v, params[TP_SIGMA0], params[TP_SIGMA1], visc_rest, params[TP_FC],
                              params[TP_FS], params[TP_VS])


@njit(cache=True, fastmath=_FM)
def friction_torque(z: float, v: float, P, b: int) -> float:
    """Friction torque ``T_f`` [N·m] (Eq. 13) of trajectory ``b`` (its parameters ``P[b]``); 0 if off.

    Indexed by row rather than given a row view: a view costs a reference count on ``P``,
    which in a parallel loop over trajectories both threads update.
    """
    if P[b, TP_ENABLED] == 0.0:
        return 0.0
    return friction_torque_of(z, v, P[b, TP_SIGMA0], P[b, TP_SIGMA1], P[b, TP_SIGMA2], P[b, TP_FC],
                              P[b, TP_FS], P[b, TP_VS])


@njit(cache=True, fastmath=_FM)
def friction_torques(z, v, params):
    """:func:`friction_torque` of each row.

    ``z``, ``v`` (N,) bristle states and fin rates; ``params`` (N, N_TP), or (1, N_TP)
    shared by all rows. One compiled loop over the scalar form (no array specialisation).
    """
    out = np.empty(z.shape[0])
    shared = params.shape[0] == 1
    for i in range(z.shape[0]):
        out[i] = friction_torque(z[i], v[i], params, 0 if shared else i)
    return out


@njit(cache=True, fastmath=_FM)
def profile_velocity(v0: float, v1: float, vm: float, u: float) -> float:
    """The fin rate over a piece at ``u = s/h``: the quadratic through ``v0``, ``v1`` with mean ``vm``.

    ``δ̇(u) = v0 + (v1 - v0) u + 6 β u (1 - u)``, ``β = vm - (v0 + v1)/2``: the velocity
    profile whose integral is the piece's displacement ``h vm`` exactly (the one
    :func:`friction_work` integrates the work on).
    """
    return v0 + (v1 - v0) * u + 6.0 * (vm - 0.5 * (v0 + v1)) * u * (1.0 - u)


@njit(cache=True, fastmath=_FM)
def _profile_mean(v0: float, v1: float, vm: float, ua: float, ub: float) -> float:
    """Mean of :func:`profile_velocity` over ``[ua, ub]``."""
    b = vm - 0.5 * (v0 + v1)
    mid = 0.5 * (ua + ub)
    return v0 + (v1 - v0) * mid + 6.0 * b * (mid - (ua * ua + ua * ub + ub * ub) / 3.0)


@njit(cache=True, fastmath=_FM)
def _profile_roots(v0: float, v1: float, vm: float):
    """Velocity reversals of :func:`profile_velocity` inside ``(0, 1)``: ``(count, u1, u2)``, ``u1 < u2``."""
    a2 = -6.0 * (vm - 0.5 * (v0 + v1))
    a1 = v1 - v0 - a2
    r1 = r2 = 2.0
    if abs(a2) <= 1e-9 * (abs(a1) + abs(v0)):
        if a1 != 0.0:
            r1 = -v0 / a1
    else:
        disc = a1 * a1 - 4.0 * a2 * v0
        if disc > 0.0:
            sq = math.sqrt(disc)
            qq = -0.5 * (a1 + (sq if a1 >= 0.0 else -sq))
            r1 = qq / a2
            r2 = v0 / qq if qq != 0.0 else 2.0
    in1 = 0.0 < r1 < 1.0
    in2 = 0.0 < r2 < 1.0
    if in1 and in2:
        return 2, min(r1, r2), max(r1, r2)
    if in1:
        return 1, r1, 2.0
    if in2:
        return 1, r2, 2.0
    return 0, 2.0, 2.0


@njit(cache=True, fastmath=_FM)
def bristle_moments(z: float, v0: float, v1: float, h: float, s0: float, s1: float, visc_rest: float,
                    fc: float, fs: float, vs: float, vm: float):
    """Bristle state at the step end and the friction input over the step, by moments.

    The fin rate is the quadratic :func:`profile_velocity` through the end velocities
    ``v0, v1`` with the step's mean velocity ``vm`` (displacement ``h vm``). Eq. (13) is
    solved exactly with ``v`` frozen at the profile's mean over each part: the two halves
    of the step without a reversal (frozen at ``vm ∓ (v1 - v0)/4``), else the step is split
    at each reversal (the kinks of ``|v|``) and each side halved. (Halves: the frozen-velocity
    error of a bristle that relaxes while the fin slides, ``-σ1 σ0|v| z/g`` with ``|v|`` moving
    within the step, falls fourfold; measured at σ0 = 10.23 (Table 4 minimum), 1.1 V_f:
    max|Δδ|/max|δ| 1.35 % with one part, 0.1 % with four.) Each part's frozen velocity has the part's
    exact displacement, so in stick ``Δz`` is the fin's displacement and ``σ1 ż`` the mean
    of ``σ1 δ̇``, exactly as the viscous ``σ_A δ̇`` inside ``A`` integrates it: the two large
    ``σ1`` terms (``σ1 δ̇`` in ``A``, ``σ1 (ż - δ̇)`` in the input) then cancel in the mean
    instead of leaving ``σ1 (∫δ̇ - h (v0 + v1)/2)``, a damping error ``∝ σ1 (ωh)²`` that
    accumulates over a growing oscillation near flutter (measured: 1.1-1.3 % at V_f on five
    Table 4 corners; σ1 = 45.2 at 1200 m/s lost its frequency).
    The input ``T(s) = σ0 z + σ1 ż + visc_rest v`` (``visc_rest = σ2 - σ_A``) enters the
    corrector as the straight line ``c0 + c1 s/h`` with the same mean and first moment
    (``∫ż = Δz`` and ``∫sż = h z(h) - ∫z`` exactly).
    Returns ``(z(h), T(h), c0, c1)``; ``T(h)`` uses ``ż`` of Eq. (13) at the end.
    """
    nr, u1, u2 = _profile_roots(v0, v1, vm)
    zc = z
    iz = 0.0
    isz = 0.0
    if nr == 0:
        q = 0.25 * (v1 - v0)
        za, ja, sa = bristle_solution(z, vm - q, 0.5 * h, s0, fc, fs, vs)
        zc, jb, sb = bristle_solution(za, vm + q, 0.5 * h, s0, fc, fs, vs)
        iz = ja + jb
        isz = sa + sb + 0.5 * h * jb
    else:
        # parts: [0, u1/2, u1, (u1+e)/2, e, ...] with e = u2 (two reversals) or 1
        ua = 0.0
        for q in range(2 * (nr + 1)):
            side = q // 2
            lo = 0.0 if side == 0 else (u1 if side == 1 else u2)
            hi = u1 if side == 0 else ((u2 if nr == 2 else 1.0) if side == 1 else 1.0)
            ub = 0.5 * (lo + hi) if q % 2 == 0 else hi
            L = (ub - ua) * h
            zn, jz, jsz = bristle_solution(zc, _profile_mean(v0, v1, vm, ua, ub), L, s0, fc, fs, vs)
            iz += jz
            isz += jsz + ua * h * jz
            zc = zn
            ua = ub
    m0 = (s0 * iz + s1 * (zc - z)) / h + visc_rest * vm
    m1 = (s0 * isz + s1 * (h * zc - iz)) / (h * h) + visc_rest * ((v1 - v0) / 12.0 + 0.5 * vm)
    return (zc, friction_torque_of(zc, v1, s0, s1, visc_rest, fc, fs, vs), 4.0 * m0 - 6.0 * m1,
            12.0 * m1 - 6.0 * m0)


@njit(cache=True, fastmath=_FM)
def _exp_integrals_d(y: float):
    """``(r2, dψ2/dy)`` with ``r2 = ∫_0^1 w² e^{-yw} dw`` (derivatives of :func:`friction.exp_integrals`).

    ``dφ1/dy = -ψ1``, ``dφ2/dy = r2 - ψ1``, ``dψ1/dy = -r2``, ``dψ2/dy = (r2 - ψ2)/y``.
    """
    if y < 0.05:
        r2 = 1 / 3 + y * (-1 / 4 + y * (1 / 10 + y * (-1 / 36 + y * (1 / 168 + y * (-1 / 960 + y * (
            1 / 6480 + y * (-1 / 50400)))))))
        q2d = -1 / 8 + y * (1 / 15 + y * (-1 / 48 + y * (1 / 210 + y * (-1 / 1152 + y * (1 / 7560 + y * (
            -1 / 57600 + y * (1 / 498960)))))))
        return r2, q2d
    E = math.exp(-y)
    r2 = (2.0 - E * (y * y + 2.0 * y + 2.0)) / (y * y * y)
    q1 = (1.0 - E * (1.0 + y)) / (y * y)
    q2 = (0.5 - q1) / y
    return r2, (r2 - q2) / y


@njit(cache=True, fastmath=_FM)
def _bristle_piece_du(z: float, u: float, L: float, s0: float, fc: float, fs: float, vs: float):
    """:func:`friction.bristle_solution` over ``L`` at frozen ``u`` with its partials wrt ``z`` and ``u``.

    Returns ``(z(L), ∫z, ∫s z ds, E, ∂z(L)/∂u, ∂∫z/∂u, ∂∫sz/∂u, L φ1, L² ψ1)``; the partials wrt
    the initial ``z`` are ``E``, ``L φ1`` and ``L² ψ1`` (chain rule through ``y = σ0|u|L/g(u)``,
    see :func:`_exp_integrals_d`).
    """
    if u != 0.0:
        sg = 1.0 if u > 0.0 else -1.0
        g, gp = stribeck_level_slope(u, fc, fs, vs)
        y = s0 * abs(u) * L / g
        yp = s0 * L * (sg * g - abs(u) * gp) / (g * g)
    else:
        y = 0.0
        yp = 0.0
    E, p1, p2, q1, q2 = exp_integrals(y)
    r2, q2d = _exp_integrals_d(y)
    zl = z * E + u * L * p1
    zlp = -z * E * yp + L * p1 - u * L * q1 * yp
    iz = z * L * p1 + u * L * L * p2
    izp = -z * L * q1 * yp + L * L * p2 + u * L * L * (r2 - q1) * yp
    isz = z * L * L * q1 + u * L * L * L * q2
    iszp = -z * L * L * r2 * yp + L * L * L * q2 + u * L * L * L * q2d * yp
    return zl, iz, isz, E, zlp, izp, iszp, L * p1, L * L * q1


@njit(cache=True, fastmath=_FM)
def bristle_moments_dv(z: float, v0: float, v1: float, h: float, s0: float, s1: float, visc_rest: float,
                       fc: float, fs: float, vs: float, vm: float):
    """:func:`bristle_moments` without a velocity reversal, with its partial derivatives.

    The two halves are frozen at ``u1 = vm - (v1 - v0)/4`` and ``u2 = vm + (v1 - v0)/4``, so
    ``∂/∂vm = ∂/∂u1 + ∂/∂u2`` and ``∂/∂v1 = (∂/∂u2 - ∂/∂u1)/4``; ``v1`` enters also through the
    viscous first moment and ``T(h)``. Returns ``(z(h), T(h), c0, c1, ∂z/∂v1, ∂z/∂vm, ∂T/∂v1,
    ∂T/∂vm, ∂c0/∂v1, ∂c0/∂vm, ∂c1/∂v1, ∂c1/∂vm)``.
    """
    q = 0.25 * (v1 - v0)
    L = 0.5 * h
    za, ja, sa, _, za1, ja1, sa1, _, _ = _bristle_piece_du(z, vm - q, L, s0, fc, fs, vs)
    zh, jb, sb, eb, zb2, jb2, sb2, jbz, sbz = _bristle_piece_du(za, vm + q, L, s0, fc, fs, vs)
    iz = ja + jb
    isz = sa + sb + L * jb
    # partials wrt u1 (through za) and u2
    zh1, zh2 = eb * za1, zb2
    iz1, iz2 = ja1 + jbz * za1, jb2
    isz1, isz2 = sa1 + (sbz + L * jbz) * za1, sb2 + L * jb2
    zhm, zhv = zh1 + zh2, 0.25 * (zh2 - zh1)
    izm, izv = iz1 + iz2, 0.25 * (iz2 - iz1)
    iszm, iszv = isz1 + isz2, 0.25 * (isz2 - isz1)
    m0 = (s0 * iz + s1 * (zh - z)) / h + visc_rest * vm
    m0m = (s0 * izm + s1 * zhm) / h + visc_rest
    m0v = (s0 * izv + s1 * zhv) / h
    m1 = (s0 * isz + s1 * (h * zh - iz)) / (h * h) + visc_rest * ((v1 - v0) / 12.0 + 0.5 * vm)
    m1m = (s0 * iszm + s1 * (h * zhm - izm)) / (h * h) + 0.5 * visc_rest
    m1v = (s0 * iszv + s1 * (h * zhv - izv)) / (h * h) + visc_rest / 12.0
    g1, g1p = stribeck_level_slope(v1, fc, fs, vs)
    a1 = abs(v1)
    sg1 = 0.0 if v1 == 0.0 else (1.0 if v1 > 0.0 else -1.0)
    zd = bristle_rate_of(zh, v1, s0, fc, fs, vs)
    zd_v = 1.0 - s0 * zh * (sg1 * g1 - a1 * g1p) / (g1 * g1)
    tz = s0 + s1 * (-s0 * a1 / g1)  # ∂T/∂z(h)
    return (zh, s0 * zh + s1 * zd + visc_rest * v1, 4.0 * m0 - 6.0 * m1, 12.0 * m1 - 6.0 * m0,
            zhv, zhm, s1 * zd_v + visc_rest + tz * zhv, tz * zhm,
            4.0 * m0v - 6.0 * m1v, 4.0 * m0m - 6.0 * m1m, 12.0 * m1v - 6.0 * m0v, 12.0 * m1m - 6.0 * m0m)


@njit(cache=True, fastmath=_FM)
def friction_work(c0: float, c1: float, vm: float, wm: float, v0: float, v1: float, dd: float, h: float,
                  visc_rest: float, visc_in_A: float) -> float:
    """Work [J] of the LuGre torque on the fin over a piece ``h`` of the integrated motion.

    (``d2 = visc_rest``, ``σ_A = visc_in_A`` below.)

    ``c0 + c1 u`` (``u = s/h``) is the friction input of the piece, ``σ0 z + σ1 ż + d2 v`` with
    the exact mean and first moment of the bristle solution (:func:`bristle_moments`,
    evaluated for the end velocity ``vm`` and mean velocity ``wm``; its ``d2 v`` part is the
    line ``d2 (wm - (vm - v0)/2) + d2 (vm - v0) u`` exactly), ``d2 = σ2 - σ_A`` and ``σ_A δ̇``
    the viscous part inside ``A``. The torque ``T_f = σ0 z + σ1 ż + σ2 v`` is taken as the
    bristle part ``b0 + b1 u`` (``b0 = c0 - d2 (wm - (vm - v0)/2)``, ``b1 = c1 - d2 (vm - v0)``)
    plus ``(d2 + σ_A) v``, so that the two large ``σ1 v`` terms (in ``A`` and in the input)
    cancel exactly instead of through two representations of ``v``. ``δ̇`` is the quadratic
    through the end velocities ``v0, v1`` with the piece's exact displacement ``dd = ∫δ̇ ds``:
    ``δ̇ = v0 + (v1 - v0) u + 6 β u (1 - u)``, ``β = dd/h - (v0 + v1)/2``; then::

        W = h [b0 ((v0 + v1)/2 + β) + b1 (v0/6 + v1/3 + β/2)]
            + (d2 + σ_A) h [(v0² + v0 v1 + v1²)/3 + β (v0 + v1) + 6 β²/5]

    Summed over the pieces this is ``∫ T_f δ̇ dt``, free of the sampling of ``T_f`` at the
    step ends (where Eq. 13's ``σ1 ż`` of a fast-relaxing bristle is stiff); 0 without friction.
    """
    b0 = c0 - visc_rest * (wm - 0.5 * (vm - v0))
    b1 = c1 - visc_rest * (vm - v0)
    b = dd / h - 0.5 * (v0 + v1)
    bristle = b0 * (0.5 * (v0 + v1) + b) + b1 * (v0 / 6.0 + v1 / 3.0 + 0.5 * b)
    visc = (v0 * v0 + v0 * v1 + v1 * v1) / 3.0 + b * (v0 + v1) + 1.2 * b * b
    return h * (bristle + (visc_rest + visc_in_A) * visc)


@njit(cache=True, fastmath=_FM)
def friction_moments(z: float, v0: float, v1: float, h: float, s0: float, s1: float, visc_rest: float,
                     fc: float, fs: float, vs: float, en: bool, vm: float):
    """:func:`bristle_moments`, or the purely viscous ``visc_rest v`` (its line) without friction."""
    if not en:
        return z, visc_rest * v1, visc_rest * (vm - 0.5 * (v1 - v0)), visc_rest * (v1 - v0)
    return bristle_moments(z, v0, v1, h, s0, s1, visc_rest, fc, fs, vs, vm)


@njit(cache=True, fastmath=_FM)
def _moments_and_partials(z: float, v0: float, v: float, vm: float, h: float, s0: float, s1: float,
                          visc_rest: float, fc: float, fs: float, vs: float, en: bool):
    """:func:`friction_moments` at end velocity ``v``, mean velocity ``vm``, and its partials.

    The layout of :func:`bristle_moments_dv`; analytic without a reversal in the step,
    forward differences across one; exact (linear) without friction.
    """
    if not en:
        return (z, visc_rest * v, visc_rest * (vm - 0.5 * (v - v0)), visc_rest * (v - v0), 0.0, 0.0,
                visc_rest, 0.0, -0.5 * visc_rest, visc_rest, visc_rest, 0.0)
    if _profile_roots(v0, v, vm)[0] == 0:
        return bristle_moments_dv(z, v0, v, h, s0, s1, visc_rest, fc, fs, vs, vm)
    za, ta, a0, a1 = bristle_moments(z, v0, v, h, s0, s1, visc_rest, fc, fs, vs, vm)
    ev = 1e-7 * max(abs(v), 1e-2)
    zb, tb, b0, b1 = bristle_moments(z, v0, v + ev, h, s0, s1, visc_rest, fc, fs, vs, vm)
    em = 1e-7 * max(abs(vm), 1e-2)
    zc, tc, d0, d1 = bristle_moments(z, v0, v, h, s0, s1, visc_rest, fc, fs, vs, vm + em)
    return (za, ta, a0, a1, (zb - za) / ev, (zc - za) / em, (tb - ta) / ev, (tc - ta) / em, (b0 - a0) / ev,
            (d0 - a0) / em, (b1 - a1) / ev, (d1 - a1) / em)


@njit(cache=True, fastmath=_FM)
def implicit_friction(z: float, v0: float, vc: float, mc: float, g0: float, g1: float, gd0: float, gd1: float,
                      T0: float, h: float, s0: float, s1: float, visc_rest: float, fc: float, fs: float,
                      vs: float, en: bool):
    """End velocity, mean velocity and friction input with the friction coupling solved implicitly.

    The corrector's end velocity and displacement are ``v = vc + g0 (c0 - T0) + g1 c1`` and
    ``h vm = h mc + gd0 (c0 - T0) + gd1 c1`` (``g0, g1`` the ``δ̇`` rows, ``gd0, gd1`` the ``δ``
    rows of ``Γ0, Γ1`` for ``T_b``; ``c0, c1`` from :func:`bristle_moments`, functions of ``v``
    and ``vm``): the root of the two residuals. A Newton step from ``(vc, mc)`` (partials of
    :func:`_moments_and_partials`) with the outputs extrapolated linearly to the new point is
    enough where the residuals are nearly linear over the step (a Rosenbrock-type step: stable
    for any σ0, σ1). Where they are not — a velocity changes sign, or the correction is large
    against the velocity (creep of a stiff bristle near stick) — Newton is iterated to
    convergence, its step halved while it does not reduce the residual.
    Returns ``(v, vm, z(h), T(h), c0, c1)``.
    """
    v, m = vc, mc
    za, ta, a0, a1, zv, zm, tv, tm, c0v, c0m, c1v, c1m = _moments_and_partials(
        z, v0, v, m, h, s0, s1, visc_rest, fc, fs, vs, en)
    rv = -g0 * (a0 - T0) - g1 * a1
    rm = -(gd0 * (a0 - T0) + gd1 * a1) / h
    for it in range(NEWTON_MAX + 1):
        j11 = 1.0 - g0 * c0v - g1 * c1v
        j12 = -g0 * c0m - g1 * c1m
        j21 = -(gd0 * c0v + gd1 * c1v) / h
        j22 = 1.0 - (gd0 * c0m + gd1 * c1m) / h
        det = j11 * j22 - j12 * j21
        if abs(det) > 1e-6:
            dv = -(rv * j22 - rm * j12) / det
            dm = -(j11 * rm - j21 * rv) / det
        else:
            dv, dm = -rv, -rm
        # (the mean velocity's correction is of the size of the end velocity's, or smaller: its
        # sign is checked, its size not, which saves iterations near stick at no measured cost)
        if it == 0 and (v + dv > 0.0) == (v > 0.0) and (m + dm > 0.0) == (m > 0.0) and \
                abs(dv) <= NEWTON_LINEAR * (abs(v) + vs * 1e-3):
            return (v + dv, m + dm, za + zv * dv + zm * dm, ta + tv * dv + tm * dm, a0 + c0v * dv + c0m * dm,
                    a1 + c1v * dv + c1m * dm)
        if it == NEWTON_MAX or (abs(dv) <= 1e-13 * (abs(v) + vs) and abs(dm) <= 1e-13 * (abs(m) + vs)):
            v += dv
            m += dm
            break
        # damped Newton: halve the step while the residual does not decrease
        res = abs(rv) + abs(rm)
        lam = 1.0
        for _ in range(8):
            vn, mn = v + lam * dv, m + lam * dm
            za, ta, a0, a1, zv, zm, tv, tm, c0v, c0m, c1v, c1m = _moments_and_partials(
                z, v0, vn, mn, h, s0, s1, visc_rest, fc, fs, vs, en)
            rvn = vn - vc - g0 * (a0 - T0) - g1 * a1
            rmn = mn - mc - (gd0 * (a0 - T0) + gd1 * a1) / h
            if abs(rvn) + abs(rmn) < res:
                break
            lam *= 0.5
        v, m, rv, rm = vn, mn, rvn, rmn
    z1, t1, c0, c1 = friction_moments(z, v0, v, h, s0, s1, visc_rest, fc, fs, vs, en, m)
    return v, m, z1, t1, c0, c1


# ----------------------------------------------------------------------------- switches
@njit(cache=True, fastmath=_FM)
def located_advance(MAT, rows, x, r: int, m: int, ext, w0, dw, e: float, sizes, consts, out, xi, k0: int):
    """Advance one piece ``h/2^k0`` from ``x`` in modes ``(r, m)`` locating every switch.

    The nonlinear inputs are ``w0 + dw·s/τ`` over the piece (``w = (T_b, dF)``). It is
    covered by binary pieces ``h/2^k``, ``k >= k0``; a piece whose end changes mode (freeplay
    regime or voltage saturation, read from the output rows ``s``, ``u_lin`` and ``ω0``
    only) is bisected down to ``h/2^K``, that finest piece is taken in the old mode
    and the step completed in the new one (several switches per step work). A
    freeplay switch also moves the rest ``(1-θ) h/2^K`` of the finest piece to the new
    regime (``θ`` the crossing fraction, linear in ``s``) by the jump of the fork force
    at the corner, ``ΔF = (rows[c⁺] - rows[c⁻])·x + k_c L e (r⁺ - r⁻)``, fed through
    ``Γ0[:, dF]``; the saturation clip is continuous and needs none.
    Returns ``(r, m, freeplay switches, saturation switches)``; the state is in ``out``.
    """
    n, no, K, iw0 = sizes[IP_N], sizes[IP_NO], sizes[IP_K], sizes[IP_IW0]
    nc = n + NXI
    kc_L, umax, head, ce = consts[CP_KC_L], consts[CP_UMAX], consts[CP_HEAD], consts[CP_CE]
    uext = consts[CP_DCMD] * ext[0] + consts[CP_DUAUG] * ext[1]
    freeplay = e > 0.0
    total = 1 << (K - k0)
    for i in range(n):
        out[i] = x[i]
    t = 0
    bis = -1  # bisection level while hunting a switch, -1 otherwise
    bis_end = 0
    nfp = 0
    nsat = 0
    while t < total:
        rem = total - t
        if bis < 0:
            kk = 0
            while (total >> kk) > rem:
                kk += 1
        else:
            kk = bis
        size = total >> kk
        k = k0 + kk  # matrix level of this piece
        c = 0 if r == 0 else 1
        q = abs(m)
        frac = t / total
        sc = 1.0 / (1 << kk)
        for i in range(n):
            xi[i] = out[i]
        xi[n], xi[n + 1], xi[n + 2] = ext[0], ext[1], ext[2]
        xi[n + 3] = w0[0] + dw[0] * frac
        xi[n + 4] = w0[1] + dw[1] * frac + kc_L * r * e
        xi[n + 5] = du_value(m, umax, head)
        xi[n + 6] = dw[0] * sc
        xi[n + 7] = dw[1] * sc
        # the three output rows that decide the modes at the piece end
        s_end = 0.0
        u_end = 0.0
        w_end = 0.0
        for j in range(nc):
            s_end += MAT[c, q, k, j, n] * xi[j]
            u_end += MAT[c, q, k, j, n + 1] * xi[j]
            w_end += MAT[c, q, k, j, iw0] * xi[j]
        rn = regime_change(s_end, r, e) if freeplay else NO_CHANGE
        mn = saturation_mode(u_end + uext, w_end, umax, head, ce)
        if mn == m:
            mn = NO_CHANGE
        switch = rn != NO_CHANGE or mn != NO_CHANGE
        if switch and k < K:
            # bisect: the switch lies in this piece
            if bis < 0:
                bis_end = t + size
            bis = kk + 1
            continue
        # take the piece (in the old mode if it holds a switch: then it is the finest one)
        x0, x1, x2, x3 = xi[0], xi[1], xi[2], xi[3]
        for i in range(no):
            out[i] = (MAT[c, q, k, 0, i] * x0 + MAT[c, q, k, 1, i] * x1) + \
                (MAT[c, q, k, 2, i] * x2 + MAT[c, q, k, 3, i] * x3)
        j = 4
        while j + 3 < nc:
            x0, x1, x2, x3 = xi[j], xi[j + 1], xi[j + 2], xi[j + 3]
            for i in range(no):
                out[i] += (MAT[c, q, k, j, i] * x0 + MAT[c, q, k, j + 1, i] * x1) + \
                    (MAT[c, q, k, j + 2, i] * x2 + MAT[c, q, k, j + 3, i] * x3)
            j += 4
        while j < nc:
            x0 = xi[j]
            for i in range(no):
                out[i] += MAT[c, q, k, j, i] * x0
            j += 1
        t += size
        if not switch:
            if bis >= 0:
                if bis < K - k0:
                    bis += 1
                if t >= bis_end:
                    bis = -1
            continue
        if rn != NO_CHANGE:
            b = e if (r == 1 or rn == 1) else -e
            f0 = -b  # the switching value at the piece start
            for i in range(n):
                f0 += rows[2, i] * xi[i]
            f1 = out[n] - b
            th = f0 / (f0 - f1) if f0 != f1 else 0.0
            th = min(max(th, 0.0), 1.0)
            c_new = 0 if rn == 0 else 1
            jump = kc_L * e * (rn - r)
            for i in range(n):
                jump += (rows[c_new, i] - rows[c, i]) * (xi[i] + th * (out[i] - xi[i]))
            wj = (1.0 - th) * jump
            for i in range(no):
                out[i] += MAT[c_new, q, K, n + 4, i] * wj
            r = rn
            nfp += 1
        if mn != NO_CHANGE:
            m = mn
            nsat += 1
        bis = -1
    return r, m, nfp, nsat


# ----------------------------------------------------------------------------- substeps
@njit(cache=True, fastmath=_FM)
def advance(MAT, rows, x, floats, ints, params, cmd: float, uaug: float, text: float, n_sub: int, sizes,
            consts,
            scr, rec, rec_every: int) -> None:
    """Advance one trajectory by ``n_sub`` substeps ``h`` with inputs held (in place).

    ``x`` is the full state (linear part then ``z``); ``floats``/``ints`` its float/int
    bookkeeping, ``params`` its parameters, ``scr`` (6, max(n+8, NO)) scratch. Every
    ``rec_every`` substeps the state goes to row ``ints[IS_RROW]`` of ``rec`` (pass a
    ``(0, n+1)`` array not to record). Per substep, the fast path (no mode change): one
    product with ``[Φ|Γ0]`` (the predictor), the ``tan δ_e`` correction, the implicit
    friction solve and the ``Γ0/Γ1`` corrector. A mode change sends the step through
    :func:`located_advance`, the friction input then taken from the predictor. The loop
    runs over pieces ``h/2^k``: ``k = k_ref = params[TP_REF]``, 0 (whole substeps) unless the
    trajectory's LuGre values ask for a finer step (:func:`flutter_env.sim.fast.refinement_level`);
    recording, control inputs and step counts stay per substep ``h``. Stops at divergence.
    """
    n, no, idl, iv, iw0 = sizes[IP_N], sizes[IP_NO], sizes[IP_ID], sizes[IP_IV], sizes[IP_IW0]
    tan_on = sizes[IP_TAN] != 0
    h, visc_in_A, kc_L, cc_L = consts[CP_H], consts[CP_VISC_IN_A], consts[CP_KC_L], consts[CP_CC_L]
    umax, head, ce, lim = consts[CP_UMAX], consts[CP_HEAD], consts[CP_CE], consts[CP_DELTA_LIMIT]
    uext = consts[CP_DCMD] * cmd + consts[CP_DUAUG] * uaug
    e = params[TP_FREEPLAY]
    en = params[TP_ENABLED] != 0.0
    s0, s1, fc, fsl, vs = params[TP_SIGMA0], params[TP_SIGMA1], params[TP_FC], params[TP_FS], params[TP_VS]
    visc_rest = params[TP_SIGMA2] * params[TP_ENABLED] - visc_in_A
    freeplay = e > 0.0
    xi, xs, xn = scr[0], scr[1], scr[2]
    ext, w0, dw = scr[3], scr[4], scr[5]
    ext[0], ext[1], ext[2] = cmd, uaug, text
    nin = n + 6  # the predictor's ramp columns are idle
    done = 0
    k = 0
    left = 0  # pieces h/2^k left in the current substep
    while done < n_sub:
        if ints[IS_DIV] != 0:
            break
        if left == 0:
            # a new substep: 2^k_ref pieces of level k_ref (automatic refinement, TP_REF)
            k = min(int(params[TP_REF]), sizes[IP_K])
            left = 1 << k
        hk = h / (1 << k)
        r = ints[IS_R]
        z = x[n]
        v0 = x[iv]
        d0 = x[idl]
        # the saturation mode follows from the state and the (possibly new) inputs
        m = saturation_mode(floats[FS_U] + uext, x[iw0], umax, head, ce)
        c = 0 if r == 0 else 1
        q = abs(m)
        T0 = floats[FS_TB]
        df0 = tan_correction(d0, v0, r, e, kc_L, cc_L, tan_on)
        for i in range(n):
            xi[i] = x[i]
        xi[n], xi[n + 1], xi[n + 2] = cmd, uaug, text
        xi[n + 3] = T0
        xi[n + 4] = df0 + kc_L * r * e
        xi[n + 5] = du_value(m, umax, head)
        # predictor xs = [Φ|Γ0] ξ, four columns per pass: the pass-to-pass chain through xs[]
        # is the latency that bounds this product, so fewer passes are faster (measured 1.5x)
        x0, x1, x2, x3 = xi[0], xi[1], xi[2], xi[3]
        for i in range(no):
            xs[i] = (MAT[c, q, k, 0, i] * x0 + MAT[c, q, k, 1, i] * x1) + \
                (MAT[c, q, k, 2, i] * x2 + MAT[c, q, k, 3, i] * x3)
        j = 4
        while j + 3 < nin:
            x0, x1, x2, x3 = xi[j], xi[j + 1], xi[j + 2], xi[j + 3]
            for i in range(no):
                xs[i] += (MAT[c, q, k, j, i] * x0 + MAT[c, q, k, j + 1, i] * x1) + \
                    (MAT[c, q, k, j + 2, i] * x2 + MAT[c, q, k, j + 3, i] * x3)
            j += 4
        while j < nin:
            x0 = xi[j]
            for i in range(no):
                xs[i] += MAT[c, q, k, j, i] * x0
            j += 1
        rn = regime_change(xs[n], r, e) if freeplay else NO_CHANGE
        slow = rn != NO_CHANGE or saturation_mode(xs[n + 1] + uext, xs[iw0], umax, head, ce) != m
        nfp = 0
        nsat = 0
        r1 = r
        m1 = m
        c1 = 0.0
        ddf = 0.0
        wc0 = 0.0  # the friction input c0 + c1 s/h applied over this piece, for end velocity wvm (FS_EW)
        wc1 = 0.0
        wvm = v0
        wm = v0
        if not slow:
            ddf = tan_correction(xs[idl], xs[iv], r, e, kc_L, cc_L, tan_on) - df0
            jT, jF = n + 6, n + 7
            vc = xs[iv] + MAT[c, q, k, jF, iv] * ddf
            mc = (xs[idl] - d0 + MAT[c, q, k, jF, idl] * ddf) / hk
            v1, wm, z1, tb, c0, c1 = implicit_friction(
                z, v0, vc, mc, MAT[c, q, k, n + 3, iv], MAT[c, q, k, jT, iv], MAT[c, q, k, n + 3, idl],
                MAT[c, q, k, jT, idl], T0, hk, s0, s1, visc_rest, fc, fsl, vs, en)
            dt0 = c0 - T0
            for i in range(no):
                xn[i] = xs[i] + MAT[c, q, k, n + 3, i] * dt0 + MAT[c, q, k, jT, i] * c1 + \
                    MAT[c, q, k, jF, i] * ddf
            T0 = c0
            wc0, wc1, wvm = c0, c1, v1
            rn = regime_change(xn[n], r, e) if freeplay else NO_CHANGE
            slow = rn != NO_CHANGE or saturation_mode(xn[n + 1] + uext, xn[iw0], umax, head, ce) != m
            if slow:
                for i in range(n):
                    xs[i] = xn[i]  # a better predictor for the located pass
        if slow:
            # inputs from the unswitched predictor (or corrector): the switch only moves them at
            # second order, and the located pass takes the switch itself exactly (a located
            # predictor as well was measured to change nothing but the cost)
            wm = (xs[idl] - d0) / hk
            _, _, w0[0], dw[0] = friction_moments(z, v0, xs[iv], hk, s0, s1, visc_rest, fc, fsl, vs, en, wm)
            w0[1] = df0
            dw[1] = tan_correction(xs[idl], xs[iv], r, e, kc_L, cc_L, tan_on) - df0
            r1, m1, nfp, nsat = located_advance(MAT, rows, x, r, m, ext, w0, dw, e, sizes, consts, xn, xi, k)
            v1 = xn[iv]
            z1, tb, _, _ = friction_moments(z, v0, v1, hk, s0, s1, visc_rest, fc, fsl, vs, en,
                                            (xn[idl] - d0) / hk)
            wc0, wc1, wvm = w0[0], dw[0], xs[iv]
        floats[FS_EW] += friction_work(wc0, wc1, wvm, wm, v0, v1, xn[idl] - d0, hk, visc_rest, visc_in_A)
        for i in range(n):
            x[i] = xn[i]
        x[n] = z1
        floats[FS_TB] = tb
        floats[FS_U] = xn[n + 1]
        t0 = floats[FS_T]
        floats[FS_T] = t0 + hk
        ints[IS_R] = r1
        ints[IS_M] = m1
        ints[IS_NFP] += nfp
        ints[IS_NSAT] += nsat
        d1 = xn[idl]
        left -= 1
        if not (abs(d1) <= lim and math.isfinite(v1) and math.isfinite(tb)):
            ints[IS_DIV] = 1
            a0, a1 = abs(d0), abs(d1)
            th = (lim - a0) / (a1 - a0) if (math.isfinite(a1) and a1 > a0) else 1.0
            floats[FS_TDIV] = t0 + hk * min(max(th, 0.0), 1.0)
            break
        if left > 0:
            continue
        done += 1
        ints[IS_NSTEP] += 1
        if rec.shape[0] > 0:
            ints[IS_RCNT] += 1
            if ints[IS_RCNT] == rec_every:
                ints[IS_RCNT] = 0
                row = ints[IS_RROW]
                if row < rec.shape[0]:
                    for i in range(n + 1):
                        rec[row, i] = x[i]
                    if rec.shape[1] > n + 1:
                        rec[row, n + 1] = floats[FS_EW]
                    ints[IS_RROW] = row + 1


# ----------------------------------------------------------------------------- drivers
@njit(cache=True, fastmath=_FM)
def run_single(MAT, rows, x, floats, ints, params, cmd, uaug, text, n_sub: int, n_total: int, sizes, consts,
               record_every: int, rec) -> int:
    """Advance one trajectory by ``n_total`` substeps, in control steps of ``n_sub`` substeps.

    ``cmd[j]``, ``uaug[j]``, ``text[j]`` are held over control step ``j`` (the last one
    may be partial). Every ``record_every`` substeps the full state is written to the
    next row of ``rec`` (row 0 is the initial state), and the friction work ``floats[FS_EW]``
    [J] in column ``n+1`` when ``rec`` has one; returns the number of rows
    written. Stops at divergence.
    """
    scr = np.empty((6, max(sizes[IP_N] + NXI, sizes[IP_NO])))
    ints[IS_RCNT] = 0
    ints[IS_RROW] = 0
    if rec.shape[0] > 0:
        rec[0, :x.size] = x
        if rec.shape[1] > x.size:
            rec[0, x.size] = floats[FS_EW]  # the friction work column (see advance)
        ints[IS_RROW] = 1
    done = 0
    j = 0
    while done < n_total and ints[IS_DIV] == 0:
        k = min(n_sub, n_total - done)
        advance(MAT, rows, x, floats, ints, params, cmd[j], uaug[j], text[j], k, sizes, consts, scr, rec,
                record_every)
        done += k
        j += 1
    return ints[IS_RROW]


def scratch_rows() -> int:
    """Rows of a batch's scratch array ``SCR``: one per thread numba may run (``NUMBA_NUM_THREADS``).

    The batch loops run in that many chunks of consecutive trajectories (:func:`chunk`), chunk
    ``t`` with scratch row ``t``: :func:`advance` only uses its scratch within a call, so a few kB
    that stay in the core's cache do, where one row per trajectory (1.3 kB each) streamed
    ~1.3 MB per control step of 1024 trajectories through memory. (Not ``numba.get_thread_id``:
    it crashes a function loaded from numba's cache that has no parallel loop, numba issue 9720.)
    """
    return int(config.NUMBA_NUM_THREADS)


@njit(cache=True, inline="always")
def chunk(n: int, n_chunks: int, t: int) -> tuple[int, int]:
    """Rows ``[lo, hi)`` of chunk ``t`` of ``n`` rows cut in ``n_chunks`` near-equal chunks."""
    return t * n // n_chunks, (t + 1) * n // n_chunks


def _step_batch(MAT, rows, slot, X, FLOATS, INTS, PARAMS, cmd, uaug, text, n_sub: int, sizes, consts, SCR,
                norec) -> None:
    """``n_sub`` substeps of every trajectory ``b`` (matrix set ``slot[b]``), in parallel.

    ``MAT[s]`` is the matrix set of distinct speed ``s``; ``X (N, n+1)``, ``FLOATS (N, 4)``,
    ``INTS (N, 6)``, ``PARAMS (N, 8)``, inputs ``(N,)``, ``SCR (n_threads, 6, max(n+8, NO))``
    scratch, one per chunk of trajectories (:func:`scratch_rows`), ``norec`` a ``(0, n+1)`` array (nothing
    recorded). Trajectories are independent and run :func:`advance`, exactly as one trajectory.
    """
    for t in prange(SCR.shape[0]):
        lo, hi = chunk(X.shape[0], SCR.shape[0], t)
        for b in range(lo, hi):
            advance(MAT[slot[b]], rows, X[b], FLOATS[b], INTS[b], PARAMS[b], cmd[b], uaug[b], text[b], n_sub,
                    sizes, consts, SCR[t], norec, 1)


#: :func:`_step_batch` over every core, and on one thread (small batches: no thread start-up);
#: no reference counting in the loop over trajectories (:data:`flutter_env.model.jit.NO_REFCOUNTS`).
step_batch, step_batch_serial = parallel_and_serial(_step_batch, fastmath=_FM, **NO_REFCOUNTS)


@njit(cache=True, parallel=True, fastmath=_FM, **NO_REFCOUNTS)
def run_batch(MAT, rows, slot, X, FLOATS, INTS, PARAMS, cmd, uaug, text, n_sub: int, n_ctrl: int, sizes,
              consts, SCR, norec, rec_index: int, REC) -> None:
    """``n_ctrl`` control steps of every trajectory with inputs held, recording one state.

    ``REC (N, n_ctrl + 1)`` receives state component ``rec_index`` at every control
    step (column 0: initial), NaN after divergence; ``norec`` as in :func:`step_batch`. For
    parameter studies.
    """
    for t in prange(SCR.shape[0]):
        lo, hi = chunk(X.shape[0], SCR.shape[0], t)
        for b in range(lo, hi):
            Ms, xb, fb, ib, tb = MAT[slot[b]], X[b], FLOATS[b], INTS[b], PARAMS[b]
            REC[b, 0] = xb[rec_index]
            for j in range(n_ctrl):
                advance(Ms, rows, xb, fb, ib, tb, cmd[b], uaug[b], text[b], n_sub, sizes, consts, SCR[t],
                        norec, 1)
                REC[b, j + 1] = xb[rec_index] if ib[IS_DIV] == 0 else np.nan
