"""The passive (friction sheet + PID) and classical (fin-rate, LQG) baselines by name."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.controllers import Controller, FinRateFeedback, LQGAugment, ZeroAction

DATA_DIR = Path(__file__).resolve().parent.parent / "data"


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
