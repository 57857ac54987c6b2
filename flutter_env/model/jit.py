"""Settings shared by the compiled (numba) forms of the component equations.

Every component module writes its equations once as ``@njit(cache=True,
fastmath=FASTMATH)`` functions of plain numbers; the fast integrator's kernels call
them per substep and, where written with NumPy ufuncs, the same functions take arrays.
"""

#: Floating-point contraction only (fused multiply-add): no re-association, so results stay
#: deterministic and identical between the single-trajectory and the batched drivers.
FASTMATH = {"contract"}
