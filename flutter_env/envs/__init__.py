"""Gymnasium environments for active flutter suppression (registered on import).

Ids (namespace ``flutter_env``), all of :class:`FinFlutterEnv` with different configs:

* ``FinFlutter-Linear-v0``        — no freeplay, no friction sheet, 800 m/s: above the
  767 m/s linear flutter speed, the PID alone diverges (stabilisation task);
* ``FinFlutter-Freeplay-v0``      — e = 0.2°, no friction sheet, 800 m/s: freeplay LCO;
* ``FinFlutter-LightFriction-v0`` — e = 0.2°, light sheet (F_c, F_s ×0.1), 850 m/s:
  the main task, suppress the LCO while losing little power in friction;
* ``FinFlutter-Randomized-v0``    — the light-friction task over 700–950 m/s, δ0 ∈
  {0.5, 1, 2}°, e ∈ [0.1, 0.5]°, each LuGre parameter ×0.1–×10, guidance profiles;
* ``FinFlutter-Benchmark-v0``     — the benchmark task, exactly what ``train.py`` trains
  (observation, ±28 V action, shaped reward, 600–1050 m/s), with its evaluation and
  randomised variants ``FinFlutter-BenchmarkEval-v0`` and ``FinFlutter-BenchmarkRandomized-v0``
  (:mod:`flutter_env.envs.benchmark`).

Remote workers (RLlib, SubprocVecEnv under spawn) that have not imported this package make
an id as ``"flutter_env.envs:flutter_env/FinFlutter-Benchmark-v0"`` (Gymnasium imports the
module before the lookup).
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from flutter_env.envs.benchmark import BENCHMARKS
from flutter_env.envs.config import FinFlutterConfig, make_config
from flutter_env.envs.fin_flutter import FinFlutterEnv

SCENARIOS: dict[str, dict] = {
    "FinFlutter-Linear-v0": {"freeplay_deg": 0.0, "friction": "none", "speed": 800.0},
    "FinFlutter-Freeplay-v0": {"freeplay_deg": 0.2, "friction": "none", "speed": 800.0},
    "FinFlutter-LightFriction-v0": {"freeplay_deg": 0.2, "friction": "light", "speed": 850.0},
    "FinFlutter-Randomized-v0": {
        "freeplay_deg": 0.2, "friction": "light", "speed": 850.0,
        "randomize": {
            "speed": {"dist": "uniform", "low": 700.0, "high": 950.0},
            "delta0_deg": {"dist": "choice", "values": [0.5, 1.0, 2.0]},
            "freeplay_deg": {"dist": "uniform", "low": 0.1, "high": 0.5},
            **{k: {"dist": "loguniform", "low": 0.1, "high": 10.0}
               for k in ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "Vs")},
            "guidance": {"dist": "choice", "values": ["hold", "steps", "sines"]},
        },
    },
}
SCENARIOS.update(BENCHMARKS)
NAMESPACE = "flutter_env"


def env_ids() -> list[str]:
    """The registered ids."""
    return [f"{NAMESPACE}/{name}" for name in SCENARIOS]


def env_settings(env_id: str) -> dict:
    """The config mapping a registered id (``namespace/`` optional) is made with (a copy)."""
    import copy

    return copy.deepcopy(SCENARIOS[env_id.split("/")[-1]])


def scenario_config(env_id: str, **overrides) -> FinFlutterConfig:
    """The config of a registered id (``namespace/`` optional), with overrides."""
    name = env_id.split("/")[-1]
    return make_config(SCENARIOS[name], **overrides)


for _name, _cfg in SCENARIOS.items():
    _id = f"{NAMESPACE}/{_name}"
    if _id not in registry:
        register(id=_id, entry_point="flutter_env.envs.fin_flutter:FinFlutterEnv",
                 kwargs={"config": _cfg}, max_episode_steps=None,
                 vector_entry_point="flutter_env.envs.vector:FinFlutterVectorEnv")

__all__ = ["FinFlutterConfig", "FinFlutterEnv", "SCENARIOS", "env_ids", "env_settings", "make_config",
           "scenario_config"]
