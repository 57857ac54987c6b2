"""Declarative domain randomisation: a distribution per scenario parameter.

A spec maps a parameter name to a distribution, e.g. (YAML)::

    randomize:
      speed: {dist: uniform, low: 700, high: 950}          # m/s
      delta0_deg: {dist: choice, values: [0.5, 1.0, 2.0]}  # deg
      freeplay_deg: {dist: uniform, low: 0.1, high: 0.5}   # deg
      sigma1: {dist: loguniform, low: 0.1, high: 10}       # factor on the design's σ1
      guidance: {dist: choice, values: [hold, steps, sines]}

Names: ``speed`` [m/s], ``delta0_deg`` [deg], ``freeplay_deg`` [deg],
``sensor_noise_deg`` [deg], ``guidance`` (hold | steps | sines), and the LuGre names
``sigma0 sigma1 sigma2 Fc Fs Vs`` as *factors* on the friction design (the paper's
×0.1 / ×10 study; the scaled value must stay inside Table 4's range).
Distributions: ``uniform`` and ``loguniform`` (``low``, ``high``), ``choice``
(``values``), ``fixed`` (``value``). Every draw uses the environment's seeded
generator, so the same seed gives the same scenarios.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flutter_env.envs.designs import friction_design
from flutter_env.errors import ParameterError
from flutter_env.model.friction import LUGRE_NAMES, TABLE4_RANGES, LuGreParams

NUMERIC = ("speed", "delta0_deg", "freeplay_deg", "sensor_noise_deg", *LUGRE_NAMES)
GUIDANCE = ("hold", "steps", "sines")
NAMES = (*NUMERIC, "guidance")
KINDS = ("uniform", "loguniform", "choice", "fixed")
LIMITS = {"speed": (0.0, 3000.0), "delta0_deg": (-10.0, 10.0), "freeplay_deg": (0.0, 10.0),
          "sensor_noise_deg": (0.0, 1.0), **{k: (1e-3, 1e3) for k in LUGRE_NAMES}}


@dataclass(frozen=True)
class Distribution:
    """One parameter's distribution."""

    name: str
    kind: str
    low: float = 0.0
    high: float = 0.0
    values: tuple = ()

    def bounds(self) -> tuple[float, float]:
        """Smallest and largest value a draw can take (numeric parameters)."""
        if self.kind in ("uniform", "loguniform"):
            return self.low, self.high
        return min(self.values), max(self.values)

    def sample(self, rng: np.random.Generator):
        # ``rng.uniform(lo, hi)`` is ``lo + (hi - lo)·u`` with ``u = rng.random()`` (NumPy's
        # ``random_uniform``): the same value and the same bits consumed, at a third of the
        # call's cost (asserted in tests/envs/test_randomization.py)
        if self.kind == "uniform":
            return self.low + (self.high - self.low) * rng.random()
        if self.kind == "loguniform":
            lo, hi = math.log(self.low), math.log(self.high)
            return math.exp(lo + (hi - lo) * rng.random())
        if self.kind == "choice":
            return self.values[int(rng.integers(len(self.values)))]
        return self.values[0]


def check_value(name: str, v, what: str = "randomize"):
    """``v`` as a valid value of parameter ``name`` (:data:`LIMITS`), or a one-line error."""
    if name == "guidance":
        if v not in GUIDANCE:
            raise ParameterError(f"{what}.guidance values must be among {GUIDANCE} (got {v!r})")
        return v
    try:
        if isinstance(v, bool):
            raise TypeError
        f = float(v)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{what}.{name} values must be numbers (got {v!r})") from None
    lo, hi = LIMITS[name]
    if not (math.isfinite(f) and lo <= f <= hi):
        raise ParameterError(f"{what}.{name} must lie in [{lo:g}, {hi:g}] (got {v!r})")
    return f


def parse_spec(spec: dict | None) -> dict[str, Distribution]:
    """Validate a randomisation spec; one-line ParameterError on any mistake."""
    out: dict[str, Distribution] = {}
    for name, d in (spec or {}).items():
        if name not in NAMES:
            raise ParameterError(f"randomize name must be one of {NAMES} (got {name!r})")
        if not isinstance(d, dict) or d.get("dist") not in KINDS:
            raise ParameterError(f"randomize.{name} must be a mapping with dist in {KINDS}")
        kind = d["dist"]
        if kind in ("uniform", "loguniform"):
            if name == "guidance":
                raise ParameterError("randomize.guidance must use dist: choice or fixed")
            lo, hi = check_value(name, d.get("low")), check_value(name, d.get("high"))
            if not lo <= hi or (kind == "loguniform" and lo <= 0):
                raise ParameterError(f"randomize.{name} needs low <= high (and low > 0 for loguniform)")
            out[name] = Distribution(name, kind, lo, hi)
        elif kind == "choice":
            vals = d.get("values")
            if not isinstance(vals, (list, tuple)) or not vals:
                raise ParameterError(f"randomize.{name}.values must be a non-empty list")
            out[name] = Distribution(name, kind, values=tuple(check_value(name, v) for v in vals))
        else:
            out[name] = Distribution(name, kind, values=(check_value(name, d.get("value")),))
    return out


def check_draws(spec: dict[str, Distribution], design, base_friction: LuGreParams,
                delta_limit_deg: float) -> None:
    """Raise now (at make) if any draw of ``spec`` could give an invalid scenario at a reset.

    Every LuGre factor range times the friction ``design``'s value must stay inside Table 4's
    range, and every release angle inside the divergence limit.
    """
    fr = friction_design(design, base_friction)
    if fr.enabled:
        for k in LUGRE_NAMES:
            f_lo, f_hi = spec[k].bounds() if k in spec else (1.0, 1.0)
            v_lo, v_hi = getattr(fr, k) * f_lo, getattr(fr, k) * f_hi
            lo, hi = TABLE4_RANGES[k]
            if v_lo < lo * (1 - 1e-9) or v_hi > hi * (1 + 1e-9):
                name = design if isinstance(design, str) else "custom"
                raise ParameterError(
                    f"randomize.{k}: friction design '{name}' ({k} = {getattr(fr, k):g}) times factors in "
                    f"[{f_lo:g}, {f_hi:g}] gives [{v_lo:g}, {v_hi:g}], outside Table 4's range "
                    f"[{lo:g}, {hi:g}]; narrow the factor range or choose another design")
    if "delta0_deg" in spec:
        lo, hi = spec["delta0_deg"].bounds()
        if max(abs(lo), abs(hi)) >= delta_limit_deg:
            raise ParameterError(f"randomize.delta0_deg must stay inside (-{delta_limit_deg:g}, "
                                 f"{delta_limit_deg:g}) deg, the divergence limit (got [{lo:g}, {hi:g}])")


def draw_order(spec: dict[str, Distribution]) -> list[Distribution]:
    """The distributions of ``spec`` in the order each reset draws them: sorted by name (reproducible)."""
    return [spec[name] for name in sorted(spec)]
