"""One controller interface for every method the benchmark compares.

A :class:`Controller` maps a batch of observations ``(N, n_obs)`` of
:class:`~flutter_env.envs.vector.FinFlutterVectorEnv` to a batch of normalised
actions ``(N, 1)`` in ``[-1, 1]`` on the env's augmentation channel (volts added to the
PID output, or a command offset). Each controller also names the friction-sheet
design it flies with (``design``, a name of :mod:`flutter_env.envs.designs` or a dict
of LuGre values) and any env settings its observations/actions need
(``env_overrides``, e.g. ``frame_stack``). A new method plugs in with one class::

    class MyController(Controller):
        name = "my-method"
        def act(self, obs):
            return np.zeros((obs.shape[0], 1))

Implementations:

* :class:`ZeroAction` — the PID alone: how every passive friction design is evaluated;
* :class:`FinRateFeedback` — ``u_aug = g·δ̇`` on the measured fin rate (static output feedback);
* :class:`LQGAugment` — speed-scheduled LQG on the linearised contact-regime model
  (:meth:`~flutter_env.model.assembly.FinActuatorSystem.linear_system`, freeplay and
  friction left out): discrete LQR at the control rate on the augmentation voltage,
  with a steady-state Kalman filter that uses only observable signals (sensor angle
  and rate, fin angle and rate, motor current) and the known PID command and applied
  augmentation;
* :class:`SB3Policy` — a trained Stable-Baselines3 model (+ VecNormalize statistics),
  deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flutter_env.envs.config import FinFlutterConfig
from flutter_env.envs.core import RATE_SCALE, action_inputs
from flutter_env.envs.observation import FRAME_INDEX, angle_unit, newest_frame
from flutter_env.model.assembly import FinActuatorSystem

#: Env config fields a controller may set (observation / action conventions, not the scenario).
CONTROLLER_FIELDS = (
    "action_mode",
    "max_voltage",
    "max_offset_deg",
    "clip_actions",
    "frame_stack",
    "full_state_obs",
    "obs_angle_deg",
    "obs_clip",
    "speed_max",
    "params",
)

#: Positions of the signals in one observation frame (flutter_env.envs.observation).
OBS = FRAME_INDEX


@dataclass
class EnvInfo:
    """What a controller may know about the batch it is about to control."""

    num_envs: int
    config: FinFlutterConfig
    system: FinActuatorSystem
    scenarios: list[dict] = field(default_factory=list)  # Scenario.to_info() per env


def last_frame(obs: np.ndarray, cfg: FinFlutterConfig) -> np.ndarray:
    """The newest 9-entry frame of each observation row, ``(N, 9)``."""
    return newest_frame(obs, cfg.frame_stack)


def physical(frame: np.ndarray, cfg: FinFlutterConfig, system: FinActuatorSystem) -> dict[str, np.ndarray]:
    """Undo the observation scaling of a frame: angles [rad], rates [rad/s], current [A], speed [m/s]."""
    a, ix = angle_unit(cfg.obs_angle_deg), FRAME_INDEX
    return {
        "ys": frame[:, ix["sensor_angle"]] * a,
        "ys_dot": frame[:, ix["sensor_rate"]] * a * RATE_SCALE,
        "delta": frame[:, ix["fin_angle"]] * a,
        "delta_dot": frame[:, ix["fin_rate"]] * a * RATE_SCALE,
        "i": frame[:, ix["current"]] * system.params.motor.i_max,
        "cmd": frame[:, ix["command"]] * a,
        "prev_action": frame[:, ix["prev_action"]],
        "speed": frame[:, ix["speed"]] * cfg.speed_max,
    }


class Controller:
    """Batched controller on the augmentation channel (override :meth:`act`)."""

    #: Short identifier used in tables, plots and the leaderboard.
    name: str = "controller"
    #: Friction-sheet design the controller flies with.
    design: str | dict = "light"
    #: Env settings this controller needs (only :data:`CONTROLLER_FIELDS`).
    env_overrides: dict = {}
    #: Does the same observation always give the same action (no internal randomness)?
    deterministic: bool = True
    #: Actions per env: 1 (voltage channel), or 2 (voltage, preload of the semi-active sheet;
    #: protocol v2 then runs the ``FinFlutter-SemiActive-v1`` env, ``flutter_env.envs.semi_active``).
    n_actions: int = 1

    def reset(self, env_info: EnvInfo) -> None:
        """Called once before the first step of a batch of new episodes."""
        self.env_info = env_info

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions ``(N, n_actions)`` in ``[-1, 1]`` for observations ``(N, n_obs)``."""
        raise NotImplementedError

    def applied(self, actions: np.ndarray) -> None:
        """Told, after :meth:`act`, the actions ``(N, n_actions)`` actually applied (a residual policy
        on top, :mod:`agents.residual`, changes them); a controller with an internal model uses
        them, the others ignore them."""

    def reset_rows(self, rows: np.ndarray) -> None:
        """Rows ``rows`` of the batch start new episodes (a training env's autoreset): a stateful
        controller forgets their state; the next :meth:`act` starts them afresh."""

    def describe(self) -> dict[str, Any]:
        """JSON-able description (name, design, parameters) for the results file."""
        return {
            "name": self.name,
            "class": type(self).__name__,
            "design": self.design,
            "env_overrides": dict(self.env_overrides),
        }

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, design={self.design!r})"


