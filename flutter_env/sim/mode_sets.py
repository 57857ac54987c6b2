"""Matrix sets of the fast integrator's modes: one mode's, and many speeds × modes in one call.

One mode's matrix set (:func:`mode_set`, see :func:`flutter_env.sim.matrices.discretise`)
takes one exponential of the augmented matrix over the finest step ``h/2^K``
(:mod:`flutter_env.sim.expm_batch`) and ``K`` squarings of ``T = [Φ | Γ0 | Γ1]``::

    Φ' = Φ²,   Γ0' = ΦΓ0 + Γ0,   Γ1' = (ΦΓ1 + Γ0[:, ramps] + Γ1)/2    (the doubled step)

:func:`mode_sets_poly` fills the sets of many speeds × modes in one parallel call.

**Rows that do not depend on the speed** (:class:`SpeedRows`). Piston theory puts the flight
speed in the fin's rows of ``A`` alone. In the freeplay gap the actuator's rows read no fin
state (the fork is not in contact: the fin is driven by the actuator, not the reverse), so
the augmented matrix has *fixed rows* (the actuator's and the inputs') whose entries in the
*speed rows*' columns are zero at every speed. Then every intermediate of the set (powers,
Padé sums, the eliminated ``V - U``, the solution, each level map) has the same fixed rows at
every speed, bit for bit: a fixed row of a product sums the same terms in the same order
(its zero terms skipped), and in the solve a fixed row is eliminated only by fixed rows.
:func:`speed_rows_mode_set` therefore computes the speed rows alone (the fin's 6 of 19),
given the fixed rows of a reference run (:func:`reference_mode_set`) kept in work arrays,
one copy per thread. It holds where the balancing gives the fixed rows the scale factors it
gave the reference, the Padé degree is the reference's and partial pivoting swaps no row;
each is checked per speed, and the whole set is computed where one fails. The result is the
whole computation's, bit for bit (``tests/sim/test_mode_sets.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from flutter_env.model.jit import parallel_and_serial
from flutter_env.sim import _kernels as kr
from flutter_env.sim import expm_batch as eb
from flutter_env.sim.memory import aligned_empty


@njit(cache=True)
def augmented(A, B, tau: float, ramps, size: int = 0):
    """``Mτ`` of ``ξ = (x, u, r)``: ``ẋ = Ax + Bu``, ``u̇[ramps] = r/τ``, ``ṙ = 0``.

    The top rows of ``e^{Mτ}`` are ``[Φ | Γ0 | Γ1]`` (see :func:`flutter_env.sim.matrices.hold_maps`).
    ``size`` > ``n + m + nr`` pads ``M`` with zero rows and columns (see :func:`padded_size`).
    """
    n, m, nr = A.shape[0], B.shape[1], ramps.size
    w = max(size, n + m + nr)
    M = np.zeros((w, w))
    for i in range(n):
        for j in range(n):
            M[i, j] = A[i, j] * tau
        for j in range(m):
            M[i, n + j] = B[i, j] * tau
    for j in range(nr):
        M[n + ramps[j], n + m + j] = 1.0
    return M


@njit(cache=True)
def augmented_poly(CA, CB, c: int, q: int, V: float, tau: float, ramps, M) -> bool:
    """:func:`augmented` of mode ``(c, q)`` at speed ``V`` into ``M``, ``A``/``B`` from the speed polynomial.

    ``A = CA[0] + V (CA[1] + V CA[2])`` (``B`` from ``CB`` alike; the coefficients of
    :func:`flutter_env.sim.matrices.speed_polynomial`), entry by entry in that order, as the
    NumPy form did, then times ``τ``. False where an entry of ``A`` or ``B`` is not finite.
    """
    n, m = CA.shape[3], CB.shape[4]
    M[:, :] = 0.0
    ok = True
    for i in range(n):
        for j in range(n):
            a = CA[0, c, q, i, j] + V * (CA[1, c, q, i, j] + V * CA[2, c, q, i, j])
            ok = ok and math.isfinite(a)
            M[i, j] = a * tau
        for j in range(m):
            b = CB[0, c, q, i, j] + V * (CB[1, c, q, i, j] + V * CB[2, c, q, i, j])
            ok = ok and math.isfinite(b)
            M[i, n + j] = b * tau
    for j in range(ramps.size):
        M[n + ramps[j], n + m + j] = 1.0
    return ok


@njit(cache=True)
def padded_size(w: int) -> int:
    """``w`` rounded up to a multiple of 4.

    A zero row and column added to the augmented matrix leave every other entry of its
    exponential (and of the squarings) bit for bit as they are: each product term they add
    is an exact zero, skipped (:func:`~flutter_env.sim.expm_batch.matmul_rows`) or subtracted
    from a ``+0``-preserving sum, and the pivot search never picks a zero row. They make every
    row of a product a whole number of 4-wide SIMD vectors, which the compiled loops run ~20 %
    faster (measured on 27 → 28).
    """
    return -(-w // 4) * 4


@njit(cache=True)
def _put_level(T, out, n: int, extra, acc) -> None:
    """``out = ([Φ|Γ0|Γ1]`` with the rows ``extra·[Φ|Γ0|Γ1]`` appended``)ᵀ``, zero padded.

    ``out``'s rows bound the columns of ``T`` read (``T`` may carry zero padding columns);
    ``acc`` is a work array of ``extra``'s shape[0] rows and ``T``'s columns. The appended rows
    are summed over ``i`` in ascending order, a row at a time (SIMD), as a dot product would.
    """
    w, ne = out.shape[0], extra.shape[0]
    acc[:, :] = 0.0
    for r in range(ne):
        for i in range(n):
            e = extra[r, i]
            if e != 0.0:  # (most of the two rows are zeros; a zero term adds nothing to a sum from +0)
                for j in range(acc.shape[1]):
                    acc[r, j] += e * T[i, j]
    for j in range(w):
        for i in range(n):
            out[j, i] = T[i, j]
        for r in range(ne):
            out[j, n + r] = acc[r, j]
        for c in range(n + ne, out.shape[1]):
            out[j, c] = 0.0


@njit(cache=True)
def _double_step(T, new, rows, n: int, m: int, ramps) -> None:
    """Rows ``rows`` of ``new`` = ``[Φ|Γ0|Γ1]`` of step ``2τ`` from ``T``, that of ``τ`` (module doc)."""
    eb.matmul_rows_dense(T, T, new, rows, n)  # (Φ = T[:, :n] is the left factor)
    for i in rows:
        for j in range(n, n + m):
            new[i, j] += T[i, j]
        for j in range(ramps.size):
            c = n + m + j
            new[i, c] = 0.5 * (new[i, c] + T[i, n + ramps[j]] + T[i, c])


@njit(cache=True)
def _levels(TL, rows, n: int, m: int, ramps, extra, out) -> None:
    """``out[k]`` from ``TL[k]``, ``k = K..0``, the rows ``rows`` of ``TL[k-1]`` squared up from ``TL[k]``."""
    K = TL.shape[0] - 1
    acc = np.empty((extra.shape[0], TL.shape[2]))
    for k in range(K, -1, -1):
        _put_level(TL[k], out[k], n, extra, acc)
        if k > 0:
            _double_step(TL[k], TL[k - 1], rows, n, m, ramps)


@njit(cache=True)
def _finish(R, d, TL, rows, n: int, m: int, ramps, extra, out) -> None:
    """Rows ``rows`` of the finest level ``TL[K] = D R D⁻¹`` (``R`` the balanced matrix's
    exponential, as :func:`~flutter_env.sim.expm_batch.balanced_expm` scales it), then the levels."""
    K = TL.shape[0] - 1
    for i in rows:
        for j in range(R.shape[1]):
            TL[K, i, j] = R[i, j] * (d[i] / d[j])
    _levels(TL, rows, n, m, ramps, extra, out)


@njit(cache=True)
def _balanced_set(M, d, K: int, n: int, m: int, ramps, extra, out, W, TL) -> int:
    """:func:`reference_mode_set` from the augmented matrix ``M`` (balanced in place)."""
    w = M.shape[0]
    eb.balance_in_place(M, d)
    deg = eb.pade_degree(eb.one_norm(M))
    every = np.arange(w)
    if deg < 4:
        status = eb.pade_rows(M, eb.PADE[deg], every, np.ones(w, np.bool_), W)
        R = W[8]
    else:
        status, R = 1, eb.expm(M)
    _finish(R, d, TL, every[:n], n, m, ramps, extra, out)
    return deg if status == 0 else -1


@njit(cache=True)
def reference_mode_set(A, B, h: float, K: int, ramps, extra, out, W, TL, d) -> int:
    """:func:`mode_set`, its intermediates kept: ``W`` (Padé work, ``(eb.PADE_WORK, w, w)``), ``TL``
    (the levels' ``[Φ|Γ0|Γ1]``, ``(K+1, n, w)``), ``d`` (the balancing's scale factors, ``(w,)``).

    Returns the Padé degree's row of :data:`~flutter_env.sim.expm_batch.PADE` when the run can
    serve as :func:`speed_rows_mode_set`'s reference, -1 when not (degree 13, or rows swapped).
    """
    M = augmented(A, B, h / 2.0 ** K, ramps, W.shape[1])
    return _balanced_set(M, d, K, A.shape[0], B.shape[1], ramps, extra, out, W, TL)


@njit(cache=True)
def mode_set(A, B, h: float, K: int, ramps, extra, out) -> None:
    """``out[k]`` (k = 0..K): the level-``k`` maps over ``h/2^k`` of one mode (``discretise``'s layout)."""
    n, w = A.shape[0], padded_size(A.shape[0] + B.shape[1] + ramps.size)
    reference_mode_set(A, B, h, K, ramps, extra, out, np.empty((eb.PADE_WORK, w, w)),
                       np.empty((K + 1, n, w)), np.empty(w))


@njit(cache=True)
def _speed_rows_set(M, d, K: int, n: int, m: int, ramps, extra, out, W, TL, rows, is_row, d_ref,
                    deg: int) -> bool:
    """:func:`speed_rows_mode_set` from the augmented matrix ``M`` (balanced in place)."""
    eb.balance_in_place(M, d)
    for i in range(M.shape[0]):
        if not is_row[i] and d[i] != d_ref[i]:
            return False
    if eb.pade_degree(eb.one_norm(M)) != deg or eb.pade_rows(M, eb.PADE[deg], rows, is_row, W) != 0:
        return False
    _finish(W[8], d, TL, rows, n, m, ramps, extra, out)
    return True


@njit(cache=True)
def speed_rows_mode_set(A, B, h: float, K: int, ramps, extra, out, W, TL, rows, is_row, d_ref,
                        deg: int) -> bool:
    """:func:`mode_set` computing only the rows ``rows`` (``is_row`` flags them), the others given.

    ``W``, ``TL`` hold the fixed rows of a :func:`reference_mode_set` run (scale factors
    ``d_ref``, degree row ``deg``) of a mode with the same fixed rows; only the rows ``rows``
    are written. False (``out`` unwritten) where this speed's balancing or Padé degree differ
    from the reference's, or pivoting would swap rows: the caller then computes the whole set.
    """
    w = W.shape[1]
    return _speed_rows_set(augmented(A, B, h / 2.0 ** K, ramps, w), np.empty(w), K, A.shape[0], B.shape[1],
                           ramps, extra, out, W, TL, rows, is_row, d_ref, deg)


def _mode_sets(A, B, h: float, K: int, ramps, extra, mat, slots) -> None:
    """``mat[slots[s], c, q] = mode_set(A[s, c, q], B[s, c, q])`` for every speed ``s`` and mode."""
    n_modes = A.shape[1] * A.shape[2]
    for t in prange(A.shape[0] * n_modes):
        s = t // n_modes
        c = (t % n_modes) // A.shape[2]
        q = t % A.shape[2]
        mode_set(A[s, c, q], B[s, c, q], h, K, ramps, extra, mat[slots[s], c, q])


def _mode_sets_poly(CA, CB, speeds, h: float, K: int, ramps, extra, mat, slots, finite,
                    fast, rows, n_rows, is_row, d_ref, deg, W, TL) -> None:
    """:func:`_mode_sets` with the mode matrices of each speed made here (:func:`augmented_poly`).

    ``finite[s]`` is cleared where a speed's matrices have a non-finite entry (its sets are
    then not computed). The tasks (speed, mode) run in ``W.shape[0]`` chunks, chunk ``t``
    with the work arrays ``W[t]``, ``TL[t]``; mode ``(c, q)`` with ``fast[c, q] = f >= 0`` has
    speed rows ``rows[f, :n_rows[f]]`` (:class:`SpeedRows`).
    """
    n_modes = CA.shape[1] * CA.shape[2]
    n, m = CA.shape[3], CB.shape[4]
    n_tasks = speeds.size * n_modes
    n_chunks = W.shape[0]
    tau = h / 2.0 ** K
    w = W.shape[3]
    for t in prange(n_chunks):
        lo, hi = kr.chunk(n_tasks, n_chunks, t)
        M, d = np.empty((w, w)), np.empty(w)  # (the chunk's augmented matrix and scale factors, and
        WW, TW = np.empty((eb.PADE_WORK, w, w)), np.empty((K + 1, n, w))  # its work for whole sets)
        for task in range(lo, hi):
            s = task // n_modes
            c = (task % n_modes) // CA.shape[2]
            q = task % CA.shape[2]
            if not augmented_poly(CA, CB, c, q, speeds[s], tau, ramps, M):
                finite[s] = False
                continue
            out = mat[slots[s], c, q]
            f = fast[c, q]
            if f >= 0:
                if _speed_rows_set(M, d, K, n, m, ramps, extra, out, W[t, f], TL[t, f], rows[f, :n_rows[f]],
                                   is_row[f], d_ref[f], deg[f]):
                    continue
                augmented_poly(CA, CB, c, q, speeds[s], tau, ramps, M)  # (balanced in place: again)
            _balanced_set(M, d, K, n, m, ramps, extra, out, WW, TW)


#: :func:`_mode_sets` over every core, and on one thread (a few speeds: no thread wake-up, which
#: on a busy machine costs more than the work).
mode_sets, mode_sets_serial = parallel_and_serial(_mode_sets)
#: :func:`_mode_sets_poly` over every core, and on one thread.
mode_sets_poly, mode_sets_poly_serial = parallel_and_serial(_mode_sets_poly)
#: Fewest new speeds of one call worth the parallel :data:`mode_sets`.
PARALLEL_SPEEDS = 8


#: Speed [m/s] of :class:`SpeedRows`' reference runs.
REFERENCE_SPEED = 800.0


def speed_rows(CA: np.ndarray, CB: np.ndarray, c: int, q: int) -> np.ndarray | None:
    """The speed rows of mode ``(c, q)`` (state indices, ascending), None where every row is one.

    The rows of ``A`` or ``B`` with an entry that depends on the speed (``CA[1]``, ``CA[2]``
    non-zero) and, repeatedly, every row with a non-zero entry (at some speed) in the column
    of a speed row: the other rows (and the augmented matrix's input rows) then read only one
    another, at every speed.
    """
    depends = (CA[1:, c, q] != 0).any(axis=(0, 2)) | (CB[1:, c, q] != 0).any(axis=(0, 2))
    reads = (CA[:, c, q] != 0).any(axis=0)  # reads[i, j]: row i has an entry in column j
    speed = depends.copy()
    while True:
        grown = speed | reads[:, speed].any(axis=1)
        if (grown == speed).all():
            break
        speed = grown
    if speed.all() or not speed.any():
        return None
    return np.flatnonzero(speed).astype(np.int64)


class SpeedRows:
    """Reference runs and per-thread work arrays of the modes with fixed rows (module doc).

    ``args`` are :func:`mode_sets_poly`'s arguments after ``finite``. The references are made
    once, at :data:`REFERENCE_SPEED` (any speed would serve where its balancing scales the
    fixed rows as at the speeds asked for; this one, inside the paper's LCO range and the
    training range, does for every speed from 0 to ~1275 m/s of the default model: above,
    the balancing scales one input column by 2⁻¹ more and those speeds get whole sets); a mode
    whose reference run cannot serve (:func:`reference_mode_set`) gets none.
    """

    def __init__(self, CA: np.ndarray, CB: np.ndarray, h: float, K: int, ramps: np.ndarray,
                 extra: np.ndarray):
        self._poly, self._h, self._K, self._ramps, self._extra = (CA, CB), h, K, ramps, extra
        n, m = CA.shape[3], CB.shape[4]
        self.w = int(padded_size(n + m + ramps.size))
        modes = [(c, q, r) for c in range(CA.shape[1]) for q in range(CA.shape[2])
                 if (r := speed_rows(CA, CB, c, q)) is not None]
        n_fast, n_chunks = len(modes), kr.scratch_rows()
        self.modes = [(c, q) for c, q, _ in modes]
        self.fast = np.full(CA.shape[1:3], -1, np.int64)
        self.rows = np.zeros((n_fast, n), np.int64)
        self.n_rows = np.zeros(n_fast, np.int64)
        self.is_row = np.zeros((n_fast, self.w), np.bool_)
        for f, (_, _, r) in enumerate(modes):
            self.rows[f, :r.size], self.n_rows[f] = r, r.size
            self.is_row[f, r] = True
        self.d_ref = np.ones((n_fast, self.w))
        self.deg = np.full(n_fast, -1, np.int64)
        self.W = aligned_empty((n_chunks, n_fast, eb.PADE_WORK, self.w, self.w))
        self.TL = aligned_empty((n_chunks, n_fast, K + 1, n, self.w))
        self.prepared = False

    def prepare(self) -> None:
        """Make the references (once) and copy them to every thread's work arrays."""
        if self.prepared:
            return
        CA, CB = self._poly
        speed = REFERENCE_SPEED
        A, B = (np.ascontiguousarray(k[0] + speed * (k[1] + speed * k[2])) for k in (CA, CB))
        if not (np.isfinite(A).all() and np.isfinite(B).all()):
            self.prepared = True  # (no references: every set is computed whole)
            return
        out = np.empty((self._K + 1, CA.shape[3] + kr.NXI, self.w))
        for f, (c, q) in enumerate(self.modes):
            self.deg[f] = reference_mode_set(A[c, q], B[c, q], self._h, self._K, self._ramps, self._extra,
                                             out, self.W[0, f], self.TL[0, f], self.d_ref[f])
            self.fast[c, q] = f if self.deg[f] >= 0 else -1
        self.W[1:] = self.W[0]
        self.TL[1:] = self.TL[0]
        self.prepared = True

    @property
    def args(self) -> tuple:
        return self.fast, self.rows, self.n_rows, self.is_row, self.d_ref, self.deg, self.W, self.TL
