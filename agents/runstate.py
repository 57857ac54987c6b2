"""The state of a training run folder that must survive stops, kills and resumes.

* :class:`RunLock` — one ``train.py`` per run folder (``train.lock``, an ``flock`` the
  kernel releases when its process dies, so a lock left by ``kill -9`` is stale and taken
  over, with a note).
* Checkpoints (``checkpoints/``): :func:`save_checkpoint` writes the model, its
  VecNormalize statistics and replay buffer (pickle-free, :mod:`agents.runfiles`), then
  ``latest.json`` (the newest entry and the history), and only then deletes what the
  history no longer lists; :func:`checkpoint_candidates` lists the checkpoints to resume
  from, newest first, falling back to the files on disk when ``latest.json`` is damaged.
* :class:`EvalLog` — every evaluation during training (``eval_log/evaluations.npz``, all
  segments) and the best score so far (``eval_log/best.json``): the best model is replaced
  only when beaten, across resumes.
* :class:`TrainingHistory` — ``training.json``: one entry per segment, written when the
  segment starts and at each checkpoint, so a killed segment is still on record.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import socket
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.runfiles import RunFolderError, member
from flutter_env.strict_json import dumps

try:
    import fcntl
except ImportError:  # not POSIX: no advisory locks
    fcntl = None

CKPT_NAME = re.compile(r"^(ckpt|vecnormalize|replay_buffer)_(\d+)\.(zip|npz|pkl)$")
CKPT_KINDS = ("model", "vecnormalize", "replay_buffer")


class RunLockedError(RunFolderError):
    """Another live process holds the run folder."""


class RunLock:
    """Exclusive use of a run folder by this process (``with RunLock(run_dir): ...``)."""

    def __init__(self, run_dir: str | Path):
        self.path = Path(run_dir) / "train.lock"
        self.fd: int | None = None
        self.stale: dict | None = None

    def _holder(self) -> dict:
        with contextlib.suppress(OSError, ValueError):
            return json.loads(os.pread(self.fd, 4096, 0).decode() or "{}")
        return {}

    def __enter__(self) -> RunLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        if fcntl is not None:
            try:
                fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                who = self._holder()
                os.close(self.fd)
                self.fd = None
                raise RunLockedError(
                    f"{self.path.parent} is in use by another train.py (pid {who.get('pid', '?')} on "
                    f"{who.get('host', '?')}, since {who.get('started', '?')}); wait for it to end or use "
                    "another --run-dir") from None
        prior = self._holder()
        if prior.get("pid"):  # the lock file names a process, but its lock is free: that process died
            self.stale = prior
            print(f"train.py: taking over the stale lock of pid {prior['pid']} (it ended without "
                  "releasing the run folder, e.g. killed)", file=sys.stderr)
        os.ftruncate(self.fd, 0)
        info = {"pid": os.getpid(), "host": socket.gethostname(),
                "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
        os.pwrite(self.fd, dumps(info).encode(), 0)
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            os.ftruncate(self.fd, 0)  # a clean end leaves no holder on record
            os.close(self.fd)  # closing releases the flock
            self.fd = None


# ----------------------------------------------------------------------------- checkpoints
def save_checkpoint(model, ck: Path, keep: int, replay_buffer: bool, reason: str) -> dict:
    """Write a checkpoint at the model's timestep; ``latest.json`` last, pruning after it."""
    from agents.runfiles import save_replay_buffer, save_vecnormalize_stats
    from flutter_env.io import atomic_path, write_json

    ck.mkdir(parents=True, exist_ok=True)
    n = int(model.num_timesteps)
    entry: dict[str, Any] = {"timesteps": n, "model": f"ckpt_{n}.zip", "reason": reason, "time": time.time()}
    with atomic_path(ck / entry["model"]) as tmp:
        model.save(str(tmp))
    vn = model.get_vec_normalize_env()
    if vn is not None:
        entry["vecnormalize"] = f"vecnormalize_{n}.npz"
        save_vecnormalize_stats(vn, ck / entry["vecnormalize"])
    if replay_buffer and getattr(model, "replay_buffer", None) is not None:
        entry["replay_buffer"] = f"replay_buffer_{n}.npz"
        save_replay_buffer(model.replay_buffer, ck / entry["replay_buffer"])
    latest = read_latest(ck)
    hist = [h for h in (latest or {}).get("history", []) if valid_entry(ck, h) and h["timesteps"] != n]
    hist = (hist + [entry])[-max(int(keep), 1):]
    write_json(ck / "latest.json", {**entry, "history": hist})
    prune(ck, hist)
    return entry