class ZeroAction(Controller):
    """No augmentation: the PID alone, with the friction sheet ``design`` (passive baseline)."""

    def __init__(self, design: str | dict = "light", name: str | None = None):
        self.design = design
        self.name = name or f"pid+{design if isinstance(design, str) else 'custom'}"
        self.env_overrides = {}

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros((obs.shape[0], 1))


class FinRateFeedback(Controller):
    """``u_aug = gain·δ̇`` [V] from the measured fin rate (clipped to the action box).

    Args:
        gain: V per rad/s of fin rate (positive: the sign that damps the flutter mode
            of this actuator, see ``agents/design_classical.py``).
        design: friction-sheet design.
        max_voltage: volts at action ±1 (env ``max_voltage``).
    """

    def __init__(
        self, gain: float, design: str | dict = "light", max_voltage: float = 10.0, name: str | None = None
    ):
        self.gain = float(gain)
        self.design = design
        self.max_voltage = float(max_voltage)
        self.name = name or f"fin-rate+{design if isinstance(design, str) else 'custom'}"
        self.env_overrides = {"action_mode": "voltage", "max_voltage": self.max_voltage}

    def act(self, obs: np.ndarray) -> np.ndarray:
        info = self.env_info
        sig = physical(last_frame(obs, info.config), info.config, info.system)
        u = self.gain * sig["delta_dot"]
        return np.clip(u / self.max_voltage, -1.0, 1.0)[:, None]

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "gain_v_per_rad_s": self.gain, "max_voltage": self.max_voltage}


# ----------------------------------------------------------------------------- LQG
MEASURED = ("ys", "ys_dot", "delta", "delta_dot", "i")


def design_model(system: FinActuatorSystem):
    """The LQG design model: the system with no freeplay and no friction sheet (contact regime)."""
    from flutter_env.analysis.flutter_eig import linear_params

    return FinActuatorSystem(linear_params(system.params))


def discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation ``(Ad, Bd)`` at step ``dt`` (the integrator's balanced expm)."""
    from flutter_env.sim.matrices import hold_maps

    Ad, Bd, _ = hold_maps(A, B, dt)
    return Ad, Bd


@dataclass(frozen=True)
class LQGWeights:
    """LQG design weights (tuned by ``agents/design_classical.py``).

    The state cost is ``q_fin`` on the fin's modal coordinates and rates (scaled by
    their characteristic values for a motion of ``scale_deg``) plus ``q_reg`` on every
    state; the control cost is ``r`` per (action = 1)², i.e. per ``max_voltage``².
    The Kalman filter assumes a process noise ``w_proc`` (relative to the state scales)
    and measurement noise ``v_meas_deg`` on the angles (rates and current scaled alike).
    """

    q_fin: float = 1.0
    q_rate_only: bool = False
    q_reg: float = 1e-6
    r: float = 1.0
    scale_deg: float = 0.2
    w_proc: float = 1e-2
    v_meas_deg: float = 0.005

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def lqg_gains(
    system: FinActuatorSystem, speed: float, weights: LQGWeights, dt: float, max_voltage: float
) -> dict[str, np.ndarray]:
    """Discrete LQR gain ``K`` (u_aug = K x̂ in volts) and Kalman gain ``L`` at one speed.

    ``system`` must be the design model (:func:`design_model`). Returns ``Ad, Bc`` (columns:
    cmd, u_aug), ``C`` (rows: :data:`MEASURED`), ``K``, ``L``.
    """
    from scipy.linalg import solve_discrete_are

    from flutter_env.model.assembly import IN_CMD, IN_UAUG

    A, B = system.linear_system(float(speed), 1)
    n = A.shape[0]
    Ad, Bd = discretise(np.asarray(A), np.asarray(B)[:, [IN_CMD, IN_UAUG]], dt)
    sc = system.state_scales(math.radians(weights.scale_deg))[:n]
    names = system.layout.names
    fin = [k for k, nm in enumerate(names[:n]) if nm.startswith("q") or nm in ("delta", "delta_dot")]
    if weights.q_rate_only:
        fin = [k for k in fin if names[k].endswith("_dot")]
    Q = np.diag(weights.q_reg / sc**2)
    for k in fin:
        Q[k, k] += weights.q_fin / sc[k] ** 2
    R = np.array([[weights.r / max_voltage**2]])
    Bu = Bd[:, [1]]
    P = solve_discrete_are(Ad, Bu, Q, R)
    K = -np.linalg.solve(R + Bu.T @ P @ Bu, Bu.T @ P @ Ad)[0]
    ix = system.idx
    C = np.zeros((len(MEASURED), n))
    for r_, nm in enumerate(MEASURED):
        C[r_, ix[nm]] = 1.0
    # Kalman filter (steady state, predictor form solved by the dual DARE)
    W = np.diag((weights.w_proc * sc) ** 2)
    vm = math.radians(weights.v_meas_deg)
    meas_scale = np.array([vm, vm * RATE_SCALE, vm, vm * RATE_SCALE, 0.01 * system.params.motor.i_max])
    V = np.diag(meas_scale**2)
    S = solve_discrete_are(Ad.T, C.T, W, V)
    L = S @ C.T @ np.linalg.inv(C @ S @ C.T + V)  # filter (measurement-update) gain
    return {"Ad": Ad, "Bc": Bd, "C": C, "K": K, "L": L}


class LQGAugment(Controller):
    """Speed-scheduled LQG augmentation designed on the linear contact-regime model.

    Output feedback only (no hidden state is read): a steady-state Kalman filter on the
    design model estimates the 19 linear states from the sensor angle and rate, the
    fin angle and rate and the motor current, using the known PID command and the
    applied augmentation; the LQR gain acts on the estimate. Gains are designed at each
    episode's flight speed (an air-data input, also in the observation), rounded to
    ``speed_step`` m/s and cached. The estimate is propagated with the *clipped* voltage.

    Args:
        weights: :class:`LQGWeights` (or a dict of them).
        design: friction-sheet design.
        max_voltage: volts at action ±1.
        speed_step: scheduling grid [m/s].
    """

    def __init__(
        self,
        weights: LQGWeights | dict | None = None,
        design: str | dict = "light",
        max_voltage: float = 10.0,
        speed_step: float = 5.0,
        name: str | None = None,
    ):
        if isinstance(weights, dict):
            weights = LQGWeights(**weights)
        self.weights = weights or LQGWeights()
        self.design = design
        self.max_voltage = float(max_voltage)
        self.speed_step = float(speed_step)
        self.name = name or f"lqg+{design if isinstance(design, str) else 'custom'}"
        self.env_overrides = {"action_mode": "voltage", "max_voltage": self.max_voltage}
        self._cache: dict[float, dict[str, np.ndarray]] = {}
        self._model: FinActuatorSystem | None = None
        self._model_of = None

    def gains(self, speed: float) -> dict[str, np.ndarray]:
        """Cached :func:`lqg_gains` at ``speed`` rounded to the scheduling grid."""
        key = round(float(speed) / self.speed_step) * self.speed_step
        if key not in self._cache:
            self._cache[key] = lqg_gains(
                self._model, key, self.weights, self.env_info.config.control_dt, self.max_voltage
            )
        return self._cache[key]

    def reset(self, env_info: EnvInfo) -> None:
        super().reset(env_info)
        if self._model is None or self._model_of is not env_info.system.params:
            self._model = design_model(env_info.system)
            self._model_of = env_info.system.params
            self._cache.clear()
        self._xhat: np.ndarray | None = None  # predicted state x̂_{k|k-1}, initialised at the first obs
        self._fresh: np.ndarray | None = None  # rows whose estimate starts at the next observation
        self._pending: tuple | None = None  # (x̂_{k|k}, command, applied action) awaiting the time update

    def _init_rows(self, rows: np.ndarray, sig: dict[str, np.ndarray], n_envs: int) -> None:
        """Gains at the rows' flight speeds; their estimate starts on the measured fin angle."""
        keys = np.round(sig["speed"][rows] / self.speed_step) * self.speed_step
        mats = [self.gains(k) for k in keys]
        if self._xhat is None or self._xhat.shape[0] != n_envs:
            n = mats[0]["Ad"].shape[0]
            self._Ad, self._Bc = np.zeros((n_envs, n, n)), np.zeros((n_envs, n, 2))
            self._K, self._L = np.zeros((n_envs, n)), np.zeros((n_envs, n, len(MEASURED)))
            self._xhat = np.zeros((n_envs, n))
            self._C = mats[0]["C"]
        for j, r in enumerate(rows):
            self._Ad[r], self._Bc[r], self._K[r], self._L[r] = (mats[j][k] for k in ("Ad", "Bc", "K", "L"))
        self._xhat[rows] = 0.0
        # start the estimate on the measured fin angle (the rest of the actuator at rest)
        self._xhat[rows, self._model.idx["delta"]] = sig["delta"][rows]

    def reset_rows(self, rows: np.ndarray) -> None:
        if self._fresh is not None:
            self._fresh[np.asarray(rows, dtype=np.int64)] = True

    def applied(self, actions: np.ndarray) -> None:
        if self._pending is not None:
            self._pending = (*self._pending[:2], np.asarray(actions, dtype=np.float64)[:, 0])

    def _time_update(self) -> None:
        """x̂_{k+1|k} from x̂_{k|k} and the inputs applied over the step (the clipped voltage)."""
        xf, cmd, a = self._pending
        u_applied, _ = action_inputs(np.clip(a, -1.0, 1.0), cmd, self.env_info.config)  # the env's mapping
        inp = np.stack([cmd, u_applied], axis=1)
        self._xhat = np.einsum("nij,nj->ni", self._Ad, xf) + np.einsum("nij,nj->ni", self._Bc, inp)
        self._pending = None

    def act(self, obs: np.ndarray) -> np.ndarray:
        info = self.env_info
        sig = physical(last_frame(obs, info.config), info.config, info.system)
        y = np.stack([sig[k] for k in MEASURED], axis=1)
        N = obs.shape[0]
        if self._pending is not None:
            self._time_update()
        if self._xhat is None or self._xhat.shape[0] != N:
            self._init_rows(np.arange(N), sig, N)
            self._fresh = np.zeros(N, bool)
        elif self._fresh.any():
            self._init_rows(np.flatnonzero(self._fresh), sig, N)
            self._fresh[:] = False
        # measurement update and control; the time update waits for the applied action (applied())
        innov = y - self._xhat @ self._C.T
        xf = self._xhat + np.einsum("nij,nj->ni", self._L, innov)
        u = np.einsum("ni,ni->n", self._K, xf)
        a = np.clip(u / self.max_voltage, -1.0, 1.0)
        self._pending = (xf, sig["cmd"], a)
        self._u = u
        return a[:, None]

    def estimate(self) -> np.ndarray:
        """The filtered state estimate x̂_{k|k} of the last :meth:`act` in units of the design's
        state scales (a fin motion of ``weights.scale_deg``), and the unclipped LQR voltage over
        ``max_voltage``: ``(N, n_states + 1)``."""
        sc = self._model.state_scales(math.radians(self.weights.scale_deg))[: self._xhat.shape[1]]
        return np.concatenate([self._pending[0] / sc, (self._u / self.max_voltage)[:, None]], axis=1)

    def describe(self) -> dict[str, Any]:
        return {
            **super().describe(),
            "weights": self.weights.to_dict(),
            "max_voltage": self.max_voltage,
            "speed_step_m_s": self.speed_step,
            "observer": "steady-state Kalman filter on "
            "(sensor angle, sensor rate, fin angle, fin rate, current)",
        }


# ----------------------------------------------------------------------------- SB3
class SB3Policy(Controller):
    """A trained Stable-Baselines3 policy, deterministic, with its VecNormalize statistics.

    Args:
        model: an SB3 algorithm or policy (anything with ``predict``), or the path of a
            model zip (loaded without unpickling when ``config`` is given, see
            :mod:`agents.runfiles`).
        vecnormalize: an object with ``normalize_obs``, the path of its statistics
            (``.npz``; a ``.pkl`` only with ``allow_pickle``), or None.
        design: friction design it was trained with.
        env_overrides: observation/action settings it was trained with.
        config: the run's config (for loading ``model`` from a path without pickles).
        allow_pickle: allow unpickling the files (runs code from them: trusted files only).
    """

    def __init__(
        self,
        model: Any,
        vecnormalize: Any = None,
        design: str | dict = "light",
        env_overrides: dict | None = None,
        name: str = "rl",
        algo: str | None = None,
        config: dict | None = None,
        allow_pickle: bool = False,
    ):
        if isinstance(model, (str, Path)):
            model = load_sb3_model(model, algo, config=config, allow_pickle=allow_pickle)
        if isinstance(vecnormalize, (str, Path)):
            vecnormalize = load_vecnormalize_stats(vecnormalize, allow_pickle=allow_pickle)
        self.model = model
        self.vecnormalize = vecnormalize
        self.design = design
        self.env_overrides = {k: v for k, v in (env_overrides or {}).items() if k in CONTROLLER_FIELDS}
        self.name = name
        self.algo = algo.upper() if algo else type(model).__name__
        space = getattr(model, "action_space", None)  # 2 actions: a semi-active (voltage, preload) policy
        self.n_actions = int(space.shape[0]) if getattr(space, "shape", None) else 1

    def act(self, obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32)
        if self.vecnormalize is not None:
            o = self.vecnormalize.normalize_obs(o)
        a, _ = self.model.predict(o, deterministic=True)
        return np.clip(np.asarray(a, dtype=np.float64).reshape(o.shape[0], -1), -1.0, 1.0)

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "algo": self.algo}


