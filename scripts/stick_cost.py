"""What a control step costs once a trajectory has come to rest in stick (a benchmark, not a test).

At zero action and 650–840 m/s (``flutter-env bench``'s distinct speeds, the light friction
sheet) most trajectories decay and come to rest within ~12 s: in contact with the fork on one
side, the sheet sticking, no mode switches. This script runs 1024 such trajectories for
``--seconds`` of simulated time, then times 300 control steps of three batches: the
trajectories at rest (``|δ̇| + |ω0| < 1e-8``), those still moving, and all 1024 from release
again. It prints µs per trajectory-step of each (medians of ``--repeats``)::

    python scripts/stick_cost.py            # ~1 min on 2 cores

Measured on 2 cores (0.9.0, 2026-12-24, five runs): at rest 1.7–2.0× the cost of the
trajectories from release (e.g. 3.10 against 1.70 µs). Not the iterated Newton of the
friction solve (``NEWTON_MAX = 0`` in ``sim/_kernels.py`` left it at 3.16 against 1.58 µs) and
not mainly denormals (flush-to-zero and denormals-are-zero set in MXCSR: 1.67–1.74×), not
located mode switches (none at rest, counted in a copy of the kernel). The cause: the rate at
rest is round-off (|δ̇| ~ 1e-17 rad/s) whose sign flips within a substep, and
``bristle_moments`` splits a substep at each reversal of the velocity profile (4 or 6
frozen-velocity parts instead of 2, and the friction solve's partials then by finite
differences, three such evaluations). A copy of the kernel whose ``_profile_roots`` reports no
reversal when ``|v0|, |v1|, |vm| < 1e-12`` rad/s (not bit for bit, so not in the package: a
numerics change for a new env version) took the at-rest cost down to that of the trajectories
still moving: 1.41 / 1.58 µs against 1.44 / 1.61 µs, where the package read 1.78 / 2.07
against 1.43 / 1.36 µs (two alternating runs each). A policy that suppresses the LCO brings
the fin to rest, so its episodes simulate at this cost.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from flutter_env.envs import bench_env
from flutter_env.sim.batch import BatchStepper


def _batch(venv, like: BatchStepper, idx: np.ndarray) -> BatchStepper:
    """A batch of trajectories ``idx`` of ``like`` (the sub-envs' kernel) in their current states."""
    bs = bench_env.kernel_like(venv, idx)
    bs.X[:], bs.FS[:], bs.IS[:] = like.X[idx], like.FS[idx], like.IS[idx]
    return bs


def _us_per_trajectory_step(bs: BatchStepper, steps: int) -> float:
    zero = np.zeros(bs.N)
    t = time.perf_counter()
    for _ in range(steps):
        bs.step(zero, zero)
    return (time.perf_counter() - t) / steps / bs.N * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=12.0,
                    help="simulated time before timing [s] (default 12)")
    ap.add_argument("--repeats", type=int, default=3, help="timed blocks per batch (default 3)")
    args = ap.parse_args()
    venv = gym.make_vec(bench_env.ENV_ID, num_envs=1024, vectorization_mode="vector_entry_point",
                        randomize=bench_env.SPEEDS)
    venv.reset(seed=0)
    env = venv.unwrapped
    settled = bench_env.kernel_like(venv)
    zero = np.zeros(settled.N)
    for _ in range(int(round(args.seconds / env.cfg.control_dt))):
        settled.step(zero, zero)
    ix = env.system.idx
    speed = np.abs(settled.X[:, ix["delta_dot"]]) + np.abs(settled.X[:, ix["omega0"]])
    rest, moving = np.flatnonzero(speed < 1e-8), np.flatnonzero(speed >= 1e-8)
    print(f"after {args.seconds:g} s: {rest.size} trajectories at rest, {moving.size} moving")
    batches = {name: _batch(venv, settled, idx) for name, idx in (("at rest", rest), ("moving", moving))
               if idx.size}
    batches["all from release"] = bench_env.kernel_like(venv)
    for bs in batches.values():
        _us_per_trajectory_step(bs, 10)  # (compile, warm caches)
    times = {name: [] for name in batches}
    for _ in range(args.repeats):
        for name, bs in batches.items():
            times[name].append(_us_per_trajectory_step(bs, 300))
    for name, t in times.items():
        print(f"{name:>17}: {np.median(t):.2f} µs per trajectory-step ({', '.join(f'{x:.2f}' for x in t)})")


if __name__ == "__main__":
    main()
