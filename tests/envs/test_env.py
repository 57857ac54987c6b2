"""Gymnasium conventions, determinism, bad input and a fuzz test of the environments."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import flutter_env.envs  # noqa: F401  (registers the ids)
from flutter_env.envs import SCENARIOS, env_ids
from flutter_env.envs.fin_flutter import FinFlutterEnv
from flutter_env.envs.vector import FinFlutterVectorEnv
from flutter_env.errors import ParameterError

SHORT = {"episode_duration": 0.05}


@pytest.mark.parametrize("env_id", env_ids())
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id, **SHORT)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    env.close()  # a double close is harmless


@pytest.mark.parametrize("env_id", env_ids())
def test_sb3_check_env(env_id):
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id, **SHORT)
    sb3.check_env(env.unwrapped, warn=True)
    env.close()


def _rollout(env, seed, n=60, policy=None):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(seed)
    for _ in range(n):
        a = policy(rng) if policy else np.zeros(1, np.float32)
        obs, r, term, trunc, info = env.step(a)
        out.append(np.concatenate([obs, [r]]))
        if term or trunc:
            break
    return out


def test_same_seed_same_trajectory_and_pickle():
    env = gym.make("flutter_env/FinFlutter-Randomized-v0", episode_duration=0.06, sensor_noise_deg=0.01)
    pol = lambda rng: rng.uniform(-1, 1, 1).astype(np.float32)  # noqa: E731
    a = _rollout(env, 7, policy=pol)
    b = _rollout(env, 7, policy=pol)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    c = _rollout(clone, 7, policy=pol)
    assert all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))
    d = _rollout(env, 8, policy=pol)
    assert not np.array_equal(a[0], d[0]) or not np.array_equal(a[-1], d[-1])


def test_zero_action_is_the_pid_alone():
    """The env's fin angle under zero action equals the fast integrator's PID-only run."""
    from flutter_env.sim.fast import FastStepper, trajectory_params

    env = FinFlutterEnv(SCENARIOS["FinFlutter-Freeplay-v0"], episode_duration=0.1)
    env.reset(seed=0)
    sc = env.scenario
    st = FastStepper(env.system, sc.speed, env.cfg.substep, delta_limit=math.radians(10))
    st.tp = trajectory_params(env.system, freeplay=sc.freeplay, friction=sc.friction)
    st.reset(delta0=sc.delta0)
    for _ in range(100):
        _, _, term, trunc, info = env.step(np.zeros(1, np.float32))
        x, _ = st.step(env.cfg.substeps)
        assert info["fin_angle_deg"] == math.degrees(x[env.system.i_delta])
        if term or trunc:
            break


def test_reward_terms_sum_and_reset_options():
    env = FinFlutterEnv(SCENARIOS["FinFlutter-LightFriction-v0"], episode_duration=0.02)
    _, info = env.reset(seed=1, options={"speed": 700.0, "freeplay_deg": 0.3, "friction": "heavy",
                                         "delta0_deg": 2.0})
    s = info["scenario"]
    assert s["speed_m_s"] == 700.0 and s["freeplay_deg"] == pytest.approx(0.3) and s["delta0_deg"] == 2.0
    assert s["Fc"] == pytest.approx(12.565)
    _, r, _, _, info = env.step(np.array([0.5], np.float32))
    w = env.cfg.reward
    t = info["reward_terms"]
    assert r == pytest.approx(-(w.lco * t["lco"] + w.friction * t["friction"] + w.effort * t["effort"]
                                + w.tracking * t["tracking"]))
    assert t["effort"] == pytest.approx(0.25)
    with pytest.raises(ParameterError, match="reset options"):
        env.reset(options={"mach": 3})


def test_bad_actions_and_config():
    env = FinFlutterEnv(episode_duration=0.01)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        env.step(np.array([1.5], np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan], np.float32))
    clip = FinFlutterEnv(episode_duration=0.01, clip_actions=True)
    clip.reset(seed=0)
    _, _, _, _, info = clip.step(np.array([3.0], np.float32))
    assert info["n_clipped_actions"] == 1
    venv = FinFlutterVectorEnv(3, episode_duration=0.01, clip_actions=True)
    venv.reset(seed=0)
    actions = np.array([[3.0], [np.nan], [0.5]])  # float64: the env reads the caller's own array
    _, _, _, _, info = venv.step(actions)
    assert info["n_clipped_actions"].tolist() == [1, 1, 0]
    assert actions[0, 0] == 3.0 and np.isnan(actions[1, 0])  # clipped for the step, not in place
    for bad, msg in [({"speed": -1}, r"speed must be in \[0, 3000"), ({"freeplay_deg": -0.1}, "freeplay_deg"),
                     ({"friction": "sticky"}, "friction design"), ({"action_mode": "torque"}, "action_mode"),
                     ({"substep": 3e-4}, "whole multiple"), ({"mach": 2}, "unknown env config keys"),
                     ({"randomize": {"speed": {"dist": "normal"}}}, "randomize.speed"),
                     ({"params": {"motor.R": -1}}, "motor.R must be > 0")]:
        with pytest.raises(ParameterError, match=msg):
            FinFlutterEnv(**bad)



def test_vector_clipped_action_counts_are_each_steps_own():
    """Each step's ``n_clipped_actions`` keeps its values (a later clip makes a new array), also
    under a partial mask (the NEXT_STEP reset step of some sub-envs)."""
    venv = FinFlutterVectorEnv(3, episode_duration=0.003, clip_actions=True)  # 3 steps an episode
    venv.reset(seed=0)
    a = np.array([[3.0], [0.0], [0.0]])
    i1 = venv.step(a)[4]
    venv.reset(options={"reset_mask": np.array([True, False, False])})  # sub-env 0: count 0, a step behind
    i2 = venv.step(a)[4]
    i3 = venv.step(a)[4]  # sub-envs 1, 2 truncated
    i4 = venv.step(a)[4]  # ... reset now (their action ignored); sub-env 0 truncated
    assert [i["n_clipped_actions"].tolist() for i in (i1, i2, i3)] == [[1, 0, 0], [1, 0, 0], [2, 0, 0]]
    assert i4["n_clipped_actions"].tolist() == [3, 0, 0]
    assert i4["_n_clipped_actions"].tolist() == [True, False, False]
    assert i4["_scenario"].tolist() == [False, True, True]
    i5 = venv.step(np.array([[3.0], [5.0], [0.0]]))[4]  # sub-env 0 reset (action ignored); 1 clipped
    assert i5["n_clipped_actions"].tolist() == [0, 1, 0] and i4["n_clipped_actions"].tolist() == [3, 0, 0]


def test_render_rgb_array():
    env = gym.make("flutter_env/FinFlutter-Freeplay-v0", render_mode="rgb_array", episode_duration=0.05)
    env.reset(seed=0)
    for _ in range(20):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert (frame != 255).any()


def test_fuzz_extremes_never_nan():
    """Random actions over Table 4's extremes: finite observations and rewards, and a
    reason for every termination."""
    extremes = {k: {"dist": "choice", "values": [0.1, 10.0]} for k in
                ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "Vs")}
    env = FinFlutterEnv(SCENARIOS["FinFlutter-Randomized-v0"], episode_duration=0.15,
                        randomize={**SCENARIOS["FinFlutter-Randomized-v0"]["randomize"], **extremes,
                                   "speed": {"dist": "uniform", "low": 0.0, "high": 1400.0}},
                        action_mode="voltage", max_voltage=28.0)
    rng = np.random.default_rng(0)
    n_term = 0
    for ep in range(12):
        obs, _ = env.reset(seed=ep)
        assert np.all(np.isfinite(obs))
        while True:
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
            assert np.all(np.isfinite(obs)) and math.isfinite(r)
            assert env.observation_space.contains(obs)
            if term or trunc:
                assert info["termination_reason"]
                n_term += term
                break
    assert n_term >= 1  # the high speeds diverge


@pytest.mark.parametrize("action", [{}, {"action_mode": "command", "max_offset_deg": 0.5}])
def test_vector_env_matches_single_envs_step_for_step(action):
    """The batched env (its step pass maps the actions to the actuator inputs) is the single env's
    ``core.action_inputs`` in either action mode, bit for bit."""
    kw = dict(episode_duration=0.04, sensor_noise_deg=0.005, **action)
    cfg = dict(SCENARIOS["FinFlutter-Randomized-v0"], **kw)
    venv = gym.make_vec("flutter_env/FinFlutter-Randomized-v0", num_envs=3,
                        vectorization_mode="vector_entry_point", **kw)
    obs, _ = venv.reset(seed=20)
    singles = [FinFlutterEnv(cfg) for _ in range(3)]
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(obs[i], e.reset(seed=20 + i)[0])
    rng = np.random.default_rng(0)
    done_prev = np.zeros(3, bool)
    for _ in range(100):
        a = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        o, r, te, tr, info = venv.step(a)
        for i, e in enumerate(singles):
            if done_prev[i]:
                oi, ri = e.reset()[0], 0.0
            else:
                oi, ri, _, _, info_i = e.step(a[i])
                assert (info["voltage_aug_v"][i], info["command_deg"][i]) == (info_i["voltage_aug_v"],
                                                                              info_i["command_deg"])
            np.testing.assert_array_equal(o[i], oi)
            assert r[i] == ri
        done_prev = te | tr
    venv.close()


def test_sb3_vecenv_adapter_autoresets_same_step():
    pytest.importorskip("stable_baselines3")
    from flutter_env.envs.sb3 import SB3VecEnv

    env = SB3VecEnv("flutter_env/FinFlutter-LightFriction-v0", num_envs=4, episode_duration=0.01)
    env.seed(3)
    obs = env.reset()
    assert obs.shape == (4, env.observation_space.shape[0])
    for _ in range(10):
        obs, rew, done, infos = env.step(np.zeros((4, 1), np.float32))
    assert done.all() and all(i["TimeLimit.truncated"] for i in infos)
    assert all("terminal_observation" in i for i in infos)
    env.close()


def test_vector_env_masked_and_per_env_reset_and_disabled_autoreset():
    """Public vector API: per-env pinned options and seeds reproduce single envs; a masked reset
    leaves the other sub-envs' episodes alone; DISABLED never autoresets."""
    from gymnasium.vector import AutoresetMode

    from flutter_env.envs.vector import FinFlutterVectorEnv

    eid = "flutter_env/FinFlutter-LightFriction-v0"
    kw = {"episode_duration": 0.02, "sensor_noise_deg": 0.01}
    venv = gym.make_vec(eid, num_envs=3, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.DISABLED, **kw)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    per_env = [{"speed": 700.0}, {"speed": 900.0, "delta0_deg": 2.0}, None]
    seeds = [5, 17, 2]
    obs, info = venv.reset(seed=seeds, options={"per_env": per_env, "freeplay_deg": 0.3})
    assert [s["speed_m_s"] for s in venv.unwrapped.scenarios][:2] == [700.0, 900.0]
    singles = [gym.make(eid, **kw) for _ in range(3)]
    for i, e in enumerate(singles):
        oi, _ = e.reset(seed=seeds[i], options={"freeplay_deg": 0.3, **(per_env[i] or {})})
        np.testing.assert_array_equal(obs[i], oi)
        assert venv.unwrapped.scenarios[i] == e.unwrapped.scenario.to_info()
        assert info["scenario"]["speed_m_s"][i] == e.unwrapped.scenario.speed and info["_scenario"][i]
    a = np.full((3, 1), 0.1, np.float32)
    for _ in range(20):  # the 20-step episode, step for step with the single envs
        obs, r, te, tr, _ = venv.step(a)
        for i, e in enumerate(singles):
            oi, ri, _, tri, _ = e.step(a[i])
            np.testing.assert_array_equal(obs[i], oi)
            assert r[i] == ri and tr[i] == tri
    assert tr.all()
    obs, r, te, tr, _ = venv.step(a)  # DISABLED: past the end it keeps stepping, never resets
    assert tr.all() and (r != 0).all()
    X1 = venv.unwrapped.states.copy()
    obs2, info2 = venv.reset(options={"reset_mask": np.array([False, True, False])})
    np.testing.assert_array_equal(info2["_scenario"], [False, True, False])  # Gymnasium's vector layout
    np.testing.assert_array_equal(venv.unwrapped.states[[0, 2]], X1[[0, 2]])
    np.testing.assert_array_equal(obs2[[0, 2]], obs[[0, 2]])
    with pytest.raises(ParameterError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.array([1, 0, 1])})
    with pytest.raises(ParameterError, match="per_env"):
        venv.reset(options={"per_env": [{}]})
    with pytest.raises(ParameterError, match="autoreset_mode"):
        FinFlutterVectorEnv(2, autoreset_mode="SometimesStep")
    venv.close()


def test_observation_layout_names_the_frame_core_writes():
    """flutter_env.envs.observation reads back what core.frames writes, by name."""
    from flutter_env.envs import observation as ob
    from flutter_env.envs.vector import FinFlutterVectorEnv

    env = FinFlutterVectorEnv(1, {"frame_stack": 3, "obs_angle_deg": 0.5, "sensor_noise_deg": 0.0,
                                  "speed": 700.0})
    obs, _ = env.reset(seed=1, options={"delta0_deg": 0.3})
    for _ in range(5):
        obs, *_ = env.step(np.array([[0.2]], np.float32))
    x, ix = env.states[0], env.system.idx
    frame = ob.newest_frame(obs, 3)[0]
    assert frame[ob.FRAME_INDEX["prev_action"]] == pytest.approx(0.2)
    obs = obs[0]
    assert obs[ob.column("fin_angle", 3)] * ob.angle_unit(0.5) == pytest.approx(x[ix["delta"]], rel=1e-6)
    assert obs[ob.column("fin_rate", 3)] * ob.rate_unit(0.5) == pytest.approx(x[ix["delta_dot"]], rel=1e-6)
    assert obs[ob.column("speed", 3, frame=0)] * env.cfg.speed_max == pytest.approx(700.0)
