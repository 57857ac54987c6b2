"""Choose the PID gains and calibrate the fin (the paper gives neither); re-runnable.

Writes flutter_env/data/calibration.yaml (atomically): the fin plate and PID gains of model
v1, the default (model v0, the first stand-in fin, is frozen in
flutter_env/data/preset_v0.yaml: ``--set fin.preset=v0``).

Linear targets (both versions), iterated to a fixed point:

1. **PID design** (closed loop at zero flight speed, linear actuator: e = 0, no
   friction). Scan (K_p, K_i/K_p, K_d) and keep the widest command bandwidth such that
   every eigenvalue is stable at nominal gains and at twice the gains (6 dB gain
   margin, by eigenvalues), the loop stays stable for every softened contact stiffness
   N·k_c, 0.01 <= N <= 1 (the describing function of the freeplay: no servo limit
   cycle at V = 0), the step overshoot is <= 10 % and the -3 dB bandwidth is 10-30 Hz.
2. **Linear flutter point.** A thin aluminium trapezoidal plate of a given planform
   (taper 0.5, leading-edge sweep a quarter of the root chord) whose pitch inertia about
   the shaft is the paper's 0.0105 kg·m² (plate + hub), 2 % modal damping, first-order
   piston theory at Mach 2.5, ρ = 1.225 kg/m³. The plate thickness and the shaft
   position are solved so that the linear model (e = 0, no friction, PID holding zero)
   has its eigenvalue flutter speed at 767 m/s (between the paper's 765 m/s time-domain
   and 769.26 m/s frequency-domain values) and its flutter frequency at 55.1 Hz
   (55.1077 Hz). Two equations, two unknowns, least squares from several starts.

Nonlinear targets (model v1): the planform. A plate fin's linear flutter point can be hit
by (thickness, shaft) for any planform, but what freeplay does depends on the planform.
``--search`` scans the planform family (root chord × span/root chord; every point
re-solved for the linear targets), and scores each with the paper's nonlinear statements
(Sections 5.3-5.4; e = 0.2°, δ0 = 1°, no friction unless stated), measured with the fast
integrator (2 s releases, the ``sweep`` classification, speeds ``ONSET_SPEEDS``):

    S1  sub-critical: the first freeplay oscillation below the linear flutter speed
    S2  the onset falls as δ0 grows 0.5 -> 1 -> 2° (Fig. 14b; strictly, on the 5 m/s grid)
    S3  the onset changes with e = 0.1, 0.2, 0.5° (Fig. 16b)
    S4  A/e grows with speed over the LCO range (Fig. 15a)
    S5  the LCO frequency rises with speed (Fig. 15b)
    S6  the nominal friction sheet raises the onset (Fig. 19)
    S7  with the nominal sheet the release from δ0 = 1° settles on an LCO (Fig. 18), not only
        converges or diverges
    S8  the friction LCO frequency is below the freeplay-only one at equal speed (Fig. 19)

Score = number of statements met; ties broken by the sub-critical margin (linear flutter
speed minus the lowest contact-regime flutter speed over softened contacts N·k_c, N·c_c,
``SOFTENING``), then by the width of the LCO range (first divergence minus onset).
Diagnostics printed for the map (docs/model.md): the contact-regime flutter speed for each
N, and the gap-regime hinge stiffness (the Schur complement of the aerodynamic + elastic
stiffness on the shaft with the shaft free) at the linear flutter speed: negative means the
fin alone in the gap is statically divergent and snaps onto a contact face.

The committed planform ``PLANFORM_V1`` is the best of the search; the default run re-solves
the linear targets on it (what tests/model/test_calibration.py re-runs) and prints the
nonlinear scores as a check.

Model v2 (a preset, not the default: ``--set fin.preset=v2``) is the same calibration on
``PLANFORM_V2`` (a smaller plate of v1's proportions, 0.5 % modal damping), on which the onset
falls strictly as δ0 grows 0.5 -> 1 -> 2° with `flutter-env reproduce`'s releases (row D2, which
v1 misses); its checks run on that grid (``ONSET_SPEEDS_V2``). v1 and v0 are unchanged.

Run:  python scripts/calibrate.py                  (calibrate v1, print the checks, write the file)
      python scripts/calibrate.py --model v2       (calibrate the v2 preset, write preset_v2.yaml)
      python scripts/calibrate.py --search coarse  (the planform map; writes nothing)
      python scripts/calibrate.py --search fine    (around the best of the coarse map)
      python scripts/calibrate.py --fc-map [--model v2]  (row P7: the F_c onset curve at σ1 ×1
                                                   and ×0.1; writes nothing)
      python scripts/calibrate.py --d2-grid [--model v2]  (row D2: the δ0 onsets on the 2 m/s
                                                   grid started at 600 and at 601 m/s, and the
                                                   V_f(N) minimum under the actuator's free
                                                   parameters)
      python scripts/calibrate.py --stribeck-map [--model v2]  (rows P4, P5: the F_s and V_s
                                                   onsets with Table 3's F_c, F_s and swapped)

Row P7 (the onset first rising then falling with F_c) is not a fin target: per cycle of shaft
amplitude A at ω a stuck sheet dissipates π σ1 ω A² (its bristle damper) and a slipping one at
most σ0 A², so with Table 3's σ0 = 300 N·m/rad and σ1 = 2.5 N·m·s/rad (π σ1 ω / σ0 = 9.1 at the
paper's 55.1 Hz) the onset rises for as long as a larger F_c makes the sheet stick over more of
the cycle. ``--fc-map`` measures the curve (3 s releases every 4 m/s, δ0 = 1°, e = 0.2°) with
the printed σ1 and with σ1 ×0.1, where the ratio is below 1 and the peak moves to F_c ×1.
Rows P4 and P5 (F_s, V_s) depend on the shape of the Stribeck curve, which Table 3's F_c = 1.2565
> F_s = 0.774 N·m inverts; ``--stribeck-map`` measures their onsets (2 m/s steps) with the printed
values and with F_c and F_s swapped (an upright curve), which the paper's P5 direction suggests.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import least_squares

from flutter_env.analysis.flutter_eig import flutter_eig, linear_params
from flutter_env.analysis.servo import freeplay_robustness, loop_metrics
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.fin_plate import PlateFinParams, plate_pitch_inertia
from flutter_env.model.parameters import CALIBRATION_FILE, SystemParams
from flutter_env.model.pid import PIDParams

TARGET_SPEED = 767.0  # m/s
TARGET_FREQ = 55.1  # Hz
#: (root chord [m], span / root chord) of the committed fins; taper 0.5, sweep = root/4.
PLANFORM_V0 = (0.36, 0.75)
PLANFORM_V1 = (0.30, 1.1875)
#: Model v2 (a preset, ``fin.preset: v2``): (root chord, span / root chord, modal damping ratio).
#: A smaller plate of v1's proportions with 0.5 % modal damping (structural damping g = 0.01)
#: instead of 2 %. Its contact-regime flutter speed V_f(N) is v1's within 10 m/s (minimum 611 m/s at
#: N ≈ 0.55, the DF branch turning at A/e ≈ 2.9), so δ0 = 0.5° (A/e = 2.5) starts on the edge of the
#: cycle's basin on both fins; on v2 the 3 s release from 0.5° first reaches the cycle at 634 m/s
#: against 620 / 618 m/s from 1° / 2° (v1: 622 / 622 / 618), which is row D2 of `flutter-env
#: reproduce`, and the nominal sheet still leaves LCOs below linear flutter (docs/model.md). Only
#: the 0.5° separation is robust: 1° and 2° differ by <= 2 m/s on both fins, and the grid from
#: 601 m/s ties them on v2 and orders them on v1 (``--d2-grid``).
PLANFORM_V2 = (0.28, 1.1875, 0.005)
#: The planform grids scanned by --search (coarse: the whole family; fine: around the best).
SEARCH_GRIDS = {"coarse": ((0.26, 0.28, 0.30, 0.32, 0.36), (0.75, 0.875, 1.0, 1.125, 1.25)),
                "fine": ((0.27, 0.28, 0.29, 0.30, 0.31), (1.0625, 1.09375, 1.125, 1.15625, 1.1875))}
KP_GRID = [600.0, 800.0, 1000.0, 1200.0, 1500.0, 1800.0, 2200.0]
TI_RATIO_GRID = [0.25, 0.5, 1.0]  # integral corner K_i/K_p in Hz
KD_GRID = [0.0, 0.5, 1.0, 2.0]
#: Contact softening factors N on k_c and c_c (the freeplay's describing function).
SOFTENING = (0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
#: Release speeds of the nonlinear checks [m/s]; 2 s releases, as `flutter-env sweep`.
ONSET_SPEEDS = tuple(float(v) for v in np.arange(620.0, 800.1, 5.0))
RELEASE_S = 2.0
#: Release grid of the v2 checks: `flutter-env reproduce`'s (3 s releases, 2 m/s steps from
#: 600 m/s), because v2's onsets lie at or below 620 m/s, where the v1 grid starts.
ONSET_SPEEDS_V2 = tuple(float(v) for v in np.arange(600.0, 800.1, 2.0))
RELEASE_S_V2 = 3.0
#: The committed fins: (shape, file written, (release speeds, release length [s]) of the checks).
#: v0 is frozen (preset_v0.yaml is not re-written).
MODELS = {"v1": (PLANFORM_V1, CALIBRATION_FILE, (ONSET_SPEEDS, RELEASE_S)),
          "v2": (PLANFORM_V2, CALIBRATION_FILE.parent / "preset_v2.yaml", (ONSET_SPEEDS_V2, RELEASE_S_V2))}


def planform(root_chord: float, span_ratio: float) -> dict:
    """Planform of the family: taper 0.5, leading-edge sweep a quarter of the root chord [m]."""
    return {"root_chord": root_chord, "tip_chord": 0.5 * root_chord, "span": span_ratio * root_chord,
            "sweep": 0.25 * root_chord}


def fin_geometry(thickness: float, axis_fraction: float, shape: tuple[float, ...] = PLANFORM_V1) -> dict:
    """Plate parameters for a thickness [m] and shaft position (fraction of the root chord).

    ``shape`` is (root chord [m], span / root chord) or, for a fin whose elastic modes are not
    damped at the default 2 %, (root chord, span / root chord, modal damping ratio).
    """
    geo = planform(*shape[:2])
    damping = {"modal_damping": shape[2]} if len(shape) > 2 else {}
    return {**geo, "thickness": thickness, "axis_x": axis_fraction * geo["root_chord"], **damping}


def base_params(fin: dict, pid: PIDParams) -> SystemParams:
    return linear_params(SystemParams(fin=PlateFinParams(**fin), pid=pid))


def design_pid(fin: dict, verbose: bool = False) -> tuple[PIDParams, dict]:
    """Step 1: the admissible gains with the widest bandwidth."""
    best = None
    for kp, ti, kd in itertools.product(KP_GRID, TI_RATIO_GRID, KD_GRID):
        pid = replace(PIDParams(), kp=kp, ki=round(kp * ti * 2 * math.pi, 3), kd=kd)
        sys_ = FinActuatorSystem(base_params(fin, pid))
        m = loop_metrics(sys_)
        if not (m["max_real"] < 0 and m["overshoot"] <= 0.10 and 10 <= m["bandwidth_hz"] <= 30):
            continue
        double = replace(pid, kp=2 * kp, ki=2 * pid.ki, kd=2 * kd)
        if loop_metrics(FinActuatorSystem(base_params(fin, double)))["max_real"] >= 0:
            continue
        if freeplay_robustness(sys_) >= 0:
            continue
        if verbose:
            print(f"  admissible kp={kp:g} ki={pid.ki:g} kd={kd:g}: bw {m['bandwidth_hz']:.2f} Hz, "
                  f"overshoot {100 * m['overshoot']:.1f} %")
        if best is None or m["bandwidth_hz"] > best[1]["bandwidth_hz"] + 1e-9:
            best = (pid, m)
    if best is None:
        raise RuntimeError("no admissible PID gains on the grid")
    return best


def flutter_of(fin: dict, pid: PIDParams, softening: float = 1.0):
    p = base_params(fin, pid)
    if softening != 1.0:
        p = replace(p, screw=replace(p.screw, kc=p.screw.kc * softening, cc=p.screw.cc * softening))
    return flutter_eig(FinActuatorSystem(p), 300.0, 1500.0, 49, xtol=0.01)


def calibrate_fin(pid: PIDParams, shape: tuple[float, ...] = PLANFORM_V1,
                  x0s=((3.7, 0.6), (4.4, 0.55), (4.0, 0.5), (3.0, 0.45))) -> dict:
    """Step 2: thickness [mm] and shaft fraction solving the two flutter targets."""
    def resid(x):
        fp = flutter_of(fin_geometry(x[0] * 1e-3, x[1], shape), pid)
        if fp.speed is None:
            return [10.0, 10.0]
        return [(fp.speed - TARGET_SPEED) / TARGET_SPEED, (fp.frequency_hz - TARGET_FREQ) / TARGET_FREQ]

    best = None
    for x0 in x0s:
        r = least_squares(resid, x0, bounds=([1.0, 0.1], [8.0, 0.95]), diff_step=1e-3)
        if best is None or r.cost < best.cost:
            best = r
    if best.cost > 1e-12:
        raise RuntimeError(f"fin calibration did not converge (residual {best.fun})")
    return {k: round(float(v), 9) for k, v in fin_geometry(best.x[0] * 1e-3, best.x[1], shape).items()}


def calibrate(verbose: bool = True, max_iter: int = 6,
              shape: tuple[float, ...] = PLANFORM_V1) -> tuple[dict, PIDParams, dict]:
    """Iterate PID design and fin calibration to a fixed point."""
    fin = fin_geometry(4.4e-3, 0.55, shape)
    pid = PIDParams()
    for it in range(max_iter):
        new_pid, metrics = design_pid(fin)
        fin = calibrate_fin(new_pid, shape)
        if verbose:
            print(f"iteration {it + 1}: kp={new_pid.kp:g} ki={new_pid.ki:g} kd={new_pid.kd:g}, "
                  f"thickness {fin['thickness'] * 1e3:.4f} mm, axis {fin['axis_x']:.5f} m")
        if new_pid == pid:
            return fin, pid, metrics
        pid = new_pid
    raise RuntimeError("PID design and fin calibration did not reach a fixed point")


# ------------------------------------------------------------------ nonlinear checks
def gap_hinge_stiffness(fin: dict, pid: PIDParams, speed: float = TARGET_SPEED) -> float:
    """Hinge stiffness of the fin with its shaft free, at ``speed`` [N·m/rad].

    Schur complement of ``K + K_aero(V)`` on the shaft angle: the static stiffness the fin
    alone offers in the gap. Negative: the fin in the gap is statically divergent.
    """
    system = FinActuatorSystem(base_params(fin, pid))
    k = system.fin.stiffness + system.aero.matrices(speed).stiffness
    # piston theory is not conservative: K_a is not symmetric, keep row and column apart
    return float(k[-1, -1] - k[-1, :-1] @ np.linalg.solve(k[:-1, :-1], k[:-1, -1]))


def _lines(fin: dict, pid: PIDParams, full: bool, grid: tuple = (ONSET_SPEEDS, RELEASE_S)) -> dict[str, dict]:
    """Time-domain release studies of the checks (label -> study line)."""
    from flutter_env.analysis.studies import Variant, run_study

    variants = [Variant("d1", delta0_deg=1.0, freeplay_deg=0.2, friction=False)]
    if full:
        variants += [Variant("d0.5", delta0_deg=0.5, freeplay_deg=0.2, friction=False),
                     Variant("d2", delta0_deg=2.0, freeplay_deg=0.2, friction=False),
                     Variant("e0.1", freeplay_deg=0.1, friction=False),
                     Variant("e0.5", freeplay_deg=0.5, friction=False),
                     Variant("fric", freeplay_deg=0.2, friction=True)]
    base = SystemParams(fin=PlateFinParams(**fin), pid=pid)
    lines = run_study(base, variants, grid[0], duration=grid[1], window=0.5, progress=False)
    return {v.label: line for v, line in zip(variants, lines, strict=True)}


def _onset(line: dict) -> float:
    v = line["onset_speed_m_s"]
    return math.inf if v is None else float(v)


def _lco_trend(line: dict, key: str) -> float | None:
    """Least-squares slope of ``key`` over the LCO points [per m/s] (None below 3 points)."""
    pts = [(s, y) for s, c, y in zip(line["speeds_m_s"], line["classification"], line[key], strict=True)
           if c == "LCO"]
    if len(pts) < 3:
        return None
    s, y = np.array(pts).T
    return float(np.polyfit(s, y, 1)[0])


def _friction_checks(off: dict, on: dict) -> dict[str, bool]:
    """S7 (an LCO with the sheet) and S8 (its frequency below the freeplay-only one at equal speed)."""
    both = [(f_on, f_off) for c_on, c_off, f_on, f_off in zip(on["classification"], off["classification"],
                                                              on["frequency_hz"], off["frequency_hz"],
                                                              strict=True)
            if c_on == "LCO" and c_off == "LCO"]
    return {"S7": "LCO" in on["classification"],
            "S8": bool(both) and all(f_on < f_off for f_on, f_off in both)}


def nonlinear_scores(fin: dict, pid: PIDParams, full: bool = True,
                     grid: tuple = (ONSET_SPEEDS, RELEASE_S)) -> dict:
    """The statements S1-S8 (module docstring), their measured values and the tie-breaks.

    ``grid``: (release speeds [m/s], release length [s]) of the time-domain checks.
    """
    vf = {n: flutter_of(fin, pid, n).speed for n in SOFTENING}
    lines = _lines(fin, pid, full, grid)
    d1 = lines["d1"]
    div = [s for s, c in zip(d1["speeds_m_s"], d1["classification"], strict=True) if c == "diverged"]
    out = {"vf_softened_m_s": vf, "gap_hinge_stiffness_n_m_rad": gap_hinge_stiffness(fin, pid),
           "onset_m_s": {k: _onset(v) for k, v in lines.items()},
           "first_diverged_m_s": min(div) if div else math.inf,
           "subcritical_margin_m_s": vf[1.0] - min(x for x in vf.values() if x is not None)}
    on = out["onset_m_s"]
    checks = {"S1": on["d1"] < TARGET_SPEED}
    if full:
        a_slope, f_slope = _lco_trend(d1, "amplitude_over_e"), _lco_trend(d1, "frequency_hz")
        out["lco_slopes"] = {"amplitude_over_e_per_m_s": a_slope, "frequency_hz_per_m_s": f_slope}
        checks.update({
            "S2": on["d2"] < on["d1"] < on["d0.5"],
            "S3": len({on["e0.1"], on["d1"], on["e0.5"]}) > 1,
            "S4": a_slope is not None and a_slope > 0,
            "S5": f_slope is not None and f_slope > 0,
            "S6": on["fric"] > on["d1"],
            **_friction_checks(d1, lines["fric"]),
        })
    out["checks"] = checks
    out["score"] = sum(checks.values())
    return out


def search(grid: str = "fine", verbose: bool = True) -> list[dict]:
    """The planform map: every (root chord, span ratio) calibrated and scored (bounded: 25 points)."""
    rows = []
    for shape in itertools.product(*SEARCH_GRIDS[grid]):
        try:
            fin, pid, _ = calibrate(verbose=False, shape=shape)
        except (RuntimeError, ValueError) as exc:
            rows.append({"shape": shape, "error": str(exc)})
            if verbose:
                print(_map_row(rows[-1]), flush=True)
            continue
        sc = nonlinear_scores(fin, pid, full=True)
        rows.append({"shape": shape, "fin": fin, "pid": pid, **sc})
        if verbose:
            print(_map_row(rows[-1]), flush=True)
    return rows


def _map_row(r: dict) -> str:
    c, ratio = r["shape"]
    if "error" in r:
        return f"| {c:.2f} | {ratio:.3f} | – | – | – | – | – | {r['error'][:40]} |"
    vf = r["vf_softened_m_s"]
    vmin_n = min((x, n) for n, x in vf.items() if x is not None)
    on = r["onset_m_s"]
    ok = "".join(k for k, v in r["checks"].items() if v) or "–"
    return (f"| {c:.2f} | {ratio:.3f} | {r['fin']['thickness'] * 1e3:.3f} | {r['fin']['axis_x']:.4f} | "
            f"{vmin_n[0]:.0f} @ {vmin_n[1]:.1f} | {r['gap_hinge_stiffness_n_m_rad']:.0f} | "
            f"{on['d0.5']:.0f} / {on['d1']:.0f} / {on['d2']:.0f} | {r['score']} ({ok}) |")


MAP_HEADER = ("| root chord m | span/root | t mm | axis m | min V_f m/s @ N | gap hinge N·m/rad | "
              "onset δ0 0.5/1/2° m/s | score (met) |\n|---|---|---|---|---|---|---|---|")


def best_of(rows: list[dict]) -> dict:
    """The search's choice: highest score, then sub-critical margin, then LCO range width."""
    ok = [r for r in rows if "error" not in r]
    return max(ok, key=lambda r: (r["score"], round(r["subcritical_margin_m_s"], 1),
                                  r["first_diverged_m_s"] - r["onset_m_s"]["d1"]))


