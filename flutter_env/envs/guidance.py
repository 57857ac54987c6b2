"""Guidance command profiles δ_cmd(t) for an episode, drawn from the env's generator.

* ``hold``  — δ_cmd = 0 (the paper's release experiment);
* ``steps`` — piecewise-constant commands, a new level every 0.2-0.5 s, uniform in
  ``±amplitude``;
* ``sines`` — ``A sin(2π f t + φ)`` with A uniform in [0.3, 1]·amplitude, f
  log-uniform in 0.5-5 Hz (below the 21 Hz servo bandwidth), φ uniform.
The profile is sampled once per control step for the whole episode at reset.
"""

from __future__ import annotations

import functools
import math

import numpy as np

PROFILES = ("hold", "steps", "sines")


@functools.lru_cache(maxsize=8)
def hold_command(n_steps: int) -> np.ndarray:
    """The ``hold`` profile of ``n_steps`` steps: one shared read-only array of zeros."""
    zeros = np.zeros(n_steps)
    zeros.flags.writeable = False
    return zeros


def command_profile(kind: str, n_steps: int, dt: float, amplitude: float,
                    rng: np.random.Generator) -> np.ndarray:
    """δ_cmd [rad] at each of ``n_steps`` control steps of length ``dt`` [s].

    ``hold`` gives one shared read-only array of zeros (a reset per episode need not make one).
    """
    if kind == "hold" or amplitude == 0.0:
        return hold_command(int(n_steps))
    t = np.arange(n_steps) * dt
    if kind == "steps":
        cmd = np.zeros(n_steps)
        t_next, level = 0.0, 0.0
        edges = []
        while t_next < t[-1] + dt:
            edges.append((t_next, level))
            t_next += float(rng.uniform(0.2, 0.5))
            level = float(rng.uniform(-amplitude, amplitude))
        for t0, lv in edges:
            cmd[t >= t0] = lv
        return cmd
    if kind == "sines":
        a = float(rng.uniform(0.3, 1.0)) * amplitude
        f = math.exp(float(rng.uniform(math.log(0.5), math.log(5.0))))
        phi = float(rng.uniform(0.0, 2 * math.pi))
        return a * np.sin(2 * math.pi * f * t + phi)
    raise ValueError(kind)
