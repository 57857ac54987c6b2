"""Compiled matrix exponentials of the fast integrator's modes: Padé, balancing, products, solve.

``e^M`` is the Padé approximant ``r_m(M) = (V - U)⁻¹(V + U)`` of degree ``m = 3, 5, 7, 9``
or ``13`` chosen by ``‖M‖₁ ≤ θ_m`` (scaling and squaring beyond ``θ13``; Higham 2005, the
algorithm of ``scipy.linalg.expm``) after a power-of-two balancing ``D⁻¹MD`` (an exact
similarity; the model's augmented matrices have norms ~1e11 from the gear scales).

The products, the Padé sums and the solve can work on a subset of rows, the other rows
given (:func:`pade_rows`): how :mod:`flutter_env.sim.mode_sets` reuses the rows of a mode
that do not depend on the flight speed. Small dense linear algebra written out in loops:
BLAS/LAPACK calls on 30×30 matrices gain nothing from threads, and a threaded OpenBLAS on a
busy machine turns a 30 µs expm into milliseconds (measured: 7.6 ms against 0.03 ms single-threaded).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: ``θ_m``: largest ``‖M‖₁`` for which the degree-``m`` Padé approximant is exact to round-off.
_THETA = np.array([1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                   2.097847961257068e0, 5.371920351148152e0])
#: Padé coefficients ``b_0..b_m`` of degrees 3, 5, 7, 9 (rows, zero padded) and 13.
PADE = np.array([[120.0, 60.0, 12.0, 1.0] + [0.0] * 6,
                  [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0] + [0.0] * 4,
                  [17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0, 0.0, 0.0],
                  [17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0,
                   110880.0, 3960.0, 90.0, 1.0]])
_PADE13 = np.array([64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
                    129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
                    40840800.0, 960960.0, 16380.0, 182.0, 1.0])


@njit(cache=True)
def matmul_rows(A, B, C, rows, m: int) -> None:
    """``C[i] = A[i, :m] B[:m]`` for each row ``i`` in ``rows`` (the other rows of ``C`` untouched).

    Two rows of ``C`` per pass over ``B`` (each row of ``B`` loaded once for both). Each
    entry's terms are added in ``k`` order and exact zeros of ``A`` skipped, as in the plain
    row-by-row loop: the same bits, whichever rows are paired.
    """
    p = B.shape[1]
    for r in rows:
        for j in range(p):
            C[r, j] = 0.0
    n_rows = rows.size
    for q in range(0, n_rows - 1, 2):
        i, i1 = rows[q], rows[q + 1]
        for k in range(m):
            a0 = A[i, k]
            a1 = A[i1, k]
            if a0 != 0.0 and a1 != 0.0:
                for j in range(p):
                    b = B[k, j]
                    C[i, j] += a0 * b
                    C[i1, j] += a1 * b
            elif a0 != 0.0:
                for j in range(p):
                    C[i, j] += a0 * B[k, j]
            elif a1 != 0.0:
                for j in range(p):
                    C[i1, j] += a1 * B[k, j]
    if n_rows % 2:
        i = rows[n_rows - 1]
        for k in range(m):
            a = A[i, k]
            if a != 0.0:
                for j in range(p):
                    C[i, j] += a * B[k, j]


@njit(cache=True)
def matmul_rows_dense(A, B, C, rows, m: int) -> None:
    """:func:`matmul_rows` four rows of ``C`` per pass, for a dense ``A`` (the same bits).

    A row of ``B`` loaded once for four rows; where one of the four factors is zero, each row
    on its own. Measured on the squarings of a level map (19 × 19 × 28, aligned arrays): 1.19
    µs against 1.57 µs two rows per pass; slower on the sparse Padé products (1.2 against 1.0).
    """
    p = B.shape[1]
    n4 = rows.size - rows.size % 4
    for q in range(0, n4, 4):
        i0, i1, i2, i3 = rows[q], rows[q + 1], rows[q + 2], rows[q + 3]
        for j in range(p):
            C[i0, j] = C[i1, j] = C[i2, j] = C[i3, j] = 0.0
        for k in range(m):
            a0, a1, a2, a3 = A[i0, k], A[i1, k], A[i2, k], A[i3, k]
            if a0 != 0.0 and a1 != 0.0 and a2 != 0.0 and a3 != 0.0:
                for j in range(p):
                    b = B[k, j]
                    C[i0, j] += a0 * b
                    C[i1, j] += a1 * b
                    C[i2, j] += a2 * b
                    C[i3, j] += a3 * b
            else:
                for i, a in ((i0, a0), (i1, a1), (i2, a2), (i3, a3)):
                    if a != 0.0:
                        for j in range(p):
                            C[i, j] += a * B[k, j]
    matmul_rows(A, B, C, rows[n4:], m)


@njit(cache=True)
def leading_rows(B) -> int:
    """``1 +`` the last row of ``B`` with a non-zero (0 for a zero matrix): the rows a product ``A B`` reads.

    The terms ``A[i, k] B[k, j]`` of the zero rows ``k`` below are zeros, which
    :func:`matmul_rows` may skip (the same bits): the inputs' rows of the augmented
    matrix's powers are zeros, a third of each Padé product.
    """
    for k in range(B.shape[0] - 1, -1, -1):
        for j in range(B.shape[1]):
            if B[k, j] != 0.0:
                return k + 1
    return 0


@njit(cache=True)
def _matmul(A, B):
    C = np.empty((A.shape[0], B.shape[1]))
    matmul_rows(A, B, C, np.arange(A.shape[0]), A.shape[1])
    return C


@njit(cache=True)
def solve_rows(LU, Xf, X, rows, is_row) -> int:
    """Rows ``rows`` of ``X = A⁻¹B`` by Gaussian elimination with partial pivoting, in place.

    On entry ``LU`` holds ``A`` and ``Xf`` holds ``B`` in the rows ``rows``; on exit those rows
    hold ``A``'s eliminated rows, ``B``'s forward-eliminated rows and (``X``) the solution.
    With every row in ``rows`` this is the whole solve. With a subset, the other rows must
    already hold their final values in all three arrays, from a solve of a matrix that
    agrees with ``A`` in those rows and has zeros in their columns of ``rows``
    (:mod:`flutter_env.sim.mode_sets`): those rows are then eliminated only by one another,
    so their values are those of this matrix too, bit for bit. Returns 0, 1 when rows were
    swapped (every row given), -1 when a subset would need a swap (nothing usable then).
    """
    n = LU.shape[0]
    status = 0
    for k in range(n):
        p = k
        big = abs(LU[k, k])
        for i in rows:
            if i > k and abs(LU[i, k]) > big:
                big, p = abs(LU[i, k]), i
        if p != k:
            if rows.size < n:
                return -1
            status = 1
            for j in range(n):
                LU[k, j], LU[p, j] = LU[p, j], LU[k, j]
            for j in range(Xf.shape[1]):
                Xf[k, j], Xf[p, j] = Xf[p, j], Xf[k, j]
        piv = LU[k, k]
        for i in rows:
            if i <= k or LU[i, k] == 0.0:  # (no division for a zero: it gives f = 0, skipped)
                continue
            f = LU[i, k] / piv
            if f != 0.0:
                for j in range(k, n):
                    LU[i, j] -= f * LU[k, j]
                for j in range(Xf.shape[1]):
                    Xf[i, j] -= f * Xf[k, j]
    # back substitution by rows (each entry's terms subtracted in the same order as a dot
    # product would, so the same bits; the rows are SIMD loops). A zero term is skipped: ``x - 0``
    # is ``x`` for finite values but ``-0``, and no entry here is ``-0`` before its division (sums
    # and differences of values that are not ``-0`` never give ``-0``; the Padé sums start from ``+0``)
    for k in range(n - 1, -1, -1):
        if not is_row[k]:
            continue
        for j in range(X.shape[1]):
            X[k, j] = Xf[k, j]
        for i in range(k + 1, n):
            f = LU[k, i]
            if f != 0.0:
                for j in range(X.shape[1]):
                    X[k, j] -= f * X[i, j]
        piv = LU[k, k]
        for j in range(X.shape[1]):
            X[k, j] = X[k, j] / piv
    return status


@njit(cache=True)
def _solve(A, B):
    """``A⁻¹ B`` (:func:`solve_rows` over every row)."""
    n = A.shape[0]
    X = np.empty_like(B)
    solve_rows(A.copy(), B.copy(), X, np.arange(n), np.ones(n, np.bool_))
    return X


@njit(cache=True)
def one_norm(A) -> float:
    nrm = 0.0
    for j in range(A.shape[1]):
        s = 0.0
        for i in range(A.shape[0]):
            s += abs(A[i, j])
        nrm = max(nrm, s)
    return nrm


#: Work matrices of :func:`pade_rows` (``W[i]``): ``A²``, two power buffers, ``U0``, ``V``, ``U``,
#: the eliminated ``V - U``, the forward-eliminated ``V + U`` and the result.
PADE_WORK = 9


@njit(cache=True)
def pade_rows(A, b, rows, is_row, W) -> int:
    """Rows ``rows`` of ``r_m(A)`` for odd ``m <= 9`` (``b`` its coefficients) into ``W[8]``.

    ``U = A Σ b_{2j+1} A^{2j}``, ``V = Σ b_{2j} A^{2j}``, ``r_m = (V - U)⁻¹(V + U)``, each
    intermediate in its work matrix of ``W`` (:data:`PADE_WORK`), entry by entry in the order
    of the NumPy expressions ``b1·I + b3·A²``, ``U0 += b5·A⁴``, ...; ``is_row`` flags ``rows``.
    With a subset of rows, the other rows of ``W[0]``, ``W[3]`` and ``W[6:9]`` must hold those of
    a matrix that agrees with ``A`` in them and has zeros in their columns of ``rows``
    (:func:`solve_rows`). Returns :func:`solve_rows`' status.
    """
    m = 3
    while m < b.size - 1 and b[m + 1] != 0.0:
        m += 2
    n = A.shape[0]
    A2, U0, V, U, LU, Xf = W[0], W[3], W[4], W[5], W[6], W[7]
    matmul_rows(A, A, A2, rows, leading_rows(A))
    for i in rows:
        for j in range(n):
            e = 1.0 if i == j else 0.0
            U0[i, j] = b[1] * e + b[3] * A2[i, j]
            V[i, j] = b[0] * e + b[2] * A2[i, j]
    P = A2
    n2 = leading_rows(A2)  # (the whole of A2: rows not in ``rows`` are given)
    for j in range(2, (m + 1) // 2):
        Pn = W[1 + j % 2]  # (A⁴ in W[1], A⁶ in W[2], A⁸ in W[1]: never the power it is made from)
        matmul_rows(P, A2, Pn, rows, n2)
        for i in rows:
            for c in range(n):
                U0[i, c] += b[2 * j + 1] * Pn[i, c]
                V[i, c] += b[2 * j] * Pn[i, c]
        P = Pn
    matmul_rows(A, U0, U, rows, n)
    for i in rows:
        for j in range(n):
            LU[i, j] = V[i, j] - U[i, j]
            Xf[i, j] = V[i, j] + U[i, j]
    return solve_rows(LU, Xf, W[8], rows, is_row)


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
def pade_degree(nrm: float) -> int:
    """Row of :data:`PADE` (degrees 3, 5, 7, 9) exact for ``‖A‖₁ = nrm``; 4: degree 13 (and squaring)."""
    for d in range(4):
        if nrm <= _THETA[d]:
            return d
    return 4


@njit(cache=True)
def expm(A):
    """``e^A`` by Padé with scaling and squaring, the degree chosen by ``‖A‖₁`` (Higham 2005).

    Meant for a balanced, moderately sized matrix (:func:`balance`).
    """
    nrm = one_norm(A)
    d = pade_degree(nrm)
    if d < 4:
        n = A.shape[0]
        W = np.empty((PADE_WORK, n, n))
        pade_rows(A, PADE[d], np.arange(n), np.ones(n, np.bool_), W)
        return W[8].copy()
    sq = 0
    if nrm > _THETA[4]:
        sq = int(math.ceil(math.log2(nrm / _THETA[4])))
    R = _pade13(A / (2.0 ** sq))
    for _ in range(sq):
        R = _matmul(R, R)
    return R


@njit(cache=True)
def balance_in_place(Mb, d) -> None:
    """``Mb ← D⁻¹ Mb D``, ``d`` the powers of two of ``D``: :func:`balance` on ``Mb`` itself."""
    n = Mb.shape[0]
    d[:] = 1.0
    # the off-diagonal non-zeros of each row (their columns) and of each column (their rows),
    # in ascending order, as the dense loop adds them
    row_nz = np.empty((n, n), np.int64)
    col_nz = np.empty((n, n), np.int64)
    n_row = np.zeros(n, np.int64)
    n_col = np.zeros(n, np.int64)
    for i in range(n):  # (one pass by rows: row i comes to each column's list in ascending order)
        for j in range(n):
            if j != i and Mb[i, j] != 0.0:
                row_nz[i, n_row[i]] = j
                n_row[i] += 1
                col_nz[j, n_col[j]] = i
                n_col[j] += 1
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


@njit(cache=True)
def balance(M):
    """``(D⁻¹MD, d)``, ``D = diag(d)`` powers of two: off-diagonal row and column 1-norms of similar size.

    The scaling loop of EISPACK ``balanc`` / LAPACK ``dgebal`` without permutations (radix 2,
    a row/column pair rescaled while that shrinks their norm sum by 5 % or more). The sums
    and rescalings run over the off-diagonal entries that are not exact zeros, listed once (a
    power-of-two scaling keeps a zero zero): the dense loop's bits, as a zero adds nothing to
    a sum and scales to itself; the augmented matrices are ~90 % zeros.
    """
    Mb = M.copy()
    d = np.ones(M.shape[0])
    balance_in_place(Mb, d)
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
