"""The flutter-suppression benchmark: a fixed, seeded evaluation protocol (``agents/protocol.md``).

Every controller (:mod:`agents.controllers`) flies the same release and guidance runs
on the natively batched environment (one compiled call per control step for all
runs); the fin-angle history of each run is classified with
:func:`flutter_env.sim.metrics.summarize`. Outputs (all written atomically): a JSON
results file, a markdown table and plots (A/e versus flight speed, friction power
versus onset speed, example time histories).

Command line (``python -m agents.evaluate`` or ``flutter-env evaluate`` once wired)::

    python -m agents.evaluate --baselines all --out out/eval
    python -m agents.evaluate --run runs/ppo_light_friction --baselines pid+nominal,pid+light
    python -m agents.evaluate --reduced --baselines pid+light --out /tmp/e
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from agents.controllers import (
    CONTROLLER_FIELDS,
    Controller,
    EnvInfo,
    FinRateFeedback,
    LQGAugment,
    ZeroAction,
    load_run,
)

PROTOCOL_VERSION = "1.0"
DATA_DIR = Path(__file__).resolve().parent / "data"


@dataclass(frozen=True)
class Protocol:
    """The evaluation protocol (version :data:`PROTOCOL_VERSION`; see ``agents/protocol.md``)."""

    version: str = PROTOCOL_VERSION
    env_id: str = "flutter_env/FinFlutter-LightFriction-v0"
    #: flight speeds of the release runs [m/s] (linear flutter speed: 767 m/s)
    speeds: tuple[float, ...] = (
        600.0,
        650.0,
        700.0,
        725.0,
        750.0,
        775.0,
        800.0,
        825.0,
        850.0,
        875.0,
        900.0,
        925.0,
        950.0,
        975.0,
        1000.0,
        1025.0,
        1050.0,
        1075.0,
        1100.0,
    )
    delta0_deg: tuple[float, ...] = (0.5, 1.0, 2.0)
    freeplay_deg: tuple[float, ...] = (0.1, 0.2, 0.5)
    seeds: tuple[int, ...] = (0, 1, 2)
    #: episode length [s] and the final window [s] that is classified
    duration: float = 2.0
    window: float = 0.5
    #: white noise on the measured angles [deg] (the only thing the seeds change for release runs)
    sensor_noise_deg: float = 0.005
    #: a run oscillates if it diverged or its final amplitude A >= lco_threshold·e
    lco_threshold: float = 0.1
    #: headline condition (δ0, e) [deg]
    reference: tuple[float, float] = (1.0, 0.2)
    #: release-run friction/electrical power is averaged over speeds <= this [m/s]
    power_speed_max: float = 750.0
    #: guidance (tracking) runs, all below the linear flutter speed (the sheet's cost in service):
    #: speeds, profiles, amplitude, freeplay
    guidance_speeds: tuple[float, ...] = (650.0, 700.0, 750.0)
    guidance_profiles: tuple[str, ...] = ("steps", "sines")
    guidance_amplitude_deg: float = 2.0
    guidance_freeplay_deg: float = 0.2
    #: speeds whose A/e goes into the markdown table
    table_speeds: tuple[float, ...] = (850.0, 900.0, 950.0, 1000.0)
    #: (speed, δ0, e) of the example time histories
    examples: tuple[tuple[float, float, float], ...] = ((850.0, 1.0, 0.2), (950.0, 1.0, 0.2))
    reduced: bool = False

    def to_dict(self) -> dict:
        return asdict(self)


def reduced_protocol(**changes) -> Protocol:
    """A small version of the protocol for tests and quick checks (not for reporting)."""
    p = Protocol(
        speeds=(700.0, 850.0, 950.0),
        delta0_deg=(1.0,),
        freeplay_deg=(0.2,),
        seeds=(0,),
        duration=0.6,
        window=0.3,
        guidance_speeds=(750.0,),
        guidance_profiles=("steps",),
        table_speeds=(850.0, 950.0),
        examples=((850.0, 1.0, 0.2),),
        reduced=True,
    )
    return replace(p, **changes)


# ----------------------------------------------------------------------------- rollouts
@dataclass
class Rollout:
    """Recorded batch of runs (``T`` control steps × ``N`` runs)."""

    cases: list[dict]
    t: np.ndarray  # (T,) [s]
    delta_deg: np.ndarray  # (T, N)
    command_deg: np.ndarray  # (T, N)
    action: np.ndarray  # (T, N)
    friction_power_w: np.ndarray  # (T, N), 0 after termination
    electrical_power_w: np.ndarray  # (T, N), 0 after termination
    alive: np.ndarray  # (T, N) bool: the step was taken before the run terminated
    terminated: np.ndarray  # (N,) bool
    n_clipped: np.ndarray  # (N,) actions the controller returned outside [-1, 1]
    wall_s: float = 0.0
    scenarios: list[dict] = field(default_factory=list)


def env_config(protocol: Protocol, controller: Controller, guidance: str = "hold"):
    """The env config a controller runs under in this protocol."""
    from flutter_env.envs import scenario_config

    bad = set(controller.env_overrides) - set(CONTROLLER_FIELDS)
    if bad:
        raise ValueError(f"controller {controller.name!r} may not override the protocol's {sorted(bad)}")
    return scenario_config(
        protocol.env_id,
        **controller.env_overrides,
        friction=controller.design,
        randomize={},
        episode_duration=protocol.duration,
        sensor_noise_deg=protocol.sensor_noise_deg,
        guidance=guidance,
        guidance_amplitude_deg=protocol.guidance_amplitude_deg,
    )


def _pinned_reset(venv, cases: list[dict]) -> np.ndarray:
    """Reset every sub-env of ``venv`` to its case (seed and pinned scenario); the observations.

    Uses the vector env's per-index reset (``_reset_indices``): sub-env ``i`` gets the
    generator ``np_random(case.seed)`` and the options of its case, exactly as a single
    ``FinFlutterEnv.reset(seed=case.seed, options=...)`` would.
    """
    from gymnasium.utils import seeding

    seeds = [int(c["seed"]) for c in cases]
    venv.reset(seed=seeds)
    venv._rngs = [seeding.np_random(s)[0] for s in seeds]
    groups: dict[tuple, list[int]] = {}
    for i, c in enumerate(cases):
        opts = {k: v for k, v in c.items() if k not in ("seed", "kind", "seed_index")}
        groups.setdefault(tuple(sorted((k, _hashable(v)) for k, v in opts.items())), []).append(i)
    for key, idx in groups.items():
        venv._reset_indices(np.asarray(idx), {k: _unhash(v) for k, v in key})
    venv._autoreset[:] = False
    return venv._obs(venv._stepper.states)


def _hashable(v):
    return tuple(sorted(v.items())) if isinstance(v, dict) else v


def _unhash(v):
    return dict(v) if isinstance(v, tuple) else v


def rollout(controller: Controller, cases: list[dict], protocol: Protocol, guidance: bool = False) -> Rollout:
    """Run ``controller`` on every case in one batch; record what the metrics need."""
    from flutter_env.envs.vector import FinFlutterVectorEnv
    from flutter_env.model.assembly import IN_CMD, IN_UAUG

    t0 = time.perf_counter()
    cfg = env_config(protocol, controller, "steps" if guidance else "hold")
    N = len(cases)
    venv = FinFlutterVectorEnv(N, cfg)
    obs = _pinned_reset(venv, cases)
    system = venv.system
    scen = [s.to_info() for s in venv._scenarios]
    controller.reset(EnvInfo(N, cfg, system, scen))
    T = cfg.n_steps
    ix = system.idx
    c_row, d_row = system.u_cmd_row
    n_lin = system.layout.n_lin
    mo = system.params.motor
    head = mo.resistance_total * mo.i_max
    rec = {k: np.zeros((T, N)) for k in ("delta", "cmd", "act", "pf", "pel")}
    alive = np.zeros((T, N), bool)
    done = np.zeros(N, bool)
    n_clipped = np.zeros(N, np.int64)
    rows = np.arange(N)
    for k in range(T):
        a = np.asarray(controller.act(obs), dtype=np.float64)
        if a.shape != (N, 1):
            raise ValueError(f"{controller.name}: act() must return shape ({N}, 1) (got {a.shape})")
        bad = ~np.isfinite(a[:, 0]) | (np.abs(a[:, 0]) > 1.0)
        n_clipped += bad & ~done
        a = np.clip(np.nan_to_num(a, nan=0.0), -1.0, 1.0)
        cmd = venv._arr.command[rows, min(k, T - 1)]
        obs, _r, term, _trunc, info = venv._advance(a)
        live = ~done
        alive[k] = live
        X = venv._stepper.states
        if cfg.action_mode == "voltage":
            u_aug, cmd_eff = a[:, 0] * cfg.max_voltage, cmd
        else:
            u_aug, cmd_eff = np.zeros(N), cmd + a[:, 0] * math.radians(cfg.max_offset_deg)
        with np.errstate(invalid="ignore", over="ignore"):
            u_cmd = X[:, :n_lin] @ c_row + d_row[IN_CMD] * cmd_eff + d_row[IN_UAUG] * u_aug
            w0 = X[:, ix["omega0"]]
            lo = np.clip(mo.Ce * w0 - head, -mo.u_max, mo.u_max)
            hi = np.clip(mo.Ce * w0 + head, -mo.u_max, mo.u_max)
            p_el = np.clip(u_cmd, lo, hi) * X[:, ix["i"]]
        rec["delta"][k] = np.where(live, info["fin_angle_deg"], rec["delta"][k - 1] if k else 0.0)
        rec["cmd"][k] = np.degrees(cmd)
        rec["act"][k] = np.where(live, a[:, 0], 0.0)
        rec["pf"][k] = np.where(live, np.nan_to_num(info["friction_power_w"]), 0.0)
        rec["pel"][k] = np.where(live & np.isfinite(p_el), p_el, 0.0)
        done |= term
    venv.close()
    return Rollout(
        cases,
        np.arange(1, T + 1) * cfg.control_dt,
        rec["delta"],
        rec["cmd"],
        rec["act"],
        rec["pf"],
        rec["pel"],
        alive,
        done,
        n_clipped,
        time.perf_counter() - t0,
        scen,
    )


# ----------------------------------------------------------------------------- cases & metrics
def release_cases(protocol: Protocol) -> list[dict]:
    """Every (speed, δ0, e, seed) release run of the protocol."""
    cases = []
    for s_i, seed in enumerate(protocol.seeds):
        for d0 in protocol.delta0_deg:
            for e in protocol.freeplay_deg:
                for v in protocol.speeds:
                    cases.append(
                        {
                            "kind": "release",
                            "speed": float(v),
                            "delta0_deg": float(d0),
                            "freeplay_deg": float(e),
                            "seed_index": s_i,
                            "seed": 100_000 * int(seed) + len(cases),
                        }
                    )
    return cases


def guidance_cases(protocol: Protocol) -> list[dict]:
    """Every (speed, profile, seed) guidance-tracking run (released from δ0 = 0)."""
    cases = []
    for s_i, seed in enumerate(protocol.seeds):
        for prof in protocol.guidance_profiles:
            for v in protocol.guidance_speeds:
                cases.append(
                    {
                        "kind": "guidance",
                        "speed": float(v),
                        "delta0_deg": 0.0,
                        "freeplay_deg": protocol.guidance_freeplay_deg,
                        "guidance": prof,
                        "seed_index": s_i,
                        "seed": 100_000 * int(seed) + 50_000 + len(cases),
                    }
                )
    return cases


def run_metrics(ro: Rollout, protocol: Protocol) -> list[dict]:
    """Per-run metrics: classification, amplitude, powers, energy, tracking error."""
    from flutter_env.sim.metrics import summarize

    out = []
    dt = float(ro.t[1] - ro.t[0]) if ro.t.size > 1 else 1e-3
    for i, c in enumerate(ro.cases):
        live = ro.alive[:, i]
        n_live = max(int(live.sum()), 1)
        e = math.radians(c["freeplay_deg"])
        sm = summarize(
            ro.t,
            np.radians(ro.delta_deg[:, i]),
            freeplay=e,
            delta0=math.radians(c["delta0_deg"]),
            diverged=bool(ro.terminated[i]),
            window=protocol.window,
        )
        a_over_e = sm.amplitude_over_e if sm.amplitude_over_e is not None else float("nan")
        diverged = sm.classification == "diverged"
        osc = diverged or (e > 0 and a_over_e >= protocol.lco_threshold)
        err = (ro.delta_deg[:, i] - ro.command_deg[:, i])[live]
        out.append(
            {
                **{k: c[k] for k in ("kind", "speed", "delta0_deg", "freeplay_deg", "seed_index", "seed")},
                "guidance": c.get("guidance", "hold"),
                "classification": sm.classification,
                "oscillating": bool(osc),
                "diverged": bool(diverged),
                "terminated": bool(ro.terminated[i]),
                "amplitude_deg": float(sm.amplitude_deg) if not diverged else None,
                "amplitude_over_e": float(a_over_e) if not diverged else None,
                "frequency_hz": float(sm.frequency_hz),
                "friction_power_w": float(ro.friction_power_w[:, i].sum() / n_live),
                "friction_energy_j": float(ro.friction_power_w[:, i].sum() * dt),
                "electrical_power_w": float(ro.electrical_power_w[:, i].sum() / n_live),
                "tracking_rms_deg": float(np.sqrt(np.mean(err**2))) if err.size else None,
                "action_rms": float(np.sqrt(np.mean(ro.action[live, i] ** 2))) if live.any() else 0.0,
                "n_clipped_actions": int(ro.n_clipped[i]),
            }
        )
    return out


def _ms(values: Sequence[float | None]) -> dict:
    """mean ± std (population) of the finite values; n counts them."""
    v = np.array([x for x in values if x is not None and np.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"mean": None, "std": None, "n": 0}
    return {"mean": float(v.mean()), "std": float(v.std()), "n": int(v.size)}


def onset_speeds(runs: list[dict], speeds: Sequence[float]) -> tuple[float | None, float | None]:
    """``(onset, lco_free_max)`` of one (δ0, e, seed) speed sweep.

    ``onset``: lowest speed at which the run oscillates (None: none of them does);
    ``lco_free_max``: highest speed up to which every run is LCO-free (None: not even the lowest).
    """
    by_v = {r["speed"]: r["oscillating"] for r in runs}
    vs = sorted(speeds)
    onset = next((v for v in vs if by_v[v]), None)
    free = None
    for v in vs:
        if by_v[v]:
            break
        free = v
    return onset, free


def summarize_controller(runs: list[dict], protocol: Protocol) -> dict:
    """Aggregate a controller's runs into the protocol's numbers (mean ± std over seeds)."""
    rel = [r for r in runs if r["kind"] == "release"]
    gui = [r for r in runs if r["kind"] == "guidance"]
    d_ref, e_ref = protocol.reference
    speeds = list(protocol.speeds)
    n_seeds = len(protocol.seeds)
    v_over = max(speeds)
    # onset per (δ0, e, seed)
    onset: dict[str, dict] = {}
    worst_on, worst_free = [], []
    per_seed_on: dict[int, list[float]] = {s: [] for s in range(n_seeds)}
    per_seed_free: dict[int, list[float]] = {s: [] for s in range(n_seeds)}
    for d0 in protocol.delta0_deg:
        for e in protocol.freeplay_deg:
            ons, frees, n_none = [], [], 0
            for s in range(n_seeds):
                sweep = [
                    r
                    for r in rel
                    if r["delta0_deg"] == d0 and r["freeplay_deg"] == e and r["seed_index"] == s
                ]
                on, free = onset_speeds(sweep, speeds)
                n_none += on is None
                # no oscillation at any protocol speed: counted at the top speed (a lower bound)
                on_v = on if on is not None else v_over
                ons.append(on_v)
                frees.append(free if free is not None else 0.0)
                per_seed_on[s].append(on_v)
                per_seed_free[s].append(free if free is not None else 0.0)
            onset[f"d0={d0:g},e={e:g}"] = {
                "onset_m_s": _ms(ons),
                "lco_free_max_m_s": _ms(frees),
                "n_no_onset": n_none,
            }
    mean_on = []
    for s in range(n_seeds):
        worst_on.append(min(per_seed_on[s]))
        worst_free.append(min(per_seed_free[s]))
        mean_on.append(float(np.mean(per_seed_on[s])))
    ref = onset.get(f"d0={d_ref:g},e={e_ref:g}")
    # A/e per speed
    per_speed = []
    for v in speeds:
        at = [r for r in rel if r["speed"] == v]
        at_ref = [r for r in at if r["delta0_deg"] == d_ref and r["freeplay_deg"] == e_ref]
        per_speed.append(
            {
                "speed": v,
                "amplitude_over_e_ref": _ms([r["amplitude_over_e"] for r in at_ref]),
                "amplitude_deg_ref": _ms([r["amplitude_deg"] for r in at_ref]),
                "diverged_ref": float(np.mean([r["diverged"] for r in at_ref])) if at_ref else None,
                "amplitude_over_e_all": _ms([r["amplitude_over_e"] for r in at]),
                "oscillating_rate": float(np.mean([r["oscillating"] for r in at])),
                "diverged_rate": float(np.mean([r["diverged"] for r in at])),
                "friction_power_w": _ms([r["friction_power_w"] for r in at]),
            }
        )

    def seed_mean(rs: list[dict], key: str) -> dict:
        vals = []
        for s in range(n_seeds):
            x = [r[key] for r in rs if r["seed_index"] == s and r[key] is not None]
            if x:
                vals.append(float(np.mean(x)))
        return _ms(vals)

    low = [r for r in rel if r["speed"] <= protocol.power_speed_max]
    summary = {
        "onset_ref_m_s": ref["onset_m_s"] if ref else None,
        "lco_free_max_ref_m_s": ref["lco_free_max_m_s"] if ref else None,
        "onset_worst_m_s": _ms(worst_on),
        "onset_mean_m_s": _ms(mean_on),
        "lco_free_max_worst_m_s": _ms(worst_free),
        "no_onset_within_protocol_ref": bool(ref and ref["n_no_onset"] == n_seeds),
        "divergence_rate": seed_mean(rel, "diverged"),
        "oscillation_rate": seed_mean(rel, "oscillating"),
        "friction_power_release_w": seed_mean(low, "friction_power_w"),
        "friction_energy_release_j": seed_mean(low, "friction_energy_j"),
        "electrical_power_release_w": seed_mean(low, "electrical_power_w"),
        "friction_power_guidance_w": seed_mean(gui, "friction_power_w"),
        "friction_energy_guidance_j": seed_mean(gui, "friction_energy_j"),
        "electrical_power_guidance_w": seed_mean(gui, "electrical_power_w"),
        "tracking_rms_deg": seed_mean(gui, "tracking_rms_deg"),
        "guidance_diverged_rate": seed_mean(gui, "diverged"),
        "guidance_oscillating_rate": seed_mean(gui, "oscillating"),
        "action_rms_release": seed_mean(rel, "action_rms"),
        "n_clipped_actions": int(sum(r["n_clipped_actions"] for r in runs)),
    }
    summary["score"] = score(summary)
    return {"summary": summary, "onset": onset, "per_speed": per_speed}


def score(summary: dict) -> dict:
    """The leaderboard's scoring rule (protocol.md): rank by worst-case LCO-free speed, then power."""
    free = summary["lco_free_max_worst_m_s"]["mean"]
    pf = summary["friction_power_guidance_w"]["mean"]
    return {"lco_free_worst_m_s": free, "friction_power_guidance_w": pf}


