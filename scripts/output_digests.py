"""Digests of every env and integrator output, to show that a change keeps them bit for bit.

Run it on two trees and compare the JSON files (identical digests = identical bits)::

    PYTHONPATH=/path/to/tree-a python scripts/output_digests.py a.json
    PYTHONPATH=/path/to/tree-b python scripts/output_digests.py b.json
    python scripts/output_digests.py --compare a.json b.json

Streams (one SHA-256 each, every array's bytes in order): the single env and the native
vector env (16 sub-envs, random actions, 2,500 steps, each autoreset mode; ``DISABLED`` reset
by ``reset_mask``) on five ids, observations, rewards, flags and the whole info (nested dicts
and object arrays included); two 130-sub-env blocks at 650–1100 m/s (the parallel pass, with
divergences and resets); a batched release at 64 speeds (``simulate_batch``); the matrix sets
of 97 speeds (every mode and level). About a minute.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import warnings
from pathlib import Path

import numpy as np

IDS = ("flutter_env/FinFlutter-LightFriction-v0", "flutter_env/FinFlutter-Benchmark-v1",
       "flutter_env/FinFlutter-BenchmarkRandomized-v0", "flutter_env/FinFlutter-SemiActive-v1",
       "flutter_env/FinFlutter-Randomized-v1")
MODES = ("NextStep", "SameStep", "Disabled")
SPEEDS = {"speed": {"dist": "uniform", "low": 650.0, "high": 1100.0}}


def _update(h, value) -> None:
    """Feed ``value`` (arrays, numbers, strings, None, nested dicts) into the hash ``h``."""
    if isinstance(value, dict):
        for key in sorted(value):
            h.update(key.encode())
            _update(h, value[key])
    elif isinstance(value, np.ndarray) and value.dtype == object:
        for item in value.tolist():
            _update(h, item)
    elif isinstance(value, np.ndarray):
        h.update(np.ascontiguousarray(value).tobytes())
    else:
        h.update(repr(value).encode())


def digests() -> dict[str, str]:
    import gymnasium as gym

    import flutter_env.envs  # noqa: F401 (registers the ids)
    from flutter_env.sim.batch import simulate_batch
    from flutter_env.sim.matrices import MatrixSets

    streams: dict = {}

    def feed(name: str, *values) -> None:
        h = streams.setdefault(name, hashlib.sha256())
        for v in values:
            _update(h, v)

    rng = np.random.default_rng(0)
    for env_id in IDS:
        for mode in MODES:
            v = gym.make_vec(env_id, num_envs=16, vectorization_mode="vector_entry_point",
                             autoreset_mode=mode)
            feed(f"{env_id}/{mode}", *v.reset(seed=3))
            for _ in range(2500):
                out = v.step(rng.uniform(-1, 1, v.action_space.shape).astype(np.float32))
                feed(f"{env_id}/{mode}", *out)
                ended = out[2] | out[3]
                if mode == "Disabled" and ended.any():
                    feed(f"{env_id}/{mode}", *v.reset(options={"reset_mask": ended}))
        e = gym.make(env_id)
        e.reset(seed=5)
        for _ in range(3000):
            obs, r, term, trunc, info = e.step(rng.uniform(-1, 1, e.action_space.shape).astype(np.float32))
            feed(f"{env_id}/single", obs, r, term, trunc, info)
            if term or trunc:
                feed(f"{env_id}/single", *e.reset())
    for env_id in IDS[:2]:
        v = gym.make_vec(env_id, num_envs=130, vectorization_mode="vector_entry_point", randomize=SPEEDS)
        feed(f"{env_id}/parallel130", *v.reset(seed=9))
        for _ in range(1100):
            actions = rng.uniform(-1, 1, v.action_space.shape).astype(np.float32)
            feed(f"{env_id}/parallel130", *v.step(actions))
    system = gym.make(IDS[0]).unwrapped.system
    out = simulate_batch(system, np.linspace(600, 1050, 64), 1.0, np.radians(1.0))
    feed("simulate_batch", out["delta"], out["states"], out["t_diverged"], out["n_events"])
    sets = MatrixSets(system)
    slots = sets.slots(np.linspace(300.0, 1500.0, 97))  # (first: it grows the array)
    feed("matrix_sets", sets.mat[slots])
    return {k: h.hexdigest() for k, h in streams.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", help="JSON file to write the digests to")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two digest files")
    args = ap.parse_args(argv)
    if args.compare:
        a, b = (json.loads(Path(p).read_text()) for p in args.compare)
        differ = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
        names = (": " + ", ".join(differ)) if differ else ""
        print(f"{len(a)} / {len(b)} streams; {len(differ)} differ{names}")
        return 1 if differ else 0
    if not args.out:
        ap.error("give an output file or --compare A B")
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    res = digests()
    Path(args.out).write_text(json.dumps(res, indent=1))
    print(f"{len(res)} streams -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
