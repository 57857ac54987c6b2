"""Performance benchmark of the fast integrator (``flutter-env bench [--json] [--quick]``).

Everything runs in one process on the full nonlinear model (freeplay + LuGre friction
+ voltage saturation, the default parameter set) at an LCO speed found by a quick
batched scan. Timings are the best of a few repetitions (the machine may be shared);
``load_average_1min`` tells how busy it was. :func:`run_bench` prints nothing and
returns a flat dict; every field and its unit:

Case and accuracy settings
    ``schema`` (-): ``flutter_env.bench/3`` (docs/cli.md, version history).
    ``model`` (-): the model preset the integrator is timed on (``v0``, fixed so that figures
    compare across versions; the env figures use ``FinFlutter-LightFriction-v0``, the same model).
    ``speed_m_s`` (m/s): flight speed of the single-trajectory and reference runs.
    ``freeplay_deg`` (deg), ``delta0_deg`` (deg): freeplay half-width, release angle.
    ``friction`` (-): LuGre parameter set (``nominal`` = Table 3).
    ``substep_s`` (s): integrator step; ``levels`` (-): bisection levels (switches
    located to ``substep_s/2**levels``); ``control_dt_s`` (s): control step.
    ``threads`` (-): numba threads of the batched kernel; ``load_average_1min`` (-).

One trajectory, one core
    ``single_simulated_s`` (s): simulated time of the timed run.
    ``single_realtime_factor`` (-): simulated seconds per wall-clock second of the
    compiled stepping loop (:meth:`FastStepper.step` with all substeps in one call).
    ``single_ns_per_substep`` (ns): wall time per substep of that run.
    ``single_switches_per_s`` (1/s): located freeplay/saturation switches per simulated second.
    ``simulate_fast_realtime_factor`` (-): the same for :func:`simulate_fast` end to
    end (states recorded every substep, output signals, Python overhead).
    ``env_step_us`` (µs): one :meth:`FastStepper.step` call of a 1 ms control step from
    Python (what a Gymnasium env pays per step).
    ``new_speed_ms`` (ms): computing the matrix set of a speed not seen before (the
    cost of an episode at a new speed); ``cached_speed_us`` (µs): switching to a cached one.
    ``matrix_set_kb`` (kB): memory of one speed's matrix set.

Batch, every core
    ``batch_trajectories`` (-), ``batch_distinct_speeds`` (-): trajectories and distinct
    flight speeds of the batch (speeds on a grid, random δ0, freeplay and LuGre factors).
    ``batch_steps_per_s`` (1/s): trajectory control steps (1 ms each) per wall second
    with one :meth:`BatchStepper.step` call per control step for the whole batch.
    ``batch_setup_s`` (s): building the batch (its matrix sets included).
    ``batch_all_distinct_speeds`` (-), ``batch_all_distinct_steps_per_s`` (1/s),
    ``batch_all_distinct_setup_s`` (s): the same with a different speed for every
    trajectory (memory-bound: one matrix set per trajectory).

Against the reference simulator (same case)
    ``speedup_by_substep`` (list): the reference comparison repeated with the fast
    integrator at substeps h, 2h, 4h (each row: ``substep_s`` [s], ``speedup`` [-],
    ``speedup_kernel`` [-], ``lco_amplitude_rel_diff`` [-], ``lco_frequency_rel_diff`` [-]);
    ``best_speedup_within_goal`` [-]: the largest end-to-end speed-up among the rows whose
    amplitude difference is within ``goal_lco_amplitude_rel_diff``, at
    ``best_speedup_substep_s`` [s] with ``best_speedup_lco_amplitude_rel_diff`` [-];
    ``meets_goals`` uses it.
    ``reference_duration_s`` (s): simulated time; ``reference_rtol`` (-): its tolerance.
    ``reference_wall_s`` (s), ``fast_wall_s`` (s): wall time of
    :func:`~flutter_env.sim.reference.simulate_reference` and of :func:`simulate_fast`
    (end to end); ``fast_kernel_s`` (s): the compiled part of the latter.
    ``speedup`` (-): ``reference_wall_s / fast_wall_s``; ``speedup_kernel`` (-):
    ``reference_wall_s / fast_kernel_s``.
    ``lco_classification`` (-): the reference run's class (metrics.summarize).
    ``lco_amplitude_ref_deg`` / ``lco_amplitude_fast_deg`` (deg), ``lco_frequency_ref_hz``
    / ``lco_frequency_fast_hz`` (Hz): oscillation of the last ``lco_window_s`` (s).
    ``lco_amplitude_rel_diff`` (-), ``lco_frequency_rel_diff`` (-): fast/reference - 1.

Goals (from the issue)
    ``goal_single_realtime_factor`` (-): 500; ``goal_batch_steps_per_s`` (1/s): 1e6;
    ``goal_speedup`` (-): 1e4 at ``goal_lco_amplitude_rel_diff`` (-) 0.005;
    ``meets_goals`` (-): all four met (speed-up taken end to end).
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

SCHEMA = "flutter_env.bench/3"
GOALS = {"goal_single_realtime_factor": 500.0, "goal_batch_steps_per_s": 1e6, "goal_speedup": 1e4,
         "goal_lco_amplitude_rel_diff": 5e-3}


def _best(fn, repeat: int) -> float:
    """Smallest wall time [s] of ``repeat`` calls of ``fn``."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def find_lco_speed(system, delta0: float, speeds: np.ndarray, duration: float = 1.0) -> float | None:
    """Lowest speed of ``speeds`` [m/s] where the fast integrator finds an LCO (one batched call)."""
    from flutter_env.sim.batch import simulate_batch
    from flutter_env.sim.metrics import summarize

    out = simulate_batch(system, speeds, duration, delta0)
    for b, v in enumerate(speeds):
        sm = summarize(out["t"], out["delta"][b], freeplay=system.e, delta0=delta0,
                       diverged=bool(out["diverged"][b]), window=0.4 * duration)
        if sm.classification == "LCO" and sm.amplitude_deg > 0.5 * math.degrees(system.e):
            return float(v)
    return None