def target_check(ctrl: dict, nominal: dict) -> dict:
    """The issue's target against the nominal sheet: onset (δ0 = 1°, e = 0.2°) ≥ +15 %, P_f ≤ −80 %."""
    on, on_n = ctrl["onset_ref_m_s"]["mean"], nominal["onset_ref_m_s"]["mean"]
    pf, pf_n = ctrl["friction_power_guidance_w"]["mean"], nominal["friction_power_guidance_w"]["mean"]
    pr, pr_n = ctrl["friction_power_release_w"]["mean"], nominal["friction_power_release_w"]["mean"]
    gain = on / on_n - 1.0 if on and on_n else None
    cut = 1.0 - pf / pf_n if pf is not None and pf_n else None
    cut_rel = 1.0 - pr / pr_n if pr is not None and pr_n else None
    return {
        "onset_gain": gain,
        "friction_power_cut_guidance": cut,
        "friction_power_cut_release": cut_rel,
        "onset_lower_bound": bool(ctrl.get("no_onset_within_protocol_ref")),
        "met": bool(
            gain is not None
            and cut is not None
            and gain >= 0.15
            and cut >= 0.8
            and (cut_rel is None or cut_rel >= 0.8)
        ),
    }


# ----------------------------------------------------------------------------- baselines
def paper_variant(**factors: float) -> dict:
    """A LuGre design: Table 3 with some parameters multiplied (the paper's ×0.1 / ×10 study)."""
    from flutter_env.model.friction import LUGRE_NAMES, LuGreParams

    base = LuGreParams()
    return {k: getattr(base, k) * factors.get(k, 1.0) for k in LUGRE_NAMES}


