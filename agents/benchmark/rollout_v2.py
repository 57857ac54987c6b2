"""Protocol v2's rollout: one batch of every case, what a controller may know, the rate noise.

Differences from v1's :mod:`agents.benchmark.rollout`:

* **what a controller may set** (:data:`V2_CONTROLLER_FIELDS`): observation and action
  conventions only. ``params`` (the physics), ``full_state_obs`` (hidden state) and every
  scenario field are refused with :class:`ProtocolViolation` unless equal to the protocol's
  own value (:func:`check_controller`);
* **what it is told** (:class:`~agents.controllers.EnvInfo`): the batch size, the public
  config (scenario fields at the id's defaults, not the runs') and the nominal model; no
  scenarios (``EnvInfo.scenarios`` is empty: no true e, δ0 or friction);
* **noise on the rates**: white noise of ``rate_noise_deg_s`` on the sensor and fin rates of
  every observation frame (the env adds ``sensor_noise_deg`` to the angles), each case's
  draws from its own seed, a frame keeps its noise while it stays in the stack;
* the semi-active sheet (:mod:`flutter_env.envs.semi_active`) for controllers with
  ``n_actions = 2``; the constraint signals (time at the voltage and current limits,
  current, fin rate) and the preload actuator's power are recorded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from agents.benchmark.protocol_v2 import ProtocolV2
from agents.controllers import Controller, EnvInfo

#: Env config fields a controller may set under protocol v2 (observation / action conventions).
V2_CONTROLLER_FIELDS = (
    "action_mode",
    "max_voltage",
    "max_offset_deg",
    "frame_stack",
    "obs_angle_deg",
    "obs_clip",
    "speed_max",
)
CASE_OPTIONS = ("speed", "delta0_deg", "freeplay_deg", "guidance")  # case keys that pin the scenario


class ProtocolViolation(ValueError):
    """A controller asks for something protocol v2 does not allow."""


def _base_config(protocol: ProtocolV2, controller: Controller) -> tuple[str, dict]:
    from flutter_env.envs import env_settings

    semi = int(getattr(controller, "n_actions", 1)) == 2
    env_id = protocol.env_id_semi_active if semi else protocol.env_id
    return env_id, env_settings(env_id)


def check_controller(controller: Controller, protocol: ProtocolV2) -> None:
    """Refuse a controller whose ``env_overrides`` change more than :data:`V2_CONTROLLER_FIELDS`."""
    from flutter_env.envs.config import FinFlutterConfig

    n_act = int(getattr(controller, "n_actions", 1))
    if n_act not in (1, 2):
        raise ProtocolViolation(
            f"controller {controller.name!r}: n_actions must be 1 (voltage) or 2 "
            f"(voltage, preload) (got {n_act})"
        )
    _, base = _base_config(protocol, controller)
    defaults = FinFlutterConfig()
    bad = sorted(
        k
        for k, v in dict(controller.env_overrides).items()
        if k not in V2_CONTROLLER_FIELDS and v != base.get(k, getattr(defaults, k, object()))
    )
    if bad:
        raise ProtocolViolation(
            f"controller {controller.name!r} may not override {bad} under protocol "
            f"{protocol.version} (allowed: {', '.join(V2_CONTROLLER_FIELDS)})"
        )


def env_config_v2(protocol: ProtocolV2, controller: Controller):
    """The env config a controller runs under (its allowed overrides and its sheet)."""
    from flutter_env.envs import scenario_config

    check_controller(controller, protocol)
    env_id, _ = _base_config(protocol, controller)
    allowed = {k: v for k, v in controller.env_overrides.items() if k in V2_CONTROLLER_FIELDS}
    return env_id, scenario_config(
        env_id,
        **allowed,
        friction=controller.design,
        randomize={},
        episode_duration=protocol.duration,
        sensor_noise_deg=protocol.sensor_noise_deg,
        guidance="hold",
        guidance_amplitude_deg=protocol.guidance_amplitude_deg,
        clip_actions=False,
    )


@dataclass
class RolloutV2:
    """Recorded batch (``T`` control steps × ``N`` runs); powers 0 after termination."""

    cases: list[dict]
    t: np.ndarray  # (T,) [s]
    delta_deg: np.ndarray  # (T, N) fin angle
    command_deg: np.ndarray  # (T, N) guidance command
    friction_power_w: np.ndarray  # (T, N)
    electrical_power_w: np.ndarray  # (T, N) u_m·i of the motor
    preload_power_w: np.ndarray  # (T, N) preload actuator supply power (0 without it)
    preload_ratio: np.ndarray  # (T, N) N/N_nom (1 without a semi-active sheet)
    at_voltage_limit: np.ndarray  # (T, N) bool: drive clipped at ±u_max
    at_current_limit: np.ndarray  # (T, N) bool: drive clipped at the current limit
    current_a: np.ndarray  # (T, N) motor current
    fin_rate_deg_s: np.ndarray  # (T, N)
    alive: np.ndarray  # (T, N) bool
    terminated: np.ndarray  # (N,)
    n_clipped: np.ndarray  # (N,) actions returned outside [-1, 1] (clipped)
    wall_s: float = 0.0
    meta: dict = field(default_factory=dict)


def rate_noise_layout(cfg, rate_noise_deg_s: float) -> tuple[float, list[tuple[int, int, int]]]:
    """(σ in observation units, [(sensor-rate column, fin-rate column, frame age) per frame])."""
    from flutter_env.envs.observation import column, rate_unit

    fs = cfg.frame_stack
    sigma = float(np.radians(rate_noise_deg_s) / rate_unit(cfg.obs_angle_deg))
    return sigma, [(column("sensor_rate", fs, j), column("fin_rate", fs, j), fs - 1 - j) for j in range(fs)]


def add_rate_noise(obs: np.ndarray, sigma: float, cols, draw_at_age, clip: float) -> np.ndarray:
    """``obs`` with ``sigma`` × the unit draws ``draw_at_age(age)`` (``[..., (sensor, fin)]``) added
    to each frame's rate columns (:func:`rate_noise_layout`), clipped to ±``clip`` (float64 copy)."""
    o = np.asarray(obs, np.float64).copy()
    for c_s, c_f, age in cols:
        w = draw_at_age(age)
        o[..., c_s] += sigma * w[..., 0]
        o[..., c_f] += sigma * w[..., 1]
    return np.clip(o, -clip, clip)