#: F_c factors and σ1 factors of ``--fc-map`` (row P7); release speeds [m/s].
FC_MAP_FACTORS = (0.1, 0.3, 1.0, 3.0, 10.0)
FC_MAP_SIGMA1 = (1.0, 0.1)
FC_MAP_SPEEDS = tuple(float(v) for v in np.arange(600.0, 900.1, 4.0))


def fc_map(params: SystemParams) -> dict[tuple[float, float], float | None]:
    """Onset [m/s] (None: none on the grid) for each (σ1 factor, F_c factor), nominal sheet otherwise."""
    from flutter_env.analysis.studies import Variant, run_study

    keys = list(itertools.product(FC_MAP_SIGMA1, FC_MAP_FACTORS))
    variants = [Variant(f"sigma1x{s1:g}_Fcx{fc:g}", delta0_deg=1.0, freeplay_deg=0.2, friction=True,
                        scales=(("sigma1", s1), ("Fc", fc))) for s1, fc in keys]
    lines = run_study(params, variants, FC_MAP_SPEEDS, duration=RELEASE_S_V2, window=0.5, progress=False)
    return {k: line["onset_speed_m_s"] for k, line in zip(keys, lines, strict=True)}


STRIBECK_MAP_SPEEDS = tuple(float(v) for v in np.arange(600.0, 900.1, 2.0))


