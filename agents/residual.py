"""Residual policies: a learned correction added to a baseline controller's action.

The issue behind it (14): a random residual of up to ±5.6 V on the speed-scheduled LQG
leaves the LQG at its level, so a policy that *adds* to the LQG starts where the LQG is
instead of at the PID's. One :class:`Residual` is used twice, so that training and
evaluation cannot drift apart:

* in training, :class:`agents.wrappers.ResidualVecEnv` runs it around the SB3 env;
* in evaluation, :class:`ResidualPolicy` (a :class:`~agents.controllers.Controller`) runs
  it around the trained SB3 policy; :func:`agents.controllers.load_run` builds it from a
  run's ``config.yaml`` (``wrappers.residual``).

Per control step, for observations ``o`` (``N × n_obs``)::

    a_base   = base.act(o)                               (N, n_act), the baseline's action
    features = [a_base, x̂/x_scale, u_LQR/u_max]          the baseline's Kalman estimate (LQG bases)
    o'       = [o, clip(features, ±obs_clip)]            what the policy observes (|f| < 1e-30 → 0)
    a        = clip(a_base + scale · a_policy, -1, 1)    what the env gets (per action column)

on the policy's ``channels`` (default: every action column); the other columns get
``a_base`` as it is, and the policy has one action per channel. ``channels: [1]`` on a
semi-active base is the **preload-only residual**: the voltage is the base's (the LQG's),
the policy moves only the preload, and a zero policy action is the base bit for bit.

and the base is told ``a`` (:meth:`~agents.controllers.Controller.applied`), so the LQG's
Kalman filter propagates the voltage actually applied, not its own. ``base`` names a
protocol-v2 baseline (:data:`agents.benchmark.baselines_v2.BASELINES_V2`): ``lqg+light`` on
the voltage-only ids, ``lqg+latched-sheet`` (or ``pid+latched-sheet``) on the semi-active
ids, where column 1 is the preload (``-1`` the lightest sheet, ``+1`` the heaviest): a
preload scale of 2 lets the policy take the sheet anywhere from the base's choice.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.controllers import Controller, EnvInfo

#: features smaller than this are observed as 0 (float32 denormals start at 1.2e-38)
TINY = 1e-30
#: the residual section of a run config, with its defaults
RESIDUAL_DEFAULTS: dict = {"base": "lqg+light", "scale": [0.25], "estimate_obs": True, "channels": None}


def residual_settings(section: dict | None) -> dict | None:
    """The run config's ``wrappers.residual`` with defaults and checks (None: no residual)."""
    if not section:
        return None
    from agents.benchmark.baselines_v2 import BASELINES_V2

    s = {**RESIDUAL_DEFAULTS, **section}
    unknown = sorted(set(s) - set(RESIDUAL_DEFAULTS))
    if unknown:
        raise ValueError(f"wrappers.residual: unknown keys {unknown} "
                         f"(allowed: {', '.join(RESIDUAL_DEFAULTS)})")
    if s["base"] not in BASELINES_V2:
        raise ValueError(f"wrappers.residual.base must be one of {', '.join(BASELINES_V2)} "
                         f"(got {s['base']!r})")
    scale = s["scale"] if isinstance(s["scale"], (list, tuple)) else [s["scale"]]
    if not all(isinstance(v, (int, float)) and 0 <= v <= 2 for v in scale):
        raise ValueError("wrappers.residual.scale must be numbers in [0, 2], one per action "
                         f"(got {s['scale']!r})")
    s["scale"] = [float(v) for v in scale]
    s["estimate_obs"] = bool(s["estimate_obs"])
    ch = s["channels"]
    if ch is not None:
        ch = ch if isinstance(ch, (list, tuple)) else [ch]
        if not (ch and all(isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in ch)
                and len(set(ch)) == len(ch)):
            raise ValueError("wrappers.residual.channels must be distinct action columns (0 voltage, "
                             f"1 preload), or null for all (got {s['channels']!r})")
        s["channels"] = sorted(int(c) for c in ch)
    return s


