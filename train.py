"""Train a Stable-Baselines3 agent that augments the fin actuator's PID to suppress flutter/LCO.

    python train.py --config configs/ppo_light_friction.yaml          # the default (~15 min, 2 cores)
    python train.py --config configs/sac_light_friction.yaml --seed 3
    python train.py --config configs/ppo_light_friction.yaml --set hyperparams.learning_rate=1e-4 \\
        --set env_kwargs.reward.friction=1.0 --total-timesteps 200000 --run-dir runs/try
    python train.py --run-dir runs/try --resume                       # continue an interrupted run

Config files (``configs/*.yaml``) follow the RL Zoo: hyperparameters keyed by env id and
algorithm, plus env kwargs (reward weights, randomisation), the seed and the budget.
Every run gets its own folder::

    config.yaml          resolved config (after --set overrides)    command.txt  command line(s)
    seed.txt             the seed                                     training.json  every segment
    policy.pt            final policy weights (torch state dict)      vecnormalize.npz  its statistics
    model.zip            final model, SB3-native                      vecnormalize.pkl  SB3-native
    best_*               the same four for the best evaluated model   eval_log/    every evaluation,
    checkpoints/         periodic checkpoints, latest.json                          best.json
    monitor/             episode logs (csv)                           tb/          TensorBoard logs
    train.lock           held while a train.py works in the folder   eval/        benchmark results

A run folder is data, not code: ``agents.controllers.load_run`` and ``--resume`` read the
pickle-free files (``agents/runfiles.py``); ``--allow-pickle`` opts in to the pickles of
older runs. Every file is written to a temporary file and renamed (``os.replace``); a
checkpoint is taken at a rollout start (so every counted step has been trained on), and
``latest.json`` is rewritten before old checkpoints are deleted. ``--resume`` continues
from the newest intact checkpoint (falling back along its history), with its
VecNormalize statistics, replay buffer (off-policy) and timestep counter; the evaluation
log, the best score (the best model is replaced only when beaten) and ``training.json``
carry over. Ctrl-C stops at the next step with a checkpoint (twice: at once); a second
``train.py`` on the same folder is refused, the lock of a killed one taken over. SB3
trains in whole rollouts, so the step count actually run is stated before training
starts (e.g. PPO rounds ``--total-timesteps`` up to a multiple of ``n_steps × n_envs``).
At the end the trained policy runs the benchmark protocol (``agents/protocol.md``)
next to the PID-only baselines, unless ``--no-evaluate``.
"""

from __future__ import annotations

import argparse
import ast
import copy
import inspect
import os
import shlex
import sys
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numba
import numpy as np
import yaml

from agents.resume import resume_model
from agents.runfiles import activation
from agents.training import make_callbacks, planned_timesteps, save_model_files, warm_up_kernels
from agents.wrappers import check_wrappers
from flutter_env.errors import OutputError, ParameterError

ALGOS = ("ppo", "sac", "td3")
EVAL_PROTOCOLS = ("full", "reduced", "v2", "v2-reduced")  # v1's (agents/protocol.md), v2's (protocol_v2.md)
DEFAULT_CONFIG = "configs/ppo_light_friction.yaml"