def stribeck_map(params: SystemParams) -> dict[str, dict[str, float | None]]:
    """Onsets [m/s] of the nominal sheet and F_s, V_s ×0.1 / ×10, printed and with F_c, F_s swapped."""
    from flutter_env.analysis.studies import Variant, run_study

    fr = params.friction
    bases = {"printed": params,
             "swapped": replace(params, friction=replace(fr, Fc=fr.Fs, Fs=fr.Fc))}
    variants = [Variant("x1", freeplay_deg=0.2, friction=True)]
    variants += [Variant(f"{n}x{f:g}", freeplay_deg=0.2, friction=True, scales=((n, f),))
                 for n in ("Fs", "Vs") for f in (0.1, 10.0)]
    out = {}
    for tag, base in bases.items():
        lines = run_study(base, variants, STRIBECK_MAP_SPEEDS, duration=RELEASE_S_V2, window=0.5,
                          progress=False)
        out[tag] = {v.label: line["onset_speed_m_s"] for v, line in zip(variants, lines, strict=True)}
    return out


#: Row D2's grid-phase check: reproduce's 2 m/s release grid started at 600 and at 601 m/s.
D2_GRID_STARTS = (600.0, 601.0)


def d2_grid(params: SystemParams) -> dict[float, list[float | None]]:
    """First oscillation [m/s] for δ0 = 0.5, 1, 2° (e = 0.2°, no friction) per grid start."""
    from flutter_env.analysis.studies import Variant, run_study

    variants = [Variant(f"d{d:g}", delta0_deg=d, freeplay_deg=0.2, friction=False) for d in (0.5, 1.0, 2.0)]
    out = {}
    for start in D2_GRID_STARTS:
        speeds = [float(v) for v in np.arange(start, 661.0, 2.0)]
        lines = run_study(params, variants, speeds, duration=RELEASE_S_V2, window=0.5, progress=False)
        out[start] = [line["onset_speed_m_s"] for line in lines]
    return out


