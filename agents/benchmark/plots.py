"""The protocol's figures: A/e versus speed, friction power versus onset, time histories."""

from __future__ import annotations

from pathlib import Path

import numpy as np

A_OVER_E_CAP = 8.0  # A/e axis limit; diverged runs are drawn at it
#: baselines drawn in the time histories when there are many controllers (and every "rl*" one)
KEY_BASELINES = ("pid+none", "pid+nominal", "pid+light", "pid+sigma1x10", "lqg+light")


def make_plots(results: dict, rollouts: dict, out: Path) -> list[Path]:
    """A/e versus speed, friction power versus onset speed, example time histories."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flutter_env.io import atomic_path

    ctrls = results["controllers"]
    cmap = plt.get_cmap("tab20")
    style = {n: {"color": cmap(k % 20), "ls": "-" if k < 10 else "--"} for k, n in enumerate(ctrls)}
    figures = {
        "amplitude_vs_speed.png": _amplitude_vs_speed(plt, results, style),
        "tradeoff_power_vs_onset.png": _tradeoff(plt, results, style),
        "time_histories.png": _time_histories(plt, results, rollouts, style),
    }
    paths = []
    for name, fig in figures.items():
        with atomic_path(out / name) as tmp:
            fig.savefig(tmp, dpi=130, bbox_inches="tight")
        plt.close(fig)
        paths.append(out / name)
    return paths


def _amplitude_vs_speed(plt, results: dict, style: dict):
    """A/e versus speed at the reference condition, mean ± std over seeds."""
    prot, ctrls = results["protocol"], results["controllers"]
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    cap = A_OVER_E_CAP
    for name, r in ctrls.items():
        v = np.array([p["speed"] for p in r["per_speed"]])
        m = np.array(
            [
                np.nan if p["amplitude_over_e_ref"]["mean"] is None else p["amplitude_over_e_ref"]["mean"]
                for p in r["per_speed"]
            ]
        )
        s = np.array(
            [
                0.0 if p["amplitude_over_e_ref"]["std"] is None else p["amplitude_over_e_ref"]["std"]
                for p in r["per_speed"]
            ]
        )
        div = np.array([bool(p["diverged_ref"]) and p["diverged_ref"] > 0.5 for p in r["per_speed"]])
        m = np.where(div, cap, np.minimum(m, cap))
        (line,) = ax.plot(v, m, marker="o", ms=3, label=name, **style[name])
        ax.fill_between(v, m - s, m + s, color=line.get_color(), alpha=0.15)
        if div.any():
            ax.plot(v[div], m[div], "x", color=line.get_color(), ms=7)
    ax.axvline(767.0, color="k", ls=":", lw=1)
    ax.text(769, cap * 0.92, "linear flutter 767 m/s", fontsize=7)
    d0, e = prot["reference"]
    ax.set(
        xlabel="flight speed [m/s]",
        ylabel="steady LCO amplitude A/e",
        title=f"A/e vs flight speed (δ0 = {d0:g}°, e = {e:g}°; × = diverged, drawn at {cap:g})",
        ylim=(-0.1, cap * 1.05),
    )
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return fig


def _tradeoff(plt, results: dict, style: dict):
    """Friction power while tracking versus onset speed, with the target region."""
    prot, ctrls = results["protocol"], results["controllers"]
    d0, e = prot["reference"]
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for name, r in ctrls.items():
        s = r["summary"]
        on, pf = s["onset_ref_m_s"], s["friction_power_guidance_w"]
        if not on or on["mean"] is None or pf["mean"] is None:
            continue
        zero = pf["mean"] < 1e-3
        y = max(pf["mean"], 1e-3)  # no sheet (0 W) is drawn on the bottom edge
        ax.errorbar(
            on["mean"],
            y,
            xerr=on["std"],
            yerr=None if zero else pf["std"],
            fmt="v" if zero else "o",
            capsize=3,
            label=name,
            color=style[name]["color"],
        )
        ax.annotate(
            name + (" (0 W)" if zero else ""),
            (on["mean"], y),
            fontsize=7,
            xytext=(4, 4),
            textcoords="offset points",
            rotation=20,
        )
    nom = ctrls.get("pid+nominal")
    if nom is not None and nom["summary"]["onset_ref_m_s"]["mean"]:
        v_n = nom["summary"]["onset_ref_m_s"]["mean"]
        p_n = nom["summary"]["friction_power_guidance_w"]["mean"]
        ax.axvline(1.15 * v_n, color="g", ls="--", lw=1)
        if p_n:
            ax.axhline(0.2 * p_n, color="g", ls="--", lw=1)
            ax.fill_between([1.15 * v_n, max(prot["speeds"]) + 25], 1e-3, 0.2 * p_n, color="g", alpha=0.08)
        ax.text(
            1.15 * v_n,
            ax.get_ylim()[0],
            " target: +15 % onset, −80 % P_f",
            color="g",
            fontsize=7,
            va="bottom",
        )
    ax.set_yscale("log")
    ax.set_ylim(bottom=8e-4)
    ax.set_xlim(min(prot["speeds"]) - 25, max(prot["speeds"]) + 25)
    ax.set(
        xlabel=f"onset speed of oscillation [m/s] (δ0 = {d0:g}°, e = {e:g}°)",
        ylabel="friction power while tracking guidance [W]",
        title="Friction power vs onset speed",
    )
    ax.grid(alpha=0.3, which="both")
    return fig


def _time_histories(plt, results: dict, rollouts: dict, style: dict):
    """Fin angle after release at the protocol's example conditions (seed 0)."""
    prot = results["protocol"]
    ex = [tuple(x) for x in prot["examples"]]
    shown = [n for n in rollouts if len(rollouts) <= 6 or n in KEY_BASELINES or n.startswith("rl")]
    fig, axes = plt.subplots(len(ex), 1, figsize=(8, 2.6 * len(ex)), squeeze=False, sharex=True)
    for j, (v, d0e, ee) in enumerate(ex):
        ax = axes[j, 0]
        for name in shown:
            ro = rollouts[name]
            if ro is None:
                continue
            idx = next(
                (
                    i
                    for i, c in enumerate(ro.cases)
                    if c["speed"] == v
                    and c["delta0_deg"] == d0e
                    and c["freeplay_deg"] == ee
                    and c["seed_index"] == 0
                ),
                None,
            )
            if idx is None:
                continue
            live = ro.alive[:, idx]
            ax.plot(ro.t[live], ro.delta_deg[live, idx], lw=0.8, label=name, color=style[name]["color"])
        ax.set(ylabel="fin angle [deg]", title=f"release at {v:g} m/s, δ0 = {d0e:g}°, e = {ee:g}°")
        ax.set_ylim(-3 * max(d0e, ee), 3 * max(d0e, ee))
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    if axes[0, 0].get_legend_handles_labels()[0]:
        axes[0, 0].legend(fontsize=7, ncol=3)
    return fig