@dataclass
class Args:
    """Command-line arguments of train.py (each field is a flag: ``--total-timesteps`` etc.)."""

    config: str = DEFAULT_CONFIG
    """YAML config (RL-Zoo style, see configs/); ignored with --resume (the run's config.yaml is used)"""
    algo: str | None = None
    """algorithm: ppo | sac | td3 (default: the config's ``algo``)"""
    env_id: str | None = None
    """registered env id (default: the config's ``env_id``)"""
    total_timesteps: int | None = None
    """training budget in env steps (default: the config's ``n_timesteps``); with --resume, the new total"""
    seed: int | None = None
    """random seed of the run: env scenarios, network init, exploration (default: the config's ``seed``)"""
    n_envs: int | None = None
    """parallel environments of the batched env (default: the config's ``n_envs``)"""
    run_dir: str | None = None
    """run folder (default: runs/<config name>_s<seed>, with _<algo> if --algo differs from the name)"""
    resume: bool = False
    """continue the run in --run-dir from its latest checkpoint"""
    set: list[str] = field(default_factory=list)
    """override any config entry: --set hyperparams.learning_rate=1e-4 --set env_kwargs.speed=900"""
    evaluate: bool = True
    """run the benchmark protocol on the trained policy at the end (--no-evaluate to skip)"""
    eval_protocol: str | None = None
    """final evaluation: full | reduced (protocol v1), v2 | v2-reduced (default: evaluation.protocol)"""
    progress_bar: bool = True
    """show a progress bar (--no-progress-bar to hide)"""
    torch_threads: int = 1
    """torch CPU threads"""
    env_threads: int = 1
    """numba threads of the batched env's compiled step (1 to the machine's cores). With 64 envs the
    env and the learner take turns, and idle numba threads waiting for the next step take CPU from
    torch: on 2 cores the main config ran at 30.5 k steps/s with 1 and 15.7 k with 2 (measured, 0.4.0).
    Results do not depend on it (each sub-env is stepped by one thread either way)."""
    device: str = "cpu"
    """torch device"""
    verbose: int = 0
    """SB3 verbosity (0, 1, 2)"""
    allow_pickle: bool = False
    """resume from pickled checkpoint files (.pkl of older runs): runs code from them, trusted runs only"""


def field_docs(cls) -> dict[str, str]:
    """The attribute docstrings of a dataclass (the string literal under each field)."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body
    docs = {}
    for a, b in zip(body, body[1:], strict=False):
        if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant):
            docs[a.target.id] = str(b.value.value)
    return docs


def parse_args(argv: list[str] | None = None) -> Args:
    """Argparse from :class:`Args`: one flag per field, help from the field docstrings."""
    docs = field_docs(Args)
    ap = argparse.ArgumentParser(
        prog="train.py",
        description=__doc__.splitlines()[0],
    )
    for f in fields(Args):
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not field else None
        if f.type in (bool, "bool"):
            ap.add_argument(flag, action=argparse.BooleanOptionalAction, default=default, help=docs[f.name])
        elif f.name == "set":
            ap.add_argument(
                flag, dest="set", action="append", default=[], metavar="KEY=VALUE", help=docs[f.name]
            )
        else:
            typ = int if "int" in str(f.type) else str
            kw: dict[str, Any] = {"type": typ, "default": default, "help": docs[f.name]}
            if f.name == "algo":
                kw["choices"] = ALGOS
            if f.name == "eval_protocol":
                kw["choices"] = EVAL_PROTOCOLS
            ap.add_argument(flag, **kw)
    ns = ap.parse_args(argv)
    if not 1 <= ns.env_threads <= numba.config.NUMBA_NUM_THREADS:
        ap.error(f"--env-threads must be in 1..{numba.config.NUMBA_NUM_THREADS} (got {ns.env_threads})")
    return Args(**vars(ns))


# ----------------------------------------------------------------------------- config
def set_dotted(cfg: dict, key: str, value: Any) -> None:
    """``cfg['a']['b'] = value`` for ``key = 'a.b'`` (creates mappings on the way)."""
    parts = key.split(".")
    d = cfg
    for p in parts[:-1]:
        if not isinstance(d.get(p), dict):
            d[p] = {}
        d = d[p]
    d[parts[-1]] = value


def parse_override(item: str) -> tuple[str, Any]:
    """``'a.b=1e-4'`` → ``('a.b', 1e-4)``; values are YAML (numbers, lists, mappings, strings)."""
    if "=" not in item:
        raise SystemExit(f"train.py: error: --set needs KEY=VALUE (got {item!r})")
    k, v = item.split("=", 1)
    try:
        val = yaml.safe_load(v)
    except (yaml.YAMLError, ValueError, RecursionError):
        raise SystemExit(
            f"train.py: error: --set {k.strip()}: {v[:40]!r} is not a valid YAML value"
        ) from None
    if isinstance(val, str):  # YAML 1.1 reads 1e-4 as a string
        try:
            val = float(val)
        except ValueError:
            pass
    return k.strip(), val


def resolve_config(args: Args) -> dict:
    """The run's full config: the YAML file, the algo/env section, command-line overrides."""
    from flutter_env.config import flatten_mapping, read_yaml_file

    raw = read_yaml_file(args.config, "--config file")
    if not isinstance(raw, dict):
        raise SystemExit(f"train.py: error: {args.config} must be a mapping (got {type(raw).__name__})")
    flatten_mapping(raw, f"--config file '{args.config}'")  # refuses recursive anchors and alias bombs
    try:
        return _resolve(args, raw)
    except (TypeError, ValueError, AttributeError) as exc:
        raise SystemExit(f"train.py: error: {args.config}: bad value ({exc})") from None


