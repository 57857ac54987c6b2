"""The paper's time-domain experiment (Section 4.2): release the fin from δ0 at one speed.

:func:`run_release` integrates the full nonlinear model with the chosen integrator,
classifies the end of the run (converged / LCO / diverged) and returns a flat,
JSON-ready summary (documented field by field in docs/cli.md). It knows nothing of
the command line, so the sweeps, the analysis tools and the CLI share it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flutter_env.errors import ParameterError, check_finite, check_nonnegative, check_positive
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.parameters import SystemParams
from flutter_env.sim.metrics import ClassificationRules, classify
from flutter_env.sim.reference import Trajectory, simulate_reference

INTEGRATORS = ("fast", "reference")
RESULT_SCHEMA = "flutter_env.release/2"


@dataclass(frozen=True)
class ReleaseCase:
    """One release: flight speed [m/s], duration [s], initial deflection [deg]."""

    speed: float
    duration: float = 2.0
    delta0_deg: float = 1.0
    integrator: str = "fast"
    delta_limit_deg: float = 10.0
    window: float = 0.5

    def __post_init__(self) -> None:
        check_nonnegative("--speed", self.speed)
        check_positive("--duration", self.duration)
        d0 = check_finite("--delta0-deg", self.delta0_deg)
        if self.integrator not in INTEGRATORS:
            raise ParameterError(f"--integrator must be one of {INTEGRATORS} (got {self.integrator!r})")
        check_positive("--delta-limit-deg", self.delta_limit_deg)
        if abs(d0) >= self.delta_limit_deg:
            raise ParameterError(f"--delta0-deg must be in (-{self.delta_limit_deg:g}, "
                                 f"{self.delta_limit_deg:g}) (got {d0:g})")
        check_positive("--window", self.window)
        shortest = 2 * ClassificationRules().min_window_s
        if self.duration < shortest:
            raise ParameterError(f"--duration must be >= {shortest:g} s to classify the run "
                                 f"(got {self.duration:g})")


def fast_available() -> bool:
    """True when the compiled fast integrator is importable."""
    try:
        import flutter_env.sim.fast  # noqa: F401
    except ImportError:
        return False
    return True


def integrate(system: FinActuatorSystem, case: ReleaseCase) -> Trajectory:
    """Run the case with its integrator."""
    d0 = math.radians(case.delta0_deg)
    lim = math.radians(case.delta_limit_deg)
    if case.integrator == "fast":
        from flutter_env.sim.fast import simulate_fast

        return simulate_fast(system, case.speed, case.duration, d0, delta_limit=lim)
    return simulate_reference(system, case.speed, case.duration, d0, delta_limit=lim)


def friction_energy(tr: Trajectory) -> float:
    """Work of the friction sheet over the run [J]: the integrator's own (fast), else ∫P dt by trapezoids."""
    if tr.friction_work is not None and tr.friction_work.size:
        return float(tr.friction_work[-1])
    return float(np.trapezoid(tr.friction_power, tr.t)) if tr.t.size > 1 else 0.0


def summarize_release(system: FinActuatorSystem, case: ReleaseCase, tr: Trajectory) -> dict:
    """Flat JSON-ready summary of a release run (units in the key names)."""
    rules = ClassificationRules(window_s=case.window).for_duration(case.duration)
    window = rules.window_s
    sm = classify(tr.t, tr.delta, freeplay=system.e, delta0=math.radians(case.delta0_deg),
                  diverged=tr.diverged, t_diverged=tr.t_diverged, rules=rules)
    sel = tr.t >= tr.t[-1] - window if tr.t.size else np.zeros(0, bool)
    p_win = float(np.mean(tr.friction_power[sel])) if sel.any() else 0.0
    energy = friction_energy(tr)
    sim_time = float(tr.t[-1]) if tr.t.size else 0.0
    return {
        "schema": RESULT_SCHEMA,
        "speed_m_s": case.speed,
        "duration_s": case.duration,
        "delta0_deg": case.delta0_deg,
        "freeplay_deg": math.degrees(system.e),
        "friction": "nominal" if system.friction_on else "none",
        "integrator": case.integrator,
        "classification": sm.classification,
        "amplitude_deg": sm.amplitude_deg,
        "amplitude_over_e": sm.amplitude_over_e,
        "frequency_hz": sm.frequency_hz,
        "amplitude_ratio": sm.amplitude_ratio,
        "growth_rate_per_s": sm.growth_rate_per_s,
        "mean_deg": sm.mean_deg,
        "drift_deg": sm.drift_deg,
        "n_cycles": sm.n_cycles,
        "t_diverged_s": sm.t_diverged,
        "mean_friction_power_w": p_win,
        "friction_energy_j": energy,
        "max_current_a": float(np.max(np.abs(tr.current))) if tr.t.size else 0.0,
        "max_voltage_v": float(np.max(np.abs(tr.voltage))) if tr.t.size else 0.0,
        "simulated_time_s": sim_time,
        "wall_time_s": tr.wall_time,
        "realtime_factor": sim_time / tr.wall_time if tr.wall_time > 0 else None,
        "n_switches": tr.n_events,
        # the fast integrator's automatic substep (fast.refinement_level); null for the reference
        "substep_s": tr.info.get("effective_substep"),
        "substep_refinement": tr.info.get("refinement"),
    }


def run_release(params: SystemParams, case: ReleaseCase,
                system: FinActuatorSystem | None = None) -> tuple[dict, Trajectory]:
    """Build the system (unless given), integrate and summarise one release."""
    system = system if system is not None else FinActuatorSystem(params)
    tr = integrate(system, case)
    return summarize_release(system, case, tr), tr
