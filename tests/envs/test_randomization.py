"""The scenario draws: the same values, from the same generator bits, as NumPy's own draws."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flutter_env.envs.guidance import command_profile
from flutter_env.envs.randomization import Distribution, draw_order, parse_spec


@pytest.mark.parametrize("low, high", [(600.0, 1050.0), (0.1, 0.5), (1e-3, 1e3), (-2.0, 2.0)])
def test_uniform_draws_are_numpys_uniform(low, high):
    """``Distribution.sample`` takes ``lo + (hi - lo)·random()``: ``Generator.uniform``'s values and bits."""
    ours, numpys = np.random.default_rng(11), np.random.default_rng(11)
    dist = Distribution("speed", "uniform", low, high)
    got = np.array([dist.sample(ours) for _ in range(20_000)])
    want = np.array([float(numpys.uniform(low, high)) for _ in range(20_000)])
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    assert ours.bit_generator.state == numpys.bit_generator.state  # the same bits consumed


def test_loguniform_draws_are_the_exp_of_numpys_uniform():
    low, high = 0.1, 10.0
    ours, numpys = np.random.default_rng(5), np.random.default_rng(5)
    dist = Distribution("sigma1", "loguniform", low, high)
    got = np.array([dist.sample(ours) for _ in range(20_000)])
    want = np.array([math.exp(numpys.uniform(math.log(low), math.log(high))) for _ in range(20_000)])
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    assert ours.bit_generator.state == numpys.bit_generator.state


def test_draw_order_is_by_name():
    spec = parse_spec({"speed": {"dist": "uniform", "low": 600, "high": 900},
                       "delta0_deg": {"dist": "fixed", "value": 1.0},
                       "Fc": {"dist": "loguniform", "low": 0.5, "high": 2.0}})
    assert [d.name for d in draw_order(spec)] == ["Fc", "delta0_deg", "speed"]


def test_hold_command_is_shared_and_read_only():
    rng = np.random.default_rng(0)
    a = command_profile("hold", 1000, 1e-3, 0.5, rng)
    b = command_profile("sines", 1000, 1e-3, 0.0, rng)
    assert a is b and not a.flags.writeable and not a.any() and a.shape == (1000,)
    with pytest.raises(ValueError):
        a[0] = 1.0


def test_command_rows_follow_the_scenarios_through_resets():
    """A ``hold`` row is written once (zeros), a drawn profile every time: the table is each scenario's."""
    from flutter_env.envs.vector import FinFlutterVectorEnv

    profiles = {"guidance": {"dist": "choice", "values": ["hold", "steps", "sines"]}}
    venv = FinFlutterVectorEnv(6, episode_duration=0.05, guidance_amplitude_deg=0.5, randomize=profiles)
    venv.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(12):
        venv.reset(options={"reset_mask": rng.uniform(size=6) < 0.5})
        arr = venv._arr
        for i, sc in enumerate(venv._scenarios):
            assert np.array_equal(arr.command[i], sc.command)
            assert arr.zero_command[i] == (sc.guidance == "hold")
