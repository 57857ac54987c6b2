"""Compiled matrix exponentials and hold maps of the fast integrator's modes, many at once.

``e^M`` is the Padé approximant ``r_m(M) = (V - U)⁻¹(V + U)`` of degree ``m = 3, 5, 7, 9``
or ``13`` chosen by ``‖M‖₁ ≤ θ_m`` (scaling and squaring beyond ``θ13``; Higham 2005, the
algorithm of ``scipy.linalg.expm``) after a power-of-two balancing ``D⁻¹MD`` (an exact
similarity; the model's augmented matrices have norms ~1e11 from the gear scales).

One mode's matrix set (:func:`mode_set`, see :func:`flutter_env.sim.matrices.discretise`)
takes one exponential of the augmented matrix over the finest step ``h/2^K`` and ``K``
squarings of ``T = [Φ | Γ0 | Γ1]``::

    Φ' = Φ²,   Γ0' = ΦΓ0 + Γ0,   Γ1' = (ΦΓ1 + Γ0[:, ramps] + Γ1)/2    (the doubled step)

:func:`mode_sets` fills the sets of many speeds × modes in one parallel call. Small dense
linear algebra written out in loops: BLAS/LAPACK calls on 30×30 matrices gain nothing
from threads, and a threaded OpenBLAS on a busy machine turns a 30 µs expm into
milliseconds (measured: 7.6 ms against 0.03 ms single-threaded).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from flutter_env.model.jit import parallel_and_serial

#: ``θ_m``: largest ``‖M‖₁`` for which the degree-``m`` Padé approximant is exact to round-off.
_THETA = np.array([1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                   2.097847961257068e0, 5.371920351148152e0])
#: Padé coefficients ``b_0..b_m`` of degrees 3, 5, 7, 9 (rows, zero padded) and 13.
_PADE = np.array([[120.0, 60.0, 12.0, 1.0] + [0.0] * 6,
                  [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0] + [0.0] * 4,
                  [17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0, 0.0, 0.0],
                  [17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0,
                   110880.0, 3960.0, 90.0, 1.0]])
_PADE13 = np.array([64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
                    129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
                    40840800.0, 960960.0, 16380.0, 182.0, 1.0])


@njit(cache=True)
def _matmul_into(A, B, C) -> None:
    """``C = A B``, two rows of ``C`` per pass over ``B`` (each row of ``B`` loaded once for both).

    Each entry's terms are added in ``k`` order and exact zeros of ``A`` skipped, as in the
    plain row-by-row loop: the same bits.
    """
    n, m, p = A.shape[0], A.shape[1], B.shape[1]
    C[:, :] = 0.0
    for i in range(0, n - 1, 2):
        for k in range(m):
            a0 = A[i, k]
            a1 = A[i + 1, k]
            if a0 != 0.0 and a1 != 0.0:
                for j in range(p):
                    b = B[k, j]
                    C[i, j] += a0 * b
                    C[i + 1, j] += a1 * b
            elif a0 != 0.0:
                for j in range(p):
                    C[i, j] += a0 * B[k, j]
            elif a1 != 0.0:
                for j in range(p):
                    C[i + 1, j] += a1 * B[k, j]
    if n % 2:
        for k in range(m):
            a = A[n - 1, k]
            if a != 0.0:
                for j in range(p):
                    C[n - 1, j] += a * B[k, j]


@njit(cache=True)
def _matmul(A, B):
    C = np.empty((A.shape[0], B.shape[1]))
    _matmul_into(A, B, C)
    return C


@njit(cache=True)
def _solve(A, B):
    """``A⁻¹ B`` by Gaussian elimination with partial pivoting."""
    n = A.shape[0]
    M = A.copy()
    X = B.copy()
    for k in range(n):
        p = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > big:
                big, p = abs(M[i, k]), i
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            for j in range(X.shape[1]):
                X[k, j], X[p, j] = X[p, j], X[k, j]
        piv = M[k, k]
        for i in range(k + 1, n):
            f = M[i, k] / piv
            if f != 0.0:
                for j in range(k, n):
                    M[i, j] -= f * M[k, j]
                for j in range(X.shape[1]):
                    X[i, j] -= f * X[k, j]
    # back substitution by rows (each entry's terms subtracted in the same order as a dot
    # product would, so the same bits; the rows are SIMD loops)
    for k in range(n - 1, -1, -1):
        for i in range(k + 1, n):
            f = M[k, i]
            for j in range(X.shape[1]):
                X[k, j] -= f * X[i, j]
        piv = M[k, k]
        for j in range(X.shape[1]):
            X[k, j] = X[k, j] / piv
    return X


@njit(cache=True)
def _one_norm(A) -> float:
    nrm = 0.0
    for j in range(A.shape[1]):
        s = 0.0
        for i in range(A.shape[0]):
            s += abs(A[i, j])
        nrm = max(nrm, s)
    return nrm


@njit(cache=True)
def _pade_low(A, b):
    """``r_m(A)`` for odd ``m <= 9`` (``b`` its coefficients).

    ``U = A Σ b_{2j+1} A^{2j}``, ``V = Σ b_{2j} A^{2j}``.
    """
    m = 3
    while m < b.size - 1 and b[m + 1] != 0.0:
        m += 2
    eye = np.eye(A.shape[0])
    A2 = _matmul(A, A)
    P = A2
    U0 = b[1] * eye + b[3] * A2
    V = b[0] * eye + b[2] * A2
    for j in range(2, (m + 1) // 2):
        P = _matmul(P, A2)
        U0 += b[2 * j + 1] * P
        V += b[2 * j] * P
    U = _matmul(A, U0)
    return _solve(V - U, V + U)


@njit(cache=True)
def _pade13(X):
    b = _PADE13
    X2 = _matmul(X, X)
    X4 = _matmul(X2, X2)
    X6 = _matmul(X4, X2)
    eye = np.eye(X.shape[0])
    W1 = b[13] * X6 + b[11] * X4 + b[9] * X2
    W2 = b[7] * X6 + b[5] * X4 + b[3] * X2 + b[1] * eye
    U = _matmul(X, _matmul(X6, W1) + W2)
    Z1 = b[12] * X6 + b[10] * X4 + b[8] * X2
    V = _matmul(X6, Z1) + b[6] * X6 + b[4] * X4 + b[2] * X2 + b[0] * eye
    return _solve(V - U, V + U)


@njit(cache=True)
def expm(A):
    """``e^A`` by Padé with scaling and squaring, the degree chosen by ``‖A‖₁`` (Higham 2005).

    Meant for a balanced, moderately sized matrix (:func:`balance`).
    """
    nrm = _one_norm(A)
    for d in range(4):
        if nrm <= _THETA[d]:
            return _pade_low(A, _PADE[d])
    sq = 0
    if nrm > _THETA[4]:
        sq = int(math.ceil(math.log2(nrm / _THETA[4])))
    R = _pade13(A / (2.0 ** sq))
    for _ in range(sq):
        R = _matmul(R, R)
    return R


@njit(cache=True)
def balance(M):
    """``(D⁻¹MD, d)``, ``D = diag(d)`` powers of two: off-diagonal row and column 1-norms of similar size.

    The scaling loop of EISPACK ``balanc`` / LAPACK ``dgebal`` without permutations (radix 2,
    a row/column pair rescaled while that shrinks their norm sum by 5 % or more). The sums
    and rescalings run over the off-diagonal entries that are not exact zeros, listed once (a
    power-of-two scaling keeps a zero zero): the dense loop's bits, as a zero adds nothing to
    a sum and scales to itself; the augmented matrices are ~90 % zeros.
    """
    n = M.shape[0]
    Mb = M.copy()
    d = np.ones(n)
    # the off-diagonal non-zeros of each row (their columns) and of each column (their rows),
    # in ascending order, as the dense loop adds them
    row_nz = np.empty((n, n), np.int64)
    col_nz = np.empty((n, n), np.int64)
    n_row = np.zeros(n, np.int64)
    n_col = np.zeros(n, np.int64)
    for i in range(n):
        for j in range(n):
            if j != i and Mb[i, j] != 0.0:
                row_nz[i, n_row[i]] = j
                n_row[i] += 1
            if j != i and Mb[j, i] != 0.0:
                col_nz[i, n_col[i]] = j
                n_col[i] += 1
    converged = False
    while not converged:
        converged = True
        for i in range(n):
            c = 0.0
            r = 0.0
            for q in range(n_col[i]):
                c += abs(Mb[col_nz[i, q], i])
            for q in range(n_row[i]):
                r += abs(Mb[i, row_nz[i, q]])
            if c == 0.0 or r == 0.0 or not (math.isfinite(c) and math.isfinite(r)):
                continue
            s = c + r
            f = 1.0
            while c < r / 2.0:
                f *= 2.0
                c *= 4.0
            while c >= r * 2.0:
                f /= 2.0
                c /= 4.0
            if (c + r) / f < 0.95 * s:
                converged = False
                d[i] *= f
                Mb[i, i] = Mb[i, i] / f * f  # (the dense loop divides the diagonal, then multiplies it)
                for q in range(n_row[i]):
                    Mb[i, row_nz[i, q]] /= f
                for q in range(n_col[i]):
                    Mb[col_nz[i, q], i] *= f
    return Mb, d


@njit(cache=True)
def balanced_expm(M):
    """``e^M`` of a badly scaled matrix: ``D e^{D⁻¹MD} D⁻¹`` (:func:`balance`, :func:`expm`)."""
    Mb, d = balance(M)
    E = expm(Mb)
    for i in range(E.shape[0]):
        for j in range(E.shape[1]):
            E[i, j] *= d[i] / d[j]
    return E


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
def padded_size(w: int) -> int:
    """``w`` rounded up to a multiple of 4.

    A zero row and column added to the augmented matrix leave every other entry of its
    exponential (and of the squarings) bit for bit as they are: each product term they add
    is an exact zero, skipped (``_matmul``) or subtracted from a ``+0``-preserving sum, and the
    pivot search never picks a zero row. They make every row of a product a whole number of
    4-wide SIMD vectors, which the compiled loops run ~20 % faster (measured on 27 → 28).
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
    for i in range(n):
        for r in range(ne):
            e = extra[r, i]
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
def _double_step(T, new, P, n: int, m: int, ramps) -> None:
    """``new`` = ``[Φ|Γ0|Γ1]`` of step ``2τ`` from ``T``, that of ``τ`` (formulas in the module doc).

    ``P`` is an ``(n, n)`` work array (a contiguous copy of ``Φ``).
    """
    P[:, :] = T[:, :n]
    _matmul_into(P, T, new)
    for i in range(n):
        for j in range(n, n + m):
            new[i, j] += T[i, j]
        for j in range(ramps.size):
            c = n + m + j
            new[i, c] = 0.5 * (new[i, c] + T[i, n + ramps[j]] + T[i, c])


