"""train.py loses nothing (issue 11, items 1-3, 6, 12): resume keeps every evaluation, the best
model (replaced only when beaten), the whole history; one process per run folder; checkpoints
pruned only after latest.json, damaged ones skipped; steps counted only when trained on."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
import train  # noqa: E402
from agents.runstate import RunLock, save_checkpoint  # noqa: E402
from tests.agents.test_train import FAST, PPO_FAST  # noqa: E402

BASE = [*FAST, *PPO_FAST, "--no-evaluate"]  # rollouts of 32 steps × 4 envs = 128


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _evals(run: Path) -> list[int]:
    with np.load(run / "eval_log" / "evaluations.npz") as z:
        return [int(t) for t in z["timesteps"]]


def _interrupt_at(n: int):
    from stable_baselines3.common.callbacks import BaseCallback

    class Interrupt(BaseCallback):
        def _on_step(self) -> bool:
            if self.model.num_timesteps >= n:
                raise KeyboardInterrupt
            return True

    return Interrupt()


def test_resume_keeps_evaluations_best_model_and_history(tmp_path, capsys):
    run = tmp_path / "run"
    args = [*BASE, "--run-dir", str(run)]
    assert train.main([*args, "--total-timesteps", "1024"], extra_callbacks=[_interrupt_at(300)]) == 130
    assert _evals(run) == [128, 256]
    # an unbeatable best so far: no later evaluation may replace the best model
    best = run / "eval_log" / "best.json"
    best.write_text(json.dumps({"timesteps": 256, "mean_reward": 1e9}))
    before = _digest(run / "best_model.zip")
    rc = train.main(
        ["--run-dir", str(run), "--resume", "--total-timesteps", "640", "--no-evaluate", "--no-progress-bar"]
    )
    assert rc == 0
    assert _evals(run) == [128, 256, 384, 512, 640]  # every evaluation of both segments
    assert _digest(run / "best_model.zip") == before and json.loads(best.read_text())["mean_reward"] == 1e9
    info = json.loads((run / "training.json").read_text())
    segs = info["segments"]
    assert [s["status"] for s in segs] == ["interrupted", "completed"]
    assert (segs[0]["start_timesteps"], segs[0]["end_timesteps"]) == (0, 256)
    assert (segs[1]["start_timesteps"], segs[1]["end_timesteps"]) == (256, 640) and info[
        "num_timesteps"
    ] == 640


def test_best_model_follows_the_best_evaluation(tmp_path):
    run = tmp_path / "run"
    assert train.main([*BASE, "--run-dir", str(run), "--total-timesteps", "512"]) == 0
    with np.load(run / "eval_log" / "evaluations.npz") as z:
        means = np.nanmean(z["results"], axis=1)
        k = int(np.argmax(means))  # first maximum: a tie does not replace
        assert json.loads((run / "eval_log" / "best.json").read_text()) == {
            "timesteps": int(z["timesteps"][k]),
            "mean_reward": float(means[k]),
        }
    for f in ("best_policy.pt", "best_vecnormalize.npz", "policy.pt", "vecnormalize.npz"):
        assert (run / f).is_file(), f
    n_evals = len(_evals(run))  # resuming a finished run trains and evaluates nothing more
    assert train.main(["--run-dir", str(run), "--resume", "--no-evaluate", "--no-progress-bar"]) == 0
    assert len(_evals(run)) == n_evals


def test_total_timesteps_rounding_is_stated_and_the_bar_does_not_overflow(tmp_path, capsys):
    run = tmp_path / "run"
    args = [a for a in BASE if a != "--no-progress-bar"]
    assert train.main([*args, "--run-dir", str(run), "--total-timesteps", "200"]) == 0
    err = capsys.readouterr().err
    assert "compiling the env's numba kernels" in err and "ready in" in err
    assert (
        "from 0 to 256 steps (200 rounded up to whole rollouts of n_steps × n_envs = 32 × 4 = 128 steps)"
        in err
    )
    import re

    pairs = [(int(a), int(b)) for a, b in re.findall(r"(\d+)/(\d+) \[", err)]
    assert pairs and all(a <= b == 256 for a, b in pairs), pairs[-3:]
    assert json.loads((run / "training.json").read_text())["num_timesteps"] == 256


def _ckpt_files(ck: Path) -> set[str]:
    return {p.name for p in ck.iterdir() if p.name != "latest.json"}


class _FakeModel:
    def __init__(self, n):
        self.num_timesteps = n

    def save(self, path):
        Path(path).write_bytes(b"model")

    def get_vec_normalize_env(self):
        return None


def test_pruning_happens_only_after_latest_json(tmp_path, monkeypatch):
    import flutter_env.io

    ck = tmp_path / "checkpoints"
    save_checkpoint(_FakeModel(128), ck, keep=1, replay_buffer=False, reason="periodic")
    assert _ckpt_files(ck) == {"ckpt_128.zip"}

    def killed(*a, **k):
        raise KeyboardInterrupt  # the process dies while rewriting latest.json

    monkeypatch.setattr(flutter_env.io, "write_json", killed)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(_FakeModel(256), ck, keep=1, replay_buffer=False, reason="periodic")
    assert "ckpt_128.zip" in _ckpt_files(ck)  # the checkpoint latest.json still names is intact
    assert json.loads((ck / "latest.json").read_text())["model"] == "ckpt_128.zip"
    monkeypatch.undo()
    save_checkpoint(_FakeModel(384), ck, keep=1, replay_buffer=False, reason="periodic")
    assert _ckpt_files(ck) == {"ckpt_384.zip"}  # and the leftovers go with the next prune


def test_latest_json_names_outside_the_folder_are_never_used(tmp_path, capsys):
    run = tmp_path / "run"
    assert train.main([*BASE, "--run-dir", str(run), "--total-timesteps", "256"]) == 0
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    ck = run / "checkpoints"
    latest = json.loads((ck / "latest.json").read_text())
    evil = {"timesteps": 999_999, "model": "../../victim.txt", "vecnormalize": "../../victim.txt"}
    latest["history"] = [evil, *latest["history"]]
    (ck / "latest.json").write_text(json.dumps({**latest, "history": latest["history"]}))
    rc = train.main(
        [
            "--run-dir",
            str(run),
            "--resume",
            "--total-timesteps",
            "384",
            "--no-evaluate",
            "--no-progress-bar",
            "--set",
            "checkpoint.keep=1",
        ]
    )
    assert rc == 0 and victim.read_text() == "precious"
    assert "victim" not in (ck / "latest.json").read_text()


def test_resume_falls_back_to_the_last_intact_checkpoint(tmp_path, capsys):
    run = tmp_path / "run"
    args = [*BASE, "--run-dir", str(run), "--set", "checkpoint.keep=3"]
    assert train.main([*args, "--total-timesteps", "384"]) == 0
    ck = run / "checkpoints"
    latest = json.loads((ck / "latest.json").read_text())
    assert latest["timesteps"] == 384 and [h["timesteps"] for h in latest["history"]] == [128, 256, 384]
    z = ck / latest["model"]
    z.write_bytes(z.read_bytes()[:1000])  # truncated
    (ck / "vecnormalize_256.npz").write_bytes(b"garbage")  # and the one before: corrupt statistics
    capsys.readouterr()
    rc = train.main(
        ["--run-dir", str(run), "--resume", "--total-timesteps", "512", "--no-evaluate", "--no-progress-bar"]
    )
    err = capsys.readouterr().err
    assert (
        rc == 0
        and "checkpoint at 384 steps is damaged" in err
        and "checkpoint at 256 steps is damaged" in err
    )
    assert "resuming" in err and "from 128 steps" in err
    # a damaged latest.json: the checkpoint files on disk are found
    (ck / "latest.json").write_text("{not json")
    rc = train.main(
        ["--run-dir", str(run), "--resume", "--total-timesteps", "640", "--no-evaluate", "--no-progress-bar"]
    )
    assert rc == 0 and json.loads((ck / "latest.json").read_text())["timesteps"] == 640


HOLD = """
import sys, time
sys.path.insert(0, {root!r})
from agents.runstate import RunLock
with RunLock({run!r}):
    print("locked", flush=True)
    time.sleep(120)
