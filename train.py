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
    seed.txt             the seed                                     model.zip    final model
    vecnormalize.pkl     final VecNormalize statistics                best_model.zip, best_vecnormalize.pkl
    checkpoints/         periodic checkpoints (atomic), latest.json   monitor/     episode logs (csv)
    tb/                  TensorBoard logs                             eval/        benchmark results

Checkpoints and models are written to a temporary file and renamed (``os.replace``), so an
interrupted run never leaves a half-written file; ``--resume`` continues from the latest
checkpoint with its VecNormalize statistics, replay buffer (off-policy) and timestep
counter. At the end the trained policy runs the benchmark protocol (``agents/protocol.md``)
next to the PID-only baselines, unless ``--no-evaluate``.
"""

from __future__ import annotations

import argparse
import ast
import copy
import inspect
import json
import math
import os
import shlex
import sys
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ALGOS = ("ppo", "sac", "td3")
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
    """final evaluation protocol: full | reduced (default: the config's ``evaluation.protocol``)"""
    progress_bar: bool = True
    """show a progress bar (--no-progress-bar to hide)"""
    torch_threads: int = 1
    """torch CPU threads (1 leaves the other core to the numba env kernel)"""
    device: str = "cpu"
    """torch device"""
    verbose: int = 0
    """SB3 verbosity (0, 1, 2)"""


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
                kw["choices"] = ("full", "reduced")
            ap.add_argument(flag, **kw)
    ns = ap.parse_args(argv)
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
    val = yaml.safe_load(v)
    if isinstance(val, str):  # YAML 1.1 reads 1e-4 as a string
        try:
            val = float(val)
        except ValueError:
            pass
    return k.strip(), val


def resolve_config(args: Args) -> dict:
    """The run's full config: the YAML file, the algo/env section, command-line overrides."""
    raw = yaml.safe_load(Path(args.config).read_text())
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
        "reward_shaping": raw.get("reward_shaping", {}),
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
    return cfg


# ----------------------------------------------------------------------------- building blocks
def make_env(cfg: dict, n_envs: int, seed: int, run_dir: Path | None = None, monitor_name: str = "train"):
    """SB3 VecEnv over the batched env (+ VecMonitor logs in run_dir/monitor)."""
    from stable_baselines3.common.vec_env import VecMonitor

    from flutter_env.envs.sb3 import SB3VecEnv

    venv = SB3VecEnv(cfg["env_id"], n_envs, **cfg["env_kwargs"])
    venv.seed(seed)
    fname = None
    if run_dir is not None:
        (run_dir / "monitor").mkdir(parents=True, exist_ok=True)
        fname = str(run_dir / "monitor" / monitor_name)
    return VecMonitor(venv, filename=fname, info_keywords=("friction_energy_j",))


def shaped(venv, cfg: dict):
    """Wrap ``venv`` with the config's ``reward_shaping`` (none when absent or ``mode: none``)."""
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
    # newest frame's fin rate in the raw observation, and its scale [rad/s per unit]
    rate_col = observation.column("fin_rate", ecfg.frame_stack)
    rate_unit = observation.rate_unit(ecfg.obs_angle_deg)
    rate_ref = (
        math.radians(float(sh.get("fin_rate_ref_deg", 0.2)))
        * 2
        * math.pi
        * float(sh.get("fin_rate_ref_hz", 55.0))
    )
    return ShapedCost(
        venv,
        mode,
        float(sh.get("clip", 25.0)),
        float(sh.get("divergence_step_cost", 0.0)),
        ecfg.n_steps,
        float(sh.get("fin_rate_weight", 0.0)),
        rate_col,
        rate_unit / rate_ref,
    )


def ShapedCost(
    venv,
    mode: str,
    clip: float,
    div_cost: float,
    n_steps: int,  # noqa: N802 — lazy SB3 import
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


def algo_class(algo: str):
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]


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
        import torch

        pk["activation_fn"] = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}[
            pk["activation_fn"]
        ]
    for k in ("buffer_size", "batch_size", "n_steps", "learning_starts", "gradient_steps", "n_epochs"):
        if k in hp:
            hp[k] = int(float(hp[k]))
    if isinstance(hp.get("train_freq"), list):
        hp["train_freq"] = tuple(hp["train_freq"])
    return hp


