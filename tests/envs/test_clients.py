"""Real RL clients on the benchmark id (issue 13): CleanRL-style PPO here; RL Zoo and RLlib where
installed (optional: skipped cleanly otherwise)."""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = "flutter_env/FinFlutter-Benchmark-v0"


def test_cleanrl_style_ppo_on_the_native_vector_env_logs_episodes():
    pytest.importorskip("torch")
    sys.path.insert(0, str(ROOT / "scripts"))
    import cleanrl_ppo

    eps = cleanrl_ppo.main(["--num-envs", "4", "--num-steps", "32", "--total-timesteps", "256",
                            "--episode-duration", "0.02", "--update-epochs", "1", "--quiet"])
    assert len(eps) >= 12  # 4 envs x 64 steps, episodes of at most 20 steps: every one logged
    for ep in eps:
        assert math.isfinite(ep["return"]) and 1 <= ep["length"] <= 20
        assert ep["termination_reason"] and ep["friction_energy_j"] is not None
    assert any(ep["termination_reason"] == "time limit" for ep in eps)
    assert all(ep["length"] == 20 for ep in eps if ep["termination_reason"] == "time limit")


@pytest.mark.skipif(importlib.util.find_spec("rl_zoo3") is None, reason="rl_zoo3 not installed")
def test_rl_zoo_trains_and_enjoys_the_benchmark_id(tmp_path):
    common = ["--algo", "ppo", "--env", BENCH, "--gym-packages", "flutter_env.envs", "-f", str(tmp_path)]
    hp = ["n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"]
    run = subprocess.run([sys.executable, "-m", "rl_zoo3.train", *common, "-n", "256", "--seed", "0",
                          "--eval-freq", "-1", "--hyperparams", *hp], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    enjoy = subprocess.run([sys.executable, "-m", "rl_zoo3.enjoy", *common, "--no-render", "-n", "300",
                            "--exp-id", "1"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert enjoy.returncode == 0, enjoy.stderr[-2000:]


def _has_rllib() -> bool:
    return importlib.util.find_spec("ray") is not None and importlib.util.find_spec("ray.rllib") is not None


@pytest.mark.skipif(not _has_rllib(), reason="ray[rllib] not installed")
def test_rllib_ppo_with_vector_entry_point():
    from ray.rllib.algorithms.ppo import PPOConfig

    config = (PPOConfig()
              .environment(f"flutter_env.envs:{BENCH}", env_config={"episode_duration": 0.05})
              .env_runners(num_env_runners=0, num_envs_per_env_runner=4,
                           gym_env_vectorize_mode="vector_entry_point")
              .training(train_batch_size_per_learner=256, minibatch_size=64, num_epochs=1))
    algo = config.build_algo()
    try:
        result = algo.train()
        assert result["env_runners"]["num_episodes"] > 0
    finally:
        algo.stop()