#: Model preset of the integrator benchmark (kept fixed so figures compare across versions).
BENCH_MODEL = "v0"


def run_bench(quick: bool = False) -> dict:
    """Run the benchmark (a few seconds with ``quick``, about a minute without); see the module doc."""
    import numba

    from flutter_env.config import apply_preset
    from flutter_env.model.assembly import FinActuatorSystem
    from flutter_env.model.parameters import default_params
    from flutter_env.sim.fast import DEFAULT_LEVELS, DEFAULT_SUBSTEP

    # model v0 (BENCH_MODEL): the published figures were measured on it, and its nominal-sheet
    # LCO (770-1000 m/s) is a sustained cycle of moderate amplitude, the integrator's hard case
    system = FinActuatorSystem(apply_preset(default_params(), BENCH_MODEL))
    h, levels, dt = DEFAULT_SUBSTEP, DEFAULT_LEVELS, 1e-3
    delta0 = math.radians(0.5)
    speed = find_lco_speed(system, delta0, np.arange(770.0, 1001.0, 10.0)) or 864.0
    out: dict = {"schema": SCHEMA, "model": BENCH_MODEL, "speed_m_s": speed,
                 "freeplay_deg": math.degrees(system.e), "delta0_deg": math.degrees(delta0),
                 "friction": "nominal" if system.friction_on else "none", "substep_s": h, "levels": levels,
                 "control_dt_s": dt, "threads": int(numba.get_num_threads()),
                 "load_average_1min": float(os.getloadavg()[0]) if hasattr(os, "getloadavg") else None}
    out.update(_single_core(system, speed, delta0, h, levels, dt, quick))
    out.update(_batched(system, speed, h, levels, dt, quick))
    out.update(_against_reference(system, speed, delta0, h, dt, quick))
    out.update(GOALS)
    amp_ok = out["lco_amplitude_rel_diff"] is not None and abs(out["lco_amplitude_rel_diff"]) <= 5e-3
    out["meets_goals"] = bool(out["single_realtime_factor"] >= GOALS["goal_single_realtime_factor"]
                              and out["batch_steps_per_s"] >= GOALS["goal_batch_steps_per_s"]
                              and (out["best_speedup_within_goal"] or 0.0) >= GOALS["goal_speedup"]
                              and amp_ok)
    return out