def _save_atomic(path: Path, saver) -> None:
    """``saver(tmp)`` then rename onto ``path``."""
    from flutter_env.io import atomic_path

    with atomic_path(path, suffix=path.suffix) as tmp:
        saver(str(tmp))


def save_checkpoint(model, run_dir: Path, cfg: dict, reason: str = "periodic") -> dict:
    """Model, VecNormalize (and replay buffer) at the current timestep; update latest.json last."""
    from flutter_env.io import write_json

    ck = run_dir / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    n = int(model.num_timesteps)
    entry = {"timesteps": n, "model": f"ckpt_{n}.zip", "reason": reason, "time": time.time()}
    _save_atomic(ck / entry["model"], model.save)
    vn = model.get_vec_normalize_env()
    if vn is not None:
        entry["vecnormalize"] = f"vecnormalize_{n}.pkl"
        _save_atomic(ck / entry["vecnormalize"], vn.save)
    if (
        cfg["checkpoint"].get("replay_buffer", True)
        and hasattr(model, "replay_buffer")
        and model.replay_buffer is not None
    ):
        entry["replay_buffer"] = f"replay_buffer_{n}.pkl"
        _save_atomic(ck / entry["replay_buffer"], model.save_replay_buffer)
    latest = ck / "latest.json"
    hist = json.loads(latest.read_text()).get("history", []) if latest.exists() else []
    hist = [h for h in hist if h["timesteps"] != n] + [entry]
    keep = int(cfg["checkpoint"].get("keep", 2))
    for old in hist[:-keep]:
        for k in ("model", "vecnormalize", "replay_buffer"):
            if k in old:
                (ck / old[k]).unlink(missing_ok=True)
    hist = hist[-keep:]
    write_json(latest, {**entry, "history": hist})
    return entry