def load_sb3_model(path: str | Path, algo: str | None = None, config: dict | None = None,
                   allow_pickle: bool = False):
    """Load an SB3 model zip.

    With the run's ``config`` nothing is unpickled (every pickled entry is rebuilt from the
    config, :func:`agents.runfiles.load_sb3_zip`). Without it the zip's pickles must be run
    to rebuild the model: only with ``allow_pickle=True`` (trusted files), ``algo``
    (ppo|sac|td3|a2c|ddpg) or guessed from the file.
    """
    from agents.runfiles import ALGOS, RunFolderError, algo_class, load_sb3_zip

    if config is not None:
        return load_sb3_zip(path, {**config, "algo": algo or config.get("algo")}, allow_pickle=allow_pickle)
    if not allow_pickle:
        raise RunFolderError(f"{path}: loading an SB3 zip without its run's config.yaml unpickles code from "
                             "it; give config=... or allow_pickle=True (--allow-pickle) for a trusted file")
    for name in (algo,) if algo else ALGOS:
        try:
            return algo_class(name).load(str(path), device="cpu")
        except Exception:  # noqa: BLE001 — wrong class for this zip: try the next one
            continue
    raise RunFolderError(f"cannot load {path} as an SB3 model")


class _ObsNormalizer:
    """The observation half of a saved ``VecNormalize`` (no env needed)."""

    def __init__(self, obs_rms, clip_obs: float, epsilon: float, norm_obs: bool):
        self.obs_rms, self.clip_obs, self.epsilon, self.norm_obs = obs_rms, clip_obs, epsilon, norm_obs

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        if not self.norm_obs:
            return obs
        o = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon)
        return np.clip(o, -self.clip_obs, self.clip_obs).astype(np.float32)


