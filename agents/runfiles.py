"""A ``train.py`` run folder as data, never code.

Researchers exchange run folders, so loading one must not run anything from it. Python
pickles can (an SB3 zip's ``data`` entries are cloudpickled objects; a ``VecNormalize``
``.pkl`` is a pickle), so every file of a run folder has a pickle-free form and the
loaders here read only those unless the caller opts in (``allow_pickle=True``,
``--allow-pickle``):

=========================  =========================================================
``policy.pt``              the policy's weights: a torch state dict, read with
``best_policy.pt``         ``torch.load(weights_only=True)`` (tensors only)
``vecnormalize.npz``       VecNormalize statistics (observation and return running
``best_vecnormalize.npz``  means/variances, clip values), read with ``allow_pickle=False``
``config.yaml``            the architecture (algorithm, policy, ``policy_kwargs``) and
                           env settings (spaces), read with ``yaml.safe_load``
``checkpoints/*.zip``      SB3 zips, loaded with every pickled entry replaced by an
                           object rebuilt from the config (:func:`load_sb3_zip`); the
                           tensors inside are read with ``weights_only=True`` by SB3
``replay_buffer_*.npz``    off-policy replay buffers (arrays)
=========================  =========================================================

The SB3-native ``model.zip`` / ``vecnormalize.pkl`` files stay for SB3 users. Every name
that comes from a file of the folder (``latest.json``) is checked to be a plain file name
inside the folder (:func:`member`) before anything is read or deleted.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from flutter_env.errors import ParameterError

ALGOS = ("ppo", "sac", "td3", "a2c", "ddpg")
ACTIVATIONS = ("tanh", "relu", "elu")
#: Entries of an SB3 zip whose pickles are replaced by None: rebuilt at the next reset/learn.
REBUILT_AS_NONE = ("_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer",
                   "ep_success_buffer", "rollout_buffer_class", "replay_buffer_class", "action_noise",
                   "lr_schedule")
VECNORM_KEYS = ("obs_mean", "obs_var", "obs_count", "ret_mean", "ret_var", "ret_count", "clip_obs",
                "clip_reward", "gamma", "epsilon", "norm_obs", "norm_reward")
BUFFER_KEYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


class RunFolderError(ParameterError):
    """A run folder (or one of its files) that cannot be used; the message is one line."""


def member(folder: str | Path, name: Any) -> Path:
    """``folder/name`` if ``name`` is a plain file name that resolves inside ``folder``, else raise."""
    folder = Path(folder)
    ok = isinstance(name, str) and name not in ("", ".", "..") and "/" not in name and "\\" not in name
    path = folder / name if ok else None
    if path is None or path.resolve().parent != folder.resolve():
        raise RunFolderError(f"{folder}: {name!r} is not a file name inside the run folder (refused)")
    return path


# ----------------------------------------------------------------------------- config
def run_config(run_dir: str | Path) -> dict:
    """The run's ``config.yaml`` (safe YAML), checked for what the loaders need."""
    from flutter_env.config import read_yaml_file

    run = Path(run_dir)
    if not run.is_dir():
        raise RunFolderError(f"{run} is not a run folder (a folder from train.py)")
    path = run / "config.yaml"
    if not path.is_file():
        raise RunFolderError(f"{run} is not a run folder: it has no config.yaml")
    try:
        cfg = read_yaml_file(path, "run config")
    except ParameterError as exc:
        raise RunFolderError(str(exc)) from None
    if not isinstance(cfg, dict):
        raise RunFolderError(f"{path} must be a mapping (got {type(cfg).__name__})")
    algo = cfg.get("algo")
    if not isinstance(algo, str) or algo.lower() not in ALGOS:
        raise RunFolderError(f"{path}: algo must be one of {', '.join(ALGOS)} (got {algo!r})")
    if not isinstance(cfg.get("env_kwargs", {}), dict):
        raise RunFolderError(f"{path}: env_kwargs must be a mapping")
    return cfg


def algo_class(algo: str):
    """The SB3 algorithm class of ``algo``."""
    import stable_baselines3 as sb3

    if not isinstance(algo, str) or algo.lower() not in ALGOS:
        raise RunFolderError(f"algo must be one of {', '.join(ALGOS)} (got {algo!r})")
    return getattr(sb3, algo.upper())


def activation(name: Any):
    """torch activation class from its config name (tanh | relu | elu)."""
    import torch

    if name not in ACTIVATIONS:
        raise RunFolderError(f"policy_kwargs.activation_fn must be one of {ACTIVATIONS} (got {name!r})")
    return {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}[name]


def policy_kwargs(cfg: dict) -> dict:
    """The policy constructor's keyword arguments from the config (plain data only)."""
    pk = dict((cfg.get("hyperparams") or {}).get("policy_kwargs") or {})
    if "activation_fn" in pk:
        pk["activation_fn"] = activation(pk["activation_fn"])
    return pk


