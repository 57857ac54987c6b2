"""The speed rows of a mode's matrix set (``flutter_env.sim.mode_sets``): the whole set's bits."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.parameters import default_params
from flutter_env.sim import expm_batch as eb
from flutter_env.sim import mode_sets as msets
from flutter_env.sim.matrices import _RAMPS, DEFAULT_LEVELS, DEFAULT_SUBSTEP, MatrixSets, n_out
from flutter_env.sim.memory import ALIGN, aligned_empty


def _sets(**friction) -> MatrixSets:
    p = default_params()
    if friction:
        p = replace(p, friction=replace(p.friction, **friction))
    return MatrixSets(FinActuatorSystem(p))


def _mode(sets: MatrixSets, c: int, q: int, speed: float) -> tuple[np.ndarray, np.ndarray]:
    CA, CB = sets._poly
    return tuple(np.ascontiguousarray(k[0, c, q] + speed * (k[1, c, q] + speed * k[2, c, q]))
                 for k in (CA, CB))


def _both(sets: MatrixSets, f: int, speed: float) -> tuple[bool, np.ndarray, np.ndarray]:
    """(speed rows used, the set from the speed rows, the whole set) of reuse mode ``f`` at ``speed``."""
    sr = sets._speed_rows
    c, q = sr.modes[f]
    A, B = _mode(sets, c, q, speed)
    n = A.shape[0]
    whole = np.full((DEFAULT_LEVELS + 1, n + 8, n_out(n)), np.nan)
    fast = whole.copy()
    msets.mode_set(A, B, DEFAULT_SUBSTEP, DEFAULT_LEVELS, _RAMPS, sets._extra, whole)
    used = msets.speed_rows_mode_set(A, B, DEFAULT_SUBSTEP, DEFAULT_LEVELS, _RAMPS, sets._extra, fast,
                                     sr.W[0, f], sr.TL[0, f], sr.rows[f, :sr.n_rows[f]], sr.is_row[f],
                                     sr.d_ref[f], int(sr.deg[f]))
    return used, fast, whole


def test_the_gap_modes_have_the_fin_rows_as_speed_rows_and_contact_modes_none():
    """In the gap the actuator reads no fin state (the fork transmits nothing); in contact it does."""
    sets = _sets()
    sr = sets._speed_rows
    assert sr.modes == [(0, 0), (0, 1), (0, 2)]
    idx = sets.system.idx
    fin = sorted(idx[k] for k in ("q1", "q2", "delta", "q1_dot", "q2_dot", "delta_dot"))
    for f in range(3):
        assert sr.rows[f, :sr.n_rows[f]].tolist() == fin
    CA, CB = sets._poly
    for c, q in sr.modes:  # the fixed rows read no speed row and do not depend on the speed
        fixed = np.setdiff1d(np.arange(CA.shape[3]), fin)
        assert not CA[:, c, q][:, fixed][:, :, fin].any()
        assert not CA[1:, c, q][:, fixed].any() and not CB[1:, c, q][:, fixed].any()


@pytest.mark.parametrize("friction", [{"enabled": False}, {}, {"sigma1": 40.0, "sigma2": 0.9}])
def test_speed_rows_give_the_whole_sets_bits_at_every_training_speed(friction):
    sets = _sets(**friction)
    sets.slots([812.5])  # the references
    sr = sets._speed_rows
    assert (sr.deg >= 0).all()
    rng = np.random.default_rng(7)
    for speed in np.concatenate([[600.0, 1050.0], rng.uniform(600.0, 1050.0, 25)]):
        for f in range(len(sr.modes)):
            used, fast, whole = _both(sets, f, speed)
            assert used, (speed, f)
            assert np.array_equal(fast.view(np.int64), whole.view(np.int64)), (speed, f)


def test_a_speed_whose_balancing_differs_is_refused_and_gets_the_whole_set():
    """Above ~1300 m/s the balancing scales an input column differently: the speed rows refuse."""
    sets = _sets()
    sets.slots([700.0])
    used, fast, _ = _both(sets, 0, 1450.0)
    assert not used and np.isnan(fast).all()  # nothing written
    speeds = np.array([1450.0, 700.5, 1390.0, 1501.0] * 3) + np.repeat([0.0, 0.25, 0.5], 4)
    slots = sets.slots(speeds)  # the parallel call, speed rows and whole sets mixed
    for s, v in zip(slots, speeds, strict=True):
        for c in range(2):
            for q in range(3):
                A, B = _mode(sets, c, q, v)
                whole = np.empty_like(sets.mat[s, c, q])
                msets.mode_set(A, B, DEFAULT_SUBSTEP, DEFAULT_LEVELS, _RAMPS, sets._extra, whole)
                assert np.array_equal(sets.mat[s, c, q].view(np.int64), whole.view(np.int64)), (v, c, q)


def test_subset_solve_refuses_a_pivot_swap_and_matches_the_whole_solve_otherwise():
    rng = np.random.default_rng(3)
    n, rows = 8, np.array([2, 5, 6])
    is_row = np.zeros(n, np.bool_)
    is_row[rows] = True
    A = np.eye(n) * 4.0 + rng.uniform(-0.5, 0.5, (n, n))
    fixed = np.flatnonzero(~is_row)
    A[np.ix_(fixed, rows)] = 0.0  # the fixed rows read no row of the subset
    B = rng.standard_normal((n, 5))
    whole = eb._solve(A, B)
    LU, Xf, X = A.copy(), B.copy(), np.empty_like(B)
    assert eb.solve_rows(LU, Xf, X, np.arange(n), np.ones(n, np.bool_)) == 0
    assert np.array_equal(X, whole)
    A2 = A.copy()
    A2[rows] = rng.uniform(-0.5, 0.5, (rows.size, n)) + 4.0 * np.eye(n)[rows]  # other values in the subset
    LU2, Xf2, X2 = LU.copy(), Xf.copy(), X.copy()  # fixed rows: the first solve's
    LU2[rows], Xf2[rows] = A2[rows], B[rows]
    assert eb.solve_rows(LU2, Xf2, X2, rows, is_row) == 0
    assert np.array_equal(X2, eb._solve(A2, B))
    A3 = A2.copy()
    A3[6, 2] = 50.0  # a subset row beats the pivot of column 2: partial pivoting would swap
    LU3, Xf3, X3 = LU.copy(), Xf.copy(), X.copy()
    LU3[rows], Xf3[rows] = A3[rows], B[rows]
    assert eb.solve_rows(LU3, Xf3, X3, rows, is_row) == -1


def test_matrix_sets_and_work_arrays_sit_on_cache_lines_after_growth_and_compaction():
    a = aligned_empty((3, 5), np.int64)
    assert a.shape == (3, 5) and a.dtype == np.int64 and a.flags.c_contiguous and a.ctypes.data % ALIGN == 0
    sets = _sets()
    sets.slots(np.linspace(700.0, 710.0, 9))  # grows the store from 4 slots
    sets.compact([700.0, 705.0])
    sr = sets._speed_rows
    for arr in (sets.mat, sr.W, sr.TL):
        assert arr.ctypes.data % ALIGN == 0
