"""Write the pickle-free files of a train.py run folder (issue 11, item 5).

    python scripts/convert_run_folder.py agents/data/runs/ppo_light_friction_s0 --allow-pickle

For the final and the best model: ``[best_]policy.pt`` (the policy's state dict, from the
SB3 zip, which is read without unpickling) and ``[best_]vecnormalize.npz`` (from the
VecNormalize pickle, which must be unpickled: hence ``--allow-pickle``, for a folder you
trust, e.g. one you trained). Re-running rewrites the same files; existing files are
replaced atomically. Afterwards the folder loads with ``agents.controllers.load_run``
without any pickle.
"""

from __future__ import annotations

import argparse
import pickle
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.runfiles import (  # noqa: E402
    RunFolderError,
    load_sb3_zip,
    member,
    run_config,
    save_policy_weights,
    save_vecnormalize_stats,
)


def convert(run_dir: Path, allow_pickle: bool) -> list[Path]:
    """The files written."""
    cfg = run_config(run_dir)
    out = []
    for prefix in ("best_", ""):
        zp = member(run_dir, f"{prefix}model.zip")
        if zp.is_file():
            model = load_sb3_zip(zp, cfg)
            save_policy_weights(model.policy, member(run_dir, f"{prefix}policy.pt"))
            out.append(member(run_dir, f"{prefix}policy.pt"))
        pk = member(run_dir, f"{prefix}vecnormalize.pkl")
        if pk.is_file():
            if not allow_pickle:
                raise RunFolderError(f"{pk} is a pickle: converting it runs code from it; "
                                     "pass --allow-pickle"
                                     " if you trust this folder")
            with open(pk, "rb") as fh:
                vn = pickle.load(fh)
            save_vecnormalize_stats(vn, member(run_dir, f"{prefix}vecnormalize.npz"))
            out.append(member(run_dir, f"{prefix}vecnormalize.npz"))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--allow-pickle", action="store_true",
                    help="unpickle the VecNormalize .pkl (trusted folders)")
    args = ap.parse_args(argv)
    try:
        for p in convert(args.run_dir, args.allow_pickle):
            print(f"wrote {p}")
    except RunFolderError as exc:
        print(f"convert_run_folder: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
