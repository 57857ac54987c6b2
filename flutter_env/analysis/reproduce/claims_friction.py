"""Claims of Section 5.4: friction and the six LuGre parameters; :func:`evaluate_claims`."""

from __future__ import annotations

import math

import numpy as np

from flutter_env.analysis.reproduce.claims_freeplay import (
    _claims_delta0,
    _claims_freeplay,
    _claims_linear,
    _claims_onset_vs_linear,
    _claims_speed_trends,
    _claims_time_frequency,
)
from flutter_env.analysis.reproduce.common import CLAIM_IDS, FIN_NOTE, THRESHOLDS
from flutter_env.analysis.reproduce.measure import (
    Claim,
    _fin,
    _first_diverged,
    _fmt_v,
    _onset_value,
    _pct,
    _r,
    _rng,
    _stiff_key_r,
    _sym,
    _trend,
    amp_change_pct,
    ordering,
    primary_branch,
    stiffness_change,
)
from flutter_env.analysis.studies import (
    LUGRE_FACTORS,
)
from flutter_env.model.friction import LUGRE_NAMES


def _claims_friction(res: dict) -> list[Claim]:
    th = THRESHOLDS
    st, stiff = res["studies"], res["stiffness"]
    base, fl = st["delta0=1deg"], st["nominal"]
    pb, pbf = primary_branch(base), primary_branch(fl)
    out = []
    # Fig. 19 sets the two time-domain frequency curves side by side: compare at equal speed
    common = sorted(set(pb) & set(pbf))
    f_on = [fl["frequency_hz"][i] for i in common]
    f_off = [base["frequency_hz"][i] for i in common]
    mf_on = float(np.mean(f_on)) if f_on else None
    mf_off = float(np.mean(f_off)) if f_off else None
    dfc = None if mf_on is None or mf_off is None else _pct(mf_on, mf_off)
    lower = sum(a < b for a, b in zip(f_on, f_off, strict=True))
    ndf = res["lugre_df_at_lco"]
    slight = dfc is not None and -th["little_amplitude_pct"] <= dfc < 0
    verdict = ("n/a" if dfc is None else "yes" if slight and lower == len(common)
               else ("partly" if dfc < 0 else "no"))
    vr = [base["speeds_m_s"][i] for i in common]
    v_rng = _rng([min(vr), max(vr)] if vr else None, 0)
    out.append(Claim(
        "P1", "5.4, Fig. 19; Conclusions", "adding friction lowers the LCO frequency slightly",
        f"at the {len(common)} speeds where both have an LCO ({v_rng} m/s): mean frequency "
        f"{_r(mf_on, 2)} Hz with friction vs {_r(mf_off, 2)} Hz without ({_r(dfc, 2)} %), lower at {lower} "
        f"of {len(common)}; the friction LCO starts at {_fmt_v(fl['onset_speed_m_s'])} m/s, the "
        f"frictionless one at {_fmt_v(base['onset_speed_m_s'])} m/s", verdict,
        "-" if verdict in ("yes", "n/a") or ndf is None else _fin(
            f"at the LCO amplitude ({ndf['amplitude_deg']:.3f}°, {ndf['frequency_hz']:.1f} Hz) the sheet "
            f"acts as a spring Re N_f = {ndf['real_n_m_per_rad']:.0f} N·m/rad and a damper Im N_f/ω = "
            f"{ndf['equivalent_damping_n_m_s_per_rad']:.2f} N·m·s/rad (LuGre DF)"),
        {"with_friction_hz": mf_on, "without_friction_hz": mf_off, "change_pct": dfc, "lugre_df": ndf,
         "n_common_speeds": len(common), "n_lower": lower}))
    tas = res["settings"]["torque_amplitudes_n_m"]
    pairs = [(stiff[_stiff_key_r(res, "friction=none", t)], stiff[_stiff_key_r(res, "nominal", t)])
             for t in tas]
    ch = [None if ("error" in a or "error" in b) else stiffness_change(a, b) for a, b in pairs]
    big = [c is not None and (c["max_abs_magnitude_change_pct"] >= th["large_stiffness_pct"]
                              or c["max_abs_phase_change_deg"] >= th["large_phase_deg"]) for c in ch]
    verdict = "yes" if all(big) else ("partly" if any(big) else "no")
    out.append(Claim(
        "P2", "5.4, Fig. 17; Conclusions", "friction changes the gain and the phase of the dynamic stiffness "
        "greatly",
        "; ".join(f"T_a = {t:g} N·m: |k| up to {c['max_abs_magnitude_change_pct']:.0f} %, phase up to "
                  f"{c['max_abs_phase_change_deg']:.1f}°" if c else f"T_a = {t:g} N·m: DF failed"
                  for t, c in zip(tas, ch, strict=True)), verdict,
        "-" if verdict == "yes" else "the describing function of the sheet shrinks as the amplitude grows",
        {"changes": ch}))
    rank = {}
    for t in tas:
        nom = stiff[_stiff_key_r(res, "nominal", t)]
        infl = {}
        for name in LUGRE_NAMES:
            other = [stiff[_stiff_key_r(res, f"{name}x{f:g}", t)] for f in LUGRE_FACTORS if f != 1.0]
            vals = [stiffness_change(nom, o)["max_complex_change_pct"] for o in other
                    if "error" not in nom and "error" not in o]
            infl[name] = max(vals) if vals else math.nan
        rank[t] = infl
    want = {"sigma0", "sigma1", "Fc"}
    tops = {t: set(sorted(r, key=lambda k, r=r: -r[k] if math.isfinite(r[k]) else 0)[:3])
            for t, r in rank.items()}
    okr = [v == want for v in tops.values()]
    verdict = "yes" if all(okr) else ("partly" if any(okr) else "no")
    out.append(Claim(
        "P3", "5.4, Fig. 17", "σ2, Fs, Vs change the dynamic stiffness little; σ0, σ1, Fc more",
        "; ".join(f"T_a = {t:g} N·m, max |Δk|/|k| over ×0.1/×10: "
                  + ", ".join(f"{_sym(n)} {r[n]:.0f} %" for n in sorted(r, key=lambda k: -r[k]))
                  for t, r in rank.items()), verdict,
        "-" if verdict == "yes" else "the ranking depends on the load amplitude (the DF is amplitude-"
        "dependent), which the paper does not give", {"influence_pct": {str(t): r for t, r in rank.items()}}))
    out += _claims_lugre(res)
    off = base
    sup = _onset_value(fl) > _onset_value(off)
    o_f = ordering([off, fl], "amplitude_deg")
    red = o_f["counts"]["decreasing"] > o_f["counts"]["increasing"]
    verdict = "yes" if sup and red else ("partly" if sup or red else "no")
    out.append(Claim(
        "P10", "5.4, Conclusions", "friction (its parameters together) suppresses the LCO at low speed, "
        "raises the flutter speed and reduces the amplitude",
        f"onset {_fmt_v(off['onset_speed_m_s'])} → {_fmt_v(fl['onset_speed_m_s'])} m/s, large-amplitude "
        "motion "
        f"{_fmt_v(_first_diverged(off))} → {_fmt_v(_first_diverged(fl))} m/s; amplitude lower with friction "
        f"at {o_f['counts']['decreasing']} speeds, higher at {o_f['counts']['increasing']}", verdict,
        "-" if verdict == "yes" else FIN_NOTE, o_f))
    return out