def env_spaces(cfg: dict):
    """(observation space, action space) of the run's env, from its config."""
    from gymnasium import spaces

    from flutter_env.envs import scenario_config
    from flutter_env.envs.fin_flutter import build_system, observation_space

    env_id = cfg.get("env_id", "flutter_env/FinFlutter-LightFriction-v0")
    try:
        ecfg = scenario_config(str(env_id), **cfg.get("env_kwargs", {}))
    except KeyError:
        raise RunFolderError(f"run config: unknown env_id {env_id!r}") from None
    except TypeError as exc:
        raise RunFolderError(f"run config: bad env_kwargs ({exc})") from None
    system = build_system(ecfg)
    obs = observation_space(ecfg, system)
    n_obs, n_act = obs.shape[0], 1
    from agents.wrappers import is_semi_active

    if is_semi_active(str(env_id)):  # the preload ratio observed, (voltage, preload) acted on
        n_obs, n_act = n_obs + 1, 2
    try:
        from agents.residual import Residual, residual_settings

        res = residual_settings((cfg.get("wrappers") or {}).get("residual"))
        if res is not None:  # the baseline's features appended, the policy's channels (agents/residual.py)
            residual = Residual(res)
            n_obs += residual.n_features(system.layout.n_lin)
            n_act = residual.n_policy_actions
    except ValueError as exc:
        raise RunFolderError(f"run config: {exc}") from None
    if n_obs != obs.shape[0]:
        obs = spaces.Box(-np.float32(ecfg.obs_clip), np.float32(ecfg.obs_clip), (n_obs,), np.float32)
    return obs, spaces.Box(-1.0, 1.0, (n_act,), np.float32)


def _policy_class(cfg: dict):
    cls = algo_class(cfg["algo"])
    name = cfg.get("policy", "MlpPolicy")
    if name not in cls.policy_aliases:
        raise RunFolderError(f"run config: policy must be one of {sorted(cls.policy_aliases)} (got {name!r})")
    return cls.policy_aliases[name]


# ----------------------------------------------------------------------------- policy weights
def save_policy_weights(policy, path: str | Path) -> None:
    """The policy's state dict (tensors only), atomically."""
    import torch

    from flutter_env.io import atomic_path

    with atomic_path(path) as tmp:
        torch.save(policy.state_dict(), tmp)


def load_policy(cfg: dict, path: str | Path):
    """The SB3 policy of the run's architecture with the weights of ``path`` (no pickle)."""
    import torch

    obs_space, act_space = env_spaces(cfg)
    kwargs = policy_kwargs(cfg)
    if (cfg.get("hyperparams") or {}).get("use_sde"):
        kwargs["use_sde"] = True
    try:
        policy = _policy_class(cfg)(obs_space, act_space, lambda _: 0.0, **kwargs)
    except TypeError as exc:
        raise RunFolderError(f"run config: bad policy_kwargs ({exc})") from None
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        policy.load_state_dict(state)
    except Exception as exc:  # noqa: BLE001 — truncated, not a state dict, pickled code, wrong shapes
        raise RunFolderError(f"{path}: not the policy weights of this run's architecture "
                             f"({type(exc).__name__}: {str(exc).splitlines()[0][:120]})") from None
    policy.set_training_mode(False)
    return policy