def _load_yaml(name: str) -> dict:
    import yaml

    path = DATA_DIR / name
    return yaml.safe_load(path.read_text()) if path.exists() else {}


def baseline_controllers(names: Sequence[str] | str = "all") -> list[Controller]:
    """The passive and classical baselines by name (see :data:`BASELINES`)."""
    if isinstance(names, str):
        names = list(BASELINES) if names == "all" else [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in names if n not in BASELINES]
    if unknown:
        raise ValueError(f"unknown baseline(s) {unknown}; choose from {', '.join(BASELINES)}")
    return [BASELINES[n]() for n in names]


def _best_fc() -> Controller:
    data = _load_yaml("passive_fc.yaml")
    f = float(data.get("best_fc_factor", 1.0))
    return ZeroAction(paper_variant(Fc=f), name="pid+best-Fc")


def _fin_rate(design: str = "light") -> Controller:
    g = _load_yaml("classical_gains.yaml").get("fin_rate", {})
    return FinRateFeedback(
        float(g.get("gain_v_per_rad_s", 5.0)),
        design=design,
        max_voltage=float(g.get("max_voltage", 10.0)),
        name=f"fin-rate+{design}",
    )


def _lqg(design: str = "light") -> Controller:
    g = _load_yaml("classical_gains.yaml").get("lqg", {})
    return LQGAugment(
        g.get("weights"),
        design=design,
        max_voltage=float(g.get("max_voltage", 10.0)),
        speed_step=float(g.get("speed_step_m_s", 5.0)),
        name=f"lqg+{design}",
    )