def prune(ck: Path, hist: list[dict]) -> list[Path]:
    """Delete checkpoint files the history does not list (only names of checkpoint files in ``ck``)."""
    kept = {h[k] for h in hist for k in CKPT_KINDS if k in h}
    gone = []
    for p in ck.iterdir():
        if CKPT_NAME.match(p.name) and p.name not in kept and p.is_file() and not p.is_symlink():
            p.unlink()
            gone.append(p)
    return gone


def valid_entry(ck: Path, entry: Any) -> bool:
    """A checkpoint entry whose names are checkpoint files inside ``ck``."""
    if not isinstance(entry, dict) or not isinstance(entry.get("timesteps"), int) or "model" not in entry:
        return False
    try:
        for k in CKPT_KINDS:
            if k in entry:
                member(ck, entry[k])
                if not CKPT_NAME.match(entry[k]):
                    return False
    except RunFolderError:
        return False
    return True


def read_latest(ck: Path) -> dict | None:
    """``latest.json`` if it is readable JSON of a mapping, else None."""
    try:
        d = json.loads((ck / "latest.json").read_text())
    except (OSError, ValueError):
        return None
    return d if isinstance(d, dict) else None


def _scan(ck: Path) -> list[dict]:
    """Checkpoint entries rebuilt from the file names on disk (when latest.json is damaged)."""
    by_n: dict[int, dict] = {}
    for p in ck.iterdir() if ck.is_dir() else ():
        m = CKPT_NAME.match(p.name)
        if m:
            kind = {"ckpt": "model"}.get(m.group(1), m.group(1))
            by_n.setdefault(int(m.group(2)), {"timesteps": int(m.group(2))})[kind] = p.name
    return [e for _, e in sorted(by_n.items()) if "model" in e]


def checkpoint_candidates(ck: Path) -> list[dict]:
    """Checkpoints to resume from, newest first: latest.json's history, else the files on disk."""
    latest = read_latest(ck)
    if latest is None:
        if (ck / "latest.json").exists():
            print(f"train.py: {ck / 'latest.json'} is damaged; looking for checkpoint files", file=sys.stderr)
        entries = _scan(ck)
    else:
        entries = [*latest.get("history", []), latest]
    out, seen = [], set()
    for e in reversed(entries):
        if valid_entry(ck, e) and e["timesteps"] not in seen:
            seen.add(e["timesteps"])
            out.append({k: e[k] for k in ("timesteps", *CKPT_KINDS) if k in e})
    return out