def load_vecnormalize_stats(path: str | Path, allow_pickle: bool = False) -> _ObsNormalizer:
    """Observation statistics of a run: ``.npz`` (data), or a ``VecNormalize.save`` pickle
    (runs code from the file: only with ``allow_pickle=True``)."""
    from types import SimpleNamespace

    from agents.runfiles import RunFolderError, read_vecnormalize_stats

    path = Path(path)
    if path.suffix == ".npz":
        st = read_vecnormalize_stats(path)
        rms = SimpleNamespace(mean=st["obs_mean"], var=st["obs_var"])
        return _ObsNormalizer(rms, float(st["clip_obs"]), float(st["epsilon"]), bool(st["norm_obs"]))
    if not allow_pickle:
        raise RunFolderError(f"{path} is a pickle (loading it runs code from the file); use the run's "
                             ".npz statistics, or allow_pickle=True (--allow-pickle) for a trusted file")
    import pickle

    try:
        with open(path, "rb") as f:
            vn = pickle.load(f)
        d = vn.__dict__  # unpickled without its venv: plain attribute access could recurse
    except Exception as exc:  # noqa: BLE001 — corrupt or not a VecNormalize
        raise RunFolderError(f"{path}: not a VecNormalize pickle ({type(exc).__name__}: {exc})") from None
    return _ObsNormalizer(
        d.get("obs_rms"),
        d.get("clip_obs", 10.0),
        d.get("epsilon", 1e-8),
        bool(d.get("norm_obs", False)) and d.get("obs_rms") is not None,
    )