BASELINES: dict[str, Any] = {
    "pid+none": lambda: ZeroAction("none"),
    "pid+nominal": lambda: ZeroAction("nominal"),
    "pid+light": lambda: ZeroAction("light"),
    "pid+sigma1x10": lambda: ZeroAction(paper_variant(sigma1=10.0), name="pid+sigma1x10"),
    "pid+Fcx0.1": lambda: ZeroAction(paper_variant(Fc=0.1), name="pid+Fcx0.1"),
    "pid+Fcx10": lambda: ZeroAction(paper_variant(Fc=10.0), name="pid+Fcx10"),
    "pid+sigma0x0.1": lambda: ZeroAction(paper_variant(sigma0=0.1), name="pid+sigma0x0.1"),
    "pid+best-Fc": _best_fc,
    "fin-rate+light": lambda: _fin_rate("light"),
    "lqg+light": lambda: _lqg("light"),
}


# ----------------------------------------------------------------------------- evaluation
def evaluate_controller(controller: Controller, protocol: Protocol, keep_rollout: bool = False) -> dict:
    """All runs of the protocol for one controller: per-run metrics and the aggregate."""
    rel = rollout(controller, release_cases(protocol), protocol)
    gui = rollout(controller, guidance_cases(protocol), protocol, guidance=True)
    runs = run_metrics(rel, protocol) + run_metrics(gui, protocol)
    res = {
        "controller": controller.describe(),
        **summarize_controller(runs, protocol),
        "runs": runs,
        "wall_s": rel.wall_s + gui.wall_s,
    }
    if keep_rollout:
        res["_rollout"] = rel
    return res


