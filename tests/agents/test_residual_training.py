"""Training-side options (agents/wrappers.py, agents/residual.py): residual on a baseline, rate noise,
the score-aligned reward, the speed curriculum, and their train.py / load_run round trip."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
import train  # noqa: E402
from agents.benchmark.baselines_v2 import lqg_v1  # noqa: E402
from agents.benchmark.protocol_v2 import reduced_protocol_v2  # noqa: E402
from agents.benchmark.rollout_v2 import rollout_v2  # noqa: E402
from agents.controllers import Controller, EnvInfo  # noqa: E402
from agents.residual import ResidualPolicy  # noqa: E402
from agents.wrappers import base_vec_env, wrap_training_env  # noqa: E402
from flutter_env.envs.rewards import ScoreAlignedWeights, score_aligned_reward  # noqa: E402

V1 = "flutter_env/FinFlutter-Benchmark-v1"
SEMI = "flutter_env/FinFlutter-SemiActive-v1"


class _Const(Controller):
    """A stand-in trained policy: a constant action."""

    def __init__(self, value: float, n: int, design="light"):
        self.value, self.n, self.design, self.env_overrides, self.name = value, n, design, {}, "const"

    def act(self, obs):
        return np.full((obs.shape[0], self.n), self.value)


def test_a_zero_residual_is_the_lqg_bit_for_bit():
    p = reduced_protocol_v2()
    cases = [{"kind": "release", "speed": v, "delta0_deg": 1.0, "freeplay_deg": 0.2, "guidance": g,
              "factors": {}, "condition": "", "seed_index": 0, "seed": 7 + k}
             for k, (v, g) in enumerate([(700.0, "hold"), (850.0, "steps"), (1000.0, "hold")])]
    ref = rollout_v2(lqg_v1("light"), cases, p)
    res = rollout_v2(ResidualPolicy(_Const(0.0, 1), {"base": "lqg+light"}), cases, p)
    assert np.array_equal(ref.delta_deg, res.delta_deg)
    assert np.array_equal(ref.electrical_power_w, res.electrical_power_w)


def test_the_lqg_filter_propagates_the_applied_voltage():
    """With a residual on top, the LQG's one-step prediction of the motor current follows the applied
    voltage; propagating its own action instead mispredicts it by the residual's effect."""
    venv = base_vec_env(V1, 2, {"randomize": {}, "speed": 700.0, "sensor_noise_deg": 0.0})
    venv.seed(0)
    obs = venv.reset()
    core = venv.venv
    told, blind = lqg_v1("light"), lqg_v1("light")
    for c in (told, blind):
        c.reset(EnvInfo(2, core.cfg, core.system, []))
    err_told, err_blind = [], []
    i_sys = core.system.idx["i"]
    for k in range(200):
        a = told.act(obs)
        blind.act(obs)
        if k > 20:  # the prediction x̂_{k|k-1} against the true current at step k
            i_true = core.states[:, i_sys]
            err_told.append(np.abs(told._xhat[:, told._model.idx["i"]] - i_true).mean())
            err_blind.append(np.abs(blind._xhat[:, blind._model.idx["i"]] - i_true).mean())
        applied = np.clip(a + 0.3 * math.sin(2 * math.pi * 40 * k * 1e-3), -1, 1)
        told.applied(applied)
        obs, *_ = venv.step(applied.astype(np.float32))
    assert np.mean(err_told) < 0.5 * np.mean(err_blind)


def test_reset_rows_restarts_one_row_as_a_fresh_controller():
    venv = base_vec_env(V1, 2, {"randomize": {}, "speed": 800.0})
    venv.seed(3)
    obs = venv.reset()
    core = venv.venv
    c = lqg_v1("light")
    c.reset(EnvInfo(2, core.cfg, core.system, []))
    for _ in range(30):
        obs, *_ = venv.step(c.act(obs).astype(np.float32))
    c.reset_rows(np.array([1]))
    a_batch = c.act(obs)
    fresh = lqg_v1("light")
    fresh.reset(EnvInfo(1, core.cfg, core.system, []))
    assert np.array_equal(a_batch[1], fresh.act(obs[1:2])[0])


def test_training_rate_noise_has_the_protocol_sigma_and_stays_with_its_frame():
    from agents.benchmark.rollout_v2 import rate_noise_layout

    clean = base_vec_env(V1, 16, {"sensor_noise_deg": 0.0})
    noisy = base_vec_env(V1, 16, {"sensor_noise_deg": 0.0})
    for v in (clean, noisy):
        v.seed(5)
    noisy, _ = wrap_training_env(noisy, {"rate_noise_deg_s": "protocol"}, seed=1, training=True)
    sigma, cols = rate_noise_layout(clean.venv.cfg, 0.005 * 100 * math.pi)
    o_c, o_n = clean.reset(), noisy.reset()
    diffs = []
    a = np.zeros((16, 1), np.float32)
    for _ in range(60):
        prev = o_n - o_c
        clean.step_async(a)
        o_c, _, done_c, _ = clean.step_wait()
        noisy.step_async(a)
        o_n, _, done_n, _ = noisy.step_wait()
        d = o_n - o_c
        keep = ~done_n
        # the middle frame now holds the noise the newest frame had one step before
        (c_s_new, _, _), (c_s_mid, _, _) = cols[-1], cols[-2]
        assert np.allclose(d[keep, c_s_mid], prev[keep, c_s_new], atol=1e-5)
        diffs.append(d[:, cols[-1][0]])
    assert np.std(np.concatenate(diffs)) == pytest.approx(sigma, rel=0.1)


