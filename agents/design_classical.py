"""Tune the classical baselines and the best passive F_c (committed, re-runnable).

    python -m agents.design_classical               # model v1 (default), ~5 min on 2 cores
    python -m agents.design_classical --model v0    # model v0 (the published leaderboard)
    python -m agents.design_classical --quick       # a coarse grid (tests)

Writes ``agents/data/classical_gains_v1.yaml`` (fin-rate gain, LQG weights) and
``agents/data/passive_fc_v1.yaml`` (the F_c sweep) for model v1 (the ``-v1`` env ids), or
``classical_gains.yaml`` / ``passive_fc.yaml`` for model v0 (``-v0`` ids, what the v0
protocol and leaderboard use), each with the full table of what was tried. Tuning uses its
own seeds (99), never the protocol's evaluation seeds.

1. **Fin-rate feedback** ``u_aug = g·δ̇``. Linear analysis first: the contact-regime
   flutter speed of the linear model (no freeplay) versus ``g`` (eigenvalues of
   ``A + B_u·g·e_δ̇ᵀ``; positive ``g`` raises it, negative lowers it). Then the gain
   and the action scale (10 V or the 28 V supply) are picked in the time domain
   with freeplay and the light sheet, because feedback from the fin closes a loop
   through the freeplay (large gains give a servo limit cycle even at low speed).
2. **LQG** (:class:`agents.controllers.LQGAugment`): the weights ``r`` (control cost),
   ``q_rate_only`` (penalise only the fin rates) and the action scale are picked on
   the same time-domain tuning sweep; each candidate's linear closed-loop stability
   range (discrete LQR on the design model, full state) is recorded alongside.
3. **Passive F_c**: Table 3 with F_c × {0.01 … 100} (Table 4's range), PID alone.

Selection rule for every family (the benchmark's scoring rule, agents/protocol.md):
highest worst-case LCO-free speed, then highest onset averaged over (δ0, e), then
highest onset at δ0 = 1°, e = 0.2°, then lowest friction power.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from agents.controllers import (
    Controller,
    FinRateFeedback,
    LQGAugment,
    LQGWeights,
    ZeroAction,
    design_model,
    discretise,
    lqg_gains,
)
from agents.evaluate import (
    DATA_DIR,
    Protocol,
    guidance_cases,
    paper_variant,
    release_cases,
    rollout,
    run_metrics,
    summarize_controller,
)

#: Per model version: the env id the tuning runs on, the tuning speeds (covering the PID-alone
#: LCO range: from 700 m/s on v0, from 600 m/s on v1, whose LCOs start near 620 m/s), file suffix.
MODELS = {
    "v1": ("flutter_env/FinFlutter-LightFriction-v1", tuple(np.arange(600.0, 1101.0, 25.0)), "_v1"),
    "v0": ("flutter_env/FinFlutter-LightFriction-v0", tuple(np.arange(700.0, 1101.0, 25.0)), ""),
}


def tuning_protocol(quick: bool = False, model: str = "v1") -> Protocol:
    """The tuning sweep: evaluation-protocol conditions, a separate seed, 1.5 s runs."""
    env_id, speeds, _ = MODELS[model]
    p = Protocol(
        env_id=env_id,
        seeds=(99,),
        duration=1.5,
        window=0.5,
        speeds=speeds,
        guidance_speeds=(750.0,),
        guidance_profiles=("steps",),
    )
    if quick:
        p = replace(
            p,
            delta0_deg=(1.0,),
            freeplay_deg=(0.2,),
            speeds=(700.0, 800.0) if model == "v1" else (800.0, 900.0),
            duration=0.4,
            window=0.2,
            reduced=True,
        )
    return p


def assess(controller: Controller, protocol: Protocol) -> dict:
    """Time-domain numbers of one candidate on the tuning sweep."""
    runs = run_metrics(rollout(controller, release_cases(protocol), protocol), protocol)
    runs += run_metrics(rollout(controller, guidance_cases(protocol), protocol, guidance=True), protocol)
    s = summarize_controller(runs, protocol)["summary"]
    return {
        "lco_free_worst_m_s": s["lco_free_max_worst_m_s"]["mean"],
        "onset_ref_m_s": s["onset_ref_m_s"]["mean"],
        "onset_mean_m_s": s["onset_mean_m_s"]["mean"],
        "friction_power_release_w": s["friction_power_release_w"]["mean"],
        "friction_power_guidance_w": s["friction_power_guidance_w"]["mean"],
        "divergence_rate": s["divergence_rate"]["mean"],
        "action_rms": s["action_rms_release"]["mean"],
    }


def rank_key(row: dict) -> tuple:
    """Selection rule: worst-case LCO-free speed, mean onset, onset at the reference, low friction power."""
    return (
        -(row["lco_free_worst_m_s"] or 0.0),
        -(row["onset_mean_m_s"] or 0.0),
        -(row["onset_ref_m_s"] or 0.0),
        row["friction_power_guidance_w"] or 0.0,
    )


def linear_flutter_speed(system, K: np.ndarray, v_max: float = 1600.0, dv: float = 10.0) -> float | None:
    """Lowest speed [m/s] at which the linear closed loop ``A + B_u K`` is unstable (continuous time)."""
    from flutter_env.model.assembly import IN_UAUG

    for v in np.arange(0.0, v_max + dv / 2, dv):
        A, B = system.linear_system(float(v), 1)
        if np.linalg.eigvals(A + np.outer(B[:, IN_UAUG], K)).real.max() > 0:
            return float(v)
    return None


def lqr_stable_range(
    system, weights: LQGWeights, design_speed: float, max_voltage: float, dt: float = 1e-3
) -> list[float]:
    """Speeds [m/s] at which a fixed full-state LQR designed at ``design_speed`` is stable (sampled)."""
    from flutter_env.model.assembly import IN_UAUG

    K = lqg_gains(system, design_speed, weights, dt, max_voltage)["K"]
    ok = []
    for v in np.arange(600.0, 1301.0, 25.0):
        A, B = system.linear_system(float(v), 1)
        Ad, Bd = discretise(np.asarray(A), np.asarray(B)[:, [IN_UAUG]], dt)
        if np.abs(np.linalg.eigvals(Ad + Bd @ K[None, :])).max() < 1.0:
            ok.append(float(v))
    return ok


def _print_row(tag: str, row: dict) -> None:
    print(
        f"  {tag:44s} LCO-free(worst) {row['lco_free_worst_m_s']}  onset(mean) {row['onset_mean_m_s']:.1f}  "
        f"onset(ref) {row['onset_ref_m_s']}  "
        f"P_f(guid) {row['friction_power_guidance_w']:.4f} W  div {row['divergence_rate']:.2f}  "
        f"|a|rms {row['action_rms']:.2f}",
        file=sys.stderr,
        flush=True,
    )


def design(quick: bool = False, out_dir: Path = DATA_DIR, model: str = "v1") -> dict:
    """Run the three tuning studies; write the two YAML files; return their content."""
    import yaml

    from flutter_env.envs import scenario_config
    from flutter_env.envs.fin_flutter import build_system
    from flutter_env.io import write_text

    t0 = time.perf_counter()
    prot = tuning_protocol(quick, model)
    system = design_model(build_system(scenario_config(prot.env_id)))
    idd = system.idx["delta_dot"]
    n = system.layout.n_lin

    # 1. fin-rate feedback
    print("fin-rate feedback: linear contact-regime flutter speed vs gain", file=sys.stderr)
    lin_rows = []
    for g in [-2.0, 0.0, 2.0, 5.0] if quick else [-3.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]:
        K = np.zeros(n)
        K[idd] = g
        lin_rows.append({"gain_v_per_rad_s": g, "linear_flutter_m_s": linear_flutter_speed(system, K)})
        print(f"  g = {g:+.1f} V/(rad/s): {lin_rows[-1]['linear_flutter_m_s']} m/s", file=sys.stderr)
    print("fin-rate feedback: time domain (freeplay, light sheet)", file=sys.stderr)
    rate_rows = []
    grid = (
        [(2.0, 10.0), (4.0, 10.0)]
        if quick
        else [(g, mv) for mv in (10.0, 28.0) for g in (1.0, 2.0, 3.0, 4.0, 5.0)]
    )
    for g, mv in grid:
        row = {
            "gain_v_per_rad_s": g,
            "max_voltage": mv,
            **assess(FinRateFeedback(g, "light", mv, name="fin-rate"), prot),
        }
        rate_rows.append(row)
        _print_row(f"g={g} V/(rad/s), {mv:g} V", row)
    best_rate = min(rate_rows, key=rank_key)

    # 2. LQG
    print("LQG: time domain (freeplay, light sheet)", file=sys.stderr)
    lqg_rows = []
    cands = (
        [(LQGWeights(r=1e4), 10.0)]
        if quick
        else [
            (LQGWeights(r=r, q_rate_only=qr), mv)
            for mv in (10.0, 28.0)
            for qr in (False, True)
            for r in (1e2, 1e3, 1e4, 1e5)
        ]
    )
    for w, mv in cands:
        row = {
            "weights": w.to_dict(),
            "max_voltage": mv,
            "linear_lqr_stable_m_s_at_900": lqr_stable_range(system, w, 900.0, mv) if not quick else None,
            **assess(LQGAugment(w, "light", mv, name="lqg"), prot),
        }
        lqg_rows.append(row)
        _print_row(f"r={w.r:g} rate_only={w.q_rate_only} {mv:g} V", row)
    best_lqg = min(lqg_rows, key=rank_key)

    # 3. passive F_c sweep (PID alone)
    print("passive F_c sweep (Table 3, PID alone)", file=sys.stderr)
    fc_rows = []
    for f in [0.1, 1.0, 10.0] if quick else [0.01, 0.03, 0.1, 0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 30.0, 100.0]:
        row = {
            "fc_factor": f,
            "Fc_n_m": paper_variant(Fc=f)["Fc"],
            **assess(ZeroAction(paper_variant(Fc=f), name="pid+Fc"), prot),
        }
        fc_rows.append(row)
        _print_row(f"Fc x{f:g}", row)
    best_fc = min(fc_rows, key=rank_key)

    head = {
        "generated_by": "python -m agents.design_classical" + (" --quick" if quick else "")
        + f" --model {model}",
        "model": model,
        "env_id": prot.env_id,
        "tuning_protocol": {
            k: v
            for k, v in prot.to_dict().items()
            if k in ("speeds", "delta0_deg", "freeplay_deg", "seeds", "duration")
        },
        "selection_rule": "max worst-case LCO-free speed, then max mean onset over (delta0, e), then "
        "max onset at (1 deg, 0.2 deg), then min guidance friction power",
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    gains = {
        **head,
        "fin_rate": {
            "gain_v_per_rad_s": best_rate["gain_v_per_rad_s"],
            "max_voltage": best_rate["max_voltage"],
            "linear_analysis": lin_rows,
            "tried": rate_rows,
        },
        "lqg": {
            "weights": best_lqg["weights"],
            "max_voltage": best_lqg["max_voltage"],
            "speed_step_m_s": 5.0,
            "design_model": "linear_system(V, regime=+1) with e = 0 and no friction sheet; "
            "discrete (ZOH, 1 kHz) LQR + steady-state Kalman filter, scheduled on speed",
            "tried": lqg_rows,
        },
    }
    passive = {
        **head,
        "best_fc_factor": best_fc["fc_factor"],
        "best_Fc_n_m": best_fc["Fc_n_m"],
        "tried": fc_rows,
    }
    out_dir = Path(out_dir)
    suffix = MODELS[model][2]
    write_text(out_dir / f"classical_gains{suffix}.yaml", yaml.safe_dump(_plain(gains), sort_keys=False))
    write_text(out_dir / f"passive_fc{suffix}.yaml", yaml.safe_dump(_plain(passive), sort_keys=False))
    print(
        f"fin-rate: g = {best_rate['gain_v_per_rad_s']} V/(rad/s) at {best_rate['max_voltage']} V; "
        f"LQG: {best_lqg['weights']} at {best_lqg['max_voltage']} V; best F_c x{best_fc['fc_factor']}; "
        f"{time.perf_counter() - t0:.0f} s",
        file=sys.stderr,
    )
    return {"classical_gains": gains, "passive_fc": passive}


def _plain(x):
    """numpy scalars → Python for YAML."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m agents.design_classical", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--quick", action="store_true", help="coarse grid and short runs (tests)")
    ap.add_argument("--out", default=str(DATA_DIR), help=f"output folder (default {DATA_DIR})")
    ap.add_argument("--model", choices=sorted(MODELS), default="v1", help="model version (default v1)")
    args = ap.parse_args(argv)
    design(args.quick, Path(args.out), args.model)
    return 0


if __name__ == "__main__":
    sys.exit(main())