# ----------------------------------------------------------------------------- evaluations
class EvalLog:
    """Every evaluation during training, over all segments, and the best score so far."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.timesteps: list[int] = []
        self.results: list[np.ndarray] = []
        self.lengths: list[np.ndarray] = []
        self.best: float = -np.inf
        self.best_timesteps: int | None = None
        self._read()

    def _read(self) -> None:
        path = self.folder / "evaluations.npz"
        with contextlib.suppress(OSError, ValueError, KeyError, EOFError):
            with np.load(path, allow_pickle=False) as z:
                t, r, ln = z["timesteps"], z["results"], z["ep_lengths"]
            self.timesteps = [int(x) for x in t]
            self.results = [np.asarray(x, float) for x in r]
            self.lengths = [np.asarray(x, int) for x in ln]
        best = None
        with contextlib.suppress(OSError, ValueError):
            best = json.loads((self.folder / "best.json").read_text())
        if isinstance(best, dict) and isinstance(best.get("mean_reward"), (int, float)):
            self.best, self.best_timesteps = float(best["mean_reward"]), best.get("timesteps")
        elif self.results:  # older runs: the best model was saved at the best evaluation
            k = int(np.argmax([r.mean() for r in self.results]))
            self.best, self.best_timesteps = float(self.results[k].mean()), self.timesteps[k]

    def add(self, timesteps: int, rewards, lengths) -> bool:
        """Record one evaluation (written at once); True when it beats the best so far."""
        from flutter_env.io import atomic_savez

        self.timesteps.append(int(timesteps))
        self.results.append(np.asarray(rewards, float))
        self.lengths.append(np.asarray(lengths, int))
        n = max(len(r) for r in self.results)
        pad = lambda rows, fill: np.array([np.pad(r, (0, n - len(r)), constant_values=fill) for r in rows])  # noqa: E731
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_savez(self.folder / "evaluations.npz", timesteps=np.array(self.timesteps),
                     results=pad(self.results, np.nan), ep_lengths=pad(self.lengths, 0))
        return float(np.mean(rewards)) > self.best

    def set_best(self, timesteps: int, mean_reward: float) -> None:
        """The best model was just written: record its score (after its files)."""
        from flutter_env.io import write_json

        self.best, self.best_timesteps = float(mean_reward), int(timesteps)
        write_json(self.folder / "best.json",
                   {"timesteps": int(timesteps), "mean_reward": float(mean_reward)})


# ----------------------------------------------------------------------------- training.json
class TrainingHistory:
    """``training.json``: every segment of the run (``status`` running | completed | interrupted |
    time_limit | killed), updated at the segment's start, at each checkpoint and at its end."""

    def __init__(self, path: Path):
        self.path = path
        data = None
        with contextlib.suppress(OSError, ValueError):
            data = json.loads(path.read_text())
        self.data = data if isinstance(data, dict) and isinstance(data.get("segments"), list) else {
            "segments": []}
        for seg in self.data["segments"]:
            if isinstance(seg, dict) and seg.get("status") == "running":  # we hold the lock: it died
                seg["status"] = "killed"
                seg["stopped_by"] = "killed (no clean end; trained to its last checkpoint)"

    def start(self, command: str, start: int, planned: int) -> None:
        last = self.data["segments"][-1] if self.data["segments"] else None
        if isinstance(last, dict) and last.get("status") == "killed" and \
                int(last.get("start_timesteps", start)) <= start and \
                int(last.get("end_timesteps", start)) < start:
            # killed between writing its last checkpoint and recording it here: that checkpoint,
            # which this segment resumes from, is where the killed one ended
            last["end_timesteps"] = int(start)
        self.seg = {"command": command, "start_timesteps": int(start), "end_timesteps": int(start),
                    "planned_timesteps": int(planned), "wall_s": 0.0, "steps_per_s": None,
                    "status": "running", "stopped_by": None}
        self.data["segments"].append(self.seg)
        self.t0 = time.perf_counter()
        self.write(start)

    def write(self, timesteps: int, status: str | None = None, stopped_by: str | None = None) -> None:
        from flutter_env.io import write_json

        wall = time.perf_counter() - self.t0
        done = int(timesteps) - self.seg["start_timesteps"]
        self.seg.update(end_timesteps=int(timesteps), wall_s=round(wall, 1),
                        steps_per_s=round(done / wall, 1) if wall > 0 and done > 0 else None)
        if status is not None:
            self.seg.update(status=status, stopped_by=stopped_by)
        self.data["num_timesteps"] = int(timesteps)
        write_json(self.path, self.data)