def drive_power(system, cfg, X0: np.ndarray, X: np.ndarray, cmd: np.ndarray, action: np.ndarray):
    """The motor drive over one control step from state ``X0`` to ``X`` with the voltage action
    ``action`` and guidance command ``cmd`` [rad]: ``(u_cmd, lo, hi, u_m, p_el)`` — the drive's
    demanded voltage, its current-limited bounds and applied voltage [V] (the clip at the step's
    start: the held inputs of the step) and the electrical power ``u_m·ī`` [W]."""
    from flutter_env.envs.core import action_inputs
    from flutter_env.model.assembly import IN_CMD, IN_UAUG
    from flutter_env.model.motor import voltage_limits

    ix, mo = system.idx, system.params.motor
    c_row, d_row = system.u_cmd_row
    u_aug, cmd_eff = action_inputs(action, cmd, cfg)
    with np.errstate(invalid="ignore", over="ignore"):
        u_cmd = X0[:, : system.layout.n_lin] @ c_row + d_row[IN_CMD] * cmd_eff + d_row[IN_UAUG] * u_aug
        lo, hi = voltage_limits(X0[:, ix["omega0"]], mo.u_max, mo.current_headroom, mo.Ce)
        u_m = np.minimum(np.maximum(u_cmd, lo), hi)
        p_el = u_m * 0.5 * (X0[:, ix["i"]] + X[:, ix["i"]])
    return u_cmd, lo, hi, u_m, p_el


class RateNoise:
    """White noise on the observed rates, one stream per case (``seed``), kept with its frame."""

    def __init__(self, cases: list[dict], n_steps: int, cfg, rate_noise_deg_s: float):
        self.sigma, self.cols = rate_noise_layout(cfg, rate_noise_deg_s)  # σ in obs units
        self.clip = cfg.obs_clip
        self.draws = (
            np.stack(
                [
                    np.random.default_rng([int(c["seed"]), 0x5EED]).standard_normal((n_steps + 1, 2))
                    for c in cases
                ]
            )
            if self.sigma > 0
            else None
        )

    def apply(self, obs: np.ndarray, k: int) -> np.ndarray:
        """Observation ``k`` (0: the reset's) with its rate noise."""
        if self.draws is None:
            return obs
        at_age = lambda age: self.draws[:, max(k - age, 0)]  # noqa: E731
        return add_rate_noise(obs, self.sigma, self.cols, at_age, self.clip)


