"""The protocol's markdown tables and its written outputs (results.json, results.md, plots)."""

from __future__ import annotations

import sys
from pathlib import Path


def _fmt(ms: dict | None, fmt: str = "{:.0f}", lower_bound: bool = False) -> str:
    """``mean ± std`` with ``fmt`` (std omitted when 0); '–' when missing."""
    if not ms or ms.get("mean") is None:
        return "–"
    pre = "≥ " if lower_bound else ""
    m, s = ms["mean"], ms["std"]
    shown = s and fmt.format(s) != fmt.format(0.0)
    return f"{pre}{fmt.format(m)} ± {fmt.format(s)}" if shown else f"{pre}{fmt.format(m)}"


def rank_key(summary: dict) -> tuple:
    """Sort key of the scoring rule (protocol.md): LCO-free (worst), onset (ref), then low P_f."""
    free = summary["lco_free_max_worst_m_s"]["mean"] or 0.0
    on = summary["onset_ref_m_s"]["mean"] or 0.0
    pf = summary["friction_power_guidance_w"]["mean"]
    return (-free, -on, pf if pf is not None else float("inf"))


def leaderboard_markdown(results: dict) -> str:
    """The methods ranked by the scoring rule, one row each (for leaderboard.md)."""
    ctrls = results["controllers"]
    order = sorted(ctrls, key=lambda n: rank_key(ctrls[n]["summary"]))
    lines = [
        "| rank | method | sheet | LCO-free to, worst case [m/s] | onset (δ0 = 1°, e = 0.2°) [m/s] | "
        "P_f guidance [W] | P_f release [W] | target met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, n in enumerate(order, 1):
        s = ctrls[n]["summary"]
        d = ctrls[n]["controller"]["design"]
        tc = ctrls[n].get("target_vs_nominal")
        met = "–" if tc is None else ("yes" if tc["met"] else "no")
        lines.append(
            f"| {k} | {n} | {d if isinstance(d, str) else 'custom'} | {_fmt(s['lco_free_max_worst_m_s'])} | "
            f"{_fmt(s['onset_ref_m_s'], lower_bound=s['no_onset_within_protocol_ref'])} | "
            f"{_fmt(s['friction_power_guidance_w'], '{:.4f}')} | "
            f"{_fmt(s['friction_power_release_w'], '{:.4f}')} | {met} |"
        )
    return "\n".join(lines) + "\n"


def markdown_table(results: dict) -> str:
    """The paper-ready markdown table of the headline numbers (mean ± std over seeds)."""
    prot = results["protocol"]
    d0, e = prot["reference"]
    vs = prot["table_speeds"]
    head = (
        [
            "controller",
            "sheet",
            f"onset [m/s] (δ0={d0:g}°, e={e:g}°)",
            "onset [m/s] (mean of 9 δ0, e)",
            "LCO-free to [m/s] (worst case)",
        ]
        + [f"A/e @ {v:g}" for v in vs]
        + [
            "P_f release [W]",
            "P_f guidance [W]",
            "E_f guidance [J]",
            "P_el guidance [W]",
            "tracking RMS [deg]",
            "divergence rate",
        ]
    )
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, r in results["controllers"].items():
        s = r["summary"]
        design = r["controller"]["design"]
        sheet = design if isinstance(design, str) else "custom"
        ps = {p["speed"]: p for p in r["per_speed"]}
        ae = []
        for v in vs:
            p = ps.get(v)
            if p is None:
                ae.append("–")
            elif p["diverged_ref"] and p["diverged_ref"] > 0.5:
                ae.append("div.")
            else:
                ae.append(_fmt(p["amplitude_over_e_ref"], "{:.2f}"))
        row = (
            [
                name,
                sheet,
                _fmt(s["onset_ref_m_s"], lower_bound=s["no_onset_within_protocol_ref"]),
                _fmt(s["onset_mean_m_s"]),
                _fmt(s["lco_free_max_worst_m_s"]),
            ]
            + ae
            + [
                _fmt(s["friction_power_release_w"], "{:.4f}"),
                _fmt(s["friction_power_guidance_w"], "{:.4f}"),
                _fmt(s["friction_energy_guidance_j"], "{:.4f}"),
                _fmt(s["electrical_power_guidance_w"], "{:.1f}"),
                _fmt(s["tracking_rms_deg"], "{:.2f}"),
                _fmt(s["divergence_rate"], "{:.2f}"),
            ]
        )
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def write_outputs(results: dict, out: Path, rollouts: dict | None = None) -> list[Path]:
    """results.json, results.md and (with rollouts) the plots, all atomically."""
    from flutter_env.io import write_json, write_text

    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "results.json", results)
    prot = results["protocol"]
    md = [
        f"# Flutter-suppression benchmark, protocol v{results['protocol_version']}"
        f"{' (REDUCED: not for reporting)' if prot.get('reduced') else ''}\n",
        f"Command: `{results.get('command') or '(python API)'}`\n",
        "Mean ± std over seeds. Onset: lowest protocol speed at which the fin oscillates (LCO with "
        f"A ≥ {prot['lco_threshold']:g}·e, or divergence); '≥' means no onset up to the top speed. "
        f"LCO-free (worst case): highest speed up to which every δ0, e is LCO-free. P_f release: mean "
        f"friction power of release runs at V ≤ {prot['power_speed_max']:g} m/s; guidance: while "
        "tracking steps/sines commands. See agents/protocol.md.\n",
        results["table_markdown"],
    ]
    ctrls = results["controllers"]
    tc = {n: r["target_vs_nominal"] for n, r in ctrls.items() if "target_vs_nominal" in r}
    if tc:
        md.append("\nTarget vs the nominal sheet (onset ≥ +15 %, friction power ≤ −80 %):\n")
        md.append(
            "| controller | onset gain | P_f cut (guidance) | P_f cut (release) | met |\n"
            "|---|---|---|---|---|"
        )
        for n, t in tc.items():
            g = (
                f"{'≥ ' if t['onset_lower_bound'] else ''}{100 * t['onset_gain']:+.1f} %"
                if t["onset_gain"] is not None
                else "–"
            )
            c1 = (
                f"{100 * t['friction_power_cut_guidance']:.1f} %"
                if t["friction_power_cut_guidance"] is not None
                else "–"
            )
            c2 = (
                f"{100 * t['friction_power_cut_release']:.1f} %"
                if t["friction_power_cut_release"] is not None
                else "–"
            )
            md.append(f"| {n} | {g} | {c1} | {c2} | {'yes' if t['met'] else 'no'} |")
        md.append("")
    md.append("\nRanking (scoring rule of agents/protocol.md):\n")
    md.append(leaderboard_markdown(results))
    write_text(out / "results.md", "\n".join(md) + "\n")
    paths = [out / "results.json", out / "results.md"]
    if rollouts:
        from agents.benchmark.plots import make_plots

        try:
            paths += make_plots(results, rollouts, out)
        except ImportError:
            print("matplotlib missing: no plots", file=sys.stderr)
    return paths
