"""Controllers, baselines, the evaluation protocol and the classical-control design for flutter_env.

* :mod:`agents.controllers` — the one :class:`~agents.controllers.Controller` interface and
  its implementations (PID alone with a friction sheet, fin-rate feedback, LQG, SB3 policies);
* :mod:`agents.evaluate` — the versioned benchmark protocol (``agents/protocol.md``): runs
  its parts in :mod:`agents.benchmark` (protocol and cases, rollout, metrics, baselines,
  report, plots) and is the ``evaluate`` command line;
* :mod:`agents.design_classical` — the committed tuning script of the classical gains and
  the passive F_c sweep (writes ``agents/data/*.yaml``).
"""

from agents.controllers import (
    Controller,
    EnvInfo,
    FinRateFeedback,
    LQGAugment,
    SB3Policy,
    ZeroAction,
)

__all__ = ["Controller", "EnvInfo", "FinRateFeedback", "LQGAugment", "SB3Policy", "ZeroAction"]
