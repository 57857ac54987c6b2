"""The Figs. 12-20 analogues."""

from __future__ import annotations

import numpy as np

from flutter_env.analysis.reproduce.common import THRESHOLDS
from flutter_env.analysis.reproduce.measure import _stiff_key_r, _sym
from flutter_env.analysis.studies import (
    LUGRE_FACTORS,
)
from flutter_env.model.friction import LUGRE_NAMES


# ============================================================== figures
def _plt():
    from flutter_env.analysis.plots import _plt as p

    return p()


def _save(fig, path) -> str:
    from flutter_env.analysis.plots import _save as s

    return str(s(fig, path))


_MARK = {"converged": ("o", 3), "LCO": ("o", 5), "diverged": ("x", 6)}


def _response_axes(ax_a, ax_f, line: dict, label: str, color=None, ylim=None) -> None:
    v = np.asarray(line["speeds_m_s"])
    cls = line["classification"]
    a = np.array([np.nan if x is None else x for x in line["amplitude_deg"]], dtype=float)
    f = np.array([np.nan if x is None else x for x in line["frequency_hz"]], dtype=float)
    lco = np.array([c == "LCO" for c in cls])
    div = np.array([c == "diverged" for c in cls])
    conv = np.array([c == "converged" for c in cls])
    aa = np.where(lco, a, np.nan)
    (ln,) = ax_a.plot(v, aa, "o-", ms=3, lw=1, label=label, color=color)
    c = ln.get_color()
    ax_a.plot(v[conv], np.zeros(conv.sum()), ".", ms=2, color=c)
    top = ylim if ylim is not None else 1.0
    ax_a.plot(v[div], np.full(div.sum(), top), "x", ms=5, color=c)
    if ax_f is not None:
        ax_f.plot(v, np.where(lco, f, np.nan), "o-", ms=3, lw=1, label=label, color=c)


