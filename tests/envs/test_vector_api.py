"""The native vector env against Gymnasium's own SyncVectorEnv of the single env, and
Gymnasium's vector wrappers on it (issue 13)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import flutter_env.envs  # noqa: F401

EID = "flutter_env/FinFlutter-Randomized-v0"
KW = {"episode_duration": 0.012, "sensor_noise_deg": 0.005}
N = 3


def _pair(mode: AutoresetMode):
    native = gym.make_vec(EID, num_envs=N, vectorization_mode="vector_entry_point", autoreset_mode=mode, **KW)
    sync = SyncVectorEnv([lambda: gym.make(EID, **KW) for _ in range(N)], autoreset_mode=mode)
    return native, sync


def assert_info_equal(a: dict, b: dict, path: str = "info") -> None:
    """Same keys, same masks, and the same values wherever the mask is set."""
    assert set(a) == set(b), f"{path}: keys {sorted(set(a) ^ set(b))} differ"
    for key in a:
        if key.startswith("_"):
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"{path}.{key}")
            continue
        if isinstance(a[key], dict):
            assert_info_equal(a[key], b[key], f"{path}.{key}")
            continue
        m = a[f"_{key}"]
        va, vb = a[key], b[key]
        assert va.dtype == vb.dtype, f"{path}.{key}: dtype {va.dtype} vs {vb.dtype}"
        if key == "final_obs":
            for i in np.flatnonzero(m):
                np.testing.assert_array_equal(va[i], vb[i], err_msg=f"{path}.{key}[{i}]")
        elif va.dtype == object:
            assert list(va[m]) == list(vb[m]), f"{path}.{key}"
        else:
            np.testing.assert_allclose(va[m], vb[m], rtol=1e-12, atol=0, err_msg=f"{path}.{key}")


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_native_vector_env_is_sync_vector_env_step_for_step(mode):
    native, sync = _pair(mode)
    assert native.metadata["autoreset_mode"] == mode == sync.metadata["autoreset_mode"]
    assert native.unwrapped.dt == sync.envs[0].unwrapped.dt == 1e-3
    o1, i1 = native.reset(seed=7)
    o2, i2 = sync.reset(seed=7)
    np.testing.assert_array_equal(o1, o2)
    assert_info_equal(i1, i2, "reset")
    rng = np.random.default_rng(1)
    n_done = 0
    for k in range(40):  # three 12-step episodes and their resets
        a = rng.uniform(-1, 1, (N, 1)).astype(np.float32)
        r1 = native.step(a)
        r2 = sync.step(a)
        for x, y, name in zip(r1[:4], r2[:4], ("obs", "reward", "terminated", "truncated"), strict=True):
            np.testing.assert_array_equal(x, y, err_msg=f"step {k}: {name}")
        assert_info_equal(r1[4], r2[4], f"step {k}")
        done = r1[2] | r1[3]
        n_done += done.sum()
        if mode == AutoresetMode.DISABLED and done.any():
            o1, i1 = native.reset(options={"reset_mask": done})
            o2, i2 = sync.reset(options={"reset_mask": done})
            np.testing.assert_array_equal(o1, o2)
            assert_info_equal(i1, i2, f"masked reset {k}")
    assert n_done >= 2 * N
    native.close()
    sync.close()


def _counts_same_step(vw) -> bool:
    """Whether this Gymnasium's vector RecordEpisodeStatistics counts SAME_STEP episodes (1.4: yes,
    1.2.2: no, it drops the first step of each next episode; the native env matches SyncVectorEnv
    either way)."""
    import inspect

    return "SAME_STEP" in inspect.getsource(vw.RecordEpisodeStatistics.step)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_gymnasium_vector_wrappers_on_the_native_env(mode):
    """DictInfoToList, RecordEpisodeStatistics, NormalizeObservation and ClipAction (Gymnasium's own)
    run on the native env and give what they give on SyncVectorEnv of the single env."""
    from gymnasium.wrappers import vector as vw

    def wrap(env):
        env = vw.ClipAction(env)
        if mode != AutoresetMode.SAME_STEP:  # Gymnasium's observation wrappers refuse SAME_STEP
            env = vw.NormalizeObservation(env)
        env = vw.RecordEpisodeStatistics(env)
        return vw.DictInfoToList(env)

    native, sync = (wrap(e) for e in _pair(mode))
    o1, l1 = native.reset(seed=3)
    o2, l2 = sync.reset(seed=3)
    np.testing.assert_allclose(o1, o2, rtol=1e-6)
    assert isinstance(l1, list) and l1 == l2 and l1[0]["scenario"]["speed_m_s"] > 0
    rng = np.random.default_rng(2)
    episodes = []
    for _ in range(30):
        a = rng.uniform(-2, 2, (N, 1)).astype(np.float32)  # ClipAction brings these into the box
        o1, r1, te1, tr1, l1 = native.step(a)
        o2, r2, te2, tr2, l2 = sync.step(a)
        np.testing.assert_allclose(o1, o2, rtol=1e-6)
        np.testing.assert_array_equal(r1, r2)
        assert [sorted(d) for d in l1] == [sorted(d) for d in l2]
        for d1, d2 in zip(l1, l2, strict=True):
            if "episode" in d1:
                assert d1["episode"]["r"] == pytest.approx(d2["episode"]["r"])
                assert d1["episode"]["l"] == d2["episode"]["l"]
                assert d1["episode"]["l"] == 12 or not _counts_same_step(vw)
                episodes.append(d1["episode"])
            assert d1.get("reward_terms", {}) == pytest.approx(d2.get("reward_terms", {}))
    assert len(episodes) >= N
    assert list(native.env.return_queue) == pytest.approx(list(sync.env.return_queue))
    native.close()
    sync.close()


def test_native_vector_env_renders_and_refuses_bad_modes():
    from flutter_env.envs.vector import RENDER_ENVS, FinFlutterVectorEnv
    from flutter_env.errors import ParameterError

    env = gym.make_vec(EID, num_envs=6, vectorization_mode="vector_entry_point", render_mode="rgb_array",
                       **KW)
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros((6, 1), np.float32))
    frames = env.render()
    assert len(frames) == RENDER_ENVS and frames[0].dtype == np.uint8 and frames[0].ndim == 3
    single = gym.make(EID, render_mode="rgb_array", **KW)
    single.reset(seed=0)
    for _ in range(5):
        single.step(np.zeros(1, np.float32))
    np.testing.assert_array_equal(frames[0], single.render())
    with pytest.raises(ParameterError, match="render_mode"):
        FinFlutterVectorEnv(2, render_mode="human")
    with pytest.raises(ParameterError, match="autoreset_mode"):
        FinFlutterVectorEnv(2, autoreset_mode="Sometimes")


def test_sb3_vecenv_is_dummy_vec_env_of_monitored_single_envs():
    """SB3VecEnv (SAME_STEP of the native env) gives what DummyVecEnv of Monitor-wrapped single envs
    gives: observations, rewards, dones, terminal observations, episode statistics, step info."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from flutter_env.envs.sb3 import SB3VecEnv

    ours = SB3VecEnv(EID, N, render_mode="rgb_array", **KW)
    ref = DummyVecEnv([lambda: Monitor(gym.make(EID, **KW)) for _ in range(N)])
    ours.seed(11)
    ref.seed(11)
    np.testing.assert_array_equal(ours.reset(), ref.reset())
    assert ours.reset_infos[0]["scenario"] == ref.reset_infos[0]["scenario"]
    rng = np.random.default_rng(4)
    n_ep = 0
    for _ in range(30):
        a = rng.uniform(-1, 1, (N, 1)).astype(np.float32)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = ref.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_allclose(r1, r2, rtol=1e-6)
        np.testing.assert_array_equal(d1, d2)
        for x, y in zip(i1, i2, strict=True):
            assert sorted(x) == sorted(y)
            if "episode" in x:
                n_ep += 1
                np.testing.assert_array_equal(x["terminal_observation"], y["terminal_observation"])
                assert x["TimeLimit.truncated"] == y["TimeLimit.truncated"]
                assert x["episode"]["r"] == pytest.approx(y["episode"]["r"], rel=1e-5)
                assert x["episode"]["l"] == y["episode"]["l"] == 12
            assert x["reward_terms"] == pytest.approx(y["reward_terms"])
    assert n_ep >= N
    img = ours.render()
    assert img is not None and img.dtype == np.uint8 and img.ndim == 3
    assert len(ours.get_images()) == min(N, 4)
    ours.close()


def test_sb3_vecenv_set_options_pins_the_next_reset_only():
    pytest.importorskip("stable_baselines3")
    from flutter_env.envs.sb3 import SB3VecEnv

    env = SB3VecEnv(EID, 2, **KW)
    env.set_options([{"speed": 700.0}, {"speed": 900.0, "delta0_deg": 2.0}])
    env.seed(0)
    env.reset()
    assert [s["speed_m_s"] for s in env.venv.scenarios] == [700.0, 900.0]
    assert env.reset_infos[1]["scenario"]["delta0_deg"] == pytest.approx(2.0)
    env.reset()
    assert 700.0 not in [s["speed_m_s"] for s in env.venv.scenarios]  # used once
    env.set_options({"speed": 800.0})
    env.reset()
    assert [s["speed_m_s"] for s in env.venv.scenarios] == [800.0, 800.0]


@pytest.mark.slow
def test_env_bench_fields_are_documented():
    """Every field ``flutter-env bench`` adds for the envs is documented in bench_env's docstring."""
    from flutter_env.envs import bench_env

    out = bench_env.run_env_bench(quick=True)
    for key, value in out.items():
        assert f"``{key}``" in bench_env.__doc__, key
        assert math.isfinite(value) and value > 0, key
    assert 0 < out["env_batched_kernel_ratio"] < 2 and 0 < out["env_new_speed_kernel_ratio"] < 2
