"""Settings, constants and the picklable frequency-domain tasks of the reproduction."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from flutter_env.analysis.studies import (
    LUGRE_FACTORS,
)
from flutter_env.model.friction import LUGRE_NAMES
from flutter_env.model.parameters import SystemParams

SCHEMA = "flutter_env.reproduce/1"
#: Judgement thresholds of the verdicts (stated in the report).
THRESHOLDS = {
    "little_onset_pct": 2.0,       # an onset change within this is "little"/"slight"
    "little_amplitude_pct": 10.0,  # an amplitude change within this is "little"/"unchanged"
    "equal_pct": 5.0,              # two amplitudes within this count as equal in an ordering
    "large_stiffness_pct": 10.0,   # a |k| change beyond this (or the phase below) is "large"
    "large_phase_deg": 10.0,
    "small_phase_deg": 2.0,        # a phase change within this is "small"
    "branch_frequency_pct": 25.0,  # LCO points within this of the onset frequency form the primary branch
}
#: Headline rows of the report, in order.
CLAIM_IDS = ("L1", "L2", "L3", "L4", "X1", "F1", "R1", "D1", "D2", "D3", "D4", "E1", "E2", "E3", "E4",
             "S1", "S2", "S3", "P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8", "P9", "P10")
PAPER = {"linear_time_m_s": 765.0, "linear_time_converged_m_s": 760.0, "linear_vg_m_s": 769.2596,
         "linear_vg_hz": 55.1077, "linear_agreement_pct": 0.5, "freeplay_agreement_pct": 1.2,
         "friction_agreement_pct": 4.4}
DELTA0S = (0.5, 1.0, 2.0)
FREEPLAYS = (0.1, 0.2, 0.5)
FIN_NOTE = "fin-dependent: the paper's fin (Table 2, geometry, ZONA7 AIC) is unpublished, ours is a stand-in"


@dataclass(frozen=True)
class Settings:
    """Sizes of one reproduction (see :func:`settings`)."""

    quick: bool
    speeds: tuple[float, ...]           # study grid [m/s]
    linear_speeds: tuple[float, ...]    # Fig. 12 sweep [m/s]
    duration: float                     # simulated time per release [s]
    window: float                       # analysis window [s]
    n_freq_vg: int                      # Fig. 13 reference frequencies (paper: 82)
    n_freq_stiffness: int               # Figs. 14a, 16a, 17 frequency points
    torque_amplitudes: tuple[float, ...]  # DF load amplitudes T_a [N·m]; the first is the figures'
    lco_amplitudes: tuple[float, ...]   # A/e of the DF LCO curves
    lco_n_freq: int
    lugre_steps: int
    n_lugre_freq: int
    f_band: tuple[float, float] = (40.0, 120.0)

    def to_dict(self) -> dict:
        return {"quick": self.quick, "speeds_m_s": list(self.speeds),
                "linear_speeds_m_s": list(self.linear_speeds),
                "duration_s": self.duration, "window_s": self.window, "n_freq_vg": self.n_freq_vg,
                "n_freq_stiffness": self.n_freq_stiffness,
                "torque_amplitudes_n_m": list(self.torque_amplitudes),
                "lco_amplitudes_over_e": list(self.lco_amplitudes), "lco_n_freq": self.lco_n_freq,
                "lugre_steps_per_period": self.lugre_steps, "n_lugre_freq": self.n_lugre_freq,
                "f_band_hz": list(self.f_band)}


def settings(quick: bool = False) -> Settings:
    """Full sizes (2 m/s speed grid, 3 s releases; the paper's 82 points for Fig. 13) or a quick smoke run.

    The stiffness figures and the LCO curves use 41 points (2 Hz) in 40–120 Hz: the V–g
    intersections of the LCO curves are refined by root finding, so the grid only brackets
    them (41 and 82 points give the same curve to 1e-12).

    The DF load amplitude of the figures, T_a = 40 N·m, gives shaft amplitudes of 1.2–1.5°, of
    the order of the δ0 range studied (0.5–2°), so that the preload matters; 10 N·m (0.3°, the
    ``stiffness`` default) is run too for the LuGre ranking.
    """
    if quick:
        return Settings(True, tuple(np.arange(700.0, 950.1, 25.0)), tuple(np.arange(750.0, 790.1, 5.0)), 1.5,
                        0.5, 12, 6, (40.0, 10.0), tuple(np.geomspace(1.5, 30.0, 5)), 12, 256, 4)
    from flutter_env.analysis.lco_prediction import DEFAULT_AMPLITUDES_OVER_E

    return Settings(False, tuple(np.arange(600.0, 1100.1, 2.0)), tuple(np.arange(740.0, 800.1, 1.0)), 3.0,
                    0.5,
                    82, 41, (40.0, 10.0), tuple(float(a) for a in DEFAULT_AMPLITUDES_OVER_E), 41, 1024, 9)


# ============================================================== frequency-domain tasks (picklable)
def _nofric(p: SystemParams, e_deg: float | None = None) -> SystemParams:
    fr = replace(p.friction, enabled=False)
    sc = p.screw if e_deg is None else replace(p.screw, freeplay_deg=float(e_deg))
    return replace(p, friction=fr, screw=sc)


def _fric(p: SystemParams, scales: dict[str, float] | None = None,
          e_deg: float | None = None) -> SystemParams:
    from flutter_env.config import apply_scales

    p = replace(p, friction=replace(p.friction, enabled=True))
    if e_deg is not None:
        p = replace(p, screw=replace(p.screw, freeplay_deg=float(e_deg)))
    return apply_scales(p, scales or {})


def task_linear(base: SystemParams, n_freq: int, f_band: tuple[float, float]) -> dict:
    """Linear flutter by eigenvalues and by V–g (Fig. 13); flutter-mode frequency trend.

    Also the flutter speed with the friction sheet stuck (bristle spring σ0 and damper σ1 + σ2 on
    the shaft, eigenvalues), the limit the releases approach as F_c grows (row P7).
    """
    from flutter_env.analysis.dynamic_stiffness import frequency_grid
    from flutter_env.analysis.flutter_eig import eigenvalues, flutter_eig, linear_params
    from flutter_env.analysis.vg import fin_actuator_model, vg_flutter
    from flutter_env.model.assembly import FinActuatorSystem

    lin = FinActuatorSystem(linear_params(base))
    fp = flutter_eig(lin, 0.0, 2000.0)
    vg = vg_flutter(fin_actuator_model(lin), frequency_grid(f_band[0], f_band[1], n_freq), 0.0, 2000.0)
    trend = []
    if fp.speed is not None:
        for dv in (0.0, 25.0, 50.0):
            lam = eigenvalues(lin, fp.speed + dv)
            osc = lam[np.abs(lam.imag) > 2 * math.pi]
            j = int(np.argmax(osc.real))
            trend.append({"speed_m_s": fp.speed + dv, "frequency_hz": float(abs(osc[j].imag) / (2 * math.pi)),
                          "growth_rate_per_s": float(osc[j].real)})
    stick = flutter_eig(lin, 0.0, 2000.0, friction="stick")
    return {"eig": fp.to_dict(), "vg": vg, "flutter_mode_trend": trend, "stick_eig": stick.to_dict()}


def task_stiffness(params: SystemParams, n_freq: int, f_band: tuple[float, float], torque: float,
                   delta0_deg: float, lugre_steps: int) -> dict:
    """DF dynamic stiffness of the actuator (T_a = ``torque`` N·m, preload δ0)."""
    from flutter_env.analysis.dynamic_stiffness import ActuatorModel, dynamic_stiffness, frequency_grid

    f = frequency_grid(f_band[0], f_band[1], n_freq)
    try:
        r = dynamic_stiffness(ActuatorModel(params), "df", f, torque, math.radians(delta0_deg),
                              lugre_steps=lugre_steps)
    except (ArithmeticError, ValueError) as exc:  # ParameterError is a ValueError
        return {"error": str(exc)}
    return {**r.to_dict(), "freeplay_deg": params.screw.freeplay_deg,
            "friction": "nominal" if params.friction.enabled else "none",
            "lugre": {k: getattr(params.friction, k) for k in LUGRE_NAMES}}


def task_lco(params: SystemParams, amplitudes: Sequence[float], n_freq: int, f_band: tuple[float, float],
             lugre_steps: int, n_lugre_freq: int) -> dict:
    """Describing-function LCO curve A/e(V) by the V–g loop (Figs. 15, 18, frequency domain)."""
    from flutter_env.analysis.lco_prediction import lco_curve
    from flutter_env.model.assembly import FinActuatorSystem

    c = lco_curve(FinActuatorSystem(params), np.asarray(amplitudes, dtype=float), method="vg",
                  f_min=f_band[0], f_max=f_band[1], n_freq=n_freq, lugre_steps=lugre_steps,
                  n_lugre_freq=n_lugre_freq)
    return c.to_dict()


def task_lco_dual(params: SystemParams, amplitudes: Sequence[float], biased: bool) -> dict:
    """Dual-input DF LCO branches (bias + first harmonic) with their stability (Figs. 15, 18)."""
    from flutter_env.analysis.lco_bias import biased_lco_curve
    from flutter_env.model.assembly import FinActuatorSystem

    return biased_lco_curve(FinActuatorSystem(params), np.asarray(amplitudes, dtype=float),
                            biased=biased).to_dict()


#: A/e of the dual-input DF: biased cycles may stay on one face (A/e < 1), symmetric ones need A/e > 1.
DUAL_AMPLITUDES = tuple(float(a) for a in np.geomspace(0.3, 40.0, 40))
DUAL_AMPLITUDES_SYMMETRIC = tuple(float(a) for a in np.geomspace(1.05, 40.0, 24))


def task_lugre_df(params: SystemParams, amplitude_deg: float, frequency_hz: float) -> dict:
    """LuGre describing function N_f [N·m/rad] at one amplitude and frequency."""
    from flutter_env.analysis.describing import lugre_df

    n = complex(lugre_df(params.friction, math.radians(amplitude_deg), 2 * math.pi * frequency_hz))
    return {"amplitude_deg": amplitude_deg, "frequency_hz": frequency_hz, "real_n_m_per_rad": n.real,
            "imag_n_m_per_rad": n.imag,
            "equivalent_damping_n_m_s_per_rad": n.imag / (2 * math.pi * frequency_hz)}


def _stiffness_jobs(base: SystemParams, st: Settings) -> dict[str, tuple]:
    jobs: dict[str, tuple] = {}
    ta0 = st.torque_amplitudes[0]
    args = (st.n_freq_stiffness, st.f_band)
    for d0 in DELTA0S:
        jobs[f"stiffness/delta0={d0:g}"] = (task_stiffness, _nofric(base, 0.2), *args, ta0, d0,
                                            st.lugre_steps)
    for e in FREEPLAYS:
        if e != 0.2:
            jobs[f"stiffness/e={e:g}"] = (task_stiffness, _nofric(base, e), *args, ta0, 1.0, st.lugre_steps)
    for ta in st.torque_amplitudes:
        if ta != ta0:
            jobs[f"stiffness/T={ta:g}/friction=none"] = (task_stiffness, _nofric(base, 0.2), *args, ta, 1.0,
                                                         st.lugre_steps)
        for name in LUGRE_NAMES:
            for f in LUGRE_FACTORS:
                key = f"stiffness/T={ta:g}/{'nominal' if f == 1.0 else f'{name}x{f:g}'}"
                if key not in jobs:
                    jobs[key] = (task_stiffness, _fric(base, {name: f}, 0.2), *args, ta, 1.0, st.lugre_steps)
    return jobs


def _stiff_key(torques: Sequence[float], label: str, ta: float | None = None) -> str:
    """Key of a stiffness result: labels ``delta0=..``, ``e=..``, ``friction=none``, ``nominal``, "
    "``NAMExF``."""
    ta0 = float(torques[0])
    ta = ta0 if ta is None else float(ta)
    if label.startswith("delta0="):
        return f"stiffness/{label}"
    if label.startswith("e="):
        return "stiffness/delta0=1" if label == "e=0.2" else f"stiffness/{label}"
    if label == "friction=none":
        return "stiffness/delta0=1" if ta == ta0 else f"stiffness/T={ta:g}/friction=none"
    return f"stiffness/T={ta:g}/{label}"
