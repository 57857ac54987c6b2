"""The compiled matrix exponential and the per-speed matrix sets against scipy (tests/sim)."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sla

from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.friction import TABLE4_RANGES
from flutter_env.model.parameters import default_params
from flutter_env.sim import expm_batch as eb
from flutter_env.sim import mode_sets as msets
from flutter_env.sim.matrices import (
    _RAMPS,
    DEFAULT_LEVELS,
    DEFAULT_SUBSTEP,
    MatrixSets,
    kernel_rows,
    mode_matrices,
    speed_polynomial,
)

#: Speeds [m/s]: the training range 600–1050 and beyond it.
SPEEDS = (300.0, 600.0, 777.7, 1050.0, 1500.0)


def _system(**lugre) -> FinActuatorSystem:
    p = default_params()
    return FinActuatorSystem(replace(p, friction=replace(p.friction, enabled=True, **lugre)))


def _table4_corners():
    """The viscous corners of Table 4 (σ1, σ2 enter the matrices; σ0, Fc, Fs, Vs do not)."""
    return [dict(sigma1=s1, sigma2=s2) for s1, s2 in itertools.product(TABLE4_RANGES["sigma1"],
                                                                       TABLE4_RANGES["sigma2"])]


def _scipy_set(A, B, h, K, extra, n_out):
    """The matrix set of one mode with every level from scipy's balanced expm (the reference)."""
    n = A.shape[0]
    out = np.zeros((K + 1, n + 8, n_out))
    for k in range(K + 1):
        M = msets.augmented(A, np.ascontiguousarray(B), h / 2**k, _RAMPS)
        Mb, (sc, _) = sla.matrix_balance(M, permute=False, separate=True)
        T = (sla.expm(Mb) * sc[:, None] / sc[None, :])[:n]
        out[k, :, :n] = T.T
        out[k, :, n:n + 2] = (extra @ T).T
    return out


@pytest.mark.parametrize("scale", [0.005, 0.1, 0.5, 1.5, 4.0, 60.0])
def test_expm_matches_scipy_in_every_pade_degree(scale):
    rng = np.random.default_rng(1)
    for _ in range(3):
        A = rng.standard_normal((27, 27))
        A *= scale / np.abs(A).sum(axis=0).max()  # ‖A‖₁ = scale: degrees 3, 5, 7, 9, 13 and squaring
        E = sla.expm(A)
        assert np.max(np.abs(eb.expm(A) - E)) <= 1e-13 * np.abs(E).max()


def test_balancing_is_an_exact_power_of_two_similarity():
    system = _system()
    A, B = mode_matrices(system, 800.0)[1][0]
    M = msets.augmented(A, np.ascontiguousarray(B), DEFAULT_SUBSTEP, _RAMPS)
    Mb, d = eb.balance(M)
    assert np.all(np.log2(d) == np.round(np.log2(d)))
    assert np.array_equal(Mb, M * d[None, :] / d[:, None])
    ref = sla.matrix_balance(M, permute=False)[0]  # LAPACK dgebal
    assert np.abs(Mb).sum(axis=0).max() <= 2.0 * np.abs(ref).sum(axis=0).max()


@pytest.mark.parametrize("lugre, speeds", [({}, SPEEDS)] + [(c, (600.0, 1050.0)) for c in _table4_corners()])
def test_matrix_sets_match_scipy_over_speeds_and_table4(lugre, speeds):
    """Every level of every mode within 1e-12 (relative to each block's largest entry) of scipy."""
    system = _system(**lugre)
    sets = MatrixSets(system)
    slots = sets.slots(speeds)
    n = system.layout.n_lin
    extra = kernel_rows(system)[2:4]
    for speed, s in zip(speeds, slots, strict=True):
        for c, row in enumerate(mode_matrices(system, speed)):
            for q, (A, B) in enumerate(row):
                ref = _scipy_set(A, B, DEFAULT_SUBSTEP, DEFAULT_LEVELS, extra, sets.mat.shape[-1])
                got = sets.mat[s, c, q]
                for blk in (slice(0, n), slice(n, n + 6), slice(n + 6, n + 8)):  # Φ, Γ0, Γ1 rows
                    for k in range(DEFAULT_LEVELS + 1):
                        r = ref[k, blk]
                        assert np.max(np.abs(got[k, blk] - r)) <= 1e-12 * np.abs(r).max(), (speed, c, q, k)


def test_mode_matrices_are_quadratic_in_speed():
    system = _system()
    CA, CB = speed_polynomial(system)
    for v in SPEEDS:
        for c, row in enumerate(mode_matrices(system, v)):
            for q, (A, B) in enumerate(row):
                for coef, direct in ((CA, A), (CB, B)):
                    poly = coef[0, c, q] + v * (coef[1, c, q] + v * coef[2, c, q])
                    assert np.all(np.abs(poly - direct) <= 1e-13 * np.abs(direct).max())


