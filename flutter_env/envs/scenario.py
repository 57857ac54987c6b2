"""One episode's scenario: what the randomisation drew, resolved into physical values.

Shared by the single and the batched environments so that both draw the same
scenario from the same generator state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flutter_env.envs.config import FinFlutterConfig
from flutter_env.envs.designs import friction_design
from flutter_env.envs.guidance import command_profile
from flutter_env.envs.randomization import NAMES, check_value, draw_order, parse_spec
from flutter_env.errors import ParameterError
from flutter_env.model.friction import LUGRE_NAMES, TABLE4_RANGES, LuGreParams

PINNABLE = ("speed", "delta0_deg", "freeplay_deg", "sensor_noise_deg", "guidance", "friction",
            *LUGRE_NAMES)


@dataclass(frozen=True)
class Scenario:
    """Resolved episode settings (SI units unless the name says otherwise)."""

    speed: float
    delta0: float
    freeplay: float
    friction: dict  # sigma0..Vs and enabled, for the fast integrator
    guidance: str
    noise: float
    command: np.ndarray  # δ_cmd per control step [rad]

    def to_info(self) -> dict:
        """The reset info's ``scenario``: speed [m/s], δ0 and e [deg], guidance, the friction sheet."""
        return {k: v[0] for k, v in info_columns([self]).items()}


def info_columns(scenarios: list[Scenario]) -> dict[str, list]:
    """:meth:`Scenario.to_info` of each scenario, by key (the batched env's reset info)."""
    fr = [s.friction for s in scenarios]
    return {"speed_m_s": [s.speed for s in scenarios],
            "delta0_deg": [math.degrees(s.delta0) for s in scenarios],
            "freeplay_deg": [math.degrees(s.freeplay) for s in scenarios],
            "guidance": [s.guidance for s in scenarios],
            "friction_enabled": [bool(f["enabled"]) for f in fr],
            **{k: [f[k] for f in fr] for k in LUGRE_NAMES}}


def check_options(options) -> dict:
    """Validated ``reset(options=...)``: None or a mapping of :data:`PINNABLE` names to valid values."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ParameterError(f"reset options must be a mapping or None (got {type(options).__name__})")
    unknown = set(options) - set(PINNABLE)
    if unknown:
        raise ParameterError(f"reset options must be among {PINNABLE} (got {sorted(unknown)})")
    return {k: (check_value(k, v, "reset option") if k in NAMES else v) for k, v in options.items()}


def draw_scenario(cfg: FinFlutterConfig, rng: np.random.Generator, base_friction: LuGreParams,
                  options: dict | None = None) -> Scenario:
    """Draw a scenario: config values, randomised by ``cfg.randomize``, pinned by ``options``."""
    return ScenarioDrawer(cfg, base_friction).draw(rng, options)


def drawer_for(drawer: ScenarioDrawer | None, cfg: FinFlutterConfig,
               base_friction: LuGreParams) -> ScenarioDrawer:
    """``drawer`` if it was made for this very ``cfg`` and base friction, else a new one.

    (A config is frozen but may be replaced on a live env, e.g. by a speed curriculum.)
    """
    if drawer is not None and drawer.cfg is cfg and drawer.base is base_friction:
        return drawer
    return ScenarioDrawer(cfg, base_friction)


class ScenarioDrawer:
    """:func:`draw_scenario` of one config and base friction; what needs neither draw nor options, done once.

    The randomisation spec is parsed here, and the friction values of the config's design
    without factors are kept after their first use: the same values, checks and generator
    draws, in the same order, as :func:`draw_scenario`. ``draw(rng, options, checked=True)``
    skips validating options that already went through :func:`check_options`.
    """

    def __init__(self, cfg: FinFlutterConfig, base_friction: LuGreParams):
        self.cfg, self.base = cfg, base_friction
        self.spec = parse_spec(cfg.randomize)
        self._draws = [(d.name, d, d.name in LUGRE_NAMES) for d in draw_order(self.spec)]
        self._plain_friction: dict | None = None  # the config's design, no factors (filled on first use)

    def _friction(self, design, factors: dict) -> dict:
        """The friction dict of ``design`` with LuGre ``factors`` (Table 4's range checked)."""
        plain = not factors and design is self.cfg.friction
        if plain and self._plain_friction is not None:
            return dict(self._plain_friction)
        fr = friction_design(design, self.base)
        fdict = {"enabled": bool(fr.enabled), "model": fr.model}
        for k in LUGRE_NAMES:
            v = getattr(fr, k) * float(factors.get(k, 1.0))
            lo, hi = TABLE4_RANGES[k]
            if fr.enabled and not lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9):
                raise ParameterError(f"friction {k} = {v:g} is outside Table 4's range [{lo:g}, {hi:g}]")
            fdict[k] = v
        if plain:
            self._plain_friction = dict(fdict)
        return fdict

    def draw(self, rng: np.random.Generator, options: dict | None = None, checked: bool = False) -> Scenario:
        """One scenario from ``rng`` (see :func:`draw_scenario`)."""
        cfg = self.cfg
        vals = {"speed": cfg.speed, "delta0_deg": cfg.delta0_deg, "freeplay_deg": cfg.freeplay_deg,
                "sensor_noise_deg": cfg.sensor_noise_deg, "guidance": cfg.guidance}
        factors = {}
        for name, dist, lugre in self._draws:
            (factors if lugre else vals)[name] = dist.sample(rng)
        opts = dict(options or {}) if checked else check_options(options)
        design = cfg.friction
        if opts:
            design = opts.pop("friction", design)
            for k in LUGRE_NAMES:
                if k in opts:
                    factors[k] = float(opts.pop(k))
            vals.update(opts)
        fdict = self._friction(design, factors)
        if vals["guidance"] not in ("hold", "steps", "sines"):
            raise ParameterError(f"guidance must be hold, steps or sines (got {vals['guidance']!r})")
        speed = float(vals["speed"])
        if not (math.isfinite(speed) and speed >= 0):
            raise ParameterError(f"speed must be >= 0 m/s (got {speed!r})")
        d0 = float(vals["delta0_deg"])
        if not abs(d0) < cfg.delta_limit_deg:
            raise ParameterError(f"delta0_deg must be in (-{cfg.delta_limit_deg:g}, {cfg.delta_limit_deg:g})")
        e = float(vals["freeplay_deg"])
        if not 0 <= e <= 10:
            raise ParameterError(f"freeplay_deg must be in [0, 10] (got {e!r})")
        cmd = command_profile(vals["guidance"], cfg.n_steps, cfg.control_dt,
                              math.radians(cfg.guidance_amplitude_deg), rng)
        return Scenario(speed=speed, delta0=math.radians(d0), freeplay=math.radians(e), friction=fdict,
                        guidance=vals["guidance"], noise=math.radians(float(vals["sensor_noise_deg"])),
                        command=cmd)
