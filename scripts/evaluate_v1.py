"""Benchmark protocol v1.0 conditions on model v1: the PID-only sheets and the re-tuned classical controllers.

The protocol (agents/protocol.md) is defined on model v0; this runs the same conditions (speeds,
δ0, e, seeds, guidance) on ``flutter_env/FinFlutter-LightFriction-v1``, with the classical gains
of ``agents/data/classical_gains_v1.yaml`` (``python -m agents.design_classical``). RL policies are
not re-trained here (the benchmark issue's job).

Run:  python scripts/evaluate_v1.py --out out/eval_v1      (writes results.json, results.md)
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import yaml

from agents.controllers import FinRateFeedback, LQGAugment, ZeroAction
from agents.evaluate import DATA_DIR, Protocol, evaluate, paper_variant

ENV_V1 = "flutter_env/FinFlutter-LightFriction-v1"


def controllers() -> list:
    gains = yaml.safe_load((DATA_DIR / "classical_gains_v1.yaml").read_text())
    fc = yaml.safe_load((DATA_DIR / "passive_fc_v1.yaml").read_text())
    fr, lq = gains["fin_rate"], gains["lqg"]
    return [
        ZeroAction("none"),
        ZeroAction("nominal"),
        ZeroAction("light"),
        ZeroAction(paper_variant(sigma1=10.0), name="pid+sigma1x10"),
        ZeroAction(paper_variant(Fc=fc["best_fc_factor"]), name="pid+best-Fc"),
        FinRateFeedback(float(fr["gain_v_per_rad_s"]), design="light", max_voltage=float(fr["max_voltage"]),
                        name="fin-rate+light"),
        LQGAugment(lq["weights"], design="light", max_voltage=float(lq["max_voltage"]),
                   speed_step=float(lq["speed_step_m_s"]), name="lqg+light"),
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/eval_v1", help="output folder")
    args = ap.parse_args(argv)
    protocol = replace(Protocol(), env_id=ENV_V1)
    res = evaluate(controllers(), protocol, out_dir=Path(args.out), plots=False,
                   command="python scripts/evaluate_v1.py --out " + args.out)
    print(res["table_markdown"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
