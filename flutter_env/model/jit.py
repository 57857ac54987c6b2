"""Settings shared by the compiled (numba) forms of the component equations.

Every component module writes its equations once as ``@njit(cache=True,
fastmath=FASTMATH)`` functions of plain numbers; the fast integrator's kernels call
them per substep and, where written with NumPy ufuncs, the same functions take arrays.
"""

#: Floating-point contraction only (fused multiply-add): no re-association, so results stay
#: deterministic and identical between the single-trajectory and the batched drivers.
FASTMATH = {"contract"}


def parallel_and_serial(fn, **options):
    """Two cached dispatchers of one Python function: ``(parallel=True, serial)``.

    Numba's on-disk cache is keyed by the function's qualified name and source line, not by
    its ``parallel`` flag: two ``njit(cache=True, ...)(fn)`` of the same ``fn`` share one cache
    entry, and a process then loads whichever was saved last for both (measured: the serial
    variant started the OpenMP threads of the parallel one, which then broke ``fork``ed
    worker pools; the parallel one may as well have run on one thread). The serial copy is
    given its own name so that each has its own entry.
    """
    import types

    from numba import njit

    serial = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_serial", fn.__defaults__,
                                fn.__closure__)
    serial.__qualname__ = fn.__qualname__ + "_serial"
    serial.__doc__, serial.__module__ = fn.__doc__, fn.__module__
    return njit(cache=True, parallel=True, **options)(fn), njit(cache=True, **options)(serial)
