"""Environment throughput figures for ``flutter-env bench`` (a benchmark, not a test).

Fields (all measured in this process; rates are medians of ``repeats`` timed blocks, a
ratio is the median over the blocks of kernel time / env time, the kernel block timed
right before its env block so that both see the same machine load):

* ``env_single_steps_per_s`` [1/s]: ``gymnasium.make("flutter_env/FinFlutter-LightFriction-v0")``
  stepped with zero actions (all default wrappers included), goal >= 20,000;
* ``env_batched_steps_per_s`` [1/s]: the natively batched env
  (``make_vec(..., vectorization_mode="vector_entry_point")``) with ``n_envs``
  sub-environments at one flight speed, sub-env steps per second, goal >= 1,000,000;
* ``env_batched_kernel_steps_per_s`` [1/s]: the batched kernel alone
  (:meth:`~flutter_env.sim.batch.BatchStepper.step`, no env bookkeeping) on the same
  ``n_envs`` scenarios, same run; ``env_batched_kernel_ratio`` [-]: env / kernel, goal >= 0.9;
* ``env_batched_random_speeds_steps_per_s`` [1/s]: the env with every sub-environment at
  its own flight speed (:data:`SPEEDS`; one matrix set per speed: memory-bound), no resets
  in the block;
* ``env_new_speed_steps_per_s`` [1/s]: the env whose every sub-env draws a new speed each
  episode, episodes of ``env_new_speed_episode_steps`` steps, the task's own (1 s), in
  timed blocks of one episode and its reset step (so each sub-env starts one new
  episode, at a speed never seen before, in every block); ``env_new_speed_kernel_steps_per_s``
  [1/s]: the kernel alone at ``n_envs`` distinct speeds on the same episodes (each of its
  timed blocks restarts the trajectories from their release states, untimed, as each env
  block starts new episodes; no new speeds: those of the env's first reset);
  ``env_new_speed_kernel_ratio`` [-]: env / that kernel, goal >= 0.8;
  ``env_new_speed_ms`` [ms]: the cost of one new speed, amortised over a reset of all
  ``n_envs`` sub-envs at fresh speeds as an episode start makes it (``reset()`` with no
  seed, what autoreset does: wall time of that reset / ``n_envs``: scenario draws and
  matrix sets, the latter computed in one parallel call), the median over
  ``env_new_speed_resets`` [-] such resets, each at speeds never seen;
  ``env_new_speed_matrices_ms`` [ms]: what the new speeds add to a reset, per sub-env (a
  seeded reset at new speeds less the same seeded reset again, its speeds then known: the
  matrix sets; the rest of ``env_new_speed_ms`` is the resets' Python bookkeeping);
  ``env_seeded_reset_ms`` [ms]: the same with an explicit seed per sub-env (a new
  generator each, Gymnasium's ``np_random``: what a ``reset(seed=...)`` costs on top);
* ``env_n_envs`` [-], ``env_repeats`` [-].
"""

from __future__ import annotations

import gc
import math
import time

import gymnasium as gym
import numpy as np

import flutter_env.envs  # noqa: F401

ENV_ID = "flutter_env/FinFlutter-LightFriction-v0"
#: Speed range of the distinct-speed figures: LCO speeds where no trajectory diverges within an
#: episode at zero action (above ~850 m/s some do: the kernel alone then freezes them while the
#: env resets them, and the two would not do the same work).
SPEEDS = {"speed": {"dist": "uniform", "low": 650.0, "high": 840.0}}


def _median_rate(fn, n_items: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        rates.append(n_items / (time.perf_counter() - t))
    return float(np.median(rates))


def kernel_like(venv, idx=None):
    """A bare :class:`BatchStepper` on the sub-envs' current scenarios (what the env steps), at release.

    ``idx`` (optional): only those sub-envs, in that order.
    """
    from flutter_env.sim.batch import BatchStepper

    env = venv.unwrapped
    cfg, sc = env.cfg, env.scenarios
    if idx is not None:
        sc = [sc[i] for i in idx]
    fr = {k: np.array([s[k] for s in sc]) for k in ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "Vs")}
    fr["enabled"] = np.array([float(s["friction_enabled"]) for s in sc])
    bs = BatchStepper(env.system, np.array([s["speed_m_s"] for s in sc]), substep=cfg.substep,
                      control_dt=cfg.control_dt, delta_limit=math.radians(cfg.delta_limit_deg),
                      freeplay=np.radians([s["freeplay_deg"] for s in sc]), friction=fr)
    bs.reset(delta0=np.radians([s["delta0_deg"] for s in sc]))
    return bs


