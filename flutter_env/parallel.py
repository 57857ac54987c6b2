"""Running many independent release simulations: one task list, one executor.

A *task* is ``(params, case)`` — a :class:`~flutter_env.model.parameters.SystemParams`
and a :class:`~flutter_env.sim.release.ReleaseCase` — and its result is the flat
summary of :func:`~flutter_env.sim.release.run_release`. :func:`run_releases` runs a
list of them in worker processes (or in this process for one worker / one task) and
returns the results in the order given, so the outcome never depends on the number of
workers or on which finishes first.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor

from flutter_env.errors import ParameterError


def release_task(task: tuple) -> dict:
    """Run one ``(params, case)`` task; return its summary (picklable, for the pool)."""
    from flutter_env.sim.release import run_release

    params, case = task
    return run_release(params, case)[0]


def run_releases(tasks: Sequence[tuple], *, jobs: int = 0, progress: bool = True, desc: str = "runs",
                 bar=None) -> list[dict]:
    """Run the tasks over ``jobs`` processes (0: every core) in order; a tqdm bar counts them.

    ``bar``: an open tqdm bar to advance instead of making one.
    """
    from tqdm import tqdm

    if jobs < 0:
        raise ParameterError(f"--jobs must be >= 0 (got {jobs})")
    n = jobs if jobs > 0 else (os.cpu_count() or 1)
    own = bar is None
    bar = tqdm(total=len(tasks), desc=desc, unit="run", file=sys.stderr, disable=not progress) if own else bar
    out: list[dict] = []
    try:
        if n == 1 or len(tasks) <= 1:
            for task in tasks:
                out.append(release_task(task))
                bar.update()
        else:
            with ProcessPoolExecutor(max_workers=min(n, len(tasks))) as ex:
                for r in ex.map(release_task, tasks, chunksize=max(1, len(tasks) // (8 * n))):
                    out.append(r)
                    bar.update()
    finally:
        if own:
            bar.close()
    return out
