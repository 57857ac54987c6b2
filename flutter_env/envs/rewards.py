"""Reward terms of the flutter-suppression task, each reported on its own in ``info``.

Per control step of length ``dt`` (all terms are costs ≥ 0, the reward is minus their
weighted sum)::

    lco       = ((δ - δ_cmd) / δ_ref)²                     fin-angle deviation, δ_ref: see below
    friction  = P_f / P_ref,  P_f = mean of T_f·δ̇ over the step [W]   power lost in the sheet
    effort    = a²                                           normalised action (|a| <= 1)
    tracking  = ((y_s - δ_cmd) / δ_ref)²  when a guidance command is active, else 0
    reward    = -(w_lco·lco + w_friction·friction + w_effort·effort + w_tracking·tracking)

and ``-divergence_penalty`` once on termination by divergence. The reference angle is the
freeplay half-width, floored (:func:`reference_angle`)::

    δ_ref = max(e, reference_angle_min_deg)   for e > 0,   δ_ref = reference_angle_deg   for e = 0

The floor (default 0.05°, below every freeplay of the registered envs and configs) keeps the
cost bounded as e → 0⁺: without it a deviation of 0.2° at e = 1e-6° would cost 4·10¹⁰ per step.
 Weights live in
:class:`RewardWeights` (config key ``reward``); the arithmetic is :func:`flutter_env.envs.core.costs`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flutter_env.errors import check_nonnegative, check_positive
from flutter_env.model._fields import param

TERMS = ("lco", "friction", "effort", "tracking")


@dataclass(frozen=True)
class RewardWeights:
    """Weights and normalisations of the reward terms."""

    lco: float = param(1.0, "-", "weight of the fin-angle deviation term")
    friction: float = param(0.1, "-", "weight of the friction-power term")
    effort: float = param(0.01, "-", "weight of the action-effort term")
    tracking: float = param(0.5, "-", "weight of the tracking term (guidance active)")
    divergence_penalty: float = param(100.0, "-", "one-off cost when the fin diverges")
    reference_angle_deg: float = param(0.2, "deg", "δ_ref when the freeplay is 0")
    reference_angle_min_deg: float = param(0.05, "deg", "floor on δ_ref = max(e, floor) when e > 0")
    reference_power_w: float = param(1.0, "W", "P_ref normalising the friction power")

    def __post_init__(self) -> None:
        for name in ("lco", "friction", "effort", "tracking", "divergence_penalty"):
            check_nonnegative(f"reward.{name}", getattr(self, name))
        check_positive("reward.reference_angle_deg", self.reference_angle_deg)
        check_positive("reward.reference_angle_min_deg", self.reference_angle_min_deg)
        check_positive("reward.reference_power_w", self.reference_power_w)


def reference_angle(freeplay: float, weights: RewardWeights) -> float:
    """δ_ref [rad] for a freeplay half-width ``freeplay`` [rad] (module docstring)."""
    if freeplay > 0:
        return max(freeplay, math.radians(weights.reference_angle_min_deg))
    return math.radians(weights.reference_angle_deg)
