"""Numerical helpers shared by the analyses, written once.

* :func:`mac`: the modal assurance criterion that follows modes and branches from one
  grid point to the next (V–g, p–k, the eigenvalue mode tracks);
* :func:`upcrossings`, :func:`refine_crossing`, :func:`first_upcrossing`: a function sampled
  on a grid crosses zero upwards between two points; Brent's method finds the root there
  (flutter onset where the growth rate or the damping ``g`` changes sign, the
  harmonic-balance amplitude of the stiffness estimates).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.optimize import brentq


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion ``|aᵢᴴ bⱼ|² / (|aᵢ|² |bⱼ|²)`` between the columns of ``a`` and ``b``.

    In [0, 1] (1: the same shape up to a complex factor); 0 where a column is zero.
    """
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, 0), np.sum(np.abs(b) ** 2, 0))
    return num / np.where(den > 0, den, 1.0)


def upcrossings(values: np.ndarray) -> np.ndarray:
    """Indices ``j`` with ``values[j] < 0 <= values[j + 1]``, in grid order (NaN never crosses)."""
    v = np.asarray(values, dtype=float)
    return np.nonzero((v[:-1] < 0) & (v[1:] >= 0))[0]


def refine_crossing(f: Callable[[float], float], grid: np.ndarray, j: int, **brentq_options) -> float:
    """Root of ``f`` between ``grid[j]`` and ``grid[j + 1]`` by Brent's method (``scipy.optimize.brentq``).

    The grid may decrease; ``brentq_options`` (``xtol``, ``rtol``) go to ``brentq``, which
    raises ``ValueError`` when ``f`` has the same sign at both ends.
    """
    lo, hi = sorted((float(grid[j]), float(grid[j + 1])))
    return float(brentq(f, lo, hi, **brentq_options))


def first_upcrossing(f: Callable[[float], float], grid: np.ndarray, values: np.ndarray | None = None,
                     **brentq_options) -> float | None:
    """The first upward zero crossing of ``f`` over ``grid``, refined; None if ``f`` never crosses.

    ``values``: ``f`` on the grid when already computed (else evaluated here).
    """
    grid = np.asarray(grid, dtype=float)
    vals = np.array([f(float(x)) for x in grid]) if values is None else values
    up = upcrossings(vals)
    if up.size == 0:
        return None
    return refine_crossing(f, grid, int(up[0]), **brentq_options)
