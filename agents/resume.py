"""Resuming a training run from its newest intact checkpoint (``train.py --resume``).

A checkpoint is data, not code: the model zip is loaded with its pickled entries rebuilt
from the run's config (:func:`agents.runfiles.load_sb3_zip`), the VecNormalize statistics and
the replay buffer from npz files; the pickles of older runs only with ``allow_pickle``. A
damaged checkpoint (truncated zip, bad statistics) falls back to the previous one in the
history (:func:`agents.runstate.checkpoint_candidates`).
"""

from __future__ import annotations

import sys
from pathlib import Path

from agents.runfiles import RunFolderError


def _load_checkpoint(cfg: dict, entry: dict, ck: Path, venv, *, device: str, allow_pickle: bool,
                     custom_objects: dict):
    """``(model, venv)`` from one checkpoint entry; RunFolderError when a file is damaged."""
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.runfiles import (
        apply_vecnormalize_stats,
        load_replay_buffer,
        load_sb3_zip,
        member,
        read_vecnormalize_stats,
    )

    if "vecnormalize" in entry:
        path = member(ck, entry["vecnormalize"])
        if path.suffix == ".pkl":  # runs of older versions
            if not allow_pickle:
                raise RunFolderError(f"{path} is a pickle; resume with --allow-pickle if you trust this run")
            venv = VecNormalize.load(str(path), venv)
        else:
            norm = cfg["normalize"] or {}
            venv = VecNormalize(venv, gamma=float(cfg["hyperparams"].get("gamma", 0.99)), **norm)
            apply_vecnormalize_stats(venv, read_vecnormalize_stats(path))
        venv.training = True
    model = load_sb3_zip(
        member(ck, entry["model"]),
        cfg,
        env=venv,
        device=device,
        allow_pickle=allow_pickle,
        custom_objects=custom_objects,
        tensorboard_log=str(ck.parent / "tb"),
    )
    if "replay_buffer" in entry and getattr(model, "replay_buffer", None) is not None:
        path = member(ck, entry["replay_buffer"])
        if path.suffix == ".pkl":
            if not allow_pickle:
                raise RunFolderError(f"{path} is a pickle; resume with --allow-pickle if you trust this run")
            model.load_replay_buffer(str(path))
        elif path.is_file():
            load_replay_buffer(model.replay_buffer, path)
    return model, venv


def resume_model(cfg: dict, run_dir: Path, venv, *, device: str = "cpu", allow_pickle: bool = False,
                 custom_objects: dict | None = None):
    """The newest intact checkpoint of the run (falling back along the history): ``(model, venv)``."""
    from agents.runstate import checkpoint_candidates

    ck = run_dir / "checkpoints"
    failures = []
    for entry in checkpoint_candidates(ck):
        try:
            model, venv_out = _load_checkpoint(cfg, entry, ck, venv, device=device, allow_pickle=allow_pickle,
                                               custom_objects=custom_objects or {})
        except Exception as exc:  # noqa: BLE001 — damaged: RunFolderError, or a corrupt pickle (opt-in)
            print(
                f"train.py: checkpoint at {entry['timesteps']} steps is damaged ({exc}); trying an older one",
                file=sys.stderr,
            )
            failures.append(f"{entry['timesteps']}: {exc}")
            continue
        print(f"resuming {run_dir} from {entry['timesteps']} steps", file=sys.stderr)
        return model, venv_out
    raise SystemExit(
        f"train.py: error: no intact checkpoint in {ck} to resume from"
        + (f" ({'; '.join(failures)})" if failures else "")
    )
