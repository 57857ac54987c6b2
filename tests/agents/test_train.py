"""train.py: arguments, config resolution, smoke training (PPO, SAC, TD3), evaluation, resume."""

from __future__ import annotations

import json
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
import train  # noqa: E402

#: a few hundred steps of short episodes, small networks, tiny evaluations
FAST = [
    "--n-envs",
    "4",
    "--no-progress-bar",
    "--eval-protocol",
    "reduced",
    "--set",
    "env_kwargs.episode_duration=0.05",
    "--set",
    "eval.freq_steps=128",
    "--set",
    "eval.n_episodes=2",
    "--set",
    "checkpoint.freq_steps=128",
    "--set",
    "evaluation.baselines=pid+light",
    "--set",
    "evaluation.seeds=[0]",
]
PPO_FAST = [
    "--set",
    "hyperparams.n_steps=32",
    "--set",
    "hyperparams.batch_size=64",
    "--set",
    "hyperparams.n_epochs=1",
]
OFF_FAST = [
    "--set",
    "hyperparams.learning_starts=64",
    "--set",
    "hyperparams.batch_size=32",
    "--set",
    "hyperparams.buffer_size=2000",
]


def configs() -> list[Path]:
    return sorted((ROOT / "configs").glob("*.yaml"))


def test_every_args_field_has_a_docstring_and_a_flag():
    docs = train.field_docs(train.Args)
    assert {f.name for f in fields(train.Args)} == set(docs)
    a = train.parse_args(
        ["--algo", "sac", "--total-timesteps", "10", "--seed", "3", "--set", "x.y=1", "--no-evaluate"]
    )
    assert (a.algo, a.total_timesteps, a.seed, a.set, a.evaluate) == ("sac", 10, 3, ["x.y=1"], False)


@pytest.mark.parametrize("bad", ["0", "-1", "999"])
def test_env_threads_out_of_range_is_one_line_exit_2(bad, capsys):
    with pytest.raises(SystemExit) as exc:
        train.parse_args(["--env-threads", bad])
    assert exc.value.code == 2 and "--env-threads must be in 1.." in capsys.readouterr().err


@pytest.mark.parametrize("path", configs(), ids=lambda p: p.name)
def test_configs_resolve(path):
    raw = yaml.safe_load(path.read_text())
    cfg = train.resolve_config(
        train.parse_args(
            ["--config", str(path), "--set", "hyperparams.gamma=0.9", "--set", "env_kwargs.reward.lco=2"]
        )
    )
    assert cfg["algo"] == raw["algo"] and cfg["hyperparams"]["gamma"] == 0.9
    assert cfg["env_kwargs"]["reward"]["lco"] == 2
    assert cfg["n_timesteps"] > 0 and cfg["seed"] == raw["seed"]
    from flutter_env.envs import scenario_config

    ecfg = scenario_config(cfg["env_id"], **cfg["env_kwargs"])  # valid env kwargs
    assert ecfg.reward.lco == 2 and ecfg.reward.friction == 0.1  # a partial reward override (0.2)
    train.build_hyperparams(cfg)


def test_default_config_serves_every_algo():
    for algo in train.ALGOS:
        cfg = train.resolve_config(train.parse_args(["--algo", algo]))
        from flutter_env.envs import scenario_config

        # since 0.2 the task is the id's (flutter_env/FinFlutter-Benchmark-v0), not env_kwargs
        assert cfg["algo"] == algo and scenario_config(cfg["env_id"], **cfg["env_kwargs"]).friction == "light"
        train.build_hyperparams(cfg)
    assert str(train.default_run_dir(cfg)) == "runs/ppo_light_friction_td3_s0"
    cfg = train.resolve_config(train.parse_args([]))
    assert str(train.default_run_dir(cfg)) == "runs/ppo_light_friction_s0"


def test_set_parses_yaml_values():
    assert train.parse_override("a.b=1e-4") == ("a.b", 1e-4)
    assert train.parse_override("a=[1, 2]") == ("a", [1, 2])
    assert train.parse_override("a={}") == ("a", {})
    assert train.parse_override("a=light") == ("a", "light")


