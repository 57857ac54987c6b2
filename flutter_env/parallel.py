"""Running many independent release simulations: one task list, two executors.

A *task* is ``(params, case)`` — a :class:`~flutter_env.model.parameters.SystemParams`
and a :class:`~flutter_env.sim.release.ReleaseCase` — and its result is the flat
summary of :func:`~flutter_env.sim.release.run_release`. :func:`run_releases` runs a
list of them and returns the results in the order given, so the outcome never depends
on the backend, the number of workers or which task finishes first:

* ``local`` (default, no extra dependency): worker processes on this machine
  (``jobs``, 0 = every core), or this process for one worker / one task;
* ``ray`` (the ``ray`` extra): Ray tasks on a local cluster started on demand, or on
  the cluster at ``address`` (``auto``: the one this machine belongs to). A task whose
  worker dies is retried (``RAY_MAX_RETRIES`` times). The cluster's workers must have
  flutter_env installed (a local cluster uses this environment).

A release is deterministic, so both backends give the same numbers bit for bit (only
the wall-clock fields ``wall_time_s`` and ``realtime_factor`` differ).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor

from flutter_env.errors import ParameterError

BACKENDS = ("local", "ray")
#: Retries of a Ray task whose worker process died (not of a task that raised).
RAY_MAX_RETRIES = 3


def release_task(task: tuple) -> dict:
    """Run one ``(params, case)`` task; return its summary (picklable, for the workers)."""
    from flutter_env.sim.release import run_release

    params, case = task
    return run_release(params, case)[0]


def check_backend(backend: str, address: str | None = None) -> None:
    """Raise a one-line error for an unknown backend or a missing Ray installation."""
    if backend not in BACKENDS:
        raise ParameterError(f"--backend must be one of {', '.join(BACKENDS)} (got {backend!r})")
    if address is not None and backend != "ray":
        raise ParameterError("--address needs --backend ray")
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ParameterError("--backend ray needs Ray: pip install -e '.[ray]'") from None


def run_releases(tasks: Sequence[tuple], *, jobs: int = 0, progress: bool = True, desc: str = "runs",
                 bar=None, backend: str = "local", address: str | None = None) -> list[dict]:
    """Run the tasks in order on ``backend``; a tqdm bar (or the open ``bar`` given) counts them."""
    from tqdm import tqdm

    check_backend(backend, address)
    if jobs < 0:
        raise ParameterError(f"--jobs must be >= 0 (got {jobs})")
    own = bar is None
    bar = tqdm(total=len(tasks), desc=desc, unit="run", file=sys.stderr, disable=not progress) if own else bar
    try:
        if backend == "ray":
            return _run_ray(tasks, address, bar)
        return _run_local(tasks, jobs if jobs > 0 else (os.cpu_count() or 1), bar)
    finally:
        if own:
            bar.close()


def _run_local(tasks: Sequence[tuple], n: int, bar) -> list[dict]:
    out: list[dict] = []
    if n == 1 or len(tasks) <= 1:
        for task in tasks:
            out.append(release_task(task))
            bar.update()
        return out
    with ProcessPoolExecutor(max_workers=min(n, len(tasks))) as ex:
        for r in ex.map(release_task, tasks, chunksize=max(1, len(tasks) // (8 * n))):
            out.append(r)
            bar.update()
    return out


def _run_ray(tasks: Sequence[tuple], address: str | None, bar) -> list[dict]:
    import ray

    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
    remote = ray.remote(max_retries=RAY_MAX_RETRIES)(release_task)
    refs = [remote.remote(t) for t in tasks]
    pending = list(refs)
    while pending:
        ready, pending = ray.wait(pending, num_returns=min(len(pending), 8), timeout=1.0)
        bar.update(len(ready))
    return ray.get(refs)