def evaluate(
    controllers: Sequence[Controller],
    protocol: Protocol | None = None,
    out_dir: str | Path | None = None,
    plots: bool = True,
    progress: bool = True,
    command: str | None = None,
) -> dict:
    """Evaluate every controller; write results.json, results.md and plots into ``out_dir``."""
    protocol = protocol or Protocol()
    results: dict[str, Any] = {
        "protocol_version": protocol.version,
        "protocol": protocol.to_dict(),
        "command": command,
        "controllers": {},
    }
    rollouts = {}
    it = controllers
    if progress:
        from tqdm import tqdm

        it = tqdm(controllers, desc="evaluate", unit="controller", file=sys.stderr)
    for c in it:
        if c.name in results["controllers"]:
            raise ValueError(f"two controllers are named {c.name!r}")
        r = evaluate_controller(c, protocol, keep_rollout=plots)
        rollouts[c.name] = r.pop("_rollout", None)
        results["controllers"][c.name] = r
    nominal = results["controllers"].get("pid+nominal")
    if nominal is not None:
        for r in results["controllers"].values():
            r["target_vs_nominal"] = target_check(r["summary"], nominal["summary"])
    results["table_markdown"] = markdown_table(results)
    if out_dir is not None:
        write_outputs(results, Path(out_dir), rollouts if plots else None)
    return results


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
        try:
            paths += make_plots(results, rollouts, out)
        except ImportError:
            print("matplotlib missing: no plots", file=sys.stderr)
    return paths