def test_score_aligned_reward_terms():
    w = ScoreAlignedWeights()
    h, t = np.array([0.0, 0.02, 0.02, 0.0]), np.array([0.9, 0.9, 0.1, 0.9])
    r, terms = score_aligned_reward(h, t, np.array([0.0, 0.0, 0.0, 0.1]), np.zeros(4), np.zeros(4, bool), w)
    assert r[0] == 1.0  # at rest, no power: the full reward
    assert terms["oscillation"][1] == pytest.approx(1.0) and r[1] == pytest.approx(0.5)
    assert terms["oscillation"][2] == pytest.approx(w.early_weight)  # early in the episode: discounted
    assert terms["friction"][3] == pytest.approx(1.0) and r[3] == pytest.approx(0.5)
    r, _ = score_aligned_reward(np.zeros(1), np.ones(1), np.zeros(1), np.zeros(1), np.ones(1, bool), w)
    assert r[0] == 0.0  # divergence forfeits the step


def test_score_aligned_reward_in_info_and_the_flutter_charged():
    venv = base_vec_env(V1, 2, {"randomize": {}, "freeplay_deg": 0.2, "guidance": "hold"})
    venv.seed(0)
    venv, _ = wrap_training_env(venv, {"aligned_reward": {}}, seed=0, training=True)
    venv.venv.set_options([{"speed": 620.0}, {"speed": 1000.0}])  # PID alone: at rest / flutter
    venv.reset()
    total = np.zeros(2)
    for _ in range(600):
        venv.step_async(np.zeros((2, 1), np.float32))
        _, r, _, infos = venv.step_wait()
        total += r
        assert set(infos[0]["aligned_terms"]) == {"oscillation", "friction", "electrical", "friction_linear",
                                                  "friction_terminal"}
        assert infos[0]["reward_aligned"] == pytest.approx(float(r[0]))
    assert total[0] > 2 * total[1]


def test_speed_curriculum_widens_with_progress():
    venv = base_vec_env(V1, 32, {})
    venv.seed(0)
    venv, cur = wrap_training_env(venv, {"curriculum": {"start": [600, 700], "end": [600, 1100],
                                                        "ramp_fraction": 0.5}}, seed=0, training=True)
    core = venv.venv
    core.reset(seed=0)
    assert max(s["speed_m_s"] for s in core.scenarios) <= 700.0
    assert cur.set_progress(0.25) == (600.0, 900.0)
    cur.set_progress(1.0)
    core.reset(seed=0)
    assert max(s["speed_m_s"] for s in core.scenarios) > 900.0


def test_unknown_wrapper_option_is_one_line_exit_2(capsys):
    assert train.main(["--config", "configs/ppo_residual_lqg_v1.yaml", "--set", "wrappers.bogus=1",
                       "--no-progress-bar"]) == 2
    assert "wrappers: unknown keys ['bogus']" in capsys.readouterr().err


COMMON = ["--n-envs", "4", "--no-progress-bar", "--set", "env_kwargs.episode_duration=0.05",
          "--set", "eval.freq_steps=128", "--set", "eval.n_episodes=2", "--set", "checkpoint.freq_steps=128"]
FAST = [*COMMON, "--set", "hyperparams.n_steps=32", "--set", "hyperparams.batch_size=64",
        "--set", "hyperparams.n_epochs=1", "--eval-protocol", "v2-reduced"]
CONFIGS = ["configs/ppo_residual_semi_active_v1.yaml", "configs/ppo_residual_lqg_v1.yaml"]


@pytest.mark.parametrize("config", CONFIGS)
def test_residual_runs_train_load_and_score_under_protocol_v2(tmp_path, config):
    import json

    from agents.controllers import load_run

    run = tmp_path / "run"
    assert train.main(["--config", config, *FAST, "--total-timesteps", "256", "--run-dir", str(run)]) == 0
    ctrl = load_run(run)
    assert isinstance(ctrl, ResidualPolicy)
    assert ctrl.n_actions == (2 if "semi" in config else 1)
    res = json.loads((run / "eval_v2" / "results_v2.json").read_text())
    (r,) = res["controllers"].values()
    assert r["env_id"].endswith("SemiActive-v1" if "semi" in config else "Benchmark-v1")
    assert r["summary"]["lco_free_worst_m_s"]["mean"] >= 700.0  # it starts at its baseline's level


def test_sac_trains_on_the_semi_active_id(tmp_path):
    run = tmp_path / "sac"
    fast = [*COMMON, "--no-evaluate", "--set", "hyperparams.learning_starts=64",
            "--set", "hyperparams.batch_size=32", "--set", "hyperparams.buffer_size=2000"]
    assert train.main(["--config", "configs/ppo_residual_semi_active_v1.yaml", "--algo", "sac", *fast,
                       "--total-timesteps", "256", "--run-dir", str(run)]) == 0
    assert isinstance(__import__("agents.controllers").controllers.load_run(run), ResidualPolicy)


def test_from_results_with_a_name_combines_training_seeds(tmp_path):
    import json

    from agents.evaluate_v2 import main

    for k, b in enumerate(("pid+light", "pid+nominal")):
        assert main(["--reduced", "--baselines", b, "--out", str(tmp_path / f"s{k}")]) == 0
    files = ",".join(str(tmp_path / f"s{k}" / "results_v2.json") for k in range(2))
    assert main(["--from-results", files, "--name", "two-seeds", "--leaderboard", str(tmp_path)]) == 0
    (e,) = json.loads((tmp_path / "leaderboard.json").read_text())["methods"]
    assert (e["name"], e["seeds_over"], e["n_seeds"]) == ("two-seeds", "training seeds", 2)