def _single_core(system, speed: float, delta0: float, h: float, levels: int, dt: float, quick: bool) -> dict:
    """One trajectory on one core: real-time factor, env-step cost, cost of a new speed."""
    from flutter_env.sim.fast import FastStepper, MatrixSets, simulate_fast

    out: dict = {}
    n_sub = round(dt / h)
    st = FastStepper(system, speed, h, levels=levels)
    sim_s = 1.0 if quick else 4.0
    n_steps = int(round(sim_s / h))

    def single() -> int:
        """The whole trajectory in one kernel call; the number of located switches."""
        st.reset(delta0=delta0)
        return st.step(n_steps)[1]["n_events"]

    single()  # compile / warm up
    w = _best(single, 3)
    out["single_simulated_s"] = sim_s
    out["single_realtime_factor"] = sim_s / w
    out["single_ns_per_substep"] = w / n_steps * 1e9
    out["single_switches_per_s"] = float(single()) / sim_s
    simulate_fast(system, speed, 0.05, delta0)
    w_sf = _best(lambda: simulate_fast(system, speed, sim_s, delta0), 2)
    out["simulate_fast_realtime_factor"] = sim_s / w_sf
    st.reset(delta0=delta0)
    n_env = 200 if quick else 1000
    w_env = _best(lambda: [st.step(n_sub) for _ in range(n_env)], 3)
    out["env_step_us"] = w_env / n_env * 1e6
    sets = MatrixSets(system, h, levels)
    sets.slot(speed)
    new = [speed + 0.1 * (k + 1) for k in range(3 if quick else 10)]
    t0 = time.perf_counter()
    for v in new:
        sets.slot(v)
    out["new_speed_ms"] = (time.perf_counter() - t0) / len(new) * 1e3
    t0 = time.perf_counter()
    for _ in range(100):
        st.set_speed(speed)
    out["cached_speed_us"] = (time.perf_counter() - t0) / 100 * 1e6
    out["matrix_set_kb"] = sets.nbytes_per_set / 1e3
    return out


def _batched(system, speed: float, h: float, levels: int, dt: float, quick: bool) -> dict:
    """Throughput of the batched stepper on every core (16 distinct speeds, and all distinct)."""
    from flutter_env.sim.batch import BatchStepper

    rng = np.random.default_rng(0)

    def batch_rate(n: int, n_speeds: int) -> tuple[float, float]:
        grid = np.linspace(0.9 * speed, 1.1 * speed, n_speeds)
        speeds = grid[np.arange(n) % n_speeds]
        fr = system.params.friction
        friction = {k: getattr(fr, k) * rng.uniform(0.8, 1.2, n) for k in ("sigma0", "sigma1", "Fc")}
        t0 = time.perf_counter()
        bs = BatchStepper(system, speeds, substep=h, control_dt=dt, levels=levels,
                          freeplay=np.radians(rng.uniform(0.1, 0.3, n)), friction=friction)
        setup = time.perf_counter() - t0
        d0 = np.radians(rng.uniform(0.5, 2.0, n))
        bs.reset(delta0=d0)
        for _ in range(20):
            bs.step()
        k = 50 if quick else 200
        best = math.inf
        for _ in range(3):
            bs.reset(delta0=d0)
            t0 = time.perf_counter()
            for _ in range(k):
                bs.step()
            best = min(best, time.perf_counter() - t0)
        return n * k / best, setup

    out: dict = {}
    n_traj = 256 if quick else 1024
    n_speeds = 16
    rate, setup = batch_rate(n_traj, n_speeds)
    out.update(batch_trajectories=n_traj, batch_distinct_speeds=n_speeds, batch_steps_per_s=rate,
               batch_setup_s=setup)
    n_all = 128 if quick else 1024
    rate, setup = batch_rate(n_all, n_all)
    out.update(batch_all_distinct_speeds=n_all, batch_all_distinct_steps_per_s=rate,
               batch_all_distinct_setup_s=setup)
    return out