def _run(tmp_path, name, *extra, total=256):
    run_dir = tmp_path / name
    rc = train.main([*FAST, "--total-timesteps", str(total), "--run-dir", str(run_dir), *extra])
    return rc, run_dir


def test_ppo_smoke_train_and_evaluate(tmp_path):
    rc, run = _run(tmp_path, "ppo", *PPO_FAST)
    assert rc == 0
    for f in (
        "model.zip",
        "vecnormalize.pkl",
        "best_model.zip",
        "best_vecnormalize.pkl",
        "config.yaml",
        "command.txt",
        "seed.txt",
        "training.json",
        "checkpoints/latest.json",
        "monitor/train.monitor.csv",
        "eval/results.json",
        "eval/results.md",
        "eval/amplitude_vs_speed.png",
    ):
        assert (run / f).exists(), f
    assert list((run / "tb").iterdir())
    res = json.loads((run / "eval" / "results.json").read_text())
    assert {"rl-ppo(best)+light", "pid+light"} <= set(res["controllers"])
    assert not list(run.glob(".*")) and not list((run / "checkpoints").glob(".*"))  # nothing half-written
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg["algo"] == "ppo" and "--total-timesteps" in (run / "command.txt").read_text()


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_smoke(tmp_path, algo):
    rc, run = _run(
        tmp_path,
        algo,
        "--config",
        str(ROOT / f"configs/{algo}_light_friction.yaml"),
        *OFF_FAST,
        "--no-evaluate",
        total=160,
    )
    assert rc == 0
    latest = json.loads((run / "checkpoints" / "latest.json").read_text())
    assert latest["timesteps"] >= 160 and (run / "checkpoints" / latest["replay_buffer"]).exists()
    from agents.controllers import load_run

    pol = load_run(run, which="final")
    a = pol.act(np.zeros((3, pol.model.observation_space.shape[0]), np.float32))
    assert a.shape == (3, 1) and np.all(np.abs(a) <= 1)


def test_resume_after_interruption_continues_the_counter(tmp_path):
    from stable_baselines3.common.callbacks import BaseCallback

    class Interrupt(BaseCallback):
        def _on_step(self) -> bool:
            if self.model.num_timesteps >= 200:  # inside the 2nd rollout (128 steps each)
                raise KeyboardInterrupt
            return True

    run = tmp_path / "run"
    args = [*FAST, *PPO_FAST, "--run-dir", str(run), "--no-evaluate"]
    assert train.main([*args, "--total-timesteps", "512"], extra_callbacks=[Interrupt()]) == 130
    latest = json.loads((run / "checkpoints" / "latest.json").read_text())
    # the steps of the rollout the interrupt cut short were never trained on: not counted (issue 11.1)
    assert latest["reason"] == "interrupted" and latest["timesteps"] == 128
    assert not (run / "model.zip").exists()
    # a fresh start into the same folder is refused; --resume continues to the budget
    assert train.main([*args, "--total-timesteps", "512"]) == 2
    assert train.main(["--run-dir", str(run), "--resume", "--no-evaluate", "--no-progress-bar"]) == 0
    info = json.loads((run / "training.json").read_text())
    seg = info["segments"][-1]
    assert seg["start_timesteps"] == latest["timesteps"] and info["num_timesteps"] >= 512
    # and once more, to a larger budget
    assert (
        train.main(
            [
                "--run-dir",
                str(run),
                "--resume",
                "--total-timesteps",
                "640",
                "--no-evaluate",
                "--no-progress-bar",
            ]
        )
        == 0
    )
    info = json.loads((run / "training.json").read_text())
    assert info["segments"][-1]["start_timesteps"] >= 512 and info["num_timesteps"] >= 640
    assert len((run / "command.txt").read_text().splitlines()) == 3


def test_same_seed_same_model(tmp_path):
    import torch

    params = []
    for name in ("a", "b"):
        rc, run = _run(tmp_path, name, *PPO_FAST, "--no-evaluate", "--seed", "7", total=128)
        assert rc == 0
        from stable_baselines3 import PPO

        m = PPO.load(str(run / "model.zip"), device="cpu")
        params.append(torch.nn.utils.parameters_to_vector(m.policy.parameters()).detach().numpy())
    np.testing.assert_array_equal(params[0], params[1])