def _stribeck_why(name: str, fr: dict, vel: float | None, ratio: float | None) -> str:
    """Why F_s or V_s act as they do here: the printed F_c > F_s makes the Stribeck curve inverted."""
    inverted = fr["Fc"] > fr["Fs"]
    shape = (f"with the printed Fc = {fr['Fc']:g} {'>' if inverted else '<='} Fs = {fr['Fs']:g} N·m the "
             f"Stribeck curve is {'inverted (friction lowest near v = 0)' if inverted else 'upright'}")
    if name == "Fs":
        stick = "" if ratio is None else (
            f"; a larger Fs also lets the sheet stick over more of the cycle, and a stuck sheet dissipates "
            f"{ratio:.1f}× the most a slipping one can (row P7), so the onset keeps rising")
        return shape + "; Fs ×10 turns it upright, a change of shape, not only of scale" + stick
    if vel is None:
        return shape
    return (shape + f"; Vs sets the width of that band: Vs ×0.1, ×1, ×10 = {0.1 * fr['Vs']:g}, {fr['Vs']:g}, "
            f"{10 * fr['Vs']:g} rad/s against the cycle's velocity amplitude Aω ≈ {vel:.1f} rad/s, so ×10 "
            + ("lowers the friction over a fifth of the cycle (less dissipation, earlier onset); with Fc and "
               "Fs swapped (an upright curve) the Vs onset rises (docs/model.md, `scripts/calibrate.py "
               "--stribeck-map`)" if inverted else "raises the friction near v = 0"))