def _estimator(ctrl: Controller):
    """The controller (or the voltage controller it wraps) that has a state estimate, or None."""
    for c in (ctrl, getattr(ctrl, "voltage", None)):
        if c is not None and hasattr(c, "estimate"):
            return c
    return None


class Residual:
    """The baseline, the features it adds to the observation and the action sum (module docstring)."""

    def __init__(self, settings: dict):
        from agents.benchmark.baselines_v2 import BASELINES_V2

        self.settings = residual_settings(settings)
        self.base: Controller = BASELINES_V2[self.settings["base"]]()
        self.n_actions = int(getattr(self.base, "n_actions", 1))
        channels = self.settings["channels"]
        self.channels = list(range(self.n_actions)) if channels is None else channels
        if self.channels[-1] >= self.n_actions:
            raise ValueError(f"wrappers.residual.channels must lie in 0..{self.n_actions - 1} for base "
                             f"{self.settings['base']!r} (got {self.channels})")
        self.n_policy_actions = len(self.channels)
        scale = self.settings["scale"]
        if len(scale) == 1:
            scale = scale * self.n_policy_actions
        if len(scale) != self.n_policy_actions:
            raise ValueError(f"wrappers.residual.scale needs 1 or {self.n_policy_actions} values for base "
                             f"{self.settings['base']!r} and channels {self.channels} (got {len(scale)})")
        self.scale = np.asarray(scale, dtype=np.float64)
        self._est = _estimator(self.base) if self.settings["estimate_obs"] else None

    def n_features(self, n_states: int) -> int:
        """Entries added to the observation (``n_states``: the design model's, 19 on the fin of model v1)."""
        return self.n_actions + (n_states + 1 if self._est is not None else 0)

    def reset(self, env_info: EnvInfo) -> None:
        self.base.reset(env_info)
        self.clip = float(env_info.config.obs_clip)

    def begin(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(policy observation ``o'``, base action) for the env's observations ``obs``."""
        a_base = np.asarray(self.base.act(obs), dtype=np.float64).reshape(obs.shape[0], self.n_actions)
        parts = [a_base] + ([self._est.estimate()] if self._est is not None else [])
        feats = np.clip(np.concatenate(parts, axis=1), -self.clip, self.clip)
        feats[np.abs(feats) < TINY] = 0.0  # float32 denormals (a decayed estimate) slow a CPU network 10×
        return np.concatenate([np.asarray(obs, np.float64), feats], axis=1).astype(np.float32), a_base

    def finish(self, a_base: np.ndarray, a_policy: np.ndarray) -> np.ndarray:
        """The applied action ``clip(a_base + scale·a_policy)`` on the policy's channels, ``a_base`` on the
        others; the base is told it."""
        shape = (a_base.shape[0], self.n_policy_actions)
        a_pol = np.clip(np.nan_to_num(np.asarray(a_policy, np.float64).reshape(shape)), -1.0, 1.0)
        a = a_base.copy()
        a[:, self.channels] = np.clip(a_base[:, self.channels] + self.scale * a_pol, -1.0, 1.0)
        self.base.applied(a)
        return a

    def reset_rows(self, rows: np.ndarray) -> None:
        self.base.reset_rows(rows)


class ResidualPolicy(Controller):
    """A trained residual policy as a controller: ``policy`` (an :class:`~agents.controllers.SB3Policy`
    trained on the residual observation) on top of the run's baseline."""

    def __init__(self, policy: Controller, settings: dict, name: str | None = None):
        self.policy = policy
        self.residual = Residual(settings)
        self.n_actions = self.residual.n_actions
        self.design = policy.design
        self.env_overrides = dict(policy.env_overrides)
        self.name = name or f"{policy.name}(residual on {self.residual.settings['base']})"

    def reset(self, env_info: EnvInfo) -> None:
        super().reset(env_info)
        self.residual.reset(env_info)

    def reset_rows(self, rows: np.ndarray) -> None:
        self.residual.reset_rows(rows)

    def act(self, obs: np.ndarray) -> np.ndarray:
        o, a_base = self.residual.begin(obs)
        return self.residual.finish(a_base, self.policy.act(o))

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "policy": self.policy.describe(), "residual": self.residual.settings,
                "base": self.residual.base.describe()}
