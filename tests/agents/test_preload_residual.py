"""The linear friction charge of the score-aligned reward and the preload-only residual (issue 14)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import train  # noqa: E402
from agents.benchmark.baselines_v2 import BASELINES_V2  # noqa: E402
from agents.benchmark.protocol_v2 import reduced_protocol_v2  # noqa: E402
from agents.benchmark.rollout_v2 import rollout_v2  # noqa: E402
from agents.controllers import Controller  # noqa: E402
from agents.residual import Residual, ResidualPolicy, residual_settings  # noqa: E402
from agents.wrappers import base_vec_env, wrap_training_env  # noqa: E402
from flutter_env.envs.rewards import ScoreAlignedWeights, linear_friction_charge  # noqa: E402

V1 = "flutter_env/FinFlutter-Benchmark-v1"
SEMI = "flutter_env/FinFlutter-SemiActive-v1"
PRELOAD_ONLY = {"base": "lqg+latched-sheet", "channels": [1], "scale": [2.0]}


def _episode_charge(powers, n_steps, diverge_at=None, w=None):
    """The summed charge and terms of one env's episode fed step by step (diverging at ``diverge_at``)."""
    w = w or ScoreAlignedWeights(friction_linear=2.0, friction_linear_ref_w=0.5)
    s, total, last = np.zeros(1), 0.0, None
    for k, p in enumerate(powers, start=1):
        charge, last, s = linear_friction_charge(np.array([p]), s, np.array([k]), n_steps,
                                                 np.array([k == diverge_at]), w)
        total += float(charge[0])
    return total, last


def test_linear_charge_of_a_constant_power_run_is_its_energy_in_closed_form():
    total, last = _episode_charge([0.3] * 1000, 1000)
    assert total == pytest.approx(2.0 * 1000 * 0.3 / 0.5, rel=1e-12)  # w · n · P / P_ref
    assert last["friction_linear"][0] == pytest.approx(0.6) and last["friction_terminal"][0] == 0.0


def test_a_divergence_is_charged_the_rest_of_the_episode_at_its_mean_power():
    powers = [0.1] * 150 + [0.5] * 49 + [4.0]  # diverges on step 200 (its power counted, as protocol v2 does)
    total, last = _episode_charge(powers, 1000, diverge_at=200)
    mean = sum(powers) / 200
    assert last["friction_terminal"][0] == pytest.approx(800 * mean / 0.5, rel=1e-12)
    assert total == pytest.approx(2.0 * 1000 * mean / 0.5, rel=1e-12)  # the run's mean power × the episode
    # a constant-power run charges the same whether it diverges or runs to the end
    assert _episode_charge([0.3] * 10, 1000, diverge_at=10)[0] == pytest.approx(_episode_charge([0.3] * 1000,
                                                                                                1000)[0])


def test_linear_charge_is_off_by_default_and_counts_nan_as_zero():
    w = ScoreAlignedWeights()
    charge, terms, s = linear_friction_charge(np.array([0.2, np.nan]), np.array([0.1, 0.3]), np.array([2, 2]),
                                              1000, np.array([False, True]), w)
    assert np.array_equal(charge, [0.0, 0.0])
    assert s == pytest.approx([0.3, 0.3])
    assert terms["friction_terminal"][1] == pytest.approx(998 * 0.15 / 0.25)


def test_the_wrapper_charges_a_diverging_env_its_rest_at_the_protocols_mean():
    venv = base_vec_env(V1, 2, {"randomize": {}, "freeplay_deg": 0.2, "guidance": "hold"})
    venv.seed(0)
    venv, _ = wrap_training_env(venv, {"aligned_reward": {"friction_linear": 1.0}}, seed=0, training=True)
    venv.venv.set_options([{"speed": 620.0}, {"speed": 1100.0}])  # PID alone: at rest / diverges at once
    venv.reset()
    n, powers, lin, k = venv.core.cfg.n_steps, [], [], 0
    while k < 200:
        k += 1
        venv.step_async(np.zeros((2, 1), np.float32))
        _, r, done, infos = venv.step_wait()
        powers.append(infos[1]["friction_power_w"])
        terms = infos[1]["aligned_terms"]
        lin.append(terms["friction_linear"] + terms["friction_terminal"])
        assert float(r[1]) == pytest.approx(infos[1]["reward_aligned"], rel=1e-6)
        if done[1]:
            break
    assert done[1] and not infos[1]["TimeLimit.truncated"] and k < 100
    mean = float(np.mean(powers))
    assert terms["friction_terminal"] == pytest.approx((n - k) * mean / 0.25, rel=1e-9)
    assert sum(lin) == pytest.approx(n * mean / 0.25, rel=1e-9)
    assert float(r[1]) == pytest.approx(-lin[-1], rel=1e-6)  # the bounded part forfeits the diverging step
    assert venv.steps[1] == 0 and venv.power_sum[1] == 0.0  # the next episode starts afresh