# ----------------------------------------------------------------------------- SB3 zips
def _zip_data(path: Path) -> dict:
    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
    except (OSError, zipfile.BadZipFile, KeyError, ValueError, EOFError) as exc:
        raise RunFolderError(f"{path} is not a readable SB3 model zip "
                             f"({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict):
        raise RunFolderError(f"{path}: its 'data' entry is not a mapping")
    return data


def safe_custom_objects(path: Path, cfg: dict) -> dict:
    """A replacement, rebuilt from the config, for every pickled entry of the zip at ``path``."""
    data = _zip_data(path)
    hp = cfg.get("hyperparams") or {}
    obs_space, act_space = env_spaces(cfg)
    known = {"policy_class": _policy_class(cfg), "policy_kwargs": policy_kwargs(cfg),
             "observation_space": obs_space, "action_space": act_space,
             "learning_rate": 0.0, "clip_range": 0.2,
             "train_freq": tuple(hp["train_freq"]) if isinstance(hp.get("train_freq"), list)
             else hp.get("train_freq", 1),
             **dict.fromkeys(REBUILT_AS_NONE)}
    pickled = [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]
    unknown = [k for k in pickled if k not in known]
    if unknown:
        raise RunFolderError(f"{path} holds pickled entries {unknown} that cannot be rebuilt from the "
                             "config; load it with allow_pickle=True (--allow-pickle) only if you trust it")
    return {k: known[k] for k in pickled}


def load_sb3_zip(path: str | Path, cfg: dict, env=None, device: str = "cpu", allow_pickle: bool = False,
                 custom_objects: dict | None = None, **kwargs):
    """``cls.load`` of an SB3 zip without unpickling anything (unless ``allow_pickle``).

    ``custom_objects`` (e.g. the learning-rate schedule of the config) take precedence.
    """
    path = Path(path)
    cls = algo_class(cfg["algo"])
    objs = {} if allow_pickle else safe_custom_objects(path, cfg)
    objs.update(custom_objects or {})
    try:
        return cls.load(str(path), env=env, device=device, custom_objects=objs, **kwargs)
    except RunFolderError:
        raise
    except Exception as exc:  # noqa: BLE001 — truncated zip, wrong shapes, pickled tensors, ...
        raise RunFolderError(f"{path}: cannot load as a {cfg['algo']} model "
                             f"({type(exc).__name__}: {str(exc).splitlines()[0][:120] if str(exc) else ''})"
                             ) from None


# ----------------------------------------------------------------------------- VecNormalize
def _rms(vn, name: str, shape: tuple) -> tuple[np.ndarray, np.ndarray, float]:
    rms = vars(vn).get(name)  # vars(): an unpickled VecNormalize has no venv to fall back on
    if rms is None:  # not kept (norm_obs false): neutral statistics
        return np.zeros(shape), np.ones(shape), 0.0
    return np.asarray(rms.mean, np.float64), np.asarray(rms.var, np.float64), float(rms.count)


def save_vecnormalize_stats(vn, path: str | Path) -> None:
    """A VecNormalize's statistics as npz (no pickle), atomically."""
    from flutter_env.io import atomic_savez

    d = vars(vn)
    om, ov, oc = _rms(vn, "obs_rms", d["observation_space"].shape)
    rm, rv, rc = _rms(vn, "ret_rms", ())
    atomic_savez(path, obs_mean=om, obs_var=ov, obs_count=oc, ret_mean=rm, ret_var=rv, ret_count=rc,
                 clip_obs=d["clip_obs"], clip_reward=d["clip_reward"], gamma=d["gamma"],
                 epsilon=d["epsilon"], norm_obs=d["norm_obs"], norm_reward=d["norm_reward"])


def read_vecnormalize_stats(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of :func:`save_vecnormalize_stats`, checked (finite, variances >= 0)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: np.array(z[k]) for k in VECNORM_KEYS}
    except Exception as exc:  # noqa: BLE001 — truncated, missing keys, object arrays
        raise RunFolderError(f"{path}: not VecNormalize statistics ({type(exc).__name__}: {exc})") from None
    nums = [d[k] for k in VECNORM_KEYS if d[k].dtype.kind in "fiu"]
    if len(nums) != len(VECNORM_KEYS) - 2 or not all(np.all(np.isfinite(a)) for a in nums) \
            or np.any(d["obs_var"] < 0) or np.any(d["ret_var"] < 0):
        raise RunFolderError(f"{path}: VecNormalize statistics must be finite numbers with variances >= 0")
    return d


def apply_vecnormalize_stats(vn, stats: dict[str, np.ndarray]) -> None:
    """Put statistics read by :func:`read_vecnormalize_stats` into a VecNormalize."""
    shape = vn.observation_space.shape
    if stats["obs_mean"].shape != shape:
        raise RunFolderError(f"VecNormalize statistics of shape {stats['obs_mean'].shape} do not fit the "
                             f"observations {shape}")
    for key in ("obs", "ret"):
        rms = vars(vn).get(f"{key}_rms")
        if rms is None:
            continue
        rms.mean = stats[f"{key}_mean"].astype(np.float64)
        rms.var = stats[f"{key}_var"].astype(np.float64)
        rms.count = float(stats[f"{key}_count"])
    vn.clip_obs, vn.clip_reward = float(stats["clip_obs"]), float(stats["clip_reward"])
    vn.gamma, vn.epsilon = float(stats["gamma"]), float(stats["epsilon"])
    vn.norm_obs, vn.norm_reward = bool(stats["norm_obs"]), bool(stats["norm_reward"])


# ----------------------------------------------------------------------------- replay buffers
def save_replay_buffer(buffer, path: str | Path) -> None:
    """An SB3 ``ReplayBuffer``'s arrays and position as npz (no pickle), atomically."""
    from flutter_env.io import atomic_savez

    arrays = {k: getattr(buffer, k) for k in BUFFER_KEYS if isinstance(getattr(buffer, k, None), np.ndarray)}
    atomic_savez(path, pos=buffer.pos, full=buffer.full, **arrays)


def load_replay_buffer(buffer, path: str | Path) -> None:
    """Fill ``buffer`` (same sizes) from :func:`save_replay_buffer`'s npz."""
    try:
        with np.load(path, allow_pickle=False) as z:
            for k in BUFFER_KEYS:
                if k in z.files:
                    dst = getattr(buffer, k)
                    if z[k].shape != dst.shape:
                        raise ValueError(f"{k} has shape {z[k].shape}, the buffer {dst.shape}")
                    dst[...] = z[k]
            pos, full = int(z["pos"]), bool(z["full"])
    except Exception as exc:  # noqa: BLE001
        raise RunFolderError(f"{path}: not a replay buffer of this run "
                             f"({type(exc).__name__}: {exc})") from None
    if not 0 <= pos <= buffer.buffer_size:
        raise RunFolderError(f"{path}: buffer position {pos} outside [0, {buffer.buffer_size}]")
    buffer.pos, buffer.full = pos, full


def finite_or_none(x: Any) -> float | None:
    """``float(x)`` when finite, else None (JSON-safe scores)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None
