"""The driver: :func:`reproduce` runs every task, measures, writes figures, results.json, report.md."""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from flutter_env.analysis.reproduce.claims_friction import evaluate_claims
from flutter_env.analysis.reproduce.common import (
    DELTA0S,
    DUAL_AMPLITUDES,
    DUAL_AMPLITUDES_SYMMETRIC,
    FREEPLAYS,
    PAPER,
    SCHEMA,
    THRESHOLDS,
    _fric,
    _nofric,
    _stiff_key,
    _stiffness_jobs,
    settings,
    task_lco,
    task_lco_dual,
    task_linear,
    task_lugre_df,
)
from flutter_env.analysis.reproduce.figures import (
    _bode_figure,
    _fig12,
    _fig19,
    _fig20,
    _lugre_bode_figure,
    _response_figure,
    _tf_figure,
)
from flutter_env.analysis.reproduce.measure import compare_dual, compare_time_frequency, primary_branch
from flutter_env.analysis.reproduce.report import render_report
from flutter_env.analysis.studies import (
    LUGRE_FACTORS,
    Variant,
    delta0_variants,
    freeplay_variants,
    growth_zero_speed,
    run_study,
    scale_variants,
)
from flutter_env.model.friction import LUGRE_NAMES
from flutter_env.model.parameters import SystemParams, default_params


# ============================================================== driver
def df_branch(c: dict) -> list[int]:
    """Indices of the DF curve's lowest-speed branch: finite points in speed order whose frequency stays
    within :data:`THRESHOLDS` ``branch_frequency_pct`` of the next (a jump is another mode)."""
    pts = [i for i, (v, f) in enumerate(zip(c["speed_m_s"], c["frequency_hz"], strict=True))
           if v is not None and f is not None]
    pts.sort(key=lambda i: c["speed_m_s"][i])
    out: list[int] = []
    for i in pts:
        if out and abs(c["frequency_hz"][i] - c["frequency_hz"][out[-1]]) > \
                THRESHOLDS["branch_frequency_pct"] / 100 * c["frequency_hz"][out[-1]]:
            break
        out.append(i)
    return out


def _curve_summary(c: dict) -> dict:
    b = df_branch(c)
    v = [c["speed_m_s"][i] for i in b]
    f = [c["frequency_hz"][i] for i in b]
    return {**c, "branch_indices": b, "speed_range": [v[0], v[-1]] if v else None,
            "frequency_range": [f[0], f[-1]] if f else None}


def _scaling_check(a: dict, b: dict) -> dict:
    same = sum(ca == cb for ca, cb in zip(a["classification"], b["classification"], strict=True))
    d = [abs(x / y - 1) * 100 for x, y, ca, cb in zip(a["amplitude_over_e"], b["amplitude_over_e"],
                                                       a["classification"], b["classification"], strict=True)
         if ca == cb == "LCO" and x and y]
    return {"n": len(a["classification"]), "same_class": same,
            "max_abs_amplitude_over_e_difference_pct": max(d) if d else None}


