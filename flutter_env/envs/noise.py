"""Per-sub-env standard-normal streams drawn a block at a time, in the generators' own order.

Every sub-env of the batched env owns a generator (the one the single env with the same
seed owns) from which it draws its scenarios at resets and, with sensor noise on, two
standard normals per observation frame (``y_s`` then ``δ``). Drawing those one frame at a
time costs a Python call per sub-env per step; :class:`NormalStreams` draws a block of an
episode's worth at once instead. NumPy's ``Generator.standard_normal(n)`` yields the same
numbers as ``n`` calls of one (each value consumes the bit stream in turn), so the values
are those of the one-at-a-time draws. Before the generator serves anything else (a
scenario draw), :meth:`NormalStreams.sync` rewinds it to the block's start and draws only
the values used, leaving it where one-at-a-time drawing would have left it.
"""

from __future__ import annotations

import numpy as np


class NormalStreams:
    """Blocks of standard normals of ``len(rngs)`` generators (module docstring)."""

    def __init__(self, rngs: list[np.random.Generator], block: int):
        self.rngs = rngs
        self.block = max(2, int(block))
        self._values: np.ndarray | None = None  # (N, block), allocated on first use
        self._pos = np.zeros(len(rngs), np.int64)  # next value of each block
        self._len = np.zeros(len(rngs), np.int64)  # values in each block (0: none drawn)
        self._start: list[dict | None] = [None] * len(rngs)  # generator state at the block's start

    def sync(self, i: int) -> None:
        """Put generator ``i`` where drawing the used values one at a time would have left it."""
        if self._start[i] is not None:
            rng = self.rngs[i]
            rng.bit_generator.state = self._start[i]
            rng.standard_normal(int(self._pos[i]))
            self._start[i] = None
        self._pos[i] = self._len[i] = 0

    def replace(self, i: int, rng: np.random.Generator) -> None:
        """Give stream ``i`` a new generator (a reseed); the old one's block is dropped."""
        self.rngs[i] = rng
        self._start[i] = None
        self._pos[i] = self._len[i] = 0

    def _refill(self, i: int) -> None:
        self.sync(i)
        if self._values is None:
            self._values = np.empty((len(self.rngs), self.block))
        rng = self.rngs[i]
        self._start[i] = rng.bit_generator.state
        self._values[i] = rng.standard_normal(self.block)
        self._len[i] = self.block

    def pairs(self, rows: np.ndarray) -> np.ndarray:
        """The next two values of each stream in ``rows`` (distinct indices), ``(len(rows), 2)``."""
        for i in rows[self._pos[rows] + 2 > self._len[rows]].tolist():
            self._refill(i)
        p = self._pos[rows]
        out = np.stack([self._values[rows, p], self._values[rows, p + 1]], axis=1)
        self._pos[rows] = p + 2
        return out
