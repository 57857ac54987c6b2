"""Results depend only on the inputs, not on how the compiled code was built.

With fast-math contraction allowed, LLVM fused ``a*b + c`` only where inlining showed it both
operations, so a freshly compiled kernel and the same kernel loaded from numba's on-disk cache
gave different trajectories (version 0.4). The package now compiles with strict IEEE arithmetic.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import flutter_env

ROOT = Path(flutter_env.__file__).resolve().parent.parent


def _dispatchers():
    for info in pkgutil.walk_packages(flutter_env.__path__, "flutter_env."):
        if info.name.endswith("__main__"):  # runs the command line
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == info.name:
                yield f"{info.name}.{name}", obj


def test_no_compiled_function_allows_fast_math():
    found = dict(_dispatchers())
    assert len(found) > 40  # the kernels, the component equations, the step pass, the expm
    flagged = {name: d.targetoptions["fastmath"] for name, d in found.items()
               if d.targetoptions.get("fastmath")}
    assert flagged == {}


_PROBE = textwrap.dedent("""
    import sys, numpy as np, gymnasium as gym
    import flutter_env.envs  # noqa: F401
    env = gym.make("flutter_env/FinFlutter-LightFriction-v0")  # 850 m/s: diverges
    env.reset(seed=5)
    rng = np.random.default_rng(2)
    rows = []
    for _ in range(1400):  # crosses a diverging episode's located switches (the 0.4 difference)
        _, r, te, tr, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        rows.append([info["fin_angle_deg"], info["friction_power_w"], r])
        if te or tr:
            env.reset()
    np.save(sys.argv[1], np.array(rows))
""")


@pytest.mark.slow
def test_fresh_build_and_cached_build_give_the_same_bits(tmp_path):
    """Two processes on one empty numba cache: the first compiles everything, the second loads it."""
    script = tmp_path / "probe.py"
    script.write_text(_PROBE)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(ROOT),
           "PYTHONWARNINGS": "ignore"}
    outputs = []
    for run in ("fresh", "cached"):
        out = tmp_path / f"{run}.npy"
        subprocess.run([sys.executable, str(script), str(out)], check=True, env=env, cwd=tmp_path)
        outputs.append(np.load(out))
    assert outputs[0].tobytes() == outputs[1].tobytes()