def _response_figure(lines: list[tuple[str, dict]], path, title: str) -> str:
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    amax = max([max([a for a, c in zip(ln["amplitude_deg"], ln["classification"], strict=True)
                     if c == "LCO" and a is not None], default=0.0) for _, ln in lines] + [0.05])
    top = 1.15 * amax
    for label, ln in lines:
        _response_axes(ax1, ax2, ln, label, ylim=top)
    ax1.set_ylim(-0.02 * top, 1.05 * top)
    ax1.set_ylabel("LCO amplitude A [deg]  (x: diverged, dots: converged)")
    ax2.set_ylabel("LCO frequency [Hz]")
    for ax in (ax1, ax2):
        ax.set_xlabel("flight speed [m/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def _bode_figure(items: list[tuple[str, dict]], path, title: str) -> str:
    from flutter_env.analysis.plots import bode_curves

    curves = [(label, r["frequencies_hz"], r["magnitude_n_m_per_rad"], r["phase_deg"])
              for label, r in items if "error" not in r]
    return str(bode_curves(curves, path, title, fontsize=8))


def _lugre_bode_figure(stiff: dict, res: dict, path) -> str:
    plt = _plt()
    fig, axes = plt.subplots(2, 6, figsize=(22, 6.5), sharex=True)
    for j, name in enumerate(LUGRE_NAMES):
        for f in LUGRE_FACTORS:
            lab = "nominal" if f == 1.0 else f"{name}x{f:g}"
            r = stiff[_stiff_key_r(res, lab)]
            if "error" in r:
                continue
            axes[0, j].plot(r["frequencies_hz"], r["magnitude_n_m_per_rad"], label=f"×{f:g}")
            axes[1, j].plot(r["frequencies_hz"], r["phase_deg"], label=f"×{f:g}")
        axes[0, j].set_title(f"({'abcdef'[j]}) {_sym(name)}")
        axes[1, j].set_xlabel("frequency [Hz]")
        for ax in axes[:, j]:
            ax.grid(True, alpha=0.3)
        axes[0, j].legend(fontsize=8)
    axes[0, 0].set_ylabel("|k_δδ| [N·m/rad]")
    axes[1, 0].set_ylabel("phase [deg]")
    fig.suptitle(f"Fig. 17 analogue: LuGre parameters on the DF dynamic stiffness (δ0 = 1°, e = 0.2°, "
                 f"T_a = {res['settings']['torque_amplitudes_n_m'][0]:g} N·m)")
    fig.tight_layout()
    return _save(fig, path)


def _tf_figure(line: dict, curve: dict, path, title: str) -> str:
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    v = np.asarray(line["speeds_m_s"])
    lco = np.array([c == "LCO" for c in line["classification"]])
    ae = np.array([np.nan if x is None else x for x in line["amplitude_over_e"]], dtype=float)
    f = np.array([np.nan if x is None else x for x in line["frequency_hz"]], dtype=float)
    ax1.plot(v[lco], ae[lco], "o", ms=4, label="time domain (LCO)")
    ax2.plot(v[lco], f[lco], "o", ms=4, label="time domain (LCO)")
    cv = np.array([np.nan if x is None else x for x in curve["speed_m_s"]], dtype=float)
    cf = np.array([np.nan if x is None else x for x in curve["frequency_hz"]], dtype=float)
    ca = np.asarray(curve["amplitude_over_e"], dtype=float)
    stable = np.asarray(curve["stable"], dtype=bool)
    order = np.argsort(np.where(np.isfinite(cv), cv, np.inf))
    cv, cf, ca, stable = cv[order], cf[order], ca[order], stable[order]
    jump = np.nonzero(np.abs(np.diff(cf)) > THRESHOLDS["branch_frequency_pct"] / 100 * cf[:-1])[0] + 1
    pv, pf, pa = (np.insert(x.astype(float), jump, np.nan) for x in (cv, cf, ca))
    ax1.plot(pv, pa, "-", color="C1", label="frequency domain (DF + V–g)")
    ax1.plot(cv[~stable], ca[~stable], "s", mfc="none", ms=4, color="C1", label="DF: unstable (dV/dA < 0)")
    ax2.plot(pv, pf, "-", color="C1", label="frequency domain (DF + V–g)")
    ax1.set_yscale("log")
    ax1.set_ylabel("A/e [-]")
    ax2.set_ylabel("frequency [Hz]")
    lo = np.nanmin(np.r_[v[lco], cv[np.isfinite(cv)]]) if (lco.any() or np.isfinite(cv).any()) else v[0]
    hi = np.nanmax(np.r_[v[lco], cv[np.isfinite(cv)]]) if (lco.any() or np.isfinite(cv).any()) else v[-1]
    for ax in (ax1, ax2):
        ax.set_xlabel("flight speed [m/s]")
        ax.set_xlim(lo - 20, min(hi, 1.6 * lo) + 20)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def _fig12(histories: list[dict], path) -> str:
    plt = _plt()
    fig, axes = plt.subplots(1, len(histories), figsize=(12, 4), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, h, tag in zip(axes, histories, "ab", strict=False):
        ax.plot(h["t_s"], h["delta_deg"], lw=0.7)
        ax.set_title(f"({tag}) {h['speed_m_s']:.0f} m/s")
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("fin shaft angle δ [deg]")
    fig.suptitle("Fig. 12 analogue: release from δ0 = 1°, e = 0, no friction")
    fig.tight_layout()
    return _save(fig, path)


def _fig19(off: dict, on: dict, path) -> str:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, ln in (("freeplay only", off), ("freeplay + friction", on)):
        v = np.asarray(ln["speeds_m_s"])
        lco = np.array([c == "LCO" for c in ln["classification"]])
        f = np.array([np.nan if x is None else x for x in ln["frequency_hz"]], dtype=float)
        ax.plot(v[lco], f[lco], "o-", ms=3, lw=1, label=label)
    ax.set_xlabel("flight speed [m/s]")
    ax.set_ylabel("LCO frequency [Hz]")
    ax.set_title("Fig. 19 analogue: time-domain LCO frequency (δ0 = 1°, e = 0.2°)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return _save(fig, path)


def _fig20(st: dict, path) -> str:
    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    for ax, name, tag in zip(axes.ravel(), LUGRE_NAMES, "abcdef", strict=True):
        lines = [(f"×{f:g}", st["nominal"] if f == 1.0 else st[f"{name}x{f:g}"]) for f in LUGRE_FACTORS]
        amax = max([max([a for a, c in zip(ln["amplitude_deg"], ln["classification"], strict=True)
                         if c == "LCO" and a is not None], default=0.0) for _, ln in lines] + [0.05])
        for label, ln in lines:
            _response_axes(ax, None, ln, label, ylim=1.15 * amax)
        ax.set_ylim(-0.02 * amax, 1.2 * amax)
        ax.set_title(f"({tag}) {_sym(name)}")
        ax.set_xlabel("flight speed [m/s]")
        ax.set_ylabel("A [deg] (x: diverged)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 20 analogue: LuGre parameters ×0.1/×1/×10 on the response (δ0 = 1°, e = 0.2°)")
    fig.tight_layout()
    return _save(fig, path)


