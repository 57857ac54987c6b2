"""Matrices of the fast integrator: the exact hold maps of every smooth mode, per speed, cached.

Per freeplay regime (contact/gap) and voltage-saturation mode, ``Φ = e^{Ah}``, ``Γ0`` and
``Γ1`` (zero-order hold and ramp responses) at every bisection level ``h/2^k`` come from
one balanced ``expm`` of the augmented matrix over the finest level and squarings
(:mod:`flutter_env.sim.mode_sets`, compiled); :class:`MatrixSets` keeps them for every
speed seen and computes all the new speeds of a reset in one parallel call (see
:mod:`flutter_env.sim.fast` for the method).
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Sequence

import numpy as np

from flutter_env.errors import ParameterError
from flutter_env.model.assembly import IN_DF, IN_DU, IN_TB, FinActuatorSystem
from flutter_env.model.screw_fork import fork_force_vectors
from flutter_env.sim import _kernels as kr
from flutter_env.sim import expm_batch as eb
from flutter_env.sim import mode_sets as ms
from flutter_env.sim.memory import aligned_empty

#: Default substep [s] (4 per 1 ms control step); chosen by the accuracy study in the tests.
DEFAULT_SUBSTEP = 2.5e-4
#: Bisection levels: switches are located to ``substep / 2**DEFAULT_LEVELS``.
DEFAULT_LEVELS = 8
#: Columns of ``B`` used by the kernels, in the order of :data:`flutter_env.sim._kernels.U_NAMES`.
_B_COLS = (0, 1, 2, IN_TB, IN_DF, IN_DU)


def balanced_expm(M: np.ndarray) -> np.ndarray:
    """``e^M`` of a badly scaled matrix: balanced first, then the compiled Padé expm.

    Balancing matters here: the model's augmented matrices have norms ~1e11 (gear
    scales), which an unbalanced scaling-and-squaring handles with a needlessly large
    number of squarings (:func:`flutter_env.sim.expm_batch.balanced_expm`).
    """
    M = np.ascontiguousarray(M, dtype=float)
    if not np.isfinite(M).all():
        raise ParameterError("the model's linear part is not finite (a parameter too large?)")
    return eb.balanced_expm(M)


def hold_maps(A: np.ndarray, B: np.ndarray, tau: float, ramps: Sequence[int] = ()
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Φ, Γ0, Γ1)`` of ``ẋ = A x + B u`` over ``tau`` from one expm of the augmented matrix.

    ``Φ = e^{Aτ}``, ``Γ0 = ∫_0^τ e^{A(τ-s)} ds B`` (zero-order hold) and ``Γ1`` the
    response to unit ramps ``s/τ`` of the inputs ``ramps`` (``(n, len(ramps))``):
    the top rows of ``e^{Mτ}`` (:func:`flutter_env.sim.mode_sets.augmented`).
    """
    n, m = A.shape[0], B.shape[1]
    M = ms.augmented(np.ascontiguousarray(A, dtype=float), np.ascontiguousarray(B, dtype=float),
                     float(tau), np.asarray(ramps, dtype=np.int64).reshape(-1))
    E = balanced_expm(M)
    return E[:n, :n].copy(), E[:n, n:n + m].copy(), E[:n, n + m:].copy()


#: Inputs of the kernels' maps that get a ramp response Γ1: ``T_b`` and ``dF`` (columns 3, 4 of U_NAMES).
_RAMPS = np.array([3, 4], dtype=np.int64)