def _equal_speed_note(nom: dict, var: dict) -> str:
    """Where the ×1 and ×10 lines are both LCOs, measured against each line's own onset and runaway."""
    common = [v for v, a, b in zip(nom["speeds_m_s"], nom["classification"], var["classification"],
                                   strict=True) if a == b == "LCO"]
    ends = (f"the ×1 line reaches the large-amplitude motion from {_fmt_v(_first_diverged(nom))} m/s, "
            f"the ×10 line from {_fmt_v(_first_diverged(var))} m/s")
    if not common:
        return (f"no speed has an LCO on both lines (×10 starts at {_fmt_v(var['onset_speed_m_s'])} m/s): "
                + ends)
    past_var = [common[0] - _onset_value(var), common[-1] - _onset_value(var)]
    past_nom = [common[0] - _onset_value(nom), common[-1] - _onset_value(nom)]
    return (f"both are LCOs only at {_rng([common[0], common[-1]], 0)} m/s, {_rng(past_var, 0)} m/s past the "
            f"×10 onset and {_rng(past_nom, 0)} m/s past the ×1 onset (the ×10 cycle there is the younger); "
            + ends)


def _stick_ratio(res: dict, fr: dict) -> float | None:
    """π σ1 ω / σ0 at the linear flutter frequency: stuck-sheet over best slipping-sheet dissipation."""
    f_hz = res["linear"]["eig"].get("flutter_frequency_hz")
    return None if f_hz is None else math.pi * fr["sigma1"] * 2 * math.pi * f_hz / fr["sigma0"]


def _fc_why(res: dict, fr: dict) -> str:
    """Why the F_c onset keeps rising up to ×10: the stuck sheet out-dissipates any slipping one.

    Per cycle of shaft amplitude A at ω, a stuck sheet dissipates π σ1 ω A² (its bristle damper);
    a slipping one (bristle spring σ0 in series with the slip torque F_c) 4 F_c (A − F_c/σ0), at
    most σ0 A² (at F_c = σ0 A/2). Where π σ1 ω / σ0 > 1, the more of the cycle the sheet sticks
    (pre-sliding range F_c/σ0 growing with F_c) the more stable the fin, so no interior optimum.
    """
    lin = res["linear"]
    f_hz = lin["eig"].get("flutter_frequency_hz")
    stick = (lin.get("stick_eig") or {}).get("flutter_speed_m_s")
    ratio = _stick_ratio(res, fr)
    if ratio is None:
        return FIN_NOTE
    pre = [math.degrees(k * fr["Fc"] / fr["sigma0"]) for k in (1, 10)]
    return (f"per cycle a stuck sheet dissipates π σ1 ω A² (bristle damper), a slipping one at most σ0 A² "
            f"(4 Fc (A − Fc/σ0), largest at Fc = σ0 A/2): with Table 3's σ0, σ1 the ratio π σ1 ω/σ0 is "
            f"{ratio:.1f} at the flutter frequency {f_hz:.1f} Hz, so the onset rises as long as a larger Fc "
            f"makes the sheet stick over more of the cycle (pre-sliding range Fc/σ0 = {pre[0]:.2f}° at ×1, "
            f"{pre[1]:.2f}° at ×10, release 1°) and levels off near the fully stuck sheet's linear flutter "
            f"speed, {_fmt_v(stick)} m/s (bristle spring σ0 and damper σ1 + σ2 on the shaft, eigenvalues); "
            "with σ1 ×0.1 (ratio below 1) the onset peaks at Fc ×1 (docs/model.md); the fin enters only "
            "through its flutter frequency, which the paper gives")


#: P6's "flight speed range of interest" (Sec. 5.4) is not stated; Fig. 20 shows the response of
#: every LuGre variant against speed, so its range must reach the speed where the last of the other
#: lines runs away. σ1 ×10 "always converges" if it converges over all of that range.
RANGE_NOTE = ("the paper does not state its range of interest; read from Fig. 20 as the speeds over which "
              "the other 17 lines (×1 and the other ×0.1/×10 variants) are shown up to their "
              "large-amplitude motion")


def range_of_interest(studies: dict) -> float | None:
    """Highest first large-amplitude (diverged) speed over the Fig. 20 lines other than σ1 ×10 [m/s].

    A line that never diverges on the grid sets the range to the grid's end; None without lines.
    """
    ends = []
    for name in LUGRE_NAMES:
        for key in (f"{name}x0.1", f"{name}x10"):
            if key != "sigma1x10":
                ends.append(studies[key])
    ends.append(studies["nominal"])
    vals = [_first_diverged(s) if _first_diverged(s) is not None else max(s["speeds_m_s"]) for s in ends]
    return max(vals) if vals else None


