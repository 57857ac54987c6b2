"""Where the semi-active sheet's service friction power goes under protocol v2 (noise seed 0).

    PYTHONPATH=$PWD python scripts/semi_active_power_budget.py              # the LQG, constant preloads
    PYTHONPATH=$PWD python scripts/semi_active_power_budget.py \
        --run agents/data/runs/ppo_residual_semi_active_v1_s0 [--motion]

For the LQG with a constant preload ratio n (0.1 and 10 by default), or a trained run: the
worst-case LCO-free speed and, over the guidance (service) runs, the mean friction power of the
runs that do not oscillate, and per speed band the mean friction power, mean preload ratio and the
number of oscillating runs. The numbers behind docs/results.md "RL on protocol v2".
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from agents.benchmark.baselines_v2 import lqg_v1
from agents.benchmark.protocol_v2 import ProtocolV2
from agents.controllers import load_run
from agents.evaluate_v2 import evaluate_controller_v2
from agents.semi_active import SpeedScheduledSheet

BANDS = ((600.0, 850.0), (860.0, 1100.0))


def report(ctrl, protocol: ProtocolV2) -> None:
    r = evaluate_controller_v2(ctrl, protocol, keep_runs=True)
    g = [x for x in r["runs"] if x["kind"] == "guidance"]
    quiet = [x["friction_power_w"] for x in g if not x["oscillating"]]
    print(f"{ctrl.name}: worst-case LCO-free {r['summary']['lco_free_worst_m_s']['mean']:g} m/s, service "
          f"friction power {np.mean([x['friction_power_w'] for x in g]):.3f} W; {len(quiet)} of {len(g)} "
          f"guidance runs without oscillation at {np.mean(quiet) if quiet else float('nan'):.3f} W")
    for lo, hi in BANDS:
        sel = [x for x in g if lo <= x["speed"] <= hi]
        p_f = np.mean([x["friction_power_w"] for x in sel])
        n = np.mean([x["mean_preload_ratio"] for x in sel])
        n_osc = sum(bool(x["oscillating"]) for x in sel)
        print(f"  {lo:.0f}-{hi:.0f} m/s: {len(sel)} runs, friction {p_f:.3f} W, preload ratio {n:.2f}, "
              f"oscillating {n_osc}")


def motion_split(ctrl, protocol: ProtocolV2, moving_deg_s: float = 5.0) -> None:
    """Per speed band of the guidance runs: the mean preload ratio on the steps where the fin moves
    (|δ̇| > ``moving_deg_s``) and where it does not, and the moving steps' share of the friction energy."""
    from agents.benchmark.protocol_v2 import cases_v2
    from agents.benchmark.rollout_v2 import rollout_v2

    cases = [c for c in cases_v2(protocol) if c["kind"] == "guidance"]
    ro = rollout_v2(ctrl, cases, protocol)
    speeds = np.array([c["speed"] for c in cases])
    moving = ro.alive & (np.abs(ro.fin_rate_deg_s) > moving_deg_s)
    still = ro.alive & ~moving
    for lo, hi in BANDS:
        cols = (speeds >= lo) & (speeds <= hi)
        mv, st = moving[:, cols], still[:, cols]
        n, pf = ro.preload_ratio[:, cols], ro.friction_power_w[:, cols]
        frac = mv.sum() / (mv.sum() + st.sum())
        print(f"  {lo:.0f}-{hi:.0f} m/s: fin moving (|rate| > {moving_deg_s:g} deg/s) {frac:.0%} of steps, "
              f"preload ratio moving {n[mv].mean():.2f} / still {n[st].mean():.2f}, moving steps' share "
              f"of the friction energy {pf[mv].sum() / max(pf[mv | st].sum(), 1e-30):.0%}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default="", help="a semi-active train.py run folder (not constant preloads)")
    ap.add_argument("--ratios", default="0.1,10", help="constant preload ratios of the LQG (comma-separated)")
    ap.add_argument("--motion", action="store_true",
                    help="with --run: also the preload ratio while the fin moves and while it is still")
    args = ap.parse_args(argv)
    protocol = replace(ProtocolV2(), seeds=(0,))
    if args.run:
        report(load_run(args.run), protocol)
        if args.motion:
            motion_split(load_run(args.run), protocol)
        return 0
    for n in (float(v) for v in args.ratios.split(",") if v):
        report(SpeedScheduledSheet(switch_speed=0.0, n_low=n, n_high=n, voltage=lqg_v1("nominal"),
                                   name=f"lqg+n{n:g}"), protocol)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