@njit(cache=True)
def mode_set(A, B, h: float, K: int, ramps, extra, out) -> None:
    """``out[k]`` (k = 0..K): the level-``k`` maps over ``h/2^k`` of one mode (``discretise``'s layout)."""
    n, m = A.shape[0], B.shape[1]
    E = balanced_expm(augmented(A, B, h / 2.0 ** K, ramps, padded_size(n + m + ramps.size)))
    T = E[:n, :].copy()
    new = np.empty_like(T)
    P = np.empty((n, n))
    acc = np.empty((extra.shape[0], T.shape[1]))
    for k in range(K, -1, -1):
        _put_level(T, out[k], n, extra, acc)
        if k > 0:
            _double_step(T, new, P, n, m, ramps)
            T, new = new, T


def _mode_sets(A, B, h: float, K: int, ramps, extra, mat, slots) -> None:
    """``mat[slots[s], c, q] = mode_set(A[s, c, q], B[s, c, q])`` for every speed ``s`` and mode."""
    n_modes = A.shape[1] * A.shape[2]
    for t in prange(A.shape[0] * n_modes):
        s = t // n_modes
        c = (t % n_modes) // A.shape[2]
        q = t % A.shape[2]
        mode_set(A[s, c, q], B[s, c, q], h, K, ramps, extra, mat[slots[s], c, q])


