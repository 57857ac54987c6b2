"""The protocol-v2 baselines by name, on model v1 (gains from ``agents/data/*_v1.yaml``).

* passive sheets, the PID alone: ``pid+none``, ``pid+light``, ``pid+nominal``, ``pid+heavy``,
  ``pid+sigma1x10`` (Table 3 with σ1 ×10), ``pid+best-Fc`` (Table 3 with the F_c factor of
  ``passive_fc_v1.yaml``);
* ``lqg+light``: the speed-scheduled LQG of ``classical_gains_v1.yaml`` on the light sheet;
* semi-active sheet (nominal sheet, preload ratio 0.1–10, :mod:`agents.semi_active`):
  ``lqg+latched-sheet`` (the LQG plus the latched detector heuristic), ``pid+latched-sheet``,
  ``pid+sheet-schedule`` (preload from the flight speed).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from agents.benchmark.baselines import _load_yaml, paper_variant
from agents.controllers import Controller, LQGAugment, ZeroAction
from agents.semi_active import LatchedSheet, SpeedScheduledSheet


def lqg_v1(design: str | dict = "light", name: str | None = None) -> LQGAugment:
    """The speed-scheduled LQG tuned on model v1 (``classical_gains_v1.yaml``)."""
    g = _load_yaml("classical_gains_v1.yaml").get("lqg", {})
    return LQGAugment(
        g.get("weights"),
        design=design,
        max_voltage=float(g.get("max_voltage", 28.0)),
        speed_step=float(g.get("speed_step_m_s", 5.0)),
        name=name or f"lqg+{design if isinstance(design, str) else 'custom'}",
    )


def _best_fc() -> Controller:
    f = float(_load_yaml("passive_fc_v1.yaml").get("best_fc_factor", 1.0))
    return ZeroAction(paper_variant(Fc=f), name="pid+best-Fc")


BASELINES_V2: dict[str, Any] = {
    "pid+none": lambda: ZeroAction("none"),
    "pid+light": lambda: ZeroAction("light"),
    "pid+nominal": lambda: ZeroAction("nominal"),
    "pid+heavy": lambda: ZeroAction("heavy"),
    "pid+sigma1x10": lambda: ZeroAction(paper_variant(sigma1=10.0), name="pid+sigma1x10"),
    "pid+best-Fc": _best_fc,
    "lqg+light": lambda: lqg_v1("light"),
    "lqg+latched-sheet": lambda: LatchedSheet(lqg_v1("nominal"), name="lqg+latched-sheet"),
    "pid+latched-sheet": lambda: LatchedSheet(None, name="pid+latched-sheet"),
    "pid+sheet-schedule": lambda: SpeedScheduledSheet(name="pid+sheet-schedule"),
}


def kind_of(controller: Controller) -> str:
    """``rl`` | ``semi-active`` | ``passive`` | ``classical`` (the leaderboard's ``kind``)."""
    if type(controller).__name__ in ("SB3Policy", "ResidualPolicy"):
        return "rl"
    if int(getattr(controller, "n_actions", 1)) == 2:
        return "semi-active"
    if type(controller).__name__ == "ZeroAction":
        return "passive"
    return "classical"


def baseline_controllers_v2(names: Sequence[str] | str = "all") -> list[Controller]:
    """The protocol-v2 baselines by name (:data:`BASELINES_V2`; ``all`` for every one)."""
    if isinstance(names, str):
        names = list(BASELINES_V2) if names == "all" else [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in names if n not in BASELINES_V2]
    if unknown:
        raise ValueError(f"unknown baseline(s) {unknown}; choose from {', '.join(BASELINES_V2)}")
    return [BASELINES_V2[n]() for n in names]