def test_batched_sets_equal_one_at_a_time_and_released_slots_are_reused():
    system = _system()
    batched = MatrixSets(system)
    single = MatrixSets(system)
    slots = batched.slots([900.0, 650.0, 900.0, 1001.5])
    assert slots[0] == slots[2] and len(batched) == 3 and batched.n_computed == 3
    for v, s in zip((900.0, 650.0, 1001.5), slots[[0, 1, 3]], strict=True):
        assert np.array_equal(batched.mat[s], single.mat[single.slot(v)])
    batched.release([650.0])
    assert len(batched) == 1 and batched.slot(650.0) == slots[1]
    new = batched.slots([700.0, 710.0])
    assert set(new.tolist()) == {slots[0], slots[3]}  # the released slots, no growth
    assert np.array_equal(batched.mat[new[0]], single.mat[single.slot(700.0)])


def _rowwise_reference_set(A, B, h, K, extra):
    """One mode's levels from the unpadded expm and plain dot products (the order the kernels must keep)."""
    n, m = A.shape[0], B.shape[1]
    M = msets.augmented(A, np.ascontiguousarray(B), h / 2.0 ** K, _RAMPS)
    assert M.shape[0] == n + m + _RAMPS.size and msets.padded_size(M.shape[0]) > M.shape[0]
    T = eb.balanced_expm(M)[:n].copy()
    levels = {}
    for k in range(K, -1, -1):
        ext = np.array([[sum(extra[r, i] * T[i, j] for i in range(n)) for j in range(T.shape[1])]
                        for r in range(extra.shape[0])])
        levels[k] = (T.copy(), ext)
        P = T[:, :n]
        new = np.array([[sum(P[i, q] * T[q, j] for q in range(n) if P[i, q] != 0.0)
                         for j in range(T.shape[1])] for i in range(n)])
        new[:, n:n + m] += T[:, n:n + m]
        for j, rj in enumerate(_RAMPS):
            c = n + m + j
            new[:, c] = 0.5 * (new[:, c] + T[:, n + rj] + T[:, c])
        T = new
    return levels


def test_mode_set_padding_and_row_loops_are_bit_exact():
    """The padded expm, the two-row products and the row-wise sums change no bit of a mode set."""
    system = _system()
    A, B = mode_matrices(system, 777.7)[1][0]
    A, B = np.ascontiguousarray(A), np.ascontiguousarray(B)
    n = A.shape[0]
    K = 3
    extra = np.ascontiguousarray(kernel_rows(system)[2:4])
    out = np.zeros((K + 1, n + 8, MatrixSets(system).mat.shape[-1]))
    msets.mode_set(A, B, DEFAULT_SUBSTEP, K, _RAMPS, extra, out)
    ref = _rowwise_reference_set(A, B, DEFAULT_SUBSTEP, K, extra)
    for k, (T, ext) in ref.items():
        assert np.array_equal(out[k, :, :n], T.T), k
        assert np.array_equal(out[k, :, n:n + 2], ext.T), k
        assert not out[k, :, n + 2:].any()


@pytest.mark.parametrize("n_speeds", [3, 12])  # the serial and the parallel call
def test_sets_from_the_speed_polynomial_in_the_compiled_call_equal_numpy_evaluated_matrices(n_speeds):
    """Mode matrices evaluated per mode inside the call: the sets of ``c0 + V (c1 + V c2)`` from NumPy."""
    system = _system()
    sets = MatrixSets(system)
    speeds = np.random.default_rng(3).uniform(300.0, 1500.0, n_speeds)
    slots = sets.slots(speeds)
    CA, CB = speed_polynomial(system)
    V = speeds[:, None, None, None, None]
    A, B = (np.add(c[0], np.multiply(V, np.add(c[1], np.multiply(V, c[2])))) for c in (CA, CB))
    mat = np.empty((n_speeds, *sets.mat.shape[1:]))
    extra = np.ascontiguousarray(kernel_rows(system)[2:4])
    msets.mode_sets_serial(A, B, DEFAULT_SUBSTEP, DEFAULT_LEVELS, _RAMPS, extra, mat, np.arange(n_speeds))
    assert np.array_equal(sets.mat[slots], mat)


def test_non_finite_mode_matrices_are_refused_and_their_slots_kept_free():
    sets = MatrixSets(_system())
    sets.slots([700.0])
    with pytest.raises(Exception, match="not finite"):
        sets.slots([np.inf])
    assert len(sets) == 1 and sets.slots([701.0])[0] == 1  # the refused speed's slot is handed out again