def _resolve(args: Args, raw: dict) -> dict:
    algo = (args.algo or raw.get("algo", "ppo")).lower()
    env_id = args.env_id or raw.get("env_id", "flutter_env/FinFlutter-LightFriction-v0")
    section = raw.get(env_id)
    if not isinstance(section, dict) or algo not in section:
        avail = [f"{k}: {sorted(v)}" for k, v in raw.items() if isinstance(v, dict) and "/" in k]
        raise SystemExit(
            f"train.py: error: {args.config} has no hyperparameters for {env_id} / {algo} (has {avail})"
        )
    hp = copy.deepcopy(section[algo])
    cfg = {
        "algo": algo,
        "env_id": env_id,
        "seed": int(raw.get("seed", 0)),
        "n_timesteps": int(float(hp.pop("n_timesteps", 100_000))),
        "n_envs": int(hp.pop("n_envs", 16)),
        "policy": hp.pop("policy", "MlpPolicy"),
        "normalize": hp.pop("normalize", {"norm_obs": True, "norm_reward": True}),
        "hyperparams": hp,
        "env_kwargs": copy.deepcopy(raw.get("env_kwargs", {})),
        "eval": {"freq_steps": 50_000, "n_episodes": 32, "seed": 12345, **raw.get("eval", {})},
        "checkpoint": {"freq_steps": 100_000, "keep": 2, "replay_buffer": True, **raw.get("checkpoint", {})},
        "evaluation": {
            "protocol": "full",
            "baselines": "pid+nominal,pid+light",
            "which": "best",
            **raw.get("evaluation", {}),
        },
        "budget": raw.get("budget", {}),
        "reward_shaping": raw.get("reward_shaping", {}),  # pre-0.2 form: see legacy_shaping
        "wrappers": copy.deepcopy(raw.get("wrappers") or {}),  # training-side options: agents/wrappers.py
        "source_config": str(args.config),
    }
    if args.seed is not None:
        cfg["seed"] = int(args.seed)
    if args.total_timesteps is not None:
        cfg["n_timesteps"] = int(args.total_timesteps)
    if args.n_envs is not None:
        cfg["n_envs"] = int(args.n_envs)
    if args.eval_protocol is not None:
        cfg["evaluation"]["protocol"] = args.eval_protocol
    cfg["overrides"] = list(args.set)
    for item in args.set:
        k, v = parse_override(item)
        set_dotted(cfg, k, v)
    check_wrappers(cfg["wrappers"])
    return legacy_shaping(cfg)


# ----------------------------------------------------------------------------- building blocks
def make_env(cfg: dict, n_envs: int, seed: int, run_dir: Path | None = None, monitor_name: str = "train",
             score_unshaped: bool = False):
    """SB3 VecEnv over the batched env, with the config's ``wrappers`` (``agents/wrappers.py``: rate
    noise, score-aligned reward, residual on a baseline, speed curriculum), + VecMonitor logs in
    run_dir/monitor. The training env's speed curriculum (or None) is its ``curriculum`` attribute.

    ``score_unshaped`` (the evaluation env): VecMonitor, hence ``evaluate_policy`` and the
    best-model choice, sums the env's weighted reward (``info["reward_unshaped"]`` of a shaped
    env such as the benchmark id), as runs of the pre-0.2 configs did (their transform sat
    above the VecMonitor), so that the same config picks the same best model; with the
    score-aligned reward it sums that one (the training objective) and has no curriculum.
    """
    from stable_baselines3.common.vec_env import VecMonitor

    from agents.wrappers import base_vec_env, wrap_training_env

    venv = base_vec_env(cfg["env_id"], n_envs, cfg["env_kwargs"])
    venv.seed(seed)
    wrappers = cfg.get("wrappers") or {}
    shaped = venv.venv.cfg.shaping.mode != "none"
    try:
        venv, curriculum = wrap_training_env(venv, wrappers, seed, training=not score_unshaped)
    except ValueError as exc:
        raise SystemExit(f"train.py: error: {exc}") from None
    if score_unshaped and shaped and wrappers.get("aligned_reward") is None:
        venv = UnshapedReward(venv)
    fname = None
    if run_dir is not None:
        (run_dir / "monitor").mkdir(parents=True, exist_ok=True)
        fname = str(run_dir / "monitor" / monitor_name)
    mon = VecMonitor(venv, filename=fname, info_keywords=("friction_energy_j",))
    mon.curriculum = curriculum
    return mon


