"""Evaluation protocol v2 (``agents/protocol_v2.md``): run controllers, write results and the leaderboard.

Command line::

    python -m agents.evaluate_v2 --baselines all --out out/v2 --leaderboard . --docs docs/results.md
    python -m agents.evaluate_v2 --baselines pid+light,lqg+light --out out/v2 --leaderboard . --merge
    python -m agents.evaluate_v2 --run runs/ppo_s0,runs/ppo_s1 --name ppo --out out/v2 --leaderboard . --merge
    python -m agents.evaluate_v2 --reduced --baselines pid+light --out /tmp/v2
    python -m agents.evaluate_v2 --from-results out/a/results_v2.json,out/b/results_v2.json --leaderboard .
    python -m agents.evaluate_v2 --from-results runs/x_s0/eval_v2/results_v2.json,runs/x_s1/... --name x \
        --leaderboard . --merge        # train.py's protocol-v2 evaluations of one method's seeds

``--merge`` keeps the other methods of an existing ``leaderboard.json`` (same protocol, model
and reduced flag), so the full protocol can be run a few methods at a time. Several ``--run``
folders are the training seeds of one method (``--name``): one entry, mean ± std over them.
Errors (unknown baseline, a controller the protocol refuses) exit with status 2 and one line.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

from agents.benchmark.baselines_v2 import BASELINES_V2, baseline_controllers_v2, kind_of
from agents.benchmark.leaderboard import combine_seeds, entry, leaderboard, write_leaderboard
from agents.benchmark.metrics_v2 import run_metrics_v2, summarize_v2
from agents.benchmark.protocol_v2 import ProtocolV2, cases_v2, reduced_protocol_v2
from agents.benchmark.rollout_v2 import ProtocolViolation, rollout_v2
from agents.controllers import Controller
from flutter_env.io import write_text
from flutter_env.strict_json import dumps


def evaluate_controller_v2(controller: Controller, protocol: ProtocolV2, keep_runs: bool = False) -> dict:
    """Every run of protocol v2 for one controller (one batch): the aggregate (and the runs)."""
    t0 = time.perf_counter()
    ro = rollout_v2(controller, cases_v2(protocol), protocol)
    runs = run_metrics_v2(ro, protocol)
    res = {
        "controller": {**controller.describe(), "n_actions": int(getattr(controller, "n_actions", 1))},
        "protocol": protocol.to_dict(),
        **summarize_v2(runs, protocol),
        "env_id": ro.meta["env_id"],
        "n_runs": len(runs),
        "wall_s": time.perf_counter() - t0,
    }
    if keep_runs:
        res["runs"] = runs
    return res


def _load_board(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    data = json.loads(path.read_text())
    return list(data.get("methods", []))


_KIND_OF_CLASS = {
    "ZeroAction": "passive",
    "SB3Policy": "rl",
    "ResidualPolicy": "rl",
    "LatchedSheet": "semi-active",
    "SpeedScheduledSheet": "semi-active",
}


def entries_from_results(paths: list[str]) -> list[dict]:
    """Leaderboard entries of earlier ``results_v2.json`` files (their own commands), without re-running."""
    out = []
    for path in paths:
        data = json.loads(Path(path).read_text())
        for r in data["controllers"].values():
            kind = r.get("kind") or _KIND_OF_CLASS.get(r["controller"]["class"], "classical")
            out.append(entry(r, data.get("command"), kind))
    return out


def _write_board(args: argparse.Namespace, new_entries: list[dict]) -> None:
    lb_dir = Path(args.leaderboard)
    names = {e["name"] for e in new_entries}
    kept = (
        [e for e in _load_board(lb_dir / "leaderboard.json") if e["name"] not in names] if args.merge else []
    )
    write_leaderboard(leaderboard(kept + new_entries), lb_dir, Path(args.docs) if args.docs else None)


def run(args: argparse.Namespace, command: str) -> dict:
    if args.from_results:
        if not args.leaderboard:
            raise ValueError("--from-results needs --leaderboard")
        entries = entries_from_results([f for f in args.from_results.split(",") if f])
        if args.name:  # the files are the training seeds of one method
            one = combine_seeds(entries, args.name) if len(entries) > 1 else {**entries[0], "name": args.name}
            entries = [one]
        _write_board(args, entries)
        return {}
    protocol = reduced_protocol_v2() if args.reduced else ProtocolV2()
    controllers: list[tuple[list[Controller], str | None]] = []
    if args.baselines and args.baselines != "none":
        controllers += [([c], None) for c in baseline_controllers_v2(args.baselines)]
    if args.run:
        from agents.controllers import load_run

        folders = [f for f in args.run.split(",") if f]
        controllers.append(([load_run(f, name=args.name) for f in folders], args.name))
    out = Path(args.out)
    new_entries, results = [], {}
    for group, name in controllers:
        seed_entries = []
        for c in group:
            r = evaluate_controller_v2(c, protocol, keep_runs=args.keep_runs)
            r["kind"] = kind_of(c)
            key = c.name if len(group) == 1 else f"{c.name}#{len(seed_entries)}"
            results[key] = r
            seed_entries.append(entry(r, command, kind_of(c)))
            print(
                f"{key}: lco_free_worst {r['summary']['lco_free_worst_m_s']['mean']} m/s, service friction "
                f"{r['summary']['friction_power_service_w']['mean']:.4g} W, {r['wall_s']:.1f} s",
                file=sys.stderr,
            )
        new_entries.append(seed_entries[0] if len(seed_entries) == 1 else combine_seeds(seed_entries, name))
    write_text(
        out / "results_v2.json",
        dumps(
            {"protocol": protocol.to_dict(), "command": command, "controllers": results},
            indent=1,
        )
        + "\n",
    )
    if args.leaderboard:
        _write_board(args, new_entries)
    return results


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--baselines",
        default="all",
        help=f"comma-separated baselines, 'all' or 'none' (choices: {', '.join(BASELINES_V2)})",
    )
    p.add_argument(
        "--run", default="", help="train.py run folder(s), comma-separated: the seeds of one method"
    )
    p.add_argument("--name", default=None, help="method name of the --run folders (with --from-results: the "
                   "files are one method's training seeds, combined into one entry)")
    p.add_argument(
        "--reduced", action="store_true", help="the reduced protocol (tests; says so in every output)"
    )
    p.add_argument("--out", default="out/eval_v2", help="folder of results_v2.json")
    p.add_argument("--leaderboard", default="", help="folder to write leaderboard.json / .md / pareto_v2.png")
    p.add_argument("--docs", default="", help="also write this results page (e.g. docs/results.md)")
    p.add_argument(
        "--merge", action="store_true", help="keep the other methods of an existing leaderboard.json"
    )
    p.add_argument("--keep-runs", action="store_true", help="keep every run's record in results_v2.json")
    p.add_argument(
        "--from-results",
        default="",
        help="build the leaderboard from these results_v2.json files (comma-separated) instead of running",
    )


def main(argv: list[str] | None = None, prog: str = "evaluate_v2") -> int:
    p = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n")[0])
    add_arguments(p)
    args = p.parse_args(argv)
    command = "python -m agents.evaluate_v2 " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
    try:
        run(args, command)
    except (ProtocolViolation, ValueError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