class _Const(Controller):
    """A stand-in trained policy: a constant action with ``n`` columns."""

    def __init__(self, value: float, n: int):
        self.value, self.n, self.design, self.env_overrides, self.name = value, n, "nominal", {}, "const"

    def act(self, obs):
        return np.full((obs.shape[0], self.n), self.value)


CASES = [{"kind": kind, "speed": v, "delta0_deg": 1.0 if kind == "release" else 0.0, "freeplay_deg": 0.2,
          "guidance": g, "factors": {}, "condition": "", "seed_index": 0, "seed": 11 + k}
         for k, (kind, v, g) in enumerate([("release", 700.0, "hold"), ("guidance", 850.0, "steps"),
                                           ("release", 1050.0, "hold")])]


def test_a_zero_preload_only_residual_is_the_lqg_with_the_latched_sheet_bit_for_bit():
    p = reduced_protocol_v2()
    ref = rollout_v2(BASELINES_V2["lqg+latched-sheet"](), CASES, p)
    res = rollout_v2(ResidualPolicy(_Const(0.0, 1), PRELOAD_ONLY), CASES, p)
    for field in ("delta_deg", "electrical_power_w", "friction_power_w", "preload_ratio"):
        assert np.array_equal(getattr(ref, field), getattr(res, field)), field


def test_the_preload_only_policy_moves_the_preload_and_leaves_the_lqg_voltage():
    r = Residual({**PRELOAD_ONLY, "base": "pid+latched-sheet"})  # the arithmetic alone (no filter to tell)
    assert (r.n_actions, r.n_policy_actions) == (2, 1)
    a_base = np.array([[0.3, -1.0], [-0.7, 1.0]])
    a = r.finish(a_base, np.array([[0.5], [0.5]]))
    assert np.array_equal(a[:, 0], a_base[:, 0])
    assert np.array_equal(a[:, 1], [0.0, 1.0])  # -1 + 2·0.5, and +1 + 1 clipped to +1
    both = Residual({"base": "lqg+latched-sheet", "scale": [0.25, 2.0]})  # the default: every channel
    assert both.channels == [0, 1] and both.n_policy_actions == 2


@pytest.mark.parametrize("channels, msg", [([1, 1], "distinct"), ([True], "distinct"), ([2], "0..1"),
                                            ([], "distinct")])
def test_bad_channels_are_refused_naming_the_key(channels, msg):
    with pytest.raises(ValueError, match=rf"wrappers\.residual\.channels.*{msg}"):
        Residual({"base": "lqg+latched-sheet", "channels": channels, "scale": [2.0]})


def test_scale_must_match_the_channels():
    with pytest.raises(ValueError, match=r"scale needs 1 or 1 values"):
        Residual({**PRELOAD_ONLY, "scale": [0.25, 2.0]})
    assert residual_settings({"base": "lqg+light"})["channels"] is None


def test_preload_only_run_trains_with_a_1d_action_loads_and_scores(tmp_path):
    import json

    from agents.controllers import load_run

    run = tmp_path / "run"
    fast = ["--n-envs", "4", "--no-progress-bar", "--set", "env_kwargs.episode_duration=0.05",
            "--set", "eval.freq_steps=128", "--set", "eval.n_episodes=2",
            "--set", "checkpoint.freq_steps=128",
            "--set", "hyperparams.n_steps=32", "--set", "hyperparams.batch_size=64",
            "--set", "hyperparams.n_epochs=1", "--eval-protocol", "v2-reduced"]
    assert train.main(["--config", "configs/ppo_preload_semi_active_v1.yaml", *fast,
                       "--total-timesteps", "256", "--run-dir", str(run)]) == 0
    ctrl = load_run(run)
    assert isinstance(ctrl, ResidualPolicy) and ctrl.n_actions == 2 and ctrl.policy.n_actions == 1
    (r,) = json.loads((run / "eval_v2" / "results_v2.json").read_text())["controllers"].values()
    assert r["env_id"].endswith("SemiActive-v1")