def UnshapedReward(venv):  # noqa: N802 — lazy SB3 import
    """``venv`` with each step's reward replaced by the env's weighted one, ``info["reward_unshaped"]``."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class _UnshapedReward(VecEnvWrapper):
        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            obs, _rew, done, infos = self.venv.step_wait()
            rew = np.array([inf["reward_unshaped"] for inf in infos], dtype=np.float32)
            return obs, rew, done, infos

    return _UnshapedReward(venv)


def legacy_shaping(cfg: dict) -> dict:
    """``cfg`` with a pre-0.2 ``reward_shaping`` section moved into the env's own ``shaping``.

    The configs of version 0.1 (``configs/ppo_light_friction_legacy.yaml``, and the
    config.yaml of their run folders) shaped the reward with a wrapper of train.py; the env
    now shapes it itself (:class:`flutter_env.envs.rewards.RewardShaping`, the same fields and
    the same arithmetic, bit for bit: tests/envs/test_benchmark_task.py), so the section
    becomes ``env_kwargs.shaping``. An id that already shapes its reward refuses a second one.
    """
    sh = dict(cfg.pop("reward_shaping", None) or {})
    if sh.get("mode", "none") == "none":
        return cfg
    from flutter_env.envs import scenario_config

    if scenario_config(cfg["env_id"], **cfg["env_kwargs"]).shaping.mode != "none":
        raise SystemExit(
            f"train.py: error: {cfg['env_id']} already shapes its reward; "
            "drop the config's reward_shaping section"
        )
    cfg["env_kwargs"] = {**cfg["env_kwargs"], "shaping": sh}
    return cfg


def algo_class(algo: str):
    import stable_baselines3 as sb3

    classes = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}
    if algo not in classes:
        raise SystemExit(f"train.py: error: algo must be one of {', '.join(ALGOS)} (got {algo!r})")
    return classes[algo]


def build_hyperparams(cfg: dict, n_actions: int = 1) -> dict:
    """SB3 constructor kwargs from the config (action noise, schedules, policy_kwargs)."""
    hp = copy.deepcopy(cfg["hyperparams"])
    noise = hp.pop("action_noise", None)
    if noise:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        kind, sigma = noise.get("type", "normal"), float(noise.get("sigma", 0.1))
        cls = NormalActionNoise if kind == "normal" else OrnsteinUhlenbeckActionNoise
        hp["action_noise"] = cls(np.zeros(n_actions), sigma * np.ones(n_actions))
    for k in ("learning_rate", "clip_range"):
        v = hp.get(k)
        if isinstance(v, str) and v.startswith("lin_"):
            v0 = float(v[4:])
            hp[k] = lambda p, v0=v0: p * v0
        elif isinstance(v, str):
            hp[k] = float(v)
    pk = hp.get("policy_kwargs")
    if isinstance(pk, dict) and isinstance(pk.get("activation_fn"), str):
        pk["activation_fn"] = activation(pk["activation_fn"])
    for k in ("buffer_size", "batch_size", "n_steps", "learning_starts", "gradient_steps", "n_epochs"):
        if k in hp:
            hp[k] = int(float(hp[k]))
    if isinstance(hp.get("train_freq"), list):
        hp["train_freq"] = tuple(hp["train_freq"])
    return hp


# ----------------------------------------------------------------------------- main
def default_run_dir(cfg: dict) -> Path:
    """runs/<config name>[_<algo> when the name does not say it]_s<seed>."""
    stem = Path(cfg["source_config"]).stem
    tag = stem if cfg["algo"] in stem.split("_") else f"{stem}_{cfg['algo']}"
    return Path("runs") / f"{tag}_s{cfg['seed']}"


def _resume_config(args: Args, run_dir: Path) -> dict:
    """The config of the run in ``run_dir`` (its config.yaml, safe YAML) with budget-like overrides."""
    from agents.runfiles import run_config

    try:
        cfg = run_config(run_dir)
    except ValueError as exc:
        raise SystemExit(f"train.py: error: {run_dir} holds no run to resume ({exc})") from None
    if args.total_timesteps is not None:
        cfg["n_timesteps"] = int(args.total_timesteps)
    for item in args.set:  # only budget-like overrides make sense here, but allow any
        k, v = parse_override(item)
        set_dotted(cfg, k, v)
    if args.eval_protocol is not None:
        cfg["evaluation"]["protocol"] = args.eval_protocol
    return legacy_shaping(cfg)


def _custom_objects(cfg: dict) -> dict:
    """Load-time replacements rebuilt from the config: schedules and action noise (not picklable
    across versions, and a run folder is data, not code)."""
    hp = build_hyperparams(cfg)
    return {k: hp[k] for k in ("learning_rate", "clip_range", "action_noise") if k in hp}


def _new_model(cls, cfg: dict, venv, args: Args, run_dir: Path):
    from stable_baselines3.common.vec_env import VecNormalize

    norm = cfg["normalize"] or {}
    if norm:
        venv = VecNormalize(venv, gamma=float(cfg["hyperparams"].get("gamma", 0.99)), **norm)
    try:
        return cls(
            cfg["policy"],
            venv,
            seed=int(cfg["seed"]),
            device=args.device,
            verbose=args.verbose,
            tensorboard_log=str(run_dir / "tb"),
            **build_hyperparams(cfg),
        )
    except TypeError as exc:
        raise SystemExit(f"train.py: error: bad hyperparameters for {cfg['algo']}: {exc}") from None


def train(args: Args, extra_callbacks: list | None = None, argv: list[str] | None = None) -> Path:
    """Train (or resume) a run; return its folder. One process per run folder (a lock)."""
    from agents.runstate import RunLock, RunLockedError

    if args.resume:
        if not args.run_dir:
            raise SystemExit("train.py: error: --resume needs --run-dir")
        run_dir = Path(args.run_dir)
        cfg = None
    else:
        cfg = resolve_config(args)
        run_dir = Path(args.run_dir) if args.run_dir else default_run_dir(cfg)
    if args.resume and not (run_dir / "config.yaml").is_file():
        raise SystemExit(f"train.py: error: {run_dir} holds no run to resume (no config.yaml)")
    try:
        with RunLock(run_dir):
            return _train_locked(args, cfg, run_dir, extra_callbacks, argv)
    except RunLockedError as exc:
        raise SystemExit(f"train.py: error: {exc}") from None
    except OutputError as exc:
        raise SystemExit(f"train.py: error: {exc}") from None
    except OSError as exc:  # the run folder itself: a file, read-only, disk full, ...
        raise SystemExit(f"train.py: error: cannot use {run_dir} as run folder: {exc.strerror}") from None


def _train_locked(args: Args, cfg: dict | None, run_dir: Path, extra_callbacks, argv) -> Path:
    import signal

    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.runstate import TrainingHistory, checkpoint_candidates, save_checkpoint
    from flutter_env.io import remove_orphans, write_text

    for folder in (run_dir, run_dir / "checkpoints", run_dir / "eval_log"):
        for p in remove_orphans(folder) if folder.is_dir() else ():
            print(f"train.py: removed {p.name}, left by an interrupted write", file=sys.stderr)
    torch.set_num_threads(max(int(args.torch_threads), 1))
    numba.set_num_threads(int(args.env_threads))
    torch.set_flush_denormal(True)  # a denormal activation makes a CPU tanh layer ~10× slower (measured)
    cmdline = "python train.py " + " ".join(shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
    resume = cfg is None
    if resume:
        cfg = _resume_config(args, run_dir)
        if not checkpoint_candidates(run_dir / "checkpoints"):
            raise SystemExit(f"train.py: error: no checkpoint in {run_dir / 'checkpoints'} to resume from")
    elif checkpoint_candidates(run_dir / "checkpoints"):
        raise SystemExit(f"train.py: error: {run_dir} already holds a run; use --resume or another --run-dir")
    write_text(run_dir / "config.yaml", yaml.safe_dump(cfg, sort_keys=False))
    with open(run_dir / "command.txt", "a") as f:
        f.write(cmdline + "\n")
    write_text(run_dir / "seed.txt", f"{cfg['seed']}\n")
    seed, n_envs, total = int(cfg["seed"]), int(cfg["n_envs"]), int(cfg["n_timesteps"])
    warm_up_kernels(cfg)
    set_random_seed(seed)
    cls = algo_class(cfg["algo"])
    n_resume = len(list((run_dir / "monitor").glob("train*.monitor.csv"))) if resume else 0
    tag = f"_resume{n_resume}" if n_resume else ""
    venv = make_env(cfg, n_envs, seed + 1000 * n_resume, run_dir, f"train{tag}")
    eval_env = make_env(cfg, max(min(int(cfg["eval"]["n_episodes"]), 64), 1), int(cfg["eval"]["seed"]),
                        run_dir, f"eval{tag}", score_unshaped=True)
    model = (
        resume_model(cfg, run_dir, venv, device=args.device, allow_pickle=args.allow_pickle,
                     custom_objects=_custom_objects(cfg))[0]
        if resume
        else _new_model(cls, cfg, venv, args, run_dir)
    )
    norm = cfg["normalize"] or {}
    if norm:
        eval_env = VecNormalize(
            eval_env, training=False, norm_obs=norm.get("norm_obs", True), norm_reward=False
        )
    start = int(model.num_timesteps)
    planned, why = planned_timesteps(cfg, start, total)
    print(f"train.py: {cfg['algo']} from {start} to {why}", file=sys.stderr)
    history = TrainingHistory(run_dir / "training.json")
    history.start(cmdline, start, planned)
    callbacks, run_cb = make_callbacks(cfg, run_dir, eval_env, n_envs, args.progress_bar, planned, history)
    more = list(extra_callbacks or [])
    if venv.curriculum is not None:
        from agents.wrappers import CurriculumCallback

        more.insert(0, CurriculumCallback(venv.curriculum, planned))
    if more:
        from stable_baselines3.common.callbacks import CallbackList

        callbacks = CallbackList([callbacks, *more])

    def on_sigint(signum, frame):  # first Ctrl-C: stop at the next step, cleanly; second: now
        signal.signal(signal.SIGINT, signal.default_int_handler)
        run_cb.stop_reason = "interrupted"
        print("\ntrain.py: stopping after this step (Ctrl-C again to abort at once)", file=sys.stderr)

    old_handler = signal.signal(signal.SIGINT, on_sigint)
    t0 = time.perf_counter()
    try:
        if total > start:
            model.learn(
                total - start,
                callback=callbacks,
                reset_num_timesteps=not resume,
                tb_log_name=cfg["algo"],
                progress_bar=False,
            )
    except KeyboardInterrupt:
        run_cb.stop_reason = "interrupted"
    finally:
        signal.signal(signal.SIGINT, old_handler)
    if run_cb.stop_reason is not None:  # the partial rollout was not trained on: do not count it
        model.num_timesteps = run_cb.trained
    wall = time.perf_counter() - t0
    reason = run_cb.stop_reason or "final"
    ckc = cfg["checkpoint"]
    save_checkpoint(
        model, run_dir / "checkpoints", ckc.get("keep", 2), ckc.get("replay_buffer", True), reason
    )
    stopped_by = {
        "time_limit": "wall-clock cap (budget.max_train_minutes)",
        "interrupted": "interrupted",
        "final": "step budget",
    }[reason]
    status = {"final": "completed"}.get(reason, reason)
    history.write(int(model.num_timesteps), status, stopped_by)
    if reason == "interrupted":
        print(
            f"interrupted at {model.num_timesteps} steps; checkpoint written. Continue with:\n"
            f"  python train.py --run-dir {run_dir} --resume",
            file=sys.stderr,
        )
        raise KeyboardInterrupt
    if cfg["eval"].get("freq_steps", 0) > 0:
        if getattr(run_cb, "model", None) is None:  # nothing trained in this segment (budget reached)
            run_cb.init_callback(model)
        run_cb.evaluate()  # the final policy competes for the best model too
    save_model_files(model, run_dir)
    venv.close()
    print(
        f"trained {cfg['algo']} to {model.num_timesteps} steps in {wall:.0f} s -> {run_dir}", file=sys.stderr
    )
    if args.evaluate:
        run_evaluation(run_dir, cfg, progress=args.progress_bar)
    return run_dir


def run_evaluation(run_dir: Path, cfg: dict, progress: bool = True) -> dict:
    """The benchmark protocol on the trained policy (+ the configured baselines) into run_dir/eval."""
    from dataclasses import replace

    from agents.controllers import load_run
    from agents.evaluate import Protocol, baseline_controllers, evaluate, reduced_protocol

    ev = cfg["evaluation"]
    if str(ev.get("protocol")).startswith("v2"):
        return run_evaluation_v2(run_dir, cfg)
    protocol = reduced_protocol() if ev.get("protocol") == "reduced" else Protocol()
    if ev.get("seeds"):
        protocol = replace(protocol, seeds=tuple(ev["seeds"]))
    which = ev.get("which", "best")
    ctrls = [
        load_run(run_dir, which=w, name=f"rl-{cfg['algo']}({w})+light")
        for w in (("best", "final") if which == "both" else (which,))
    ]
    if ev.get("baselines"):
        ctrls += baseline_controllers(ev["baselines"])
    t0 = time.perf_counter()
    res = evaluate(
        ctrls,
        protocol,
        out_dir=run_dir / "eval",
        plots=True,
        progress=progress,
        command=f"train.py final evaluation of {run_dir}",
    )
    print(res["table_markdown"])
    print(
        f"evaluation ({time.perf_counter() - t0:.0f} s): {run_dir / 'eval' / 'results.md'}", file=sys.stderr
    )
    return res


def run_evaluation_v2(run_dir: Path, cfg: dict) -> dict:
    """Protocol v2 (``agents/protocol_v2.md``) on the trained policy into run_dir/eval_v2/results_v2.json."""
    from agents.benchmark.protocol_v2 import ProtocolV2, reduced_protocol_v2
    from agents.controllers import load_run
    from agents.evaluate_v2 import evaluate_controller_v2
    from flutter_env.io import write_text
    from flutter_env.strict_json import dumps

    ev = cfg["evaluation"]
    protocol = reduced_protocol_v2() if ev.get("protocol") == "v2-reduced" else ProtocolV2()
    which = ev.get("which", "best")
    ctrl = load_run(run_dir, which=which if which in ("best", "final") else "best")
    res = evaluate_controller_v2(ctrl, protocol)
    command = (f"python -m agents.evaluate_v2 --run {shlex.quote(str(run_dir))} --baselines none "
               f"--out {shlex.quote(str(run_dir / 'eval_v2'))}" + (" --reduced" if protocol.reduced else ""))
    write_text(run_dir / "eval_v2" / "results_v2.json",
               dumps({"protocol": protocol.to_dict(), "command": command, "controllers": {ctrl.name: res}},
                     indent=1) + "\n")
    s = res["summary"]
    print(f"protocol v2 ({res['wall_s']:.0f} s): worst-case LCO-free {s['lco_free_worst_m_s']['mean']:g} "
          f"m/s, service friction power {s['friction_power_service_w']['mean']:.4g} W, held-out LCO-free "
          f"{res['held_out']['lco_free_worst_m_s']['mean']:g} m/s -> {run_dir / 'eval_v2'}", file=sys.stderr)
    return res


def main(argv: list[str] | None = None, extra_callbacks: list | None = None) -> int:
    args = parse_args(argv)
    os.environ.setdefault("KMP_WARNINGS", "0")
    try:
        train(args, extra_callbacks=extra_callbacks, argv=argv)
    except KeyboardInterrupt:
        return 130
    except ParameterError as exc:  # bad config, run folder or output path: one line, exit 2
        print(f"train.py: error: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        if isinstance(exc.code, str):
            print(exc.code, file=sys.stderr)
            return 2
        raise
    return 0


if __name__ == "__main__":
    sys.exit(main())
