"""The Python of a batched env step, apart from its compiled pass (a benchmark, not a test).

Two figures for ``num_envs`` sub-envs of ``flutter-env bench``'s env at distinct speeds
(650–840 m/s), each a median over ``--repeats`` blocks:

* *between real passes*: a step's wall time less the time inside
  ``step_pass.step_envs`` (the caches are cold after the kernel's pass, as in training);
  the bare batch kernel's step and its Python are printed beside it, from the same blocks
  (kernel block first, then the env block, as ``flutter-env bench`` pairs them);
* *no-op pass*: the whole step with ``step_pass.step_envs`` replaced by a no-op (warm caches:
  the Python alone).

Run it on two trees to compare them::

    PYTHONPATH=/path/to/tree python scripts/step_python_cost.py      # ~1 min on 2 cores

Measured on 2 cores (2026-12-24, six alternating runs): 0.8.0 92 / 75 / 126 / 116 / 93 / 113
µs between real passes → 0.9.0 67 / 60 / 72 / 94 / 70 / 63 µs; no-op pass 46 / 64 / 36 →
35 / 32 / 24 µs.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from flutter_env.envs import bench_env, step_pass


def _env(n: int):
    venv = gym.make_vec(bench_env.ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                        randomize=bench_env.SPEEDS)
    venv.reset(seed=0)
    return venv


def between_real_passes(n: int, repeats: int, steps: int = 100) -> dict[str, float]:
    """Medians [µs per step] of the env's step, its Python, the kernel's step and its Python."""
    venv = _env(n)
    kernel = bench_env.kernel_like(venv)
    inside = {"env": 0.0, "kernel": 0.0}
    real_pass, real_batch = step_pass.step_envs, step_pass.kr.step_batch

    def timed(key, fn):
        def call(*args):
            t = time.perf_counter()
            out = fn(*args)
            inside[key] += time.perf_counter() - t
            return out
        return call

    step_pass.step_envs = timed("env", real_pass)
    step_pass.kr.step_batch = timed("kernel", real_batch)
    try:
        zero, acts = np.zeros(n), np.zeros((n, 1), np.float32)
        rows = []
        for _ in range(repeats + 1):  # (the first block warms up and is dropped)
            inside["env"] = inside["kernel"] = 0.0
            t = time.perf_counter()
            for _ in range(steps):
                kernel.step(zero, zero)
            t_kernel = time.perf_counter() - t
            t = time.perf_counter()
            for _ in range(steps):
                venv.step(acts)
            t_env = time.perf_counter() - t
            rows.append((t_env, t_env - inside["env"], t_kernel, t_kernel - inside["kernel"]))
    finally:
        step_pass.step_envs, step_pass.kr.step_batch = real_pass, real_batch
    med = np.median(np.array(rows[1:]), axis=0) / steps * 1e6
    names = ("env_step_us", "env_python_us", "kernel_step_us", "kernel_python_us")
    return dict(zip(names, med.tolist(), strict=True))


def with_no_op_pass(n: int, repeats: int, steps: int = 2000) -> float:
    """Median [µs per step] of the env's step with the pass a no-op (its flags cleared: nothing ends)."""
    venv = _env(n)
    real_pass = step_pass.step_envs

    def no_op(*args):
        args[-3].fill(False)  # (flags: no sub-env terminates or is truncated)
        return 0

    step_pass.step_envs = no_op
    try:
        acts = np.zeros((n, 1), np.float32)
        blocks = []
        for _ in range(repeats):
            t = time.perf_counter()
            for _ in range(steps):
                venv.step(acts)
            blocks.append((time.perf_counter() - t) / steps * 1e6)
    finally:
        step_pass.step_envs = real_pass
    return float(np.median(blocks))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", type=int, default=1024, help="sub-envs (default 1024)")
    ap.add_argument("--repeats", type=int, default=7, help="timed blocks per figure (default 7)")
    args = ap.parse_args()
    real = between_real_passes(args.num_envs, args.repeats)
    print("between real passes [µs per step]: " + ", ".join(f"{k} {v:.1f}" for k, v in real.items()))
    print(f"no-op pass: env_python_us {with_no_op_pass(args.num_envs, 2 * args.repeats + 1):.1f}")


if __name__ == "__main__":
    main()