def _reset_options(cases: list[dict]) -> list[dict]:
    return [
        {**{k: c[k] for k in CASE_OPTIONS}, **{k: float(v) for k, v in c.get("factors", {}).items()}}
        for c in cases
    ]


def rollout_v2(controller: Controller, cases: list[dict], protocol: ProtocolV2) -> RolloutV2:
    """Run ``controller`` on every case in one batch under protocol v2."""
    from gymnasium.vector import AutoresetMode

    t0 = time.perf_counter()
    env_id, cfg = env_config_v2(protocol, controller)
    N, T = len(cases), cfg.n_steps
    semi = int(getattr(controller, "n_actions", 1)) == 2
    if semi:
        from flutter_env.envs.semi_active import SemiActiveVectorEnv as Venv
    else:
        from flutter_env.envs.vector import FinFlutterVectorEnv as Venv
    venv = Venv(N, cfg, autoreset_mode=AutoresetMode.DISABLED)
    obs, _ = venv.reset(seed=[int(c["seed"]) for c in cases], options={"per_env": _reset_options(cases)})
    system = venv.system
    controller.reset(EnvInfo(N, cfg, system, []))  # no scenario truth (module docstring)
    noise = RateNoise(cases, T, cfg, protocol.rate_noise_deg_s)
    obs = noise.apply(obs, 0)
    ix = system.idx
    mo = system.params.motor
    n_act = 2 if semi else 1
    f64 = {k: np.zeros((T, N)) for k in ("delta", "cmd", "pf", "pel", "ppre", "i", "rate")}
    ratio = np.ones((T, N))
    vlim = np.zeros((T, N), bool)
    ilim = np.zeros((T, N), bool)
    alive = np.zeros((T, N), bool)
    done = np.zeros(N, bool)
    n_clipped = np.zeros(N, np.int64)
    for k in range(T):
        a = np.asarray(controller.act(obs), dtype=np.float64)
        if a.shape != (N, n_act):
            raise ProtocolViolation(
                f"{controller.name}: act() must return shape ({N}, {n_act}) (got {a.shape})"
            )
        bad = (~np.isfinite(a) | (np.abs(a) > 1.0)).any(axis=1)
        n_clipped += bad & ~done
        a = np.clip(np.nan_to_num(a, nan=0.0), -1.0, 1.0)
        cmd = venv.command
        X0 = venv.states.copy()
        obs, _r, term, _trunc, info = venv.step(a if semi else a[:, :1])
        obs = noise.apply(obs, k + 1)
        live = ~done
        alive[k] = live
        X = venv.states
        u_cmd, lo, hi, u_m, p_el = drive_power(system, cfg, X0, X, cmd, a[:, 0])
        sup = np.isclose(np.abs(u_m), mo.u_max, rtol=1e-9, atol=0.0)
        vlim[k] = live & sup
        ilim[k] = live & ~sup & ((u_cmd >= hi) | (u_cmd <= lo))
        f64["delta"][k] = np.where(live, info["fin_angle_deg"], f64["delta"][k - 1] if k else 0.0)
        f64["cmd"][k] = np.degrees(cmd)
        f64["pf"][k] = np.where(live, np.nan_to_num(info["friction_power_w"]), 0.0)
        f64["pel"][k] = np.where(live & np.isfinite(p_el), p_el, 0.0)
        f64["i"][k] = np.where(live, np.nan_to_num(X[:, ix["i"]]), 0.0)
        f64["rate"][k] = np.where(live, np.degrees(np.nan_to_num(X[:, ix["delta_dot"]])), 0.0)
        if semi:
            f64["ppre"][k] = np.where(live, info["preload_power_w"], 0.0)
            ratio[k] = info["preload_ratio"]
        done |= term
    venv.close()
    return RolloutV2(
        cases,
        np.arange(1, T + 1) * cfg.control_dt,
        f64["delta"],
        f64["cmd"],
        f64["pf"],
        f64["pel"],
        f64["ppre"],
        ratio,
        vlim,
        ilim,
        f64["i"],
        f64["rate"],
        alive,
        done,
        n_clipped,
        time.perf_counter() - t0,
        {"env_id": env_id, "n_actions": n_act},
    )