"""


def test_one_train_per_run_folder_and_stale_locks(tmp_path, capsys):
    run = tmp_path / "run"
    p = subprocess.Popen(
        [sys.executable, "-c", HOLD.format(root=str(ROOT), run=str(run))], stdout=subprocess.PIPE, text=True
    )
    try:
        assert p.stdout.readline().strip() == "locked"
        capsys.readouterr()
        assert train.main([*BASE, "--run-dir", str(run), "--total-timesteps", "128"]) == 2
        assert f"in use by another train.py (pid {p.pid}" in capsys.readouterr().err
        assert not (run / "config.yaml").exists()  # nothing written into the held folder
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    with RunLock(run) as lock:  # the kernel released the dead process's lock: taken over
        assert lock.stale["pid"] == p.pid
    assert "stale lock" in capsys.readouterr().err


def _training_subprocess(run: Path, min_steps: int, **popen) -> subprocess.Popen:
    """A real ``train.py`` on ``run``, returned once a checkpoint of ``min_steps`` or more is written."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [
        sys.executable,
        str(ROOT / "train.py"),
        *BASE,
        "--run-dir",
        str(run),
        "--total-timesteps",
        "100000",
    ]
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, **popen)
    latest = run / "checkpoints" / "latest.json"
    t_end = time.time() + 240
    while not (latest.exists() and json.loads(latest.read_text())["timesteps"] >= min_steps):
        if time.time() > t_end or p.poll() is not None:
            p.kill()
            pytest.fail(f"no checkpoint of {min_steps} steps within 240 s (rc {p.wait()})")
        time.sleep(0.2)
    return p