def _claims_lugre(res: dict) -> list[Claim]:
    th = THRESHOLDS
    st = res["studies"]
    nom = st["nominal"]
    on_nom = _onset_value(nom)
    out = []

    def lug(name: str) -> list[dict]:
        return [st[f"{name}x0.1"], nom, st[f"{name}x10"]]

    def onsets(name: str) -> list[float]:
        return [_onset_value(s) for s in lug(name)]

    def little_onset(name: str) -> bool:
        return all(math.isfinite(o) and abs(o - on_nom) <= th["little_onset_pct"] / 100 * on_nom
                   for o in onsets(name))

    def amps(name: str) -> list[float | None]:
        return [amp_change_pct(nom, st[f"{name}x{f:g}"]) for f in (0.1, 10)]

    def onset_txt(name: str) -> str:
        return (f"onset {', '.join(_fmt_v(o) for o in onsets(name))} m/s for ×0.1, ×1, ×10 "
                f"({_trend(onsets(name), 0.0)})")

    def amp_txt(name: str) -> str:
        a = amps(name)
        return f"LCO amplitude at equal speed vs ×1: ×0.1 {_r(a[0], 0)} %, ×10 {_r(a[1], 0)} %"

    def amp_little(name: str) -> bool:
        a = [x for x in amps(name) if x is not None]
        return bool(a) and all(abs(x) <= th["little_amplitude_pct"] for x in a)

    step = float(np.min(np.diff(nom["speeds_m_s"])))
    pbn = primary_branch(nom)
    vel = (float(np.median([math.radians(nom["amplitude_deg"][i]) * 2 * math.pi * nom["frequency_hz"][i]
                            for i in pbn])) if pbn else None)
    fr = res["lugre_nominal"]
    for cid, name, paper_txt, want_on in (
            ("P4", "Fs", "Fs has little influence; as Fs increases the onset speed first rises then falls "
                         "slightly, the amplitude at equal speed stays almost unchanged", ("peak",)),
            ("P5", "Vs", "Vs has little influence; as Vs increases the onset speed rises slightly, the "
                         "amplitude at equal speed is almost unchanged", ("increasing", "non-decreasing"))):
        t_on = _trend(onsets(name), 0.0)
        lit = little_onset(name) and amp_little(name)
        good = t_on in want_on
        verdict = "yes" if lit and good else ("partly" if lit or good else "no")
        parts = []
        d = max(abs(o - on_nom) for o in onsets(name))
        if not good:
            parts.append(f"the onsets differ by at most {_r(d, 0)} m/s on a {step:g} m/s grid")
        if not good or not lit:
            parts.append(_stribeck_why(name, fr, vel, _stick_ratio(res, fr)))
        out.append(Claim(cid, "5.4, Fig. 20; Conclusions", paper_txt, f"{onset_txt(name)}; {amp_txt(name)}",
                         verdict, "-" if verdict == "yes" else _fin("; ".join(parts)),
                         {"onset_m_s": onsets(name), "amplitude_change_pct": amps(name)}))
    infl_on = {n: max(abs(o - on_nom) for o in onsets(n)) for n in LUGRE_NAMES}
    top = max(infl_on, key=infl_on.get)
    s1 = st["sigma1x10"]
    s1_conv = s1["onset_speed_m_s"] is None
    vmax = max(s1["speeds_m_s"])
    extra = "" if s1_conv else (
        f"; at {_fmt_v(s1['onset_speed_m_s'])} m/s a "
        f"{_r(s1['frequency_hz'][s1['speeds_m_s'].index(s1['onset_speed_m_s'])], 0)} Hz oscillation appears")
    conv_to = vmax if s1_conv else s1["last_converged_speed_m_s"]
    v_int = range_of_interest(st)
    s1_in = s1_conv or (v_int is not None and s1["onset_speed_m_s"] > v_int)
    verdict = "yes" if top == "sigma1" and s1_in else ("partly" if top == "sigma1" else "no")
    out.append(Claim(
        "P6", "5.4, Fig. 20; Conclusions", "σ1 has the greatest influence; with σ1 ×10 the fin always "
        "converges in the speed range of interest",
        f"largest onset change: {_sym(top)} ("
        + ", ".join(f"{_sym(n)} {_r(v, 0)}" for n, v in infl_on.items())
        + f" m/s); σ1 ×10 converges up to {_fmt_v(conv_to)} m/s (×1: onset {_fmt_v(on_nom)} m/s{extra}); "
        f"range of interest up to {_fmt_v(v_int)} m/s, where the last other Fig. 20 line reaches the "
        f"large-amplitude motion (grid end {_fmt_v(vmax)} m/s)",
        verdict, RANGE_NOTE if verdict == "yes" else (
            "σ1 ×10 starts to oscillate inside the range in which the other Fig. 20 lines are still shown"
            if top == "sigma1" else FIN_NOTE),
        {"onset_change_m_s": infl_on, "sigma1x10_onset_m_s": s1["onset_speed_m_s"],
         "range_of_interest_m_s": v_int}))
    t_fc = _trend(onsets("Fc"), 0.0)
    a_fc = amps("Fc")
    have = [(a, sgn) for a, sgn in zip(a_fc, (-1, 1), strict=True) if a is not None]
    amp_up = bool(have) and all(a * sgn > 0 for a, sgn in have)
    verdict = "yes" if t_fc == "peak" and amp_up else ("partly" if t_fc == "peak" or amp_up else "no")
    out.append(Claim(
        "P7", "5.4, Fig. 20; Conclusions", "as Fc increases the onset speed first rises then falls; the "
        "amplitude at equal speed increases", f"{onset_txt('Fc')}; {amp_txt('Fc')}", verdict,
        "-" if verdict == "yes" else _fc_why(res, fr),
        {"onset_m_s": onsets("Fc"), "amplitude_change_pct": a_fc}))
    t_s0 = _trend(onsets("sigma0"), 0.0)
    a_on = [s["amplitude_deg"][s["speeds_m_s"].index(s["onset_speed_m_s"])]
            if s["onset_speed_m_s"] is not None else None for s in lug("sigma0")]
    sharp = (a_on[0] is not None and a_on[1] is not None
             and a_on[0] > (1 + th["little_amplitude_pct"] / 100) * a_on[1])
    verdict = ("yes" if t_s0 == "decreasing" and sharp else
               ("partly" if t_s0 in ("decreasing", "non-increasing") or sharp else "no"))
    out.append(Claim(
        "P8", "5.4, Fig. 20; Conclusions", "the smaller σ0, the higher the onset speed; once oscillating, "
        "the amplitude rises sharply",
        f"{onset_txt('sigma0')}; amplitude at the onset {', '.join(_r(a, 3) for a in a_on)}° for ×0.1, ×1, "
        "×10",
        verdict, "-" if verdict == "yes" else FIN_NOTE,
        {"onset_m_s": onsets("sigma0"), "amplitude_at_onset_deg": a_on}))
    t_s2 = _trend(onsets("sigma2"), 0.0)
    a_s2 = amps("sigma2")
    have = [(a, sgn) for a, sgn in zip(a_s2, (-1, 1), strict=True) if a is not None]
    up2 = bool(have) and all(a * sgn > 0 for a, sgn in have)
    slight = little_onset("sigma2") and t_s2 in ("increasing", "non-decreasing")
    verdict = "yes" if slight and up2 else ("partly" if slight or up2 else "no")
    out.append(Claim(
        "P9", "5.4, Fig. 20", "larger σ2 raises the onset speed slightly but increases the amplitude at "
        "equal speed", f"{onset_txt('sigma2')}; {amp_txt('sigma2')}", verdict,
        "-" if verdict == "yes" else _fin(
            f"σ2 ×10 = {10 * fr['sigma2']:g} N·m·s/rad is still small beside the bristle damping σ1 = "
            f"{fr['sigma1']:g} N·m·s/rad; {_equal_speed_note(nom, st['sigma2x10'])}"),
        {"onset_m_s": onsets("sigma2"), "amplitude_change_pct": a_s2}))
    return out


def evaluate_claims(res: dict) -> list[Claim]:
    """Every headline result and stated effect, measured from the results of :func:`reproduce`."""
    claims = _claims_linear(res)
    claims.append(_claims_onset_vs_linear(res))
    claims += _claims_time_frequency(res)
    claims += _claims_delta0(res)
    claims += _claims_freeplay(res)
    claims += _claims_speed_trends(res)
    claims += _claims_friction(res)
    order = {c: i for i, c in enumerate(CLAIM_IDS)}
    return sorted(claims, key=lambda c: order.get(c.id, len(order)))


