"""Env validation at make, reset options, actions, the reward floor (issue 11, items 9 and 10)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import flutter_env.envs  # noqa: F401  (registers the ids)
from flutter_env.envs.config import make_config
from flutter_env.envs.fin_flutter import FinFlutterEnv
from flutter_env.envs.rewards import RewardWeights, reference_angle
from flutter_env.envs.vector import FinFlutterVectorEnv
from flutter_env.errors import ParameterError

RANDOMIZED = "flutter_env/FinFlutter-Randomized-v0"


def test_invalid_draws_fail_at_make_not_at_a_random_reset():
    with pytest.raises(ParameterError, match="outside Table 4's range"):
        gym.make(RANDOMIZED, friction="heavy")
    with pytest.raises(ParameterError, match="outside Table 4's range"):
        FinFlutterVectorEnv(4, config=make_config(friction="heavy", randomize={
            "Fs": {"dist": "loguniform", "low": 0.1, "high": 10.0}}))
    with pytest.raises(ParameterError, match="divergence limit"):
        FinFlutterEnv(delta_limit_deg=1.0, delta0_deg=0.5,
                      randomize={"delta0_deg": {"dist": "choice", "values": [0.5, 2.0]}})
    env = gym.make(RANDOMIZED)  # the registered ranges are valid: every seeded reset works
    for seed in range(40):
        env.reset(seed=seed)


@pytest.mark.parametrize("options", [42, "speed", [("speed", 1)]])
def test_reset_options_must_be_a_mapping(options):
    env = FinFlutterEnv()
    with pytest.raises(ParameterError, match="reset options must be a mapping"):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize(("key", "value"), [("sensor_noise_deg", -1), ("sensor_noise_deg", math.nan),
                                            ("sensor_noise_deg", math.inf), ("speed", 5000),
                                            ("speed", 1e308), ("speed", "fast"), ("freeplay_deg", -0.1),
                                            ("sigma1", 0.0), ("delta0_deg", True)])
def test_reset_option_values_are_checked(key, value):
    env = FinFlutterEnv()
    with pytest.raises(ParameterError, match=f"reset option.{key}"):
        env.reset(seed=0, options={key: value})


@pytest.mark.parametrize("mask", [None, np.zeros(3, bool)])
def test_vector_reset_checks_shared_options_once_for_all_sub_envs(mask):
    venv = FinFlutterVectorEnv(3)
    venv.reset(seed=0)
    with pytest.raises(ParameterError, match="reset option.speed"):  # even when no sub-env is reset
        venv.reset(options={"speed": 5000, "reset_mask": mask})


def test_scenario_drawer_draws_what_draw_scenario_draws():
    """Same values and the same generator state after, pinned options and factors included."""
    from flutter_env.envs.fin_flutter import build_system
    from flutter_env.envs.scenario import ScenarioDrawer, draw_scenario

    cfg = make_config(randomize={"speed": {"dist": "uniform", "low": 600, "high": 1000},
                                 "sigma1": {"dist": "loguniform", "low": 0.5, "high": 2.0},
                                 "guidance": {"dist": "choice", "values": ["hold", "steps", "sines"]}})
    base = build_system(cfg).params.friction
    drawer = ScenarioDrawer(cfg, base)
    for seed, opts in [(0, None), (1, {}), (2, {"speed": 700.0}), (3, {"friction": "nominal", "Fc": 1.5}),
                       (4, {"friction": {"sigma0": 1e4}}), (5, None)]:
        r1, r2 = np.random.default_rng(seed), np.random.default_rng(seed)
        a, b = draw_scenario(cfg, r1, base, opts), drawer.draw(r2, opts)
        assert a.to_info() == b.to_info() and a.friction == b.friction
        assert np.array_equal(a.command, b.command)
        assert r1.random() == r2.random()
    plain = make_config()
    d = ScenarioDrawer(plain, base)
    first, second = d.draw(np.random.default_rng(0)), d.draw(np.random.default_rng(0))
    assert first.friction == second.friction
    assert first.friction is not second.friction  # kept, handed out as copies


def test_a_config_replaced_on_a_live_env_is_drawn_from_at_the_next_reset():
    """(What a speed curriculum does: the drawer made for the old config is not reused.)"""
    from dataclasses import replace

    for env in (FinFlutterVectorEnv(4), FinFlutterEnv()):
        env.reset(seed=0)
        env.cfg = replace(env.cfg, randomize={"speed": {"dist": "uniform", "low": 1200.0, "high": 1300.0}})
        env.reset(seed=1)
        vector = isinstance(env, FinFlutterVectorEnv)
        speeds = [s["speed_m_s"] for s in env.scenarios] if vector else [env.scenario.speed]
        assert all(1200.0 <= v <= 1300.0 for v in speeds)


def test_reset_options_none_and_valid_pins():
    env = FinFlutterEnv()
    env.reset(seed=0, options=None)
    _, info = env.reset(seed=0, options={"speed": 800.0, "sensor_noise_deg": 0.01})
    assert info["scenario"]["speed_m_s"] == 800.0


def test_actions_of_the_wrong_type_or_shape_are_refused():
    env = FinFlutterEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be a number"):
        env.step({"u": 0.0})
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2))
    venv = FinFlutterVectorEnv(4)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(4, 1\)"):
        venv.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="actions must be numbers"):
        venv.step({"u": 0})
    venv.step(np.zeros(4))  # (N,) is fine
    venv.step(np.zeros((4, 1)))


def test_config_speed_is_bounded():
    with pytest.raises(ParameterError, match=r"speed must be in \[0, 3000\]"):
        gym.make("flutter_env/FinFlutter-LightFriction-v0", speed=1e308)


def test_episode_duration_is_bounded():
    with pytest.raises(ParameterError, match=r"episode_duration must be in \(0, 60\]"):
        gym.make("flutter_env/FinFlutter-LightFriction-v0", episode_duration=1e9)


def test_reward_reference_angle_has_a_floor():
    w = RewardWeights()
    tiny = math.radians(1e-6)
    assert reference_angle(tiny, w) == pytest.approx(math.radians(w.reference_angle_min_deg))
    assert reference_angle(math.radians(0.3), w) == pytest.approx(math.radians(0.3))  # e above the floor
    assert reference_angle(0.0, w) == pytest.approx(math.radians(w.reference_angle_deg))
    # the cost of the same motion stays bounded as e -> 0+ (was -1.3e14 over 100 steps at e = 1e-6 deg)
    env = FinFlutterEnv(freeplay_deg=1e-6, delta0_deg=1.0, speed=600.0)
    env.reset(seed=0)
    rewards = [env.step(np.zeros(1))[1] for _ in range(100)]
    total = sum(rewards)
    assert math.isfinite(total) and -1e5 < total < 0, total
    with pytest.raises(ParameterError, match="reference_angle_min_deg"):
        RewardWeights(reference_angle_min_deg=0.0)
