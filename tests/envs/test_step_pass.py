"""The compiled per-step pass (flutter_env.envs.step_pass) against the equations written out in NumPy."""

import math

import numpy as np
import pytest

from flutter_env.envs import core
from flutter_env.envs.observation import FRAME_INDEX, RATE_SCALE
from flutter_env.envs.rewards import cost_terms, weighted_reward
from flutter_env.envs.vector import FinFlutterVectorEnv


@pytest.mark.parametrize("full_state", [False, True])
def test_step_values_follow_the_equations(full_state):
    venv = FinFlutterVectorEnv(5, frame_stack=3, full_state_obs=full_state, max_voltage=28.0,
                               randomize={"speed": {"dist": "uniform", "low": 650.0, "high": 840.0}})
    cfg, ix = venv.cfg, venv._ix
    obs0, _ = venv.reset(seed=4)
    rng = np.random.default_rng(0)
    p_prev = core.friction_power(venv.states[:, ix.dd], venv.states[:, -1], venv._stepper.TP)
    energy = np.zeros(5)
    for _ in range(30):
        act = rng.uniform(-1, 1, 5)
        cmd = venv.command.copy()
        obs, reward, term, trunc, info = venv.step(act[:, None].astype(np.float32))
        X = venv.states
        act = act.astype(np.float32).astype(np.float64)
        p1 = core.friction_power(X[:, ix.dd], X[:, -1], venv._stepper.TP)
        p_f = 0.5 * (p_prev + p1)
        energy = energy + p_f * cfg.control_dt
        np.testing.assert_allclose(info["friction_power_w"], p_f, rtol=1e-14, atol=0)
        np.testing.assert_allclose(info["friction_energy_j"], energy, rtol=1e-14, atol=0)
        a = math.radians(cfg.obs_angle_deg)
        ref = venv._arr.ref_angle
        lco = ((X[:, ix.d] - cmd) / ref) ** 2
        np.testing.assert_allclose(info["reward_terms"]["lco"], lco, rtol=1e-14)
        np.testing.assert_array_equal(info["reward_terms"]["effort"], act * act)
        w = cfg.reward
        expect = -(w.lco * lco + w.friction * np.maximum(p_f, 0) / w.reference_power_w + w.effort * act * act
                   + w.tracking * info["reward_terms"]["tracking"])
        np.testing.assert_allclose(reward, expect, rtol=1e-13)
        newest = obs[:, 18:27]
        sub = {"sensor_angle": X[:, ix.ys] / a, "sensor_rate": X[:, ix.ysd] / (a * RATE_SCALE),
               "fin_angle": X[:, ix.d] / a, "fin_rate": X[:, ix.dd] / (a * RATE_SCALE),
               "current": X[:, ix.i] / ix.i_max, "command": venv.command / a,
               "error": (venv.command - X[:, ix.ys]) / a, "prev_action": act,
               "speed": venv._arr.speed / cfg.speed_max}
        for name, v in sub.items():
            np.testing.assert_allclose(newest[:, FRAME_INDEX[name]],
                                       np.clip(v, -cfg.obs_clip, cfg.obs_clip).astype(np.float32), rtol=1e-6)
        np.testing.assert_array_equal(obs[:, :18], obs0[:, 9:27])  # the stack shifted by one frame
        if full_state:
            np.testing.assert_allclose(obs[:, 27:], np.clip(X / ix.scales, -cfg.obs_clip, cfg.obs_clip)
                                       .astype(np.float32), rtol=1e-6)
        assert not (term | trunc).any()
        obs0, p_prev = obs, p1


def test_cost_terms_scalar_form():
    """The compiled reward terms: friction power below 0 is charged as 0, tracking only with guidance."""
    lco, fric, eff, trk = cost_terms(0.3, 0.1, 0.2, -5.0, 0.25, 0.1, False, 2.0)
    assert (lco, fric, eff, trk) == pytest.approx((1.0, 0.0, 0.25, 0.0))
    lco, fric, eff, trk = cost_terms(0.3, 0.1, 0.2, 4.0, 0.25, 0.1, True, 2.0)
    assert (fric, trk) == pytest.approx((2.0, 1.0))
    assert weighted_reward(1.0, 2.0, 3.0, 4.0, 1.0, 0.1, 0.01, 0.5) == pytest.approx(-(1 + 0.2 + 0.03 + 2))


def _run_vector(n_envs: int, steps: int, serial_work: int, monkeypatch) -> list:
    import flutter_env.sim.batch as batch

    monkeypatch.setattr(batch, "SERIAL_WORK", serial_work)
    venv = FinFlutterVectorEnv(n_envs, randomize={"speed": {"dist": "uniform", "low": 650.0, "high": 1100.0}})
    out = list(venv.reset(seed=11))
    rng = np.random.default_rng(3)
    for _ in range(steps):
        obs, r, te, tr, info = venv.step(rng.uniform(-1, 1, (n_envs, 1)).astype(np.float32))
        out += [obs, r, te, tr, info["friction_energy_j"], info["reward_terms"]["lco"], venv.states.copy()]
    return out


def test_parallel_pass_is_the_serial_pass_bit_for_bit(monkeypatch):
    """The fused pass over every core (chunks of envs, one scratch row each) = the one-thread pass.

    71 envs (odd: uneven chunks) at 650–1100 m/s for 1100 steps: divergences, truncations and
    NEXT_STEP resets inside; the parallel pass compiles without reference counting.
    """
    import numba

    par = _run_vector(71, 1100, 0, monkeypatch)
    ser = _run_vector(71, 1100, 10**9, monkeypatch)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)  # the chunks on one worker: the same bits again
    try:
        one = _run_vector(71, 60, 0, monkeypatch)
    finally:
        numba.set_num_threads(threads)
    assert len(par) == len(ser)
    for a, b in zip(par, ser, strict=True):
        if isinstance(a, dict):
            continue
        np.testing.assert_array_equal(a, b)
    for a, b in zip(one, par, strict=False):
        if not isinstance(a, dict):
            np.testing.assert_array_equal(a, b)
    ended = sum(int(np.sum(x)) for x in par[4::7]) + sum(int(np.sum(x)) for x in par[5::7])
    assert ended > 71  # resets happened (every env truncates at 1000 steps, some diverge before)


@pytest.mark.parametrize("mode", ["voltage", "command"])
def test_action_inputs_of_numbers_and_arrays(mode):
    """``core.action_inputs``: u_aug = a·max_voltage (voltage mode) or δ_cmd + a·max_offset (command
    mode), the same for numbers and arrays (one compiled form, :func:`core.action_input`)."""
    from flutter_env.envs.config import make_config
    from flutter_env.envs.core import action_inputs

    cfg = make_config(None, action_mode=mode, max_voltage=28.0, max_offset_deg=0.5)
    a, cmd = np.array([-1.0, 0.3, 1.0]), np.array([0.01, -0.02, 0.0])
    u, c = action_inputs(a, cmd, cfg)
    if mode == "voltage":
        np.testing.assert_array_equal(u, a * 28.0)
        np.testing.assert_array_equal(c, cmd)
    else:
        np.testing.assert_array_equal(u, np.zeros(3))
        np.testing.assert_array_equal(c, cmd + a * math.radians(0.5))
    assert action_inputs(0.3, -0.02, cfg) == (u[1], c[1])
    u2, c2 = action_inputs(a[:, None], -0.02, cfg)  # (broadcast: one command for every action)
    assert u2.shape == c2.shape == (3, 1) and c2[1, 0] == c[1]