def run_files(run_dir: str | Path, which: str = "best") -> dict[str, Path | None]:
    """The policy and normalisation files :func:`load_run` reads (``which`` = best | final).

    The best model's files when ``which`` is best and it exists (else the final model's):
    ``policy`` (``[best_]policy.pt``, or None), ``zip`` (``[best_]model.zip``, or None),
    ``stats`` (``[best_]vecnormalize.npz``, or None), ``pickle`` (``[best_]vecnormalize.pkl``,
    or None). Every path is checked to lie inside the folder.
    """
    from agents.runfiles import RunFolderError, member

    run = Path(run_dir)
    if which not in ("best", "final"):
        raise RunFolderError(f"which must be best or final (got {which!r})")
    names = {"policy": "policy.pt", "zip": "model.zip", "stats": "vecnormalize.npz",
             "pickle": "vecnormalize.pkl"}
    best = {k: member(run, "best_" + v) for k, v in names.items()}
    use_best = which == "best" and (best["policy"].is_file() or best["zip"].is_file())
    files = best if use_best else {k: member(run, v) for k, v in names.items()}
    return {k: (p if p.is_file() else None) for k, p in files.items()}


def run_environment(cfg: dict) -> tuple[dict, str | dict]:
    """(env settings, friction design) a run config trained on: its id's settings, then its env_kwargs."""
    from agents.runfiles import RunFolderError
    from flutter_env.envs import env_settings

    try:  # the benchmark ids carry the observation/action settings themselves
        env_kwargs = {**env_settings(str(cfg.get("env_id", "flutter_env/FinFlutter-LightFriction-v0"))),
                      **cfg.get("env_kwargs", {})}
    except KeyError:
        raise RunFolderError(f"run config: unknown env_id {cfg.get('env_id')!r}") from None
    return env_kwargs, env_kwargs.get("friction", "light")


def load_run(run_dir: str | Path, which: str = "best", name: str | None = None,
             allow_pickle: bool = False) -> Controller:
    """The policy of a ``train.py`` run folder (``which`` = best | final), read as data.

    Weights from ``[best_]policy.pt`` (or, for older runs, the SB3 zip with its pickled
    entries rebuilt from the config), the architecture from ``config.yaml``, observation
    statistics from ``[best_]vecnormalize.npz``; nothing from the folder is unpickled unless
    ``allow_pickle`` (see :mod:`agents.runfiles`). An RLlib run folder (``framework: rllib``)
    gives an :class:`agents.rllib.RLlibPolicy`. Errors are one-line
    :class:`~agents.runfiles.RunFolderError` (a :class:`ValueError`).
    """
    from agents.runfiles import RunFolderError, load_policy, run_config

    run = Path(run_dir)
    cfg = run_config(run)
    if cfg.get("framework") == "rllib":  # scripts/train_rllib.py's run folders
        from agents.rllib import load_rllib_run

        return load_rllib_run(run, which=which, name=name)
    algo = cfg["algo"].lower()
    files = run_files(run, which)
    if files["policy"] is not None:
        model = load_policy(cfg, files["policy"])
    elif files["zip"] is not None:
        model = load_sb3_model(files["zip"], algo, config=cfg, allow_pickle=allow_pickle)
    else:
        raise RunFolderError(f"no trained model in {run} (policy.pt / model.zip / best_*)")
    norm_obs = bool((cfg.get("normalize") or {}).get("norm_obs", False))
    stats = files["stats"] or (files["pickle"] if allow_pickle or norm_obs else None)
    env_kwargs, design = run_environment(cfg)
    policy = SB3Policy(
        model,
        stats,
        design=design,
        env_overrides=env_kwargs,
        name=name or f"rl-{algo}+{design if isinstance(design, str) else 'custom'}",
        algo=algo,
        allow_pickle=allow_pickle,
    )
    residual = (cfg.get("wrappers") or {}).get("residual")
    if residual:  # trained as a residual on a baseline (agents/residual.py): evaluated the same way
        from agents.residual import ResidualPolicy

        try:
            return ResidualPolicy(policy, residual, name=policy.name)
        except ValueError as exc:
            raise RunFolderError(f"run config: {exc}") from None
    return policy