def _paired(venv, n_steps: int, repeats: int, kernel=None, restart=None) -> tuple[float, float, float]:
    """(env rate, kernel rate, median kernel/env time ratio) from interleaved timed blocks.

    ``restart`` (if given) is called before each kernel block, untimed (the kernel's episodes).
    """
    n = venv.num_envs
    acts = np.zeros((n, 1), np.float32)
    bs = kernel if kernel is not None else kernel_like(venv)
    zero = np.zeros(n)
    t_env, t_ker = [], []
    for _ in range(repeats + 1):  # the first pair warms caches and is dropped
        if restart is not None:
            restart()
        t = time.perf_counter()
        for _ in range(n_steps):
            bs.step(zero, zero)
        t_ker.append(time.perf_counter() - t)
        t = time.perf_counter()
        for _ in range(n_steps):
            venv.step(acts)
        t_env.append(time.perf_counter() - t)
    t_env, t_ker = np.array(t_env[1:]), np.array(t_ker[1:])
    items = n * n_steps
    return (float(np.median(items / t_env)), float(np.median(items / t_ker)), float(np.median(t_ker / t_env)))


def run_env_bench(quick: bool = False) -> dict:
    """Single and batched environment steps per second, and the batched env against its kernel."""
    repeats = 3 if quick else 5
    # each section starts from a collected heap: garbage left by what ran before (the integrator
    # bench, an earlier section's env; their matrix caches hold hundreds of MB) is otherwise freed
    # by a collection inside a timed block (measured after the integrator bench in one process:
    # env_new_speed_ms 0.17 / 0.21 ms without, 0.11 ms with)
    gc.collect()
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    a = np.zeros(1, np.float32)
    n_single = 500 if quick else 2000

    def single():
        env.reset()
        for _ in range(n_single):
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:  # episodes are 1000 steps: the reset is part of the cost
                env.reset()

    single()  # compile and warm caches
    single_rate = _median_rate(single, n_single, repeats)
    env.close()
    gc.collect()
    out = {"env_single_steps_per_s": single_rate}
    n_envs = 256 if quick else 1024
    n_steps = 20 if quick else 100
    mk = dict(num_envs=n_envs, vectorization_mode="vector_entry_point")
    venv = gym.make_vec(ENV_ID, **mk)
    venv.reset(seed=0)
    rate, k_rate, ratio = _paired(venv, n_steps, repeats)
    out.update(env_batched_steps_per_s=rate, env_batched_kernel_steps_per_s=k_rate,
               env_batched_kernel_ratio=ratio)
    venv.close()
    gc.collect()
    venv = gym.make_vec(ENV_ID, randomize=SPEEDS, **mk)
    venv.reset(seed=0)
    out["env_batched_random_speeds_steps_per_s"] = _paired(venv, n_steps, repeats)[0]
    venv.close()
    gc.collect()
    # every sub-env starts one episode (the task's length) at a fresh speed in each block
    venv = gym.make_vec(ENV_ID, randomize=SPEEDS, **mk)
    episode_steps = venv.unwrapped.cfg.n_steps
    venv.reset(seed=1)
    kernel = kernel_like(venv)
    # (the kernel runs episodes from release too, as the env does: a release transient and a
    # settled limit cycle need not cost the same per step; measured here within 1-2 %)
    release = np.radians([s["delta0_deg"] for s in venv.unwrapped.scenarios])
    rate, k_rate, ratio = _paired(venv, episode_steps + 1, repeats, kernel,  # + the NEXT_STEP reset step
                                  restart=lambda: kernel.reset(delta0=release))
    reset_ms, seeded_ms, known_ms = [], [], []
    for r in range(repeats):  # all n_envs sub-envs at speeds never seen, each time (then seen)
        for seed, times in ((None, reset_ms), (10_000 * (r + 1), seeded_ms), (10_000 * (r + 1), known_ms)):
            t = time.perf_counter()
            venv.reset(seed=seed)  # (no seed: each sub-env's generator goes on, so its next speed is new)
            times.append((time.perf_counter() - t) / n_envs * 1e3)
    venv.close()
    gc.collect()
    out.update(env_new_speed_steps_per_s=rate, env_new_speed_kernel_steps_per_s=k_rate,
               env_new_speed_kernel_ratio=ratio, env_new_speed_episode_steps=episode_steps,
               env_new_speed_ms=float(np.median(reset_ms)), env_seeded_reset_ms=float(np.median(seeded_ms)),
               env_new_speed_matrices_ms=float(np.median(np.subtract(seeded_ms, known_ms))),
               env_new_speed_resets=repeats, env_n_envs=n_envs, env_repeats=repeats)
    return out