def reproduce(out_dir: str | Path, quick: bool = False, base: SystemParams | None = None, *,
              progress: bool = True, jobs: int = 0, backend: str = "local", address: str | None = None,
              log: Callable[[str], None] | None = None) -> dict:
    """Run everything, write the figures, ``results.json`` and ``report.md`` into ``out_dir``.

    The frequency-domain tasks run on ``backend`` (:func:`flutter_env.parallel.run_tasks`:
    ``local`` processes, ``jobs`` of them, or Ray tasks at ``address``); the time-domain
    releases run batched in this process. Returns the results dictionary (as written to
    ``results.json``, which is written last and atomically).
    """
    from tqdm import tqdm

    from flutter_env.io import write_json, write_text
    from flutter_env.parallel import call_task, check_backend, run_tasks

    check_backend(backend, address)
    t_start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = default_params() if base is None else base
    st = settings(quick)
    n_workers = jobs if jobs > 0 else (os.cpu_count() or 1)
    say = log or (lambda m: None)

    # ---------------------------------------------------------------- frequency domain (pool)
    fjobs: dict[str, tuple] = {}
    lco_args = (st.lco_amplitudes, st.lco_n_freq, st.f_band, st.lugre_steps, st.n_lugre_freq)
    fjobs["lco/freeplay"] = (task_lco, _nofric(base, 0.2), *lco_args)
    fjobs["lco/friction"] = (task_lco, _fric(base, None, 0.2), *lco_args)
    thin = slice(None, None, 3) if quick else slice(None)  # quick: every third amplitude
    fjobs["lco_dual/freeplay"] = (task_lco_dual, _nofric(base, 0.2), DUAL_AMPLITUDES[thin], True)
    # friction: symmetric branch only (the LuGre mean torque is zero, so the bias equation is the
    # freeplay one; the biased search with the friction DF iteration costs minutes)
    fjobs["lco_dual/friction"] = (task_lco_dual, _fric(base, None, 0.2), DUAL_AMPLITUDES_SYMMETRIC[thin],
                                  False)
    fjobs["linear"] = (task_linear, base, st.n_freq_vg, st.f_band)
    fjobs.update(_stiffness_jobs(base, st))
    say(f"frequency domain: {len(fjobs)} tasks on " + (f"{min(n_workers, len(fjobs))} processes"
                                                        if backend == "local" else "Ray"))
    fres = dict(zip(fjobs, run_tasks(call_task, list(fjobs.values()), jobs=n_workers, progress=progress,
                                     desc="frequency domain", backend=backend, address=address, spawn=True),
                    strict=True))
    lin_fd = fres["linear"]
    vg = lin_fd["vg"]

    # ---------------------------------------------------------------- time domain (batched)
    lin_var = [Variant("linear", delta0_deg=1.0, freeplay_deg=0.0, friction=False)]
    variants = (delta0_variants(DELTA0S, freeplay_deg=0.2, friction=False)
                + freeplay_variants([e for e in FREEPLAYS if e != 0.2], delta0_deg=1.0, friction=False)
                + [Variant("nominal", delta0_deg=1.0, freeplay_deg=0.2, friction=True)]
                + [v for name in LUGRE_NAMES
                   for v in scale_variants(name, [f for f in LUGRE_FACTORS if f != 1.0], delta0_deg=1.0,
                                           freeplay_deg=0.2)])
    n_td = len(st.linear_speeds) + 2 + len(variants) * len(st.speeds)
    bar = tqdm(total=n_td, desc="time domain", unit="run", file=sys.stderr, disable=not progress)
    kw = {"duration": st.duration, "window": st.window, "bar": bar}
    try:
        lin_line = run_study(base, lin_var, st.linear_speeds, **kw)[0]
        v_td = growth_zero_speed(lin_line)
        ref = v_td if v_td is not None else (lin_fd["eig"]["flutter_speed_m_s"] or st.linear_speeds[-1])
        below = 5.0 * math.floor(ref / 5.0)
        if below == ref:
            below -= 5.0
        pair = [below, below + 5.0]
        hist = run_study(base, lin_var, pair, keep=[(0, v) for v in pair], **kw)[0]
        lines = run_study(base, variants, st.speeds, **kw)
    finally:
        bar.close()
    studies = {v.label: ln for v, ln in zip(variants, lines, strict=True)}

    # LuGre DF at the measured friction LCO (reason of P1)
    pbf = primary_branch(studies["nominal"])
    ndf = None
    if pbf:
        a_l = float(np.median([studies["nominal"]["amplitude_deg"][i] for i in pbf]))
        f_l = float(np.median([studies["nominal"]["frequency_hz"][i] for i in pbf]))
        ndf = task_lugre_df(_fric(base, None, 0.2), a_l, f_l)

    curves = {"freeplay": _curve_summary(fres["lco/freeplay"]),
              "friction": _curve_summary(fres["lco/friction"])}
    stiff = {k: v for k, v in fres.items() if k.startswith("stiffness/")}
    res: dict = {
        "schema": SCHEMA, "settings": st.to_dict(), "paper": PAPER, "thresholds": THRESHOLDS,
        "linear": {"eig": lin_fd["eig"], "vg": vg.to_dict(),
                   "flutter_mode_trend": lin_fd["flutter_mode_trend"],
                   "stick_eig": lin_fd["stick_eig"],
                   "time_domain_flutter_m_s": v_td, "time_domain_onset_m_s": lin_line["onset_speed_m_s"],
                   "time_domain_last_converged_m_s": lin_line["last_converged_speed_m_s"],
                   "time_domain_line": lin_line, "fig12_speeds_m_s": pair},
        "studies": studies,
        "stiffness": stiff,
        "lco_curves": curves,
        "lco_dual": {"freeplay": fres["lco_dual/freeplay"], "friction": fres["lco_dual/friction"]},
        "time_vs_frequency": {"freeplay": compare_dual(studies["delta0=1deg"], fres["lco_dual/freeplay"]),
                              "friction": compare_dual(studies["nominal"], fres["lco_dual/friction"])},
        "time_vs_frequency_vg": {
            "freeplay": compare_time_frequency(studies["delta0=1deg"], curves["freeplay"]),
            "friction": compare_time_frequency(studies["nominal"], curves["friction"])},
        "lugre_df_at_lco": ndf,
        "lugre_nominal": {k: float(getattr(base.friction, k)) for k in LUGRE_NAMES},
        "scaling_check": _scaling_check(studies["e=0.1deg"], studies["delta0=2deg"]),
        "n_releases": n_td, "n_frequency_tasks": len(fjobs), "n_workers": n_workers,
        "backend": backend,
    }
    claims = evaluate_claims(res)
    res["claims"] = [c.to_dict() for c in claims]
    res["agreement_counts"] = {k: sum(c.agrees == k for c in claims) for k in ("yes", "partly", "no", "n/a")}

    # ---------------------------------------------------------------- figures
    say("figures")
    from flutter_env.analysis.plots import vg_plot

    ta = st.torque_amplitudes[0]

    def sk(label: str) -> dict:
        return stiff[_stiff_key(st.torque_amplitudes, label)]

    def e_line(e: float) -> dict:
        return studies["delta0=1deg" if e == 0.2 else f"e={e:g}deg"]

    figs = {
        "fig12": _fig12(hist["histories"], out / "fig12_time_response.png"),
        "fig13": str(vg_plot(vg, out / "fig13_vg_flutter.png")),
        "fig14a": _bode_figure([(f"δ0 = {d:g}°", sk(f"delta0={d:g}")) for d in DELTA0S],
                               out / "fig14a_delta0_stiffness.png",
                               f"Fig. 14a analogue: δ0 on the DF stiffness (e = 0.2°, T_a = {ta:g} N·m)"),
        "fig14b": _response_figure([(f"δ0 = {d:g}°", studies[f"delta0={d:g}deg"]) for d in DELTA0S],
                                   out / "fig14b_delta0_response.png",
                                   "Fig. 14b analogue: δ0 on the response (e = 0.2°, no friction)"),
        "fig15": _tf_figure(studies["delta0=1deg"], curves["freeplay"], out / "fig15_time_vs_frequency.png",
                            "Fig. 15 analogue: time vs frequency domain (δ0 = 1°, e = 0.2°, no friction)"),
        "fig16a": _bode_figure([(f"e = {e:g}°", sk(f"e={e:g}")) for e in FREEPLAYS],
                               out / "fig16a_freeplay_stiffness.png",
                               f"Fig. 16a analogue: e on the DF stiffness (δ0 = 1°, T_a = {ta:g} N·m)"),
        "fig16b": _response_figure([(f"e = {e:g}°", e_line(e)) for e in FREEPLAYS],
                                   out / "fig16b_freeplay_response.png",
                                   "Fig. 16b analogue: e on the response (δ0 = 1°, no friction)"),
        "fig17": _lugre_bode_figure(stiff, res, out / "fig17_lugre_stiffness.png"),
        "fig18": _tf_figure(studies["nominal"], curves["friction"],
                            out / "fig18_time_vs_frequency_friction.png",
                            "Fig. 18 analogue: time vs frequency domain with friction (δ0 = 1°, e = 0.2°)"),
        "fig19": _fig19(studies["delta0=1deg"], studies["nominal"], out / "fig19_lco_frequency_friction.png"),
        "fig20": _fig20(studies, out / "fig20_lugre_response.png"),
    }
    res["figures"] = figs

    res["wall_time_s"] = time.perf_counter() - t_start
    res["files"] = {"results": str(out / "results.json"), "report": str(out / "report.md"), **figs}
    write_text(out / "report.md", render_report(res))
    res["wall_time_s"] = time.perf_counter() - t_start
    write_json(out / "results.json", _jsonable(res))
    return res


def _jsonable(obj):
    """Drop non-finite floats (JSON null) and convert numpy scalars/arrays, recursively."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
