"""The registered benchmark task: what train.py trains, in the env (issue 13)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from flutter_env.envs import env_settings, scenario_config
from flutter_env.envs.rewards import RewardShaping, shaped_reward
from flutter_env.errors import ParameterError
from tests.envs.test_vector_api import assert_info_equal

ROOT = Path(__file__).resolve().parents[2]
BENCH = "flutter_env/FinFlutter-Benchmark-v0"


def _legacy_shaped(venv, cfg: dict):
    """The oracle: version 0.1's train.py wrapper (``ShapedCost``), frozen here as it was, which
    ``flutter_env/FinFlutter-Benchmark-v0`` must reproduce bit for bit."""
    sh = cfg.get("reward_shaping") or {}
    mode = sh.get("mode", "none")
    if mode == "none":
        return venv
    if mode not in ("log", "clip", "bounded"):
        raise SystemExit(
            f"train.py: error: reward_shaping.mode must be none, bounded, log or clip (got {mode!r})"
        )
    from flutter_env.envs import observation, scenario_config

    ecfg = scenario_config(cfg["env_id"], **cfg["env_kwargs"])
    if ecfg.shaping.mode != "none":
        raise SystemExit(
            f"train.py: error: {cfg['env_id']} already shapes its reward "
            f"(shaping.mode = {ecfg.shaping.mode}); drop the config's reward_shaping section"
        )
    # newest frame's fin rate in the raw observation, and its scale [rad/s per unit]
    rate_col = observation.column("fin_rate", ecfg.frame_stack)
    rate_unit = observation.rate_unit(ecfg.obs_angle_deg)
    rate_ref = (
        math.radians(float(sh.get("fin_rate_ref_deg", 0.2)))
        * 2
        * math.pi
        * float(sh.get("fin_rate_ref_hz", 55.0))
    )
    return _LegacyShapedCost(
        venv,
        mode,
        float(sh.get("clip", 25.0)),
        float(sh.get("divergence_step_cost", 0.0)),
        ecfg.n_steps,
        float(sh.get("fin_rate_weight", 0.0)),
        rate_col,
        rate_unit / rate_ref,
    )


def _LegacyShapedCost(  # noqa: N802 (the v0.1 name)
    venv,
    mode: str,
    clip: float,
    div_cost: float,
    n_steps: int,
    rate_weight: float = 0.0,
    rate_col: int = 3,
    rate_scale: float = 1.0,
):
    """Training-only reward transform (the env's own reward stays in the VecMonitor logs underneath).

    Per step, with ``c = -r`` the env's cost: ``bounded`` gives ``1 / (1 + c)`` in (0, 1] (a
    reward for every step alive, 1 at perfect rest: divergence forfeits the rest of the
    episode, no penalty spike); ``log`` gives ``-log(1 + c)``, ``clip`` gives ``-min(c, clip)``,
    and then an episode that diverges is charged ``divergence_step_cost`` for every step it
    had left, as if it sat at the divergence limit to the end. All three keep the order
    rest < bounded LCO < divergence.

    ``fin_rate_weight`` adds ``w·(δ̇/δ̇_ref)²`` to the cost (``δ̇`` the observed fin rate,
    ``δ̇_ref`` a ``fin_rate_ref_deg`` oscillation at ``fin_rate_ref_hz``): a cost on fin
    *motion*, which unlike the env's angle term does not prefer a small oscillation about
    zero to rest against one side of the freeplay (the PID's integrator holds the fork
    at the command, so the resting fin sits at ±e).
    """
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class _ShapedCost(VecEnvWrapper):
        def __init__(self, venv):
            super().__init__(venv)
            self.k = np.zeros(venv.num_envs, np.int64)

        def reset(self):
            self.k[:] = 0
            return self.venv.reset()

        def step_wait(self):
            obs, rew, done, infos = self.venv.step_wait()
            self.k += 1
            c = np.maximum(-np.asarray(rew, dtype=np.float64), 0.0)
            if rate_weight:
                c = c + rate_weight * (np.asarray(obs, dtype=np.float64)[:, rate_col] * rate_scale) ** 2
            if mode == "bounded":
                r = 1.0 / (1.0 + c)
                r[done & ~np.array([bool(inf.get("TimeLimit.truncated", False)) for inf in infos])] = 0.0
                self.k[done] = 0
                return obs, r.astype(np.float32), done, infos
            r = -np.log1p(c) if mode == "log" else -np.minimum(c, clip)
            for i in np.flatnonzero(done):
                if not infos[i].get("TimeLimit.truncated", False):  # diverged
                    r[i] = -div_cost * (n_steps - self.k[i] + 1)
            self.k[done] = 0
            return obs, r.astype(np.float32), done, infos

    return _ShapedCost(venv)


def test_legacy_config_and_benchmark_id_train_on_identical_rewards():
    """configs/ppo_light_friction_legacy.yaml (LightFriction-v0 + env_kwargs + train.py's ShapedCost)
    and the Benchmark id give the same observations, rewards and dones, bit for bit."""
    pytest.importorskip("stable_baselines3")
    sys.path.insert(0, str(ROOT))
    import train
    from flutter_env.envs.sb3 import SB3VecEnv

    raw = yaml.safe_load((ROOT / "configs" / "ppo_light_friction_legacy.yaml").read_text())
    short = {"episode_duration": 0.03}
    cfg = {"env_id": raw["env_id"], "env_kwargs": {**raw["env_kwargs"], **short},
           "reward_shaping": raw["reward_shaping"]}
    old = _legacy_shaped(SB3VecEnv(cfg["env_id"], 8, **cfg["env_kwargs"]), cfg)
    new = SB3VecEnv(BENCH, 8, **short)
    old.seed(5)
    new.seed(5)
    np.testing.assert_array_equal(old.reset(), new.reset())
    rng = np.random.default_rng(0)
    n_done = n_div = 0
    for k in range(200):
        a = rng.uniform(-1, 1, (8, 1)).astype(np.float32) * (1.0 if k % 5 == 0 else 0.1)
        o1, r1, d1, i1 = old.step(a)
        o2, r2, d2, i2 = new.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        n_done += d1.sum()
        n_div += sum(d and not i["TimeLimit.truncated"] for d, i in zip(d1, i1, strict=True))
    assert n_done >= 40 and n_div >= 1  # time limits and divergences both compared
    # the evaluation during training scores both forms by the same (weighted, unshaped) returns
    ev_old = train.make_env(cfg, 4, 12345)
    ev_new = train.make_env({"env_id": BENCH, "env_kwargs": short}, 4, 12345, score_unshaped=True)
    ev_old.reset()
    ev_new.reset()
    for _ in range(35):
        a = rng.uniform(-1, 1, (4, 1)).astype(np.float32)
        i1, i2 = ev_old.step(a)[3], ev_new.step(a)[3]
        assert [i.get("episode", {}).get("r") for i in i1] == [i.get("episode", {}).get("r") for i in i2]
    assert "episode" in i1[0] or ev_old.episode_count > 0
    with pytest.raises(SystemExit, match="already shapes"):  # no double shaping
        train.legacy_shaping({"env_id": BENCH, "env_kwargs": {}, "reward_shaping": raw["reward_shaping"]})
    moved = train.legacy_shaping(dict(cfg))  # the legacy section becomes the env's own shaping
    assert moved["env_kwargs"]["shaping"] == raw["reward_shaping"] and "reward_shaping" not in moved


def test_benchmark_configs_name_the_id_with_no_transform():
    for algo in ("ppo", "sac", "td3"):
        raw = yaml.safe_load((ROOT / "configs" / f"{algo}_light_friction.yaml").read_text())
        assert raw["env_id"] == BENCH and BENCH in raw and not raw.get("env_kwargs")
        assert "reward_shaping" not in raw
    legacy = yaml.safe_load((ROOT / "configs" / "ppo_light_friction_legacy.yaml").read_text())
    assert scenario_config(BENCH) == scenario_config(legacy["env_id"], **legacy["env_kwargs"],
                                                     shaping={"mode": "bounded", "fin_rate_weight": 1.0})


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_benchmark_native_vector_env_is_sync_vector_env(mode):
    kw = {"episode_duration": 0.015}
    native = gym.make_vec(BENCH, num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                          **kw)
    sync = SyncVectorEnv([lambda: gym.make(BENCH, **kw) for _ in range(3)], autoreset_mode=mode)
    o1, i1 = native.reset(seed=9)
    o2, i2 = sync.reset(seed=9)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(3)
    for k in range(40):
        a = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        r1, r2 = native.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y, err_msg=f"step {k}")
        assert_info_equal(r1[4], r2[4], f"step {k}")
        info = r1[4] if mode == AutoresetMode.NEXT_STEP else r1[4].get("final_info", r1[4])
        if "reward_unshaped" in info:
            m = info["_reward_unshaped"]
            assert (info["reward_unshaped"][m] <= 0).all()
    assert (r1[1] >= 0).all() and (r1[1] <= 1).all()  # bounded shaping


def test_shaped_reward_closed_forms_and_bounds():
    r = np.array([-3.0, -3.0, -0.0, -3.0])
    term = np.array([False, True, False, False])
    trunc = np.array([False, False, False, True])
    k = np.array([10, 10, 10, 100])
    zero = np.zeros(4)
    b = shaped_reward(r, zero, 1.0, term, trunc, k, 100, RewardShaping(mode="bounded"))
    np.testing.assert_allclose(b, [0.25, 0.0, 1.0, 0.25])
    lg = shaped_reward(r, zero, 1.0, term, trunc, k, 100, RewardShaping(mode="log", divergence_step_cost=2.0))
    np.testing.assert_allclose(lg, [-math.log(4.0), -2.0 * 91, 0.0, -math.log(4.0)])
    cl = shaped_reward(r, zero, 1.0, term, trunc, k, 100, RewardShaping(mode="clip", clip=2.0))
    np.testing.assert_allclose(cl, [-2.0, 0.0, 0.0, -2.0])
    sh = RewardShaping(mode="bounded", fin_rate_weight=1.0, fin_rate_ref_deg=0.2, fin_rate_ref_hz=55.0)
    ref = math.radians(0.2) * 2 * math.pi * 55.0
    # one reference oscillation's peak rate costs 1; not charged on the step that ends an episode
    rate = np.full(4, 2.0)
    out = shaped_reward(np.zeros(4), rate, ref / 2.0, term, trunc, k, 100, sh)
    np.testing.assert_allclose(out, [0.5, 0.0, 0.5, 1.0])
    with pytest.raises(ParameterError, match="shaping.mode"):
        RewardShaping(mode="square")
    with pytest.raises(ParameterError, match="shaping.fin_rate_weight"):
        RewardShaping(fin_rate_weight=-1.0)
    with pytest.raises(ParameterError, match="unknown shaping keys"):
        scenario_config(BENCH, shaping={"gain": 2})


def test_partial_reward_override_keeps_the_ids_other_weights():
    cfg = scenario_config(BENCH, reward={"friction": 1.0})
    assert cfg.reward.friction == 1.0 and cfg.reward.lco == 0.05 and cfg.shaping.mode == "bounded"
    assert env_settings(BENCH)["frame_stack"] == 3


def test_benchmark_eval_variant_uses_the_protocols_grids():
    from agents.benchmark.protocol import Protocol

    p = Protocol()
    spec = env_settings("flutter_env/FinFlutter-BenchmarkEval-v0")["randomize"]
    assert spec["speed"]["values"] == list(p.speeds)
    assert spec["delta0_deg"]["values"] == list(p.delta0_deg)
    assert spec["freeplay_deg"]["values"] == list(p.freeplay_deg)
    assert scenario_config("flutter_env/FinFlutter-BenchmarkEval-v0").episode_duration == p.duration
    assert scenario_config("flutter_env/FinFlutter-BenchmarkEval-v0").sensor_noise_deg == p.sensor_noise_deg
    for eid in ("flutter_env/FinFlutter-BenchmarkEval-v0", "flutter_env/FinFlutter-BenchmarkRandomized-v0"):
        env = gym.make(eid)
        obs, info = env.reset(seed=0)
        assert obs.shape == (27,) and env.unwrapped.cfg.max_voltage == 28.0
        env.close()


def test_remote_worker_form_of_the_id():
    """``"flutter_env.envs:<id>"`` imports the package first (what RLlib / spawn workers need)."""
    import subprocess

    code = ("import gymnasium as gym; env = gym.make('flutter_env.envs:" + BENCH + "'); "
            "print(env.unwrapped.cfg.shaping.mode)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "bounded", out.stderr