def _mode_sets_poly(CA, CB, speeds, h: float, K: int, ramps, extra, mat, slots, finite) -> None:
    """:func:`_mode_sets` with the mode matrices of each speed ``V`` evaluated here, per mode.

    ``A = CA[0] + V (CA[1] + V CA[2])`` (``B`` from ``CB`` alike; the coefficients of
    :func:`flutter_env.sim.matrices.speed_polynomial`), entry by entry in that order, as the
    NumPy form did, in each task's own small arrays (no ``(S, 2, 3, n, n)`` temporaries).
    ``finite[s]`` is cleared where a speed's matrices have a non-finite entry (its sets are
    then not computed).
    """
    n_modes = CA.shape[1] * CA.shape[2]
    n, m = CA.shape[3], CB.shape[4]
    for t in prange(speeds.size * n_modes):
        s = t // n_modes
        c = (t % n_modes) // CA.shape[2]
        q = t % CA.shape[2]
        V = speeds[s]
        A = np.empty((n, n))
        B = np.empty((n, m))
        ok = True
        for i in range(n):
            for j in range(n):
                A[i, j] = CA[0, c, q, i, j] + V * (CA[1, c, q, i, j] + V * CA[2, c, q, i, j])
                ok = ok and math.isfinite(A[i, j])
            for j in range(m):
                B[i, j] = CB[0, c, q, i, j] + V * (CB[1, c, q, i, j] + V * CB[2, c, q, i, j])
                ok = ok and math.isfinite(B[i, j])
        if ok:
            mode_set(A, B, h, K, ramps, extra, mat[slots[s], c, q])
        else:
            finite[s] = False


#: :func:`_mode_sets` over every core, and on one thread (a few speeds: no thread wake-up, which
#: on a busy machine costs more than the work).
mode_sets, mode_sets_serial = parallel_and_serial(_mode_sets)
#: :func:`_mode_sets_poly` over every core, and on one thread.
mode_sets_poly, mode_sets_poly_serial = parallel_and_serial(_mode_sets_poly)
#: Fewest new speeds of one call worth the parallel :data:`mode_sets`.
PARALLEL_SPEEDS = 8
