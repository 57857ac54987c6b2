"""Reproduction of the paper's Figures 12–20 and headline results (``flutter-env reproduce``).

:func:`reproduce` runs, on the default model (or a given base parameter set):

* frequency domain (a process pool, every core): the linear flutter point by eigenvalues
  and by the V–g iteration of Fig. 11 on 82 points in 40–120 Hz (Fig. 13); describing-function
  dynamic stiffness for δ0 = 0.5, 1, 2° (Fig. 14a), e = 0.1, 0.2, 0.5° (Fig. 16a) and each
  LuGre parameter ×0.1, ×1, ×10 (Fig. 17); describing-function LCO curves without and with
  friction (Figs. 15, 18);
* time domain (the batched fast integrator, :mod:`flutter_env.analysis.studies`): the linear
  release sweep (Fig. 12), and release sweeps over speed for each δ0, e, friction on/off and
  LuGre factor (Figs. 14b, 15, 16b, 18, 19, 20);

then measures every headline result and every effect the paper states in Sections 5.2–5.4
and the Conclusions (:func:`evaluate_claims`), and writes ``fig*.png``, ``results.json``
(everything measured, units in the key names) and ``report.md`` (the table paper | ours |
agrees? | why not). Nothing of ours is hard-coded: every number in the report is measured
in the run, and every verdict is computed from those numbers with the thresholds in
:data:`THRESHOLDS`.

The stand-in fin (docs/model.md) is calibrated to the paper's linear flutter point, so the
linear rows agree by construction; every freeplay and friction result depends on the
unpublished fin (Table 2, geometry, ZONA7 AIC) and is compared in trend only, with the
reason stated where it differs.
"""


from flutter_env.analysis.reproduce.claims_friction import evaluate_claims
from flutter_env.analysis.reproduce.common import (
    CLAIM_IDS,
    PAPER,
    SCHEMA,
    THRESHOLDS,
    Settings,
    settings,
)
from flutter_env.analysis.reproduce.driver import reproduce
from flutter_env.analysis.reproduce.measure import Claim, compare_time_frequency, ordering, primary_branch
from flutter_env.analysis.reproduce.report import render_report

__all__ = ["CLAIM_IDS", "PAPER", "SCHEMA", "THRESHOLDS", "Claim", "Settings", "compare_time_frequency",
           "evaluate_claims", "ordering", "primary_branch", "render_report", "reproduce", "settings"]