def make_plots(results: dict, rollouts: dict, out: Path) -> list[Path]:
    """A/e versus speed, friction power versus onset speed, example time histories."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flutter_env.io import atomic_path

    prot = results["protocol"]
    ctrls = results["controllers"]
    paths = []
    cmap = plt.get_cmap("tab20")
    style = {n: {"color": cmap(k % 20), "ls": "-" if k < 10 else "--"} for k, n in enumerate(ctrls)}
    # 1. A/e versus speed (reference condition)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    cap = 8.0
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
    with atomic_path(out / "amplitude_vs_speed.png") as tmp:
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    paths.append(out / "amplitude_vs_speed.png")
    # 2. trade-off: friction power versus onset speed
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
    with atomic_path(out / "tradeoff_power_vs_onset.png") as tmp:
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    paths.append(out / "tradeoff_power_vs_onset.png")
    # 3. example time histories (the RL policies and the key baselines when there are many)
    ex = [tuple(x) for x in prot["examples"]]
    key = ("pid+none", "pid+nominal", "pid+light", "pid+sigma1x10", "lqg+light")
    shown = [n for n in rollouts if len(rollouts) <= 6 or n in key or n.startswith("rl")]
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
    with atomic_path(out / "time_histories.png") as tmp:
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    paths.append(out / "time_histories.png")
    return paths


# ----------------------------------------------------------------------------- CLI
def add_arguments(p: argparse.ArgumentParser) -> None:
    """The evaluate command's options."""
    p.add_argument(
        "--baselines",
        default="all",
        help=f"comma-separated baselines, 'all' or 'none' (choices: {', '.join(BASELINES)})",
    )
    p.add_argument(
        "--run",
        action="append",
        default=[],
        metavar="DIR",
        help="a train.py run folder to evaluate (repeatable)",
    )
    p.add_argument("--which", choices=("best", "final"), default="best", help="model of a run folder")
    p.add_argument("--out", default="out/eval", help="output folder (default out/eval)")
    p.add_argument(
        "--reduced", action="store_true", help="small protocol for quick checks (not for reporting)"
    )
    p.add_argument("--seeds", default=None, help="override the seeds, e.g. 0,1 (reported in the JSON)")
    p.add_argument("--no-plots", action="store_true", help="skip the plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--allow-pickle", action="store_true",
                   help="let run folders without pickle-free files load their pickles (runs code from "
                        "them: only for folders you trust; see agents/runfiles.py)")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``evaluate`` on an argparse subparsers object; dispatch with :func:`run`."""
    p = subparsers.add_parser(
        "evaluate", help="benchmark controllers and friction designs (agents/protocol.md)"
    )
    add_arguments(p)
    p.set_defaults(func=run)
    return p


def controllers_from_args(args) -> list[Controller]:
    ctrls: list[Controller] = []
    if args.baselines and args.baselines != "none":
        ctrls += baseline_controllers(args.baselines)
    for run_dir in args.run:
        ctrls.append(load_run(run_dir, which=args.which, allow_pickle=args.allow_pickle))
    return ctrls


def run(args) -> int:
    """Execute parsed ``evaluate`` arguments; exit code."""
    from flutter_env.io import check_writable

    protocol = reduced_protocol() if args.reduced else Protocol()
    try:
        if args.seeds:
            seeds = tuple(int(s) for s in args.seeds.split(","))
            if min(seeds) < 0:
                raise ValueError
            protocol = replace(protocol, seeds=seeds)
    except ValueError:
        print(f"evaluate: error: --seeds must be a comma list of integers >= 0 (got {args.seeds!r})",
              file=sys.stderr)
        return 2
    try:
        check_writable(args.out, folder=True)
        ctrls = controllers_from_args(args)
    except (ValueError, OSError) as exc:
        print(f"evaluate: error: {exc}", file=sys.stderr)
        return 2
    if not ctrls:
        print("evaluate: error: nothing to evaluate (give --baselines and/or --run)", file=sys.stderr)
        return 2
    cmd = getattr(args, "command_line", None) or "flutter-env evaluate " + " ".join(sys.argv[2:])
    try:
        res = evaluate(
            ctrls, protocol, out_dir=args.out, plots=not args.no_plots, progress=not args.quiet, command=cmd
        )
    except OSError as exc:
        print(f"evaluate: error: {exc}", file=sys.stderr)
        return 2
    print(res["table_markdown"])
    print(f"results: {Path(args.out) / 'results.json'}")
    return 0


def main(argv: list[str] | None = None, prog: str = "python -m agents.evaluate") -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    add_arguments(ap)
    args = ap.parse_args(argv)
    args.command_line = f"{prog} " + " ".join(argv if argv is not None else sys.argv[1:])
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
