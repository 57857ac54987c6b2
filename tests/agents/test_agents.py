"""The controller interface, the baselines and the evaluation protocol (reduced)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from agents.controllers import (
    Controller,
    EnvInfo,
    FinRateFeedback,
    LQGAugment,
    LQGWeights,
    ZeroAction,
    design_model,
    discretise,
    lqg_gains,
    physical,
)
from agents.evaluate import (
    BASELINES,
    PROTOCOL_VERSION,
    Protocol,
    add_parser,
    baseline_controllers,
    evaluate,
    guidance_cases,
    main,
    onset_speeds,
    reduced_protocol,
    release_cases,
    rollout,
    run_metrics,
    target_check,
)
from flutter_env.envs import scenario_config
from flutter_env.envs.fin_flutter import build_system

TINY = reduced_protocol(speeds=(700.0, 950.0), duration=0.3, window=0.15)


@pytest.fixture(scope="module")
def env_info():
    cfg = scenario_config("flutter_env/FinFlutter-LightFriction-v0")
    return EnvInfo(4, cfg, build_system(cfg))


class Bias(Controller):
    """A new method in one class: a constant small augmentation."""

    name = "bias"
    design = "light"

    def act(self, obs):
        return np.full((obs.shape[0], 1), 0.01)


class AngleFeedback(Controller):
    """Feeds the (noisy) measured fin angle back: sees the sensor-noise realisation."""

    name = "angle-fb"

    def act(self, obs):
        return np.clip(0.01 * obs[:, 2:3], -1, 1)


def test_every_baseline_honours_the_interface(env_info):
    obs = np.random.default_rng(0).normal(size=(4, 9)).astype(np.float32)
    obs[:, 8] = 850.0 / env_info.config.speed_max
    names = set()
    for c in baseline_controllers("all"):
        assert isinstance(c, Controller)
        assert c.name not in names
        names.add(c.name)
        c.reset(env_info)
        a = c.act(obs)
        assert a.shape == (4, 1) and np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)
        d = json.loads(json.dumps(c.describe()))
        assert d["name"] == c.name
    assert names == set(BASELINES)
    with pytest.raises(ValueError, match="unknown baseline"):
        baseline_controllers("pid+nominal,nope")


def test_fin_rate_feedback_is_gain_times_measured_rate(env_info):
    c = FinRateFeedback(2.0, max_voltage=10.0)
    c.reset(env_info)
    obs = np.zeros((4, 9), np.float32)
    obs[:, 3] = [0.0, 0.1, -0.1, 5.0]
    rate = physical(obs, env_info.config, env_info.system)["delta_dot"]
    a = c.act(obs)[:, 0]
    np.testing.assert_allclose(a, np.clip(2.0 * rate / 10.0, -1, 1), rtol=1e-6)
    assert a[1] > 0 and a[2] < 0 and a[3] == 1.0


def test_lqr_part_stabilises_the_linear_model_beyond_flutter(env_info):
    """The full-state discrete LQR closes a stable loop at 900 m/s, where the PID alone flutters."""
    from flutter_env.model.assembly import IN_UAUG

    model = design_model(env_info.system)
    w = LQGWeights(r=1e4, q_rate_only=True)
    g = lqg_gains(model, 900.0, w, 1e-3, 28.0)
    A, B = model.linear_system(900.0, 1)
    Ad, Bd = discretise(np.asarray(A), np.asarray(B)[:, [IN_UAUG]], 1e-3)
    assert np.abs(np.linalg.eigvals(Ad)).max() > 1.0  # open loop (PID only) unstable
    assert np.abs(np.linalg.eigvals(Ad + Bd @ g["K"][None, :])).max() < 1.0
    # the Kalman filter's error dynamics are stable
    C, L = g["C"], g["L"]
    assert np.abs(np.linalg.eigvals(Ad - Ad @ L @ C)).max() < 1.0


def test_custom_controller_plugs_into_the_protocol(tmp_path):
    res = evaluate([Bias(), ZeroAction("light")], TINY, out_dir=tmp_path, plots=True, progress=False)
    assert set(res["controllers"]) == {"bias", "pid+light"}
    for name in (
        "results.json",
        "results.md",
        "amplitude_vs_speed.png",
        "tradeoff_power_vs_onset.png",
        "time_histories.png",
    ):
        assert (tmp_path / name).stat().st_size > 0
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["protocol_version"] == PROTOCOL_VERSION
    s = data["controllers"]["pid+light"]["summary"]
    assert s["divergence_rate"]["mean"] is not None
    assert "| bias |" in (tmp_path / "results.md").read_text()
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_zero_action_is_deterministic_and_classifies_the_known_cases():
    """PID alone, light sheet: converges at 700 m/s, diverges at 950 m/s (docs/model.md)."""
    p = reduced_protocol(speeds=(700.0, 950.0), duration=0.6, window=0.3, seeds=(0, 1))
    a = run_metrics(rollout(ZeroAction("light"), release_cases(p), p), p)
    b = run_metrics(rollout(ZeroAction("light"), release_cases(p), p), p)
    assert a == b
    by = {(r["speed"], r["seed_index"]): r for r in a}
    assert not by[(700.0, 0)]["oscillating"] and by[(950.0, 0)]["diverged"]
    # the sensor noise is on the observation only: the PID alone is blind to the seed,
    # a controller that feeds the measurement back is not
    assert by[(700.0, 0)]["electrical_power_w"] == by[(700.0, 1)]["electrical_power_w"]
    fb = run_metrics(rollout(AngleFeedback(), release_cases(p), p), p)
    assert fb[0]["electrical_power_w"] != fb[2]["electrical_power_w"]
    onset, free = onset_speeds([r for r in a if r["seed_index"] == 0], p.speeds)
    assert (onset, free) == (950.0, 700.0)


def test_guidance_runs_track_and_report_power():
    ro = rollout(ZeroAction("nominal"), guidance_cases(TINY), TINY, guidance=True)
    (m,) = run_metrics(ro, TINY)
    assert m["guidance"] == "steps" and m["tracking_rms_deg"] is not None
    assert m["electrical_power_w"] > 0 and m["friction_power_w"] >= 0


def test_lqg_runs_in_the_batch(env_info):
    ro = rollout(LQGAugment(LQGWeights(r=1e4, q_rate_only=True), max_voltage=28.0), release_cases(TINY), TINY)
    assert ro.action.shape == (300, 2) and np.abs(ro.action).max() <= 1.0
    assert ro.n_clipped.sum() == 0


def test_onset_and_target_rules():
    runs = [{"speed": v, "oscillating": o} for v, o in [(700, False), (800, True), (900, False)]]
    assert onset_speeds(runs, [700, 800, 900]) == (800, 700)
    assert onset_speeds([{"speed": 700, "oscillating": True}], [700]) == (700, None)
    assert onset_speeds([{"speed": 700, "oscillating": False}], [700]) == (None, 700)

    def summ(on, pf, pr):
        return {
            "onset_ref_m_s": {"mean": on},
            "friction_power_guidance_w": {"mean": pf},
            "friction_power_release_w": {"mean": pr},
            "no_onset_within_protocol_ref": False,
        }

    nom = summ(850.0, 0.2, 0.05)
    assert target_check(summ(1000.0, 0.03, 0.005), nom)["met"]
    assert not target_check(summ(950.0, 0.03, 0.005), nom)["met"]  # +11.8 %
    assert not target_check(summ(1000.0, 0.05, 0.005), nom)["met"]  # -75 %


def test_protocol_is_documented_and_versioned():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "agents" / "protocol.md").read_text()
    assert f"v{PROTOCOL_VERSION}" in text
    p = Protocol()
    for v in p.speeds:
        assert f"{v:g}" in text
    assert len(release_cases(p)) == len(p.speeds) * 9 * len(p.seeds)
    assert min(p.speeds) < 767.0 < max(p.speeds)


def test_cli_main_and_parser(tmp_path, capsys):
    import argparse

    assert (
        main(
            [
                "--reduced",
                "--baselines",
                "pid+light",
                "--out",
                str(tmp_path),
                "--no-plots",
                "--quiet",
                "--seeds",
                "0",
            ]
        )
        == 0
    )
    assert (tmp_path / "results.json").exists() and "pid+light" in capsys.readouterr().out
    assert main(["--baselines", "none", "--out", str(tmp_path)]) == 2
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="command")
    add_parser(sub)
    args = ap.parse_args(["evaluate", "--reduced", "--baselines", "pid+none"])
    assert args.func.__name__ == "run" and args.reduced and math.isfinite(len(args.baselines))


def test_all_baselines_on_the_reduced_protocol():
    res = evaluate(baseline_controllers("all"), TINY, plots=False, progress=False)
    assert set(res["controllers"]) == set(BASELINES)
    for r in res["controllers"].values():
        assert "target_vs_nominal" in r and r["summary"]["onset_ref_m_s"]["mean"] in TINY.speeds
    # the nominal sheet loses more power in service than the light one
    c = res["controllers"]
    assert (
        c["pid+nominal"]["summary"]["friction_power_guidance_w"]["mean"]
        > c["pid+light"]["summary"]["friction_power_guidance_w"]["mean"]
        > 0
    )
    assert c["pid+none"]["summary"]["friction_power_guidance_w"]["mean"] == 0


def test_design_script_quick(tmp_path):
    import yaml

    from agents.design_classical import main as design_main

    assert design_main(["--quick", "--out", str(tmp_path)]) == 0  # model v1 by default
    gains = yaml.safe_load((tmp_path / "classical_gains_v1.yaml").read_text())
    assert gains["fin_rate"]["gain_v_per_rad_s"] > 0 and "weights" in gains["lqg"]
    assert gains["env_id"].endswith("-v1") and gains["model"] == "v1"
    fc = yaml.safe_load((tmp_path / "passive_fc_v1.yaml").read_text())
    assert fc["best_fc_factor"] in [row["fc_factor"] for row in fc["tried"]]


def test_committed_ppo_policy_loads_and_runs():
    pytest.importorskip("stable_baselines3")
    from pathlib import Path

    from agents.controllers import SB3Policy, load_run

    run = Path(__file__).resolve().parents[2] / "agents" / "data" / "runs" / "ppo_light_friction_s0"
    pol = load_run(run)
    assert isinstance(pol, SB3Policy) and pol.env_overrides["frame_stack"] == 3
    p = reduced_protocol(speeds=(700.0,), duration=0.6)
    (m,) = run_metrics(rollout(pol, release_cases(p), p), p)
    assert not m["oscillating"]  # the trained policy keeps the fin at rest at 700 m/s