#: Free parameters the paper does not give, varied one at a time for the V_f(N) shape (row D2):
#: (label, dotted path, value; a string value "×f" scales the current one by f).
VF_SHAPE_VARIANTS = (("as calibrated", None, None), ("contact damping c_c ×0.2", "screw.cc", "×0.2"),
                     ("contact damping c_c ×4", "screw.cc", "×4"), ("K_p ×0.5", "pid.kp", "×0.5"),
                     ("K_p ×2", "pid.kp", "×2"), ("modal damping 0.5 %", "fin.modal_damping", 0.005),
                     ("modal damping 5 %", "fin.modal_damping", 0.05), ("3 elastic modes", "fin.n_modes", 3))
VF_SHAPE_N = (0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.9, 1.0)


def vf_shape(params: SystemParams) -> dict[str, list[float | None]]:
    """Contact-regime flutter speed V_f(N) [m/s] over ``VF_SHAPE_N`` for each ``VF_SHAPE_VARIANTS``.

    A δ0 = 1° release (A/e = 5, freeplay gain 0.747) starts below the DF branch's turning
    amplitude, so that the onset can fall strictly with δ0, only if the minimum lies at N > 0.747.
    """
    from flutter_env.config import set_parameter

    out = {}
    for name, path, value in VF_SHAPE_VARIANTS:
        p = params
        if path is not None:
            group, leaf = path.split(".")
            if isinstance(value, str):
                value = float(value[1:]) * getattr(getattr(p, group), leaf)
            p = set_parameter(p, path, value)
        curve = []
        for n in VF_SHAPE_N:
            q = replace(p, screw=replace(p.screw, kc=p.screw.kc * n, cc=p.screw.cc * n))
            curve.append(flutter_eig(FinActuatorSystem(linear_params(q)), 300.0, 1500.0, 49, xtol=0.5).speed)
        out[name] = curve
    return out


