"""One batched rollout of a controller over protocol cases (the natively batched env)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from agents.benchmark.protocol import Protocol
from agents.controllers import CONTROLLER_FIELDS, Controller, EnvInfo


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


CASE_BOOKKEEPING = ("seed", "kind", "seed_index")  # case keys that are not reset options


def _pinned_reset(venv, cases: list[dict]) -> tuple[np.ndarray, list[dict]]:
    """Reset every sub-env of ``venv`` to its case (seed and pinned scenario): (observations, scenarios).

    Sub-env ``i`` is reset exactly as a single ``FinFlutterEnv.reset(seed=case.seed,
    options=...)`` would (the vector env's per-env reset options).
    """
    per_env = [{k: v for k, v in c.items() if k not in CASE_BOOKKEEPING} for c in cases]
    obs, _ = venv.reset(seed=[int(c["seed"]) for c in cases], options={"per_env": per_env})
    return obs, venv.scenarios


def rollout(controller: Controller, cases: list[dict], protocol: Protocol, guidance: bool = False) -> Rollout:
    """Run ``controller`` on every case in one batch; record what the metrics need."""
    from gymnasium.vector import AutoresetMode

    from flutter_env.envs.core import action_inputs
    from flutter_env.envs.vector import FinFlutterVectorEnv
    from flutter_env.model.assembly import IN_CMD, IN_UAUG
    from flutter_env.model.motor import terminal_voltage

    t0 = time.perf_counter()
    cfg = env_config(protocol, controller, "steps" if guidance else "hold")
    N = len(cases)
    venv = FinFlutterVectorEnv(N, cfg, autoreset_mode=AutoresetMode.DISABLED)
    obs, scen = _pinned_reset(venv, cases)
    system = venv.system
    controller.reset(EnvInfo(N, cfg, system, scen))
    T = cfg.n_steps
    ix = system.idx
    c_row, d_row = system.u_cmd_row
    n_lin = system.layout.n_lin
    mo = system.params.motor
    rec = {k: np.zeros((T, N)) for k in ("delta", "cmd", "act", "pf", "pel")}
    alive = np.zeros((T, N), bool)
    done = np.zeros(N, bool)
    n_clipped = np.zeros(N, np.int64)
    for k in range(T):
        a = np.asarray(controller.act(obs), dtype=np.float64)
        if a.shape != (N, 1):
            raise ValueError(f"{controller.name}: act() must return shape ({N}, 1) (got {a.shape})")
        bad = ~np.isfinite(a[:, 0]) | (np.abs(a[:, 0]) > 1.0)
        n_clipped += bad & ~done
        a = np.clip(np.nan_to_num(a, nan=0.0), -1.0, 1.0)
        cmd = venv.command
        obs, _r, term, _trunc, info = venv.step(a)
        live = ~done
        alive[k] = live
        X = venv.states
        u_aug, cmd_eff = action_inputs(a[:, 0], cmd, cfg)  # the env's own mapping
        with np.errstate(invalid="ignore", over="ignore"):
            u_cmd = X[:, :n_lin] @ c_row + d_row[IN_CMD] * cmd_eff + d_row[IN_UAUG] * u_aug
            u_m = terminal_voltage(np.ascontiguousarray(u_cmd), np.ascontiguousarray(X[:, ix["omega0"]]),
                                   mo.u_max, mo.current_headroom, mo.Ce)  # the drive's clip (motor.py)
            p_el = u_m * X[:, ix["i"]]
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