def test_kill_9_then_resume(tmp_path):
    """A real ``kill -9`` mid-training: the resume keeps the evaluations and the history, cleans the
    temporary files and trains on from the last checkpoint."""
    run = tmp_path / "run"
    latest = run / "checkpoints" / "latest.json"
    p = _training_subprocess(run, 384, stderr=subprocess.DEVNULL)
    p.send_signal(signal.SIGKILL)
    p.wait()
    n_killed = json.loads(latest.read_text())["timesteps"]
    evals_before = _evals(run)
    assert evals_before[:3] == [128, 256, 384]
    orphan = run / "checkpoints" / ".ckpt_999.zip.tmp-abcdefgh.zip"  # as a killed write leaves it
    orphan.write_bytes(b"half")
    rc = train.main(
        [
            "--run-dir",
            str(run),
            "--resume",
            "--total-timesteps",
            str(n_killed + 256),
            "--no-evaluate",
            "--no-progress-bar",
        ]
    )
    assert rc == 0 and not orphan.exists()
    evals = _evals(run)
    assert evals[: len(evals_before)] == evals_before and evals[-1] == n_killed + 256
    segs = json.loads((run / "training.json").read_text())["segments"]
    assert segs[0]["status"] == "killed" and segs[0]["end_timesteps"] >= 384
    assert segs[1]["start_timesteps"] == n_killed and segs[1]["status"] == "completed"


@pytest.mark.parametrize(
    ("extra", "msg"),
    [
        (["--set", "hyperparams.gamma={"], "not a valid YAML value"),
        (["--set", "hyperparams.gamma=[1"], "not a valid YAML value"),
        (["--config", "{bad_utf8}"], "is not UTF-8"),
        (["--config", "{recursive}"], "recursive YAML anchor"),
        (["--config", "{folder}"], "is a folder"),
        (["--resume"], "holds no run to resume"),
    (["--run-dir", "{file}"], "cannot use"),
    ],
)
def test_train_bad_input_one_line_exit_2(tmp_path, capsys, extra, msg):
    (tmp_path / "bad_utf8.yaml").write_bytes(b"algo: \xff\n")
    (tmp_path / "recursive.yaml").write_text("a: &x\n  b: *x\n")
    subs = {
        "{bad_utf8}": tmp_path / "bad_utf8.yaml",
        "{recursive}": tmp_path / "recursive.yaml",
        "{folder}": tmp_path,
        "{file}": tmp_path / "bad_utf8.yaml",
    }
    extra = [str(subs.get(e, e)) for e in extra]
    rc = train.main([*BASE, "--run-dir", str(tmp_path / "run"), "--total-timesteps", "128", *extra])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err and msg in err, err


