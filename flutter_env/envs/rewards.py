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
:class:`RewardWeights` (config key ``reward``); the terms are :func:`cost_terms` and
:func:`weighted_reward` (compiled, called per env by the environments' step pass,
:mod:`flutter_env.envs.step_pass`).

Shaping (config key ``shaping``, :class:`RewardShaping`; off by default) turns the cost
``c = -reward ≥ 0`` of a step into the training reward of the benchmark task
(``FinFlutter-Benchmark-v0``, what ``train.py`` trains), in the env itself so that every
client (SB3, RL Zoo, CleanRL, RLlib) trains the same objective::

    c'        = c + w_rate·(δ̇_obs/δ̇_ref)²    δ̇_obs the newest observed fin rate, δ̇_ref = 2π·f_ref·δ_rate_ref
    bounded:  r = 1 / (1 + c')  in (0, 1], and 0 on the step that diverges (the episode's
              remaining steps are forfeited: no penalty spike)
    log:      r = -log(1 + c'),  clip: r = -min(c', clip); on divergence both give
              -divergence_step_cost·(n_steps - k + 1) instead (k the steps taken), as if the
              fin sat at the limit to the end

All three keep the order rest < bounded LCO < divergence. The fin-rate term charges fin
*motion*, which unlike the angle term does not prefer a small oscillation about zero to
rest against one side of the freeplay. Two details reproduce the transform ``train.py``
applied before (``reward_shaping`` in its configs, which read SB3's float32 rewards and
observations) bit for bit: ``c`` is rounded to float32 first, and the fin-rate term is
not charged on the step that ends an episode (SB3 returned the next episode's first
observation there, whose fin rate is 0: the fin is released at rest). The env's own
weighted reward stays in ``info["reward_unshaped"]`` (and its terms in ``reward_terms``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from flutter_env.errors import ParameterError, check_nonnegative, check_positive
from flutter_env.model._fields import param

TERMS = ("lco", "friction", "effort", "tracking")
SHAPING_MODES = ("none", "bounded", "log", "clip")


def check_fields(obj, section: str, nonnegative: tuple[str, ...] = (),
                 positive: tuple[str, ...] = ()) -> None:
    """One-line :class:`ParameterError` naming ``section.field`` for a negative / non-positive field."""
    for name in nonnegative:
        check_nonnegative(f"{section}.{name}", getattr(obj, name))
    for name in positive:
        check_positive(f"{section}.{name}", getattr(obj, name))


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
        check_fields(self, "reward",
                     nonnegative=("lco", "friction", "effort", "tracking", "divergence_penalty"),
                     positive=("reference_angle_deg", "reference_angle_min_deg", "reference_power_w"))


def reference_angle(freeplay: float, weights: RewardWeights) -> float:
    """δ_ref [rad] for a freeplay half-width ``freeplay`` [rad] (module docstring)."""
    if freeplay > 0:
        return max(freeplay, math.radians(weights.reference_angle_min_deg))
    return math.radians(weights.reference_angle_deg)


@njit(cache=True)
def cost_terms(delta: float, ys: float, cmd: float, p_f: float, a2: float, ref_angle: float, guidance: bool,
               reference_power_w: float) -> tuple[float, float, float, float]:
    """``(lco, friction, effort, tracking)`` of one env's step (module docstring).

    ``delta``, ``ys``, ``cmd`` [rad] at the step end, ``p_f`` [W] the step's mean friction
    power, ``a2`` the squared action, ``ref_angle`` δ_ref [rad], ``guidance`` whether the
    tracking term is active. Negative friction power is charged as 0 (NaN stays NaN).
    """
    dev = (delta - cmd) / ref_angle
    err = (ys - cmd) / ref_angle
    p_pos = p_f if (p_f >= 0.0 or p_f != p_f) else 0.0
    return dev * dev, p_pos / reference_power_w, a2, (err * err if guidance else 0.0)


@njit(cache=True)
def weighted_reward(lco: float, friction: float, effort: float, tracking: float, w_lco: float,
                    w_friction: float, w_effort: float, w_tracking: float) -> float:
    """``-(w_lco·lco + w_friction·friction + w_effort·effort + w_tracking·tracking)`` (module docstring)."""
    return -(w_lco * lco + w_friction * friction + w_effort * effort + w_tracking * tracking)


@dataclass(frozen=True)
class RewardShaping:
    """The training reward made from the cost of a step (module docstring); ``mode: none`` = off."""

    mode: str = param("none", "-", "none | bounded | log | clip")
    fin_rate_weight: float = param(0.0, "-", "w_rate, weight of the observed fin-rate term")
    fin_rate_ref_deg: float = param(0.2, "deg", "amplitude of the reference fin oscillation")
    fin_rate_ref_hz: float = param(55.0, "Hz", "frequency of the reference fin oscillation")
    clip: float = param(25.0, "-", "largest cost charged per step (mode clip)")
    divergence_step_cost: float = param(0.0, "-", "cost per step left when the fin diverges (log, clip)")

    def __post_init__(self) -> None:
        if self.mode not in SHAPING_MODES:
            raise ParameterError(f"shaping.mode must be one of {SHAPING_MODES} (got {self.mode!r})")
        for name in ("fin_rate_weight", "divergence_step_cost"):
            check_nonnegative(f"shaping.{name}", getattr(self, name))
        for name in ("fin_rate_ref_deg", "fin_rate_ref_hz", "clip"):
            check_positive(f"shaping.{name}", getattr(self, name))

    @property
    def fin_rate_ref(self) -> float:
        """δ̇_ref [rad/s]: the reference oscillation's peak rate."""
        return math.radians(self.fin_rate_ref_deg) * 2 * math.pi * self.fin_rate_ref_hz


def shaped_reward(reward: np.ndarray, fin_rate_obs: np.ndarray, rate_unit: float, terminated: np.ndarray,
                  truncated: np.ndarray, steps_taken: np.ndarray, n_steps: int,
                  shaping: RewardShaping) -> np.ndarray:
    """The shaped reward of one step of ``N`` envs (module docstring).

    ``fin_rate_obs`` is the newest observed fin rate in observation units (the float32
    observation column), ``rate_unit`` [rad/s] one unit of it.
    """
    c = np.maximum(-reward.astype(np.float32).astype(np.float64), 0.0)
    if shaping.fin_rate_weight:
        scale = rate_unit / shaping.fin_rate_ref
        rate = np.where(terminated | truncated, 0.0, np.asarray(fin_rate_obs, np.float64) * scale)
        c = c + shaping.fin_rate_weight * rate**2
    if shaping.mode == "bounded":
        return np.where(terminated, 0.0, 1.0 / (1.0 + c))
    r = -np.log1p(c) if shaping.mode == "log" else -np.minimum(c, shaping.clip)
    return np.where(terminated, -shaping.divergence_step_cost * (n_steps - steps_taken + 1), r)


# ----------------------------------------------------------------------------- score-aligned reward
#: the terms of :func:`score_aligned_reward`, reported one by one in ``info["aligned_terms"]``
SCORE_TERMS = ("oscillation", "friction", "electrical")


@dataclass(frozen=True)
class ScoreAlignedWeights:
    """Weights of the score-aligned reward (:func:`score_aligned_reward`; ``agents/protocol_v2.md``).

    Protocol v2 scores a run by the oscillation left in its last 0.5 s (LCO or divergence
    above an absolute floor of 0.02°) and charges the friction (with the preload drive) and
    electrical power over the whole run; the reward charges the same three things.
    """

    oscillation: float = param(1.0, "-", "weight of the flutter-band oscillation term")
    oscillation_ref_deg: float = param(0.02, "deg", "amplitude whose high-passed square costs 1 (the floor)")
    highpass_hz: float = param(20.0, "Hz", "corner of the first-order high-pass on δ − δ_cmd (guidance and "
                                           "the 21 Hz servo band below, the 55 Hz flutter above)")
    late_start_s: float = param(0.5, "s", "oscillation counts fully from this episode time on")
    early_weight: float = param(0.1, "-", "weight of the oscillation term before late_start_s")
    friction: float = param(1.0, "-", "weight of the friction (+ preload drive) power term")
    friction_ref_w: float = param(0.1, "W", "power that costs 1 (σ1 ×10's service power is 0.36 W)")
    electrical: float = param(0.02, "-", "weight of the motor's electrical power term")
    electrical_ref_w: float = param(1.0, "W", "electrical power that costs 1 (before its weight)")
    friction_linear: float = param(0.0, "-", "weight of the linear friction charge (0: off; "
                                             ":func:`linear_friction_charge`)")
    friction_linear_ref_w: float = param(0.25, "W", "power whose linear charge is 1 per step "
                                                    "(before its weight)")

    def __post_init__(self) -> None:
        check_fields(self, "aligned_reward",
                     nonnegative=("oscillation", "early_weight", "friction", "electrical", "late_start_s",
                                  "friction_linear"),
                     positive=("oscillation_ref_deg", "highpass_hz", "friction_ref_w", "electrical_ref_w",
                               "friction_linear_ref_w"))


def score_aligned_reward(highpassed_deg: np.ndarray, t: np.ndarray, friction_w: np.ndarray,
                         electrical_w: np.ndarray, terminated: np.ndarray,
                         w: ScoreAlignedWeights) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The score-aligned reward of one step of ``N`` envs and its terms (costs ≥ 0)::

        oscillation = w_t · (h / A_ref)²      h: δ − δ_cmd high-passed [deg], w_t = early_weight for
                                              t < late_start_s, else 1
        friction    = (P_f + P_preload) / P_f,ref
        electrical  = |P_el| / P_el,ref
        c = w_osc·oscillation + w_f·friction + w_el·electrical,   r = 1 / (1 + c),  0 on divergence

    (the ``bounded`` form of :class:`RewardShaping`: rest earns 1 per step, a diverged episode
    forfeits its remaining steps).
    """
    wt = np.where(np.asarray(t) < w.late_start_s, w.early_weight, 1.0)
    terms = {
        "oscillation": wt * (np.asarray(highpassed_deg, np.float64) / w.oscillation_ref_deg) ** 2,
        "friction": np.maximum(np.asarray(friction_w, np.float64), 0.0) / w.friction_ref_w,
        "electrical": np.abs(np.asarray(electrical_w, np.float64)) / w.electrical_ref_w,
    }
    c = sum(getattr(w, k) * terms[k] for k in SCORE_TERMS)
    c = np.nan_to_num(c, nan=0.0, posinf=1e12)
    return np.where(terminated, 0.0, 1.0 / (1.0 + c)), terms


#: the terms of :func:`linear_friction_charge`, reported with the others in ``info["aligned_terms"]``
LINEAR_TERMS = ("friction_linear", "friction_terminal")


def linear_friction_charge(power_w: np.ndarray, power_sum_before_w: np.ndarray, steps: np.ndarray,
                           n_steps: int, diverged: np.ndarray,
                           w: ScoreAlignedWeights) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """The linear friction charge of one step of ``N`` envs (subtracted from the bounded reward)::

        friction_linear   = P_k / P_lin,ref                         every live step k (1-based)
        friction_terminal = (n − k) · (S_k / k) / P_lin,ref          on the step k that diverges, else 0
        charge            = w_lin · (friction_linear + friction_terminal)

    ``P_k`` the step's friction + preload drive power [W] (NaN → 0 and signed, as protocol v2 counts it),
    ``S_k = S_{k-1} + P_k`` (``S_{k-1}`` = ``power_sum_before_w``; returned as the third value),
    ``k`` = ``steps`` (this step included), ``n`` the episode's steps. Summed over an episode
    the charge is ``w_lin · n · P̄ / P_lin,ref`` with ``P̄`` the mean power over the live steps,
    diverging or not: protocol v2's accounting (a run's power is its mean over its live
    steps, the diverging step included), where the bounded
    ``1/(1 + c)`` charges a diverging run at most the reward it forfeits.
    """
    # not clipped at 0: protocol v2 averages the signed T_f·δ̇ (the bristles may return stored energy)
    p = np.nan_to_num(np.asarray(power_w, np.float64), nan=0.0, posinf=1e12, neginf=-1e12)
    k = np.maximum(np.asarray(steps, np.float64), 1.0)
    power_sum = np.asarray(power_sum_before_w, np.float64) + p
    mean_so_far = power_sum / k
    rest = np.maximum(float(n_steps) - k, 0.0)
    terms = {"friction_linear": p / w.friction_linear_ref_w,
             "friction_terminal": np.where(diverged, rest * mean_so_far / w.friction_linear_ref_w, 0.0)}
    return w.friction_linear * (terms["friction_linear"] + terms["friction_terminal"]), terms, power_sum