def n_out(n: int) -> int:
    """Output rows of the kernel matrices: the state, the switching value and ``u_lin``, padded to 4."""
    return -(-(n + 2) // 4) * 4


def discretise(A: np.ndarray, B: np.ndarray, h: float, levels: int, extra_rows: np.ndarray) -> np.ndarray:
    """Matrix set of one mode: ``M_k = [Φ | Γ0 | Γ1]`` over ``h/2^k`` for ``k = 0..levels``.

    The finest level ``h/2^K`` from one balanced expm, the others by squaring,
    ``Φ_{k-1} = Φ_k²``, ``Γ0_{k-1} = Φ_kΓ0_k + Γ0_k``,
    ``Γ1_{k-1} = (Φ_kΓ1_k + Γ0_k + Γ1_k)/2`` (the ramp over the doubled interval).
    ``extra_rows`` (2, n) append ``extra_rows·M`` (switching value, PID part); zero
    padding to :func:`n_out`. Returned transposed: shape (K+1, n+8, n_out(n))
    (:func:`flutter_env.sim.mode_sets.mode_set`).
    """
    n = A.shape[0]
    out = np.zeros((int(levels) + 1, n + kr.NXI, n_out(n)))
    ms.mode_set(np.ascontiguousarray(A, dtype=float), np.ascontiguousarray(B, dtype=float), float(h),
                int(levels), _RAMPS, np.ascontiguousarray(extra_rows, dtype=float), out)
    return out


def kernel_rows(system: FinActuatorSystem) -> np.ndarray:
    """``rows`` (4, n) of the kernels: fork force of the gap and of contact, switching row, PID row.

    ``F = k_c (ρθ3 - c L δ + c L e r) + c_c (ρω3 - c L δ̇)`` in contact (``c = 1``); in the
    gap the paper's model keeps ``k_c ρθ3 + c_c ρω3`` (the dead zone acts on δ alone),
    the relative model has no force.
    """
    sc = system.params.screw
    lay = system.layout
    rows = np.zeros((4, lay.n_lin))
    for c in (0, 1):
        travel, _ = fork_force_vectors(sc, c, lay.n_mech)
        rows[c, lay.pos] = sc.kc * travel
        rows[c, lay.vel] = sc.cc * travel
    rows[2] = system.switch_row
    rows[3] = system.u_cmd_row[0]
    return rows


def viscous_in_A(system: FinActuatorSystem) -> float:
    """Viscous coefficient on ``δ̇`` inside the kernels' ``A`` [N·m·s/rad]: ``σ1 + σ2`` with friction.

    ``σ2`` is in the assembly's ``A`` already; ``σ1`` (the bristle damping, as ``ż ≈ δ̇``)
    is added here so that the fast ``σ1/J`` decay is integrated exactly (measured: 10x
    smaller errors with σ1 ×10 than with σ1 in the friction input alone).
    """
    if not system.friction_on:
        return 0.0
    c = system.friction_coefficients
    return c["sigma2"] + c["sigma1"]


def mode_matrices(system: FinActuatorSystem, speed: float) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """``(A, B)`` of every kernel mode at ``speed``: ``[c][q]``, ``c`` gap/contact, ``q = |m|``.

    ``B`` has the columns of :data:`flutter_env.sim._kernels.U_NAMES`. In a saturated
    mode ``du = g_q·x + d·u - b`` with ``g_1`` the PID output row (supply limit) and
    ``g_2 = g_1 - C_e e_ω0`` (current limit); ``g_q`` and ``d`` move into ``A, B``.
    """
    cu, du = system.u_cmd_row
    visc = viscous_in_A(system)
    g2 = np.array(cu, dtype=float)
    g2[system.idx["omega0"]] -= system.params.motor.Ce
    out = []
    for regime in (0, 1):
        A, B = system.linear_system(float(speed), regime)
        A = np.array(A)
        B = np.asarray(B)[:, _B_COLS]
        # the bristle damping σ1 (as ż ≈ δ̇) joins σ2 inside A (viscous_in_A); the friction
        # input then carries σ0 z + σ1 (ż - δ̇) for the system's own LuGre values
        s2_in_assembly = system.friction_coefficients["sigma2"] if system.friction_on else 0.0
        A[:, system.i_delta_dot] += (visc - s2_in_assembly) * B[:, 3]
        bdu = B[:, 5]
        row = []
        for g in (None, np.asarray(cu, dtype=float), g2):
            if g is None:
                row.append((A, B))
                continue
            Bq = B.copy()
            Bq[:, 0] += bdu * du[0]
            Bq[:, 1] += bdu * du[1]
            row.append((A + np.outer(bdu, g), Bq))
        out.append(row)
    return out


#: Speeds [m/s] of the quadratic fit of the mode matrices in ``V`` (:func:`speed_polynomial`), and its check.
_FIT_SPEEDS = (500.0, 1000.0, 1500.0)
_CHECK_SPEEDS = (637.25, 1234.5)


def _stacked_modes(system: FinActuatorSystem, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`mode_matrices` as arrays ``A (2, 3, n, n)``, ``B (2, 3, n, 6)``."""
    modes = mode_matrices(system, speed)
    return np.array([[a for a, _ in row] for row in modes]), np.array([[b for _, b in row] for row in modes])


def speed_polynomial(system: FinActuatorSystem) -> tuple[np.ndarray, np.ndarray] | None:
    """``(CA, CB)`` (3, 2, 3, n, ·) with ``A(V) = CA[0] + V·CA[1] + V²·CA[2]`` for every mode (``B`` alike).

    Piston theory makes the aerodynamic damping ∝ V and stiffness ∝ V², so the mode
    matrices are quadratic in ``V``: the coefficients are the divided differences at
    :data:`_FIT_SPEEDS` (entries that do not depend on ``V`` come out bit for bit). None
    when the polynomial misses :func:`mode_matrices` at :data:`_CHECK_SPEEDS` by more than
    1e-12 of an entry's size (another aerodynamic model): then every speed is assembled.
    """
    (A0, B0), (A1, B1), (A2, B2) = (_stacked_modes(system, v) for v in _FIT_SPEEDS)
    if not all(np.isfinite(f).all() for f in (A0, B0, A1, B1, A2, B2)):
        return None  # (MatrixSets then reports the non-finite matrices of the speed asked for)
    v0, v1, v2 = _FIT_SPEEDS
    out = []
    for f0, f1, f2 in ((A0, A1, A2), (B0, B1, B2)):
        d01, d12 = (f1 - f0) / (v1 - v0), (f2 - f1) / (v2 - v1)
        c2 = (d12 - d01) / (v2 - v0)
        c1 = d01 - c2 * (v0 + v1)
        c0 = f0 - v0 * (c1 + v0 * c2)
        out.append(np.stack([c0, c1, c2]))
    size = [np.maximum(np.maximum(abs(f0), abs(f1)), abs(f2)) for f0, f1, f2 in ((A0, A1, A2), (B0, B1, B2))]
    for v in _CHECK_SPEEDS:
        for c, direct, sz in zip(out, _stacked_modes(system, v), size, strict=True):
            if np.any(np.abs(c[0] + v * (c[1] + v * c[2]) - direct) > 1e-12 * sz):
                return None
    return out[0], out[1]


class MatrixSets:
    """Per-speed cache of the discretised matrices, stacked for the kernels.

    ``mat[s]`` (2, 3, K+1, n+8, n_out) holds the set of the speed in slot ``s`` (freeplay
    gap/contact × saturation linear/supply/current limit; see
    :mod:`flutter_env.sim._kernels`). :meth:`slots` computes all the new speeds of a call
    in one compiled parallel call, the mode matrices from :func:`speed_polynomial`. Slots
    grow by doubling; :meth:`release` frees the slots of speeds no longer needed for new
    ones (no copy), :meth:`compact` drops them into a smaller array.
    """

    def __init__(self, system: FinActuatorSystem, substep: float = DEFAULT_SUBSTEP,
                 levels: int = DEFAULT_LEVELS, capacity: int = 4):
        if not substep > 0:
            raise ParameterError(f"substep must be positive (got {substep})")
        if not 0 <= int(levels) <= 20:
            raise ParameterError(f"levels must be in [0, 20] (got {levels})")
        self.system = system
        self.substep = float(substep)
        self.levels = int(levels)
        self.n = system.layout.n_lin
        self._slot: dict[float, int] = {}
        self._free: list[int] = []
        self._n_used = 0  # slots 0.._n_used-1 have been handed out (held or in _free)
        self._extra = np.ascontiguousarray(kernel_rows(system)[2:4])
        self._poly = speed_polynomial(system)
        self._speed_rows = (None if self._poly is None else
                            ms.SpeedRows(*self._poly, self.substep, self.levels, _RAMPS, self._extra))
        self.mat = aligned_empty((max(1, int(capacity)), 2, 3, self.levels + 1, self.n + kr.NXI,
                                  n_out(self.n)))
        self.n_computed = 0
        self.seconds_computing = 0.0

    def __len__(self) -> int:
        return len(self._slot)

    @property
    def nbytes_per_set(self) -> int:
        """Memory of one speed's matrix set [bytes]."""
        return int(self.mat[0].nbytes)

    def slot(self, speed: float) -> int:
        """Slot of ``speed`` [m/s], computing its matrices on first use."""
        return int(self.slots([speed])[0])

    def slots(self, speeds: Sequence[float] | np.ndarray) -> np.ndarray:
        """Slots of many speeds [m/s] (``int64`` array); the new ones computed together."""
        keys = [float(v) for v in np.ravel(speeds)]
        new = [k for k in dict.fromkeys(keys) if k not in self._slot]
        if new:
            self._compute(new)
        return np.array([self._slot[k] for k in keys], dtype=np.int64)

    def _mode_arrays(self, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``A (S, 2, 3, n, n)``, ``B (S, 2, 3, n, 6)`` of every mode at each speed (no speed polynomial)."""
        pairs = [_stacked_modes(self.system, v) for v in speeds]
        return np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])

    def _take_slots(self, m: int) -> np.ndarray:
        take = self._free[:m]
        del self._free[:m]
        need = m - len(take)
        if self._n_used + need > self.mat.shape[0]:
            grown = aligned_empty((max(2 * self.mat.shape[0], self._n_used + need), *self.mat.shape[1:]))
            grown[:self._n_used] = self.mat[:self._n_used]
            self.mat = grown
        take += range(self._n_used, self._n_used + need)
        self._n_used += need
        return np.array(take, dtype=np.int64)

    def _compute(self, new: list[float]) -> None:
        t0 = time.perf_counter()
        slots = self._take_slots(len(new))
        speeds = np.array(new)
        parallel = len(new) >= ms.PARALLEL_SPEEDS
        if self._poly is not None:  # the mode matrices evaluated inside the compiled call, per mode
            finite = np.ones(speeds.size, np.bool_)
            self._speed_rows.prepare()
            fill = ms.mode_sets_poly if parallel else ms.mode_sets_poly_serial
            fill(*self._poly, speeds, self.substep, self.levels, _RAMPS, self._extra, self.mat, slots, finite,
                 *self._speed_rows.args)
            ok = bool(finite.all())
        else:
            A, B = self._mode_arrays(speeds)
            ok = bool(np.isfinite(A).all() and np.isfinite(B).all())
            if ok:
                fill = ms.mode_sets if parallel else ms.mode_sets_serial
                fill(A, B, self.substep, self.levels, _RAMPS, self._extra, self.mat, slots)
        if not ok:
            self._free.extend(slots.tolist())  # (no speed of this call is registered: its slots are free)
            raise ParameterError("the model's linear part is not finite (a parameter too large?)")
        self._slot.update(zip(new, slots.tolist(), strict=True))
        self.n_computed += len(new)
        self.seconds_computing += time.perf_counter() - t0

    def release(self, keep: Sequence[float] | np.ndarray) -> None:
        """Forget the speeds not in ``keep``; new speeds reuse their slots (the others keep theirs).

        The released slots are overwritten later: only for a caller that no longer steps them.
        """
        keep_keys = {float(v) for v in np.ravel(keep)}
        for key in [k for k in self._slot if k not in keep_keys]:
            self._free.append(self._slot.pop(key))

    def compact(self, keep: Sequence[float] | np.ndarray) -> None:
        """Keep only the speeds in ``keep`` (slots are renumbered: re-query them).

        A new array is allocated, so views handed out before (``mat[s]``) stay valid.
        """
        keep_keys = sorted({float(v) for v in np.ravel(keep)} & set(self._slot))
        old = [self._slot[k] for k in keep_keys]
        mat = aligned_empty((max(4, 2 * len(old)), *self.mat.shape[1:]))
        mat[: len(old)] = self.mat[old]
        self.mat = mat
        self._slot = {k: i for i, k in enumerate(keep_keys)}
        self._free, self._n_used = [], len(old)


_CACHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: Speeds kept by the shared cache of one system before it starts afresh (~0.4 MB each).
SHARED_CACHE_SPEEDS = 256


def matrix_sets(system: FinActuatorSystem, substep: float = DEFAULT_SUBSTEP,
                levels: int = DEFAULT_LEVELS) -> MatrixSets:
    """The shared :class:`MatrixSets` of ``system`` for ``(substep, levels)`` (one-trajectory use).

    Once it holds :data:`SHARED_CACHE_SPEEDS` speeds it is replaced by an empty one;
    steppers created before keep their own views of the old matrices.
    """
    per = _CACHES.setdefault(system, {})
    key = (float(substep), int(levels))
    sets = per.get(key)
    if sets is None or len(sets) >= SHARED_CACHE_SPEEDS:
        sets = per[key] = MatrixSets(system, substep, levels)
    return sets