def _print_friction_map(args) -> None:
    """The ``--fc-map`` / ``--stribeck-map`` tables (markdown, onsets in m/s)."""
    from flutter_env.config import apply_preset

    params = apply_preset(SystemParams(), args.model)

    def cell(v):
        return "–" if v is None else f"{v:.0f}"

    if args.d2_grid:
        print("| grid from m/s | onset δ0 0.5 / 1 / 2° m/s |\n|---|---|")
        for start, on in d2_grid(params).items():
            print(f"| {start:g} | " + " / ".join(cell(v) for v in on) + " |")
        print("\n| variant | " + " | ".join(f"N {n:g}" for n in VF_SHAPE_N) + " | minimum at N |")
        print("|---" * (len(VF_SHAPE_N) + 2) + "|")
        for name, curve in vf_shape(params).items():
            n_min = VF_SHAPE_N[int(np.argmin([math.inf if v is None else v for v in curve]))]
            print(f"| {name} | " + " | ".join(cell(v) for v in curve) + f" | {n_min:g} |")
    if args.fc_map:
        onsets = fc_map(params)
        print("| σ1 factor | " + " | ".join(f"F_c ×{f:g}" for f in FC_MAP_FACTORS) + " |")
        print("|---" * (len(FC_MAP_FACTORS) + 1) + "|")
        for s1 in FC_MAP_SIGMA1:
            print(f"| ×{s1:g} | " + " | ".join(cell(onsets[(s1, f)]) for f in FC_MAP_FACTORS) + " |")
    if args.stribeck_map:
        print("| F_c, F_s | F_s ×0.1 / ×1 / ×10 | V_s ×0.1 / ×1 / ×10 |\n|---|---|---|")
        for tag, on in stribeck_map(params).items():
            print(f"| {tag} | " + " / ".join(cell(on[k]) for k in ("Fsx0.1", "x1", "Fsx10")) + " | "
                  + " / ".join(cell(on[k]) for k in ("Vsx0.1", "x1", "Vsx10")) + " |")


