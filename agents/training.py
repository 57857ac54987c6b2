"""train.py's pieces that run inside SB3's training loop and write the run folder.

* :func:`make_callbacks` — at each rollout start (when every counted step has been trained
  on): evaluation on the seeded scenarios (every one kept, :class:`agents.runstate.EvalLog`;
  the best model replaced only when beaten, across resumes), checkpoints, the training
  history; stop requests (Ctrl-C, the wall-clock cap) at the next step; the progress bar.
* :func:`save_model_files` — a model's SB3-native files and their pickle-free twins.
* :func:`planned_timesteps` — what a step budget actually runs (whole rollouts).
* :func:`warm_up_kernels` — the numba compilation, shown before the first step.
"""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path

import numpy as np


def save_model_files(model, run_dir: Path, prefix: str = "") -> None:
    """``[prefix]model.zip`` + ``[prefix]vecnormalize.pkl`` (SB3-native) and their pickle-free twins
    ``[prefix]policy.pt`` + ``[prefix]vecnormalize.npz`` (what :func:`agents.controllers.load_run` reads)."""
    from agents.runfiles import save_policy_weights, save_vecnormalize_stats
    from flutter_env.io import atomic_path

    with atomic_path(run_dir / f"{prefix}model.zip") as tmp:
        model.save(str(tmp))
    save_policy_weights(model.policy, run_dir / f"{prefix}policy.pt")
    vn = model.get_vec_normalize_env()
    if vn is not None:
        with atomic_path(run_dir / f"{prefix}vecnormalize.pkl") as tmp:
            vn.save(str(tmp))
        save_vecnormalize_stats(vn, run_dir / f"{prefix}vecnormalize.npz")


def planned_timesteps(cfg: dict, start: int, total: int) -> tuple[int, str]:
    """The step count training will actually reach from ``start`` for a budget ``total``, and why.

    SB3 trains in whole rollouts: PPO collects ``n_steps × n_envs`` steps per update, the
    off-policy algorithms ``train_freq × n_envs`` (an episode-based ``train_freq`` is not
    known ahead: then the figure is a lower bound).
    """
    hp, n_envs = cfg["hyperparams"], int(cfg["n_envs"])
    if cfg["algo"] == "ppo":
        per, unit = (
            int(float(hp.get("n_steps", 2048))) * n_envs,
            f"n_steps × n_envs = {hp.get('n_steps', 2048)} × {n_envs}",
        )
    else:
        tf = hp.get("train_freq", 1)
        k, kind = tf if isinstance(tf, (list, tuple)) else (tf, "step")
        if str(kind).startswith("episode"):
            return total, f"at least {total} steps (train_freq counts episodes)"
        per, unit = int(k) * n_envs, f"train_freq × n_envs = {k} × {n_envs}"
    left = max(total - start, 0)
    planned = start + -(-left // per) * per
    why = f"{planned} steps" + (
        f" ({total} rounded up to whole rollouts of {unit} = {per} steps)" if planned != total else ""
    )
    return planned, why


def warm_up_kernels(cfg: dict) -> None:
    """Compile the env's numba kernels before training, and say so (cached after the first run)."""
    from agents.wrappers import base_vec_env

    print(
        "train.py: compiling the env's numba kernels (first run only; cached afterwards) ...",
        end="",
        file=sys.stderr,
        flush=True,
    )
    t0 = time.perf_counter()
    env = base_vec_env(cfg["env_id"], 1, cfg["env_kwargs"])
    env.seed(0)
    env.reset()
    env.step(np.zeros((1, *env.action_space.shape), np.float32))
    env.close()
    print(f" ready in {time.perf_counter() - t0:.1f} s", file=sys.stderr)


def make_callbacks(cfg: dict, run_dir: Path, eval_env, n_envs: int, progress: bool, total: int, history):
    """The run's callback (evaluation, best model, checkpoints, stop requests, wall-clock cap) and the
    progress bar: ``(CallbackList, run callback)``."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import sync_envs_normalization

    from agents.runstate import EvalLog, save_checkpoint

    ev, ckc = cfg["eval"], cfg["checkpoint"]
    cap = (cfg.get("budget") or {}).get("max_train_minutes")

    class RunCallback(BaseCallback):
        """At each rollout start every counted step has been trained on: evaluate (the best model
        is replaced only when beaten, across resumes), checkpoint, record; stop on request."""

        def __init__(self):
            super().__init__()
            self.log = EvalLog(run_dir / "eval_log")
            self.eval_freq = int(ev.get("freq_steps", 0)) if eval_env is not None else 0
            self.ck_freq = max(int(ckc["freq_steps"]), 1)
            self.max_s = 60.0 * float(cap) if cap else None
            self.stop_reason: str | None = None
            self.trained = 0

        @staticmethod
        def _next(n: int, freq: int) -> int:
            return (n // freq + 1) * freq

        def _on_training_start(self) -> None:
            n = self.trained = int(self.model.num_timesteps)
            self.next_eval = self._next(n, self.eval_freq) if self.eval_freq > 0 else None
            self.next_ck = self._next(n, self.ck_freq)
            self.t0 = time.perf_counter()

        def _on_rollout_start(self) -> None:
            n = self.trained = int(self.model.num_timesteps)
            if self.next_eval is not None and n >= self.next_eval:
                self.evaluate()
                self.next_eval = self._next(n, self.eval_freq)
            if n >= self.next_ck:
                save_checkpoint(
                    self.model,
                    run_dir / "checkpoints",
                    ckc.get("keep", 2),
                    ckc.get("replay_buffer", True),
                    "periodic",
                )
                history.write(n)
                self.next_ck = self._next(n, self.ck_freq)

        def _on_step(self) -> bool:
            if self.max_s is not None and time.perf_counter() - self.t0 > self.max_s:
                self.stop_reason = self.stop_reason or "time_limit"
            return self.stop_reason is None

        def evaluate(self) -> None:
            """Evaluate the current policy on the seeded scenarios; save it when it beats the best."""
            n = int(self.model.num_timesteps)
            if self.log.timesteps and self.log.timesteps[-1] == n:
                return
            sync_envs_normalization(self.model.get_env(), eval_env)
            eval_env.seed(int(ev["seed"]))
            rewards, lengths = evaluate_policy(
                self.model,
                eval_env,
                n_eval_episodes=int(ev["n_episodes"]),
                deterministic=True,
                return_episode_rewards=True,
            )
            mean = float(np.mean(np.asarray(rewards, float)))  # as EvalLog stores them (float64)
            with contextlib.suppress(AttributeError):  # no logger before the first learn()
                self.logger.record("eval/mean_reward", mean)
            if self.log.add(n, rewards, lengths):
                save_model_files(self.model, run_dir, "best_")
                self.log.set_best(n, mean)

    class Progress(BaseCallback):
        """tqdm progress bar over the planned steps (continues from the resumed timestep)."""

        def _on_training_start(self) -> None:
            from tqdm import tqdm

            self.bar = tqdm(
                total=total,
                initial=min(self.model.num_timesteps, total),
                unit="step",
                dynamic_ncols=True,
                desc=f"{cfg['algo']} {cfg['env_id'].split('/')[-1]}",
                file=sys.stderr,
            )

        def _on_step(self) -> bool:
            self.bar.update(min(self.model.num_timesteps, total) - self.bar.n)
            r = self.logger.name_to_value.get("eval/mean_reward")
            if r is not None:
                self.bar.set_postfix(eval_reward=f"{r:.3g}", refresh=False)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    run_cb = RunCallback()
    return CallbackList([run_cb, *([Progress()] if progress else [])]), run_cb
