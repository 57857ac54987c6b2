"""Settings shared by the compiled (numba) forms of the component equations.

Every component module writes its equations once as ``@njit(cache=True,
fastmath=FASTMATH)`` functions of plain numbers; the fast integrator's kernels call
them per substep and, where written with NumPy ufuncs, the same functions take arrays.
"""

#: No fast-math flags at all, not even contraction into fused multiply-adds: strict IEEE
#: arithmetic, so a result depends only on the inputs. Contraction is permitted, not
#: required, so LLVM fuses ``a*b + c`` only where it sees both operations in one function
#: after inlining: with ``{"contract"}`` (versions <= 0.4) a freshly compiled kernel and the
#: same kernel loaded from numba's on-disk cache gave different trajectories (measured in
#: 0.4.0: 23,795 of 416,120 env output arrays differed, up to 1.5e-9 relative, from the
#: first step of a located switch on), as would a CPU without FMA. Strict arithmetic costs
#: ~14 % on one trajectory and ~20 % on the batched kernel (medians of three alternating bench
#: pairs) and moved one leaderboard figure by a grid step (docs/cli.md, version 0.5.0). The
#: way back to that speed without the nondeterminism is an explicit fused multiply-add
#: (``llvm.fma``, correctly rounded on every CPU) in the kernels' hot products.
#: Numba's cache is keyed by each function's own source file: after editing this value,
#: delete the ``__pycache__/*.nbi``/``*.nbc`` files, or stale builds are loaded.
FASTMATH: bool = False

#: Options of the compiled drivers that loop over many trajectories or envs (the batch
#: kernels, the envs' fused step pass): numba's reference counting off. With it on, every
#: row view (``X[b]``) and every inlined helper that takes an array increments and then
#: decrements that array's reference count, an atomic operation on a count that the threads
#: of a parallel loop share, so they fight over its cache line: measured in 0.5.0, 38 count
#: updates per env in the step pass, which took 245 µs per 1024 envs on one thread against
#: 85 µs without them (same bits). Such a driver must allocate nothing (numba then refuses to
#: compile it): its work arrays are arguments, and the functions it calls count as usual.
NO_REFCOUNTS: dict = {"_nrt": False}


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