def write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--search", choices=sorted(SEARCH_GRIDS), help="scan a planform grid (prints the map)")
    ap.add_argument("--model", choices=sorted(MODELS), default="v1",
                    help="which committed fin to calibrate and write (default v1)")
    ap.add_argument("--fc-map", action="store_true",
                    help="row P7: the F_c onset curve at σ1 ×1 and ×0.1 on --model (prints; writes nothing)")
    ap.add_argument("--stribeck-map", action="store_true",
                    help="rows P4, P5: F_s and V_s onsets, printed and swapped F_c/F_s (prints only)")
    ap.add_argument("--d2-grid", action="store_true",
                    help="row D2: δ0 onsets on the 2 m/s grid from 600 and from 601 m/s (prints only)")
    args = ap.parse_args(argv)
    if args.fc_map or args.stribeck_map or args.d2_grid:
        _print_friction_map(args)
        return 0
    if args.search:
        print(MAP_HEADER)
        rows = search(args.search)
        b = best_of(rows)
        print(f"best: root chord {b['shape'][0]} m, span/root {b['shape'][1]} (score {b['score']})")
        return 0
    shape, path, grid = MODELS[args.model]
    fin, pid, metrics = calibrate(shape=shape)
    fp = flutter_of(fin, pid)
    sc = nonlinear_scores(fin, pid, full=True, grid=grid)
    j_plate = plate_pitch_inertia(PlateFinParams(**fin, pitch_inertia=1.0))
    system = FinActuatorSystem(base_params(fin, pid))
    on = sc["onset_m_s"]
    data = {"fin": fin, "pid": {"kp": pid.kp, "ki": pid.ki, "kd": pid.kd}}
    role = ("Model v1 (the default)." if args.model == "v1" else
            f"Model {args.model}, a preset: --set fin.preset={args.model} (not the default).")
    flag = "" if args.model == "v1" else f" --model {args.model}"
    how = "" if args.model == "v1" else (f", {grid[1]:g} s releases every {grid[0][1] - grid[0][0]:g} m/s "
                                          f"from {grid[0][0]:g}")
    text = (f"# Written by scripts/calibrate.py{flag} -- do not edit by hand. {role}\n"
            f"# linear flutter V_f = {fp.speed:.3f} m/s, f_f = {fp.frequency_hz:.4f} Hz; "
            f"plate pitch inertia {j_plate:.5f} kg m^2 (+ hub {0.0105 - j_plate:.5f});\n"
            f"# elastic branch {np.round(system.fin.frequencies_hz, 2).tolist()} Hz; servo at V = 0: "
            f"bandwidth {metrics['bandwidth_hz']:.2f} Hz, overshoot {100 * metrics['overshoot']:.1f} %\n"
            f"# nonlinear checks {''.join(k for k, v in sc['checks'].items() if v)} met; "
            f"onset (e 0.2 deg{how}) "
            f"delta0 0.5/1/2 deg: {on['d0.5']:.0f}/{on['d1']:.0f}/{on['d2']:.0f} m/s\n"
            + yaml.safe_dump(data, sort_keys=False))
    write_atomic(path, text)
    print(text)
    print({k: v for k, v in sc.items() if k != "checks"}, sc["checks"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