def make_callbacks(cfg: dict, run_dir: Path, eval_env, n_envs: int, progress: bool, total: int):
    """Checkpointing, evaluation during training (best model + its VecNormalize), wall-clock cap,
    progress bar: ``(CallbackList, wall-clock callback or None)``."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback

    class CheckpointCallback(BaseCallback):
        """Atomic periodic checkpoint every ``freq_steps`` env steps."""

        def __init__(self, freq_steps: int):
            super().__init__()
            self.freq = max(int(freq_steps), 1)
            self.next_at = None

        def _on_training_start(self) -> None:
            self.next_at = (self.model.num_timesteps // self.freq + 1) * self.freq

        def _on_step(self) -> bool:
            if self.model.num_timesteps >= self.next_at:
                save_checkpoint(self.model, run_dir, cfg)
                self.next_at = (self.model.num_timesteps // self.freq + 1) * self.freq
            return True

    class SaveBest(BaseCallback):
        """On a new best eval reward: best_model.zip and best_vecnormalize.pkl, atomically."""

        def _on_step(self) -> bool:
            _save_atomic(run_dir / "best_model.zip", self.model.save)
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                _save_atomic(run_dir / "best_vecnormalize.pkl", vn.save)
            return True

    class SeededEval(EvalCallback):
        """EvalCallback on the same seeded scenarios at every evaluation."""

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(int(cfg["eval"]["seed"]))
            return super()._on_step()

    class Progress(BaseCallback):
        """tqdm progress bar over the total budget (continues from the resumed timestep)."""

        def _on_training_start(self) -> None:
            from tqdm import tqdm

            self.bar = tqdm(
                total=total,
                initial=self.model.num_timesteps,
                unit="step",
                dynamic_ncols=True,
                desc=f"{cfg['algo']} {cfg['env_id'].split('/')[-1]}",
                file=sys.stderr,
            )

        def _on_step(self) -> bool:
            self.bar.update(self.model.num_timesteps - self.bar.n)
            r = self.logger.name_to_value.get("eval/mean_reward")
            if r is not None:
                self.bar.set_postfix(eval_reward=f"{r:.3g}", refresh=False)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    class WallClock(BaseCallback):
        """Stop training (cleanly: checkpoint, model, evaluation follow) after ``max_s`` seconds."""

        def __init__(self, max_s: float):
            super().__init__()
            self.max_s, self.hit = max_s, False

        def _on_training_start(self) -> None:
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            self.hit = time.perf_counter() - self.t0 > self.max_s
            return not self.hit

    cbs = [CheckpointCallback(cfg["checkpoint"]["freq_steps"])]
    cap = (cfg.get("budget") or {}).get("max_train_minutes")
    wall_clock = WallClock(60.0 * float(cap)) if cap else None
    if wall_clock is not None:
        cbs.append(wall_clock)
    ev = cfg["eval"]
    if ev.get("freq_steps", 0) > 0 and eval_env is not None:
        cbs.append(
            SeededEval(
                eval_env,
                callback_on_new_best=SaveBest(),
                n_eval_episodes=int(ev["n_episodes"]),
                eval_freq=max(int(ev["freq_steps"]) // n_envs, 1),
                log_path=str(run_dir / "eval_log"),
                best_model_save_path=None,
                deterministic=True,
                verbose=0,
            )
        )
    if progress:
        cbs.append(Progress())
    return CallbackList(cbs), wall_clock


# ----------------------------------------------------------------------------- main
def default_run_dir(cfg: dict) -> Path:
    """runs/<config name>[_<algo> when the name does not say it]_s<seed>."""
    stem = Path(cfg["source_config"]).stem
    tag = stem if cfg["algo"] in stem.split("_") else f"{stem}_{cfg['algo']}"
    return Path("runs") / f"{tag}_s{cfg['seed']}"


def train(args: Args, extra_callbacks: list | None = None, argv: list[str] | None = None) -> Path:
    """Train (or resume) a run; return its folder."""
    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from flutter_env.io import write_json, write_text

    torch.set_num_threads(max(int(args.torch_threads), 1))
    cmdline = "python train.py " + " ".join(shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
    if args.resume:
        if not args.run_dir:
            raise SystemExit("train.py: error: --resume needs --run-dir")
        run_dir = Path(args.run_dir)
        if not (run_dir / "config.yaml").exists():
            raise SystemExit(f"train.py: error: {run_dir} holds no run to resume (no config.yaml)")
        cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
        latest_path = run_dir / "checkpoints" / "latest.json"
        if not latest_path.exists():
            raise SystemExit(f"train.py: error: no checkpoint in {run_dir / 'checkpoints'} to resume from")
        latest = json.loads(latest_path.read_text())
        if args.total_timesteps is not None:
            cfg["n_timesteps"] = int(args.total_timesteps)
        for item in args.set:  # only budget-like overrides make sense here, but allow any
            k, v = parse_override(item)
            set_dotted(cfg, k, v)
        if args.eval_protocol is not None:
            cfg["evaluation"]["protocol"] = args.eval_protocol
    else:
        cfg = resolve_config(args)
        run_dir = Path(args.run_dir) if args.run_dir else default_run_dir(cfg)
        if (run_dir / "checkpoints" / "latest.json").exists():
            raise SystemExit(
                f"train.py: error: {run_dir} already holds a run; use --resume or another --run-dir"
            )
        latest = None
    run_dir.mkdir(parents=True, exist_ok=True)
    write_text(run_dir / "config.yaml", yaml.safe_dump(cfg, sort_keys=False))
    with open(run_dir / "command.txt", "a") as f:
        f.write(cmdline + "\n")
    write_text(run_dir / "seed.txt", f"{cfg['seed']}\n")
    seed, n_envs, total = int(cfg["seed"]), int(cfg["n_envs"]), int(cfg["n_timesteps"])
    set_random_seed(seed)
    cls = algo_class(cfg["algo"])
    n_resume = 0 if latest is None else len(list((run_dir / "monitor").glob("train*.monitor.csv")))
    venv = make_env(
        cfg, n_envs, seed + 1000 * n_resume, run_dir, "train" if not n_resume else f"train_resume{n_resume}"
    )
    norm = cfg["normalize"] or {}
    eval_env = make_env(
        cfg,
        max(min(int(cfg["eval"]["n_episodes"]), 64), 1),
        int(cfg["eval"]["seed"]),
        run_dir,
        "eval" if not n_resume else f"eval_resume{n_resume}",
    )
    ck = run_dir / "checkpoints"
    venv = shaped(venv, cfg)
    eval_env = shaped(eval_env, cfg)
    if latest is None:
        if norm:
            venv = VecNormalize(venv, gamma=float(cfg["hyperparams"].get("gamma", 0.99)), **norm)
        try:
            model = cls(
                cfg["policy"],
                venv,
                seed=seed,
                device=args.device,
                verbose=args.verbose,
                tensorboard_log=str(run_dir / "tb"),
                **build_hyperparams(cfg),
            )
        except TypeError as exc:
            raise SystemExit(f"train.py: error: bad hyperparameters for {cfg['algo']}: {exc}") from None
    else:
        if "vecnormalize" in latest:
            venv = VecNormalize.load(str(ck / latest["vecnormalize"]), venv)
            venv.training = True
        model = cls.load(
            str(ck / latest["model"]),
            env=venv,
            device=args.device,
            tensorboard_log=str(run_dir / "tb"),
            **_custom_objects(cfg),
        )
        if "replay_buffer" in latest and (ck / latest["replay_buffer"]).exists():
            model.load_replay_buffer(str(ck / latest["replay_buffer"]))
        print(f"resuming {run_dir} from {latest['timesteps']} steps", file=sys.stderr)
    if norm:
        eval_env = VecNormalize(
            eval_env, training=False, norm_obs=norm.get("norm_obs", True), norm_reward=False
        )
    callbacks, wall_clock = make_callbacks(cfg, run_dir, eval_env, n_envs, args.progress_bar, total)
    if extra_callbacks:
        from stable_baselines3.common.callbacks import CallbackList

        callbacks = CallbackList([callbacks, *extra_callbacks])
    remaining = total - int(model.num_timesteps)
    t0 = time.perf_counter()
    interrupted = False
    if remaining > 0:
        try:
            model.learn(
                remaining,
                callback=callbacks,
                reset_num_timesteps=latest is None,
                tb_log_name=cfg["algo"],
                progress_bar=False,
            )
        except KeyboardInterrupt:
            interrupted = True
    wall = time.perf_counter() - t0
    time_capped = bool(wall_clock is not None and wall_clock.hit)
    save_checkpoint(
        model,
        run_dir,
        cfg,
        reason="interrupted" if interrupted else ("time_limit" if time_capped else "final"),
    )
    if interrupted:
        print(
            f"interrupted at {model.num_timesteps} steps; checkpoint written. Continue with:\n"
            f"  python train.py --run-dir {run_dir} --resume",
            file=sys.stderr,
        )
        raise KeyboardInterrupt
    _save_atomic(run_dir / "model.zip", model.save)
    vn = model.get_vec_normalize_env()
    if vn is not None:
        _save_atomic(run_dir / "vecnormalize.pkl", vn.save)
    info_path = run_dir / "training.json"
    prev = json.loads(info_path.read_text()) if info_path.exists() else {"segments": []}
    start = total - max(remaining, 0)
    prev["segments"].append(
        {
            "command": cmdline,
            "start_timesteps": start,
            "end_timesteps": int(model.num_timesteps),
            "wall_s": round(wall, 1),
            "steps_per_s": round((model.num_timesteps - start) / wall, 1) if wall > 0 else None,
            "stopped_by": "wall-clock cap (budget.max_train_minutes)" if time_capped else "step budget",
        }
    )
    prev["num_timesteps"] = int(model.num_timesteps)
    write_json(info_path, prev)
    venv.close()
    print(
        f"trained {cfg['algo']} to {model.num_timesteps} steps in {wall:.0f} s -> {run_dir}", file=sys.stderr
    )
    if args.evaluate:
        run_evaluation(run_dir, cfg, progress=args.progress_bar)
    return run_dir


def _custom_objects(cfg: dict) -> dict:
    """Load-time replacements: schedules are not picklable across versions; rebuild them from the config."""
    hp = build_hyperparams(cfg)
    obj = {k: hp[k] for k in ("learning_rate", "clip_range") if k in hp}
    return {"custom_objects": obj} if obj else {}


def run_evaluation(run_dir: Path, cfg: dict, progress: bool = True) -> dict:
    """The benchmark protocol on the trained policy (+ the configured baselines) into run_dir/eval."""
    from dataclasses import replace

    from agents.controllers import load_run
    from agents.evaluate import Protocol, baseline_controllers, evaluate, reduced_protocol

    ev = cfg["evaluation"]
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


def main(argv: list[str] | None = None, extra_callbacks: list | None = None) -> int:
    args = parse_args(argv)
    os.environ.setdefault("KMP_WARNINGS", "0")
    try:
        train(args, extra_callbacks=extra_callbacks, argv=argv)
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