def _rel_diff(x: float, ref: float) -> float | None:
    """``x/ref - 1``; None when the reference is 0 or missing."""
    return x / ref - 1.0 if ref else None


def _against_reference(system, speed: float, delta0: float, h: float, dt: float, quick: bool) -> dict:
    """Speed-up over the reference simulator and the LCO differences, at 1, 2 and 4 substeps."""
    from flutter_env.sim.fast import simulate_fast
    from flutter_env.sim.metrics import summarize
    from flutter_env.sim.reference import simulate_reference

    dur = 0.3 if quick else 1.0
    window = 0.5 * dur
    rtol = 1e-9
    ref = simulate_reference(system, speed, dur, delta0, rtol=rtol, atol_scale=rtol, output_dt=h)
    fast = min((simulate_fast(system, speed, dur, delta0) for _ in range(3)), key=lambda tr: tr.wall_time)
    sr, sf = (summarize(tr.t, tr.delta, freeplay=system.e, delta0=delta0, diverged=tr.diverged, window=window)
              for tr in (ref, fast))
    k_s = fast.info["kernel_time"]
    out = dict(reference_duration_s=dur, reference_rtol=rtol, reference_wall_s=ref.wall_time,
               fast_wall_s=fast.wall_time, fast_kernel_s=k_s, speedup=ref.wall_time / fast.wall_time,
               speedup_kernel=ref.wall_time / k_s,
               lco_classification=sr.classification, lco_window_s=window,
               lco_amplitude_ref_deg=sr.amplitude_deg, lco_amplitude_fast_deg=sf.amplitude_deg,
               lco_frequency_ref_hz=sr.frequency_hz, lco_frequency_fast_hz=sf.frequency_hz,
               lco_amplitude_rel_diff=_rel_diff(sf.amplitude_deg, sr.amplitude_deg),
               lco_frequency_rel_diff=_rel_diff(sf.frequency_hz, sr.frequency_hz))
    # ---- the same comparison at coarser substeps: speed against accuracy
    rows = []
    for hh in (h, 2 * h, 4 * h):
        if round(dt / hh) < 1 or abs(round(dt / hh) * hh - dt) > 1e-12:
            continue
        tr = min((simulate_fast(system, speed, dur, delta0, substep=hh) for _ in range(3)),
                 key=lambda t: t.wall_time)
        sm = summarize(tr.t, tr.delta, freeplay=system.e, delta0=delta0, diverged=tr.diverged, window=window)
        rows.append({"substep_s": hh, "speedup": ref.wall_time / tr.wall_time,
                     "speedup_kernel": ref.wall_time / tr.info["kernel_time"],
                     "lco_amplitude_rel_diff": _rel_diff(sm.amplitude_deg, sr.amplitude_deg),
                     "lco_frequency_rel_diff": _rel_diff(sm.frequency_hz, sr.frequency_hz)})
    out["speedup_by_substep"] = rows
    within = [r for r in rows if r["lco_amplitude_rel_diff"] is not None
              and abs(r["lco_amplitude_rel_diff"]) <= GOALS["goal_lco_amplitude_rel_diff"]]
    best = max(within, key=lambda r: r["speedup"]) if within else None
    out["best_speedup_within_goal"] = best["speedup"] if best else None
    out["best_speedup_substep_s"] = best["substep_s"] if best else None
    out["best_speedup_lco_amplitude_rel_diff"] = best["lco_amplitude_rel_diff"] if best else None
    return out


def main() -> None:
    """``python -m flutter_env.bench [--quick]``: print the figures as JSON."""
    import sys

    from flutter_env.strict_json import dumps

    print(dumps(run_bench(quick="--quick" in sys.argv[1:]), indent=2))


if __name__ == "__main__":
    main()
