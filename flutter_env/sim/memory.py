"""Arrays for the compiled loops, aligned to a cache line.

NumPy aligns a large array (one it maps from the system) to 16 bytes only: its rows of
doubles then start 16 bytes into a 32-byte AVX vector, and a loop over them splits loads and
stores across cache lines. Measured: the squaring product of a level map (19 × 19 × 28)
1.19 µs with its output 64-byte aligned, 2.0 µs at a 16-byte offset; a mode's matrix set,
and the kernels' reads of the matrix sets, run on such arrays.
"""

from __future__ import annotations

import numpy as np

#: Alignment [bytes] of :func:`aligned_empty`: a cache line.
ALIGN = 64


def aligned_empty(shape: tuple[int, ...] | int, dtype=np.float64) -> np.ndarray:
    """``np.empty(shape, dtype)`` whose first element sits on an :data:`ALIGN`-byte boundary."""
    shape = (shape,) if isinstance(shape, int) else tuple(int(k) for k in shape)
    dtype = np.dtype(dtype)
    n = int(np.prod(shape))
    buf = np.empty(n * dtype.itemsize + ALIGN, np.uint8)
    start = -buf.ctypes.data % ALIGN
    return buf[start:start + n * dtype.itemsize].view(dtype).reshape(shape)