def test_replay_buffer_and_statistics_round_trip_without_pickles(tmp_path):
    from gymnasium import spaces
    from stable_baselines3.common.buffers import ReplayBuffer
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.runfiles import (
        apply_vecnormalize_stats,
        load_replay_buffer,
        read_vecnormalize_stats,
        save_replay_buffer,
        save_vecnormalize_stats,
    )

    obs, act = spaces.Box(-1, 1, (3,), np.float32), spaces.Box(-1, 1, (1,), np.float32)
    buf = ReplayBuffer(50, obs, act, n_envs=2)
    rng = np.random.default_rng(0)
    for _ in range(30):
        buf.add(
            rng.random((2, 3)), rng.random((2, 3)), rng.random((2, 1)), rng.random(2), np.zeros(2), [{}, {}]
        )
    save_replay_buffer(buf, tmp_path / "rb.npz")
    new = ReplayBuffer(50, obs, act, n_envs=2)
    load_replay_buffer(new, tmp_path / "rb.npz")
    assert (new.pos, new.full) == (buf.pos, buf.full)
    np.testing.assert_array_equal(new.observations, buf.observations)
    np.testing.assert_array_equal(new.rewards, buf.rewards)

    import gymnasium as gym

    def make():
        return gym.make("flutter_env/FinFlutter-LightFriction-v0", episode_duration=0.01)

    vn = VecNormalize(DummyVecEnv([make]), gamma=0.9)
    vn.reset()
    for _ in range(5):
        vn.step(np.zeros((1, 1)))
    save_vecnormalize_stats(vn, tmp_path / "vn.npz")
    vn2 = VecNormalize(DummyVecEnv([make]))
    apply_vecnormalize_stats(vn2, read_vecnormalize_stats(tmp_path / "vn.npz"))
    np.testing.assert_array_equal(vn2.obs_rms.mean, vn.obs_rms.mean)
    np.testing.assert_array_equal(vn2.ret_rms.var, vn.ret_rms.var)
    assert (vn2.gamma, vn2.obs_rms.count) == (0.9, vn.obs_rms.count)


def test_ctrl_c_stops_cleanly_at_a_trained_step(tmp_path):
    """SIGINT to a real train.py: exit 130, a checkpoint at a whole rollout, the segment on record."""
    run = tmp_path / "run"
    latest = run / "checkpoints" / "latest.json"
    p = _training_subprocess(run, 256, stderr=subprocess.PIPE, text=True)
    try:
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "Continue with" in err
    ck = json.loads(latest.read_text())
    assert ck["reason"] == "interrupted" and ck["timesteps"] % 128 == 0
    seg = json.loads((run / "training.json").read_text())["segments"][-1]
    assert seg["status"] == "interrupted" and seg["end_timesteps"] == ck["timesteps"]
    assert json.loads((run / "train.lock").read_text() or "{}") == {}  # released on a clean end


def test_a_segment_killed_after_its_checkpoint_ends_at_that_checkpoint(tmp_path):
    """``kill -9`` can land between a checkpoint's ``latest.json`` and its ``training.json`` line:
    the resume, which starts from that checkpoint, records it as the killed segment's end."""
    from agents.runstate import TrainingHistory

    path = tmp_path / "training.json"
    path.write_text(json.dumps({"segments": [{"command": "a", "start_timesteps": 0, "end_timesteps": 256,
                                              "status": "running"}]}))
    history = TrainingHistory(path)
    history.start("b", 384, 640)
    segs = json.loads(path.read_text())["segments"]
    assert segs[0]["status"] == "killed" and segs[0]["end_timesteps"] == 384
    assert segs[1]["start_timesteps"] == 384 and segs[1]["status"] == "running"
    # a resume from an older checkpoint (a newer one was damaged) leaves the record as it was
    path.write_text(json.dumps({"segments": [{"command": "a", "start_timesteps": 0, "end_timesteps": 512,
                                              "status": "running"}]}))
    TrainingHistory(path).start("b", 384, 640)
    assert json.loads(path.read_text())["segments"][0]["end_timesteps"] == 512
