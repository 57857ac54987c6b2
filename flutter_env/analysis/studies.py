"""Time-domain parameter studies (paper Section 4.2, Figs. 12, 14b, 15, 16b, 18–20).

A *study* releases the fin from ``δ0`` at every speed of a grid for each of a list of
:class:`Variant` s (initial deflection, freeplay, friction sheet on/off, LuGre factors,
any other parameter) and classifies every run with
:func:`flutter_env.sim.metrics.classify`, exactly as :func:`flutter_env.sim.release.run_release`
does (same analysis window, same rules).

Execution
    With the fast integrator every run goes through the batched stepper
    (:class:`flutter_env.sim.batch.BatchStepper`, one compiled call over all trajectories,
    every core). The batch varies speed, freeplay, δ0 and the LuGre σ0, F_c, F_s, V_s per
    trajectory; σ1, σ2 and the friction switch also change the stiff part of the matrices,
    so variants are grouped by everything else *and* those three, and each group runs as
    one batch on its own :class:`~flutter_env.model.assembly.FinActuatorSystem`. A batched
    trajectory then reproduces ``run_release(..., integrator="fast")`` sample for sample
    (the batch is stepped with ``control_dt = substep``, so δ is sampled at every
    substep, as the single-trajectory integrator records it). With
    ``integrator="reference"`` (or without the compiled integrator) the runs go to a
    process pool of :func:`~flutter_env.sim.release.run_release`.

Results (JSON-ready, units in the key names) per variant: ``speeds_m_s``,
``classification``, ``amplitude_deg``, ``amplitude_over_e``, ``frequency_hz``,
``mean_deg``, ``amplitude_ratio``, ``growth_rate_per_s`` (as ``simulate``, docs/cli.md),
``onset_speed_m_s`` (first speed with an LCO or divergence) and
``last_converged_speed_m_s``.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from flutter_env.errors import ParameterError, check_finite, check_positive
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.friction import LUGRE_NAMES
from flutter_env.model.parameters import SystemParams
from flutter_env.sim.metrics import ClassificationRules, classify, onset

__all__ = ["Variant", "run_study", "onset", "growth_zero_speed", "delta0_variants", "freeplay_variants",
           "scale_variants", "friction_variants", "LUGRE_FACTORS", "STUDY_SCHEMA"]

STUDY_SCHEMA = "flutter_env.study/1"
#: The paper's factors on each LuGre parameter (Section 5.4: ×0.1 and ×10 of Table 3).
LUGRE_FACTORS = (0.1, 1.0, 10.0)
#: Substeps per chunk of a batched run (bounds the recorded memory).
_CHUNK = 2000


@dataclass(frozen=True)
class Variant:
    """One line of a study: changes to the base parameter set and the release angle.

    Attributes:
        label: name in plots and JSON.
        delta0_deg: release angle δ0 [deg].
        freeplay_deg: freeplay half-width e [deg] (None: the base's).
        friction: friction sheet on/off (None: the base's).
        scales: LuGre factors ``((name, factor), ...)`` on the base values (``sigma0 sigma1
            sigma2 Fc Fs Vs``).
        sets: other overrides ``((dotted.path, value), ...)`` (any parameter).
    """

    label: str
    delta0_deg: float = 1.0
    freeplay_deg: float | None = None
    friction: bool | None = None
    scales: tuple[tuple[str, float], ...] = ()
    sets: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        check_finite("delta0_deg", self.delta0_deg)
        if self.freeplay_deg is not None and not self.freeplay_deg >= 0:
            raise ParameterError(f"freeplay_deg must be >= 0 (got {self.freeplay_deg})")
        for name, factor in self.scales:
            if name not in LUGRE_NAMES:
                raise ParameterError(f"LuGre scale name must be one of {', '.join(LUGRE_NAMES)} "
                                     f"(got {name!r})")
            check_positive(f"scale {name}", factor)

    def params(self, base: SystemParams) -> SystemParams:
        """The variant's full parameter set."""
        from flutter_env.config import apply_scales, set_parameter

        p = base
        for path, value in self.sets:
            p = set_parameter(p, path, value)
        p = apply_scales(p, dict(self.scales))
        if self.freeplay_deg is not None:
            p = set_parameter(p, "screw.freeplay_deg", float(self.freeplay_deg))
        if self.friction is not None:
            p = set_parameter(p, "friction.enabled", bool(self.friction))
        return p

    def describe(self, base: SystemParams) -> dict:
        """JSON description: what the variant runs with."""
        p = self.params(base)
        return {"label": self.label, "delta0_deg": self.delta0_deg, "freeplay_deg": p.screw.freeplay_deg,
                "friction": "nominal" if p.friction.enabled else "none",
                "lugre_scales": {k: float(v) for k, v in self.scales},
                "lugre": {k: float(getattr(p.friction, k)) for k in LUGRE_NAMES},
                "sets": {k: v for k, v in self.sets}}


# ------------------------------------------------------------------ variant builders
def delta0_variants(values_deg: Iterable[float], **common) -> list[Variant]:
    """One variant per release angle δ0 [deg] (the paper's 0.5, 1, 2)."""
    return [Variant(f"delta0={v:g}deg", delta0_deg=float(v), **common) for v in values_deg]


def freeplay_variants(values_deg: Iterable[float], **common) -> list[Variant]:
    """One variant per freeplay half-width e [deg] (the paper's 0.1, 0.2, 0.5)."""
    return [Variant(f"e={v:g}deg", freeplay_deg=float(v), **common) for v in values_deg]


def scale_variants(name: str, factors: Iterable[float] = LUGRE_FACTORS, **common) -> list[Variant]:
    """One variant per factor on LuGre parameter ``name`` (friction on)."""
    common.setdefault("friction", True)
    return [Variant(f"{name}x{f:g}", scales=((name, float(f)),), **common) for f in factors]


def friction_variants(**common) -> list[Variant]:
    """Friction sheet off and nominal."""
    return [Variant("friction=none", friction=False, **common), Variant("friction=nominal", friction=True,
                                                                         **common)]


# ------------------------------------------------------------------ helpers
def _none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


@dataclass
class _Group:
    """Variants sharing one system (one batch)."""

    system: FinActuatorSystem
    members: list[int] = field(default_factory=list)


def _matrix_key(p: SystemParams) -> str:
    """Everything a batch cannot vary per trajectory (freeplay, σ0, F_c, F_s, V_s can)."""
    fr = replace(p.friction, sigma0=1.0, Fc=1.0, Fs=1.0, Vs=1.0)
    if not p.friction.enabled:
        fr = replace(fr, sigma1=1.0, sigma2=1.0)
    return repr(replace(p, screw=replace(p.screw, freeplay_deg=0.0), friction=fr))


def _point(t: np.ndarray, delta: np.ndarray, *, e: float, delta0: float, diverged: bool,
           t_div: float | None, window: float) -> dict:
    sm = classify(t, delta, freeplay=e, delta0=delta0, diverged=diverged, t_diverged=t_div,
                  rules=ClassificationRules(window_s=window))
    return {"classification": sm.classification, "amplitude_deg": sm.amplitude_deg,
            "amplitude_over_e": sm.amplitude_over_e, "frequency_hz": sm.frequency_hz,
            "mean_deg": sm.mean_deg, "amplitude_ratio": sm.amplitude_ratio,
            "growth_rate_per_s": sm.growth_rate_per_s, "t_diverged_s": sm.t_diverged}


def _run_batch(system: FinActuatorSystem, speeds: np.ndarray, delta0: np.ndarray, freeplay: np.ndarray,
               friction: dict, duration: float, window: float, delta_limit: float,
               keep: np.ndarray, tick: Callable[[float], None]) -> tuple[list[dict], dict[int, tuple]]:
    """Run one batch; return per-trajectory points and the kept full histories ``{j: (t, δ)}``."""
    from flutter_env.sim.batch import BatchStepper
    from flutter_env.sim.fast import DEFAULT_SUBSTEP

    h = DEFAULT_SUBSTEP
    bs = BatchStepper(system, speeds, substep=h, control_dt=h, freeplay=freeplay, friction=friction,
                      delta_limit=delta_limit)
    bs.reset(delta0=delta0)
    N = speeds.size
    # as simulate_fast: whole 1 ms control steps of 4 substeps, every substep recorded
    n_tot = int(math.ceil(duration / 1e-3 - 1e-9)) * int(round(1e-3 / h))
    t_all = np.arange(n_tot + 1) * h
    win = min(window, 0.5 * duration)
    i_win = int(np.searchsorted(t_all, t_all[-1] - win, side="left"))
    tail = np.empty((N, n_tot + 1 - i_win))
    dmax = np.abs(delta0).astype(float)
    hist = {int(j): np.empty(n_tot + 1) for j in np.flatnonzero(keep)}
    done = 0
    first = True
    while done < n_tot:
        k = min(_CHUNK, n_tot - done)
        rec = bs.run(k)                       # (N, k+1): column 0 is the state before the chunk
        lo = 0 if first else 1
        seg = rec[:, lo:]
        idx0 = done + lo
        with np.errstate(invalid="ignore"):
            dmax = np.fmax(dmax, np.nanmax(np.abs(seg), axis=1, initial=0.0))
        a, b = max(idx0, i_win), idx0 + seg.shape[1]
        if b > a:
            tail[:, a - i_win:b - i_win] = seg[:, a - idx0:b - idx0]
        for j, arr in hist.items():
            arr[idx0:idx0 + seg.shape[1]] = seg[j]
        done += k
        first = False
        tick(N * k / n_tot)
    div = bs.diverged.copy()
    tdiv = bs.t_diverged.copy()
    t_tail = t_all[i_win:]
    pts = []
    for j in range(N):
        e = float(freeplay[j])
        if div[j]:
            # what run_release sees: the trajectory up to the divergence
            d = np.array([dmax[j]]) if np.isfinite(dmax[j]) else np.array([np.nan])
            pts.append(_point(t_tail[:1], d, e=e, delta0=float(delta0[j]), diverged=True,
                              t_div=_none(float(tdiv[j])), window=win))
        else:
            pts.append(_point(t_tail, tail[j], e=e, delta0=float(delta0[j]), diverged=False, t_div=None,
                              window=win))
    return pts, {j: (t_all, arr) for j, arr in hist.items()}


def _release_worker(job) -> dict:
    params, case = job
    from flutter_env.sim.release import run_release

    return run_release(params, case)[0]


def _pool_runs(jobs_list: list, jobs: int, tick: Callable[[float], None]) -> list[dict]:
    n = jobs if jobs > 0 else (os.cpu_count() or 1)
    out: list[dict] = []
    if n == 1 or len(jobs_list) <= 1:
        for j in jobs_list:
            out.append(_release_worker(j))
            tick(1.0)
        return out
    with ProcessPoolExecutor(max_workers=min(n, len(jobs_list))) as ex:
        for r in ex.map(_release_worker, jobs_list):
            out.append(r)
            tick(1.0)
    return out


def _resolve_integrator(name: str) -> str:
    from flutter_env.sim.release import fast_available

    if name == "auto":
        return "fast" if fast_available() else "reference"
    if name not in ("fast", "reference"):
        raise ParameterError(f"integrator must be auto, fast or reference (got {name!r})")
    if name == "fast" and not fast_available():
        raise ParameterError("the fast integrator is not available in this build (use reference)")
    return name


# ------------------------------------------------------------------ the runner
def _check_study(variants: Sequence[Variant], speeds: Sequence[float], duration: float, window: float,
                 delta_limit_deg: float) -> np.ndarray:
    """Validate a study's inputs; the speeds sorted ascending."""
    if not variants:
        raise ParameterError("a study needs at least one variant")
    sp = np.sort(np.asarray([float(v) for v in speeds], dtype=float))
    if sp.size == 0 or np.any(~np.isfinite(sp)) or np.any(sp < 0):
        raise ParameterError("study speeds must be finite and >= 0 m/s")
    check_positive("duration", duration)
    check_positive("window", window)
    check_positive("delta_limit_deg", delta_limit_deg)
    for v in variants:
        if abs(v.delta0_deg) >= delta_limit_deg:
            raise ParameterError(f"delta0 must be within (-{delta_limit_deg:g}, {delta_limit_deg:g}) deg "
                                 f"(got {v.delta0_deg:g})")
    return sp


class _Progress:
    """Fractional progress onto a tqdm bar that counts whole runs."""

    def __init__(self, bar, n_runs: int):
        self.bar, self.n_runs = bar, n_runs
        self.done, self.reported = 0.0, 0

    def tick(self, x: float) -> None:
        self.done += x
        k = min(int(self.done + 1e-9), self.n_runs) - self.reported
        if k > 0:
            self.bar.update(k)
            self.reported += k

    def finish(self) -> None:
        if self.reported < self.n_runs:
            self.bar.update(self.n_runs - self.reported)


def _run_fast(variants: Sequence[Variant], vparams: list[SystemParams], sp: np.ndarray, keep_set: set,
              duration: float, window: float, delta_limit_deg: float,
              tick: Callable[[float], None]) -> tuple[list[list[dict]], list[list[dict]]]:
    """Every variant on the batched fast integrator, one batch per distinct matrix set."""
    points: list[list[dict]] = [[] for _ in variants]
    histories: list[list[dict]] = [[] for _ in variants]
    groups: dict[str, _Group] = {}
    for i, p in enumerate(vparams):
        key = _matrix_key(p)
        if key not in groups:
            groups[key] = _Group(FinActuatorSystem(p))
        groups[key].members.append(i)
    for g in groups.values():
        m = g.members
        speeds_b = np.tile(sp, len(m))
        d0 = np.repeat([math.radians(variants[i].delta0_deg) for i in m], sp.size)
        e = np.repeat([math.radians(vparams[i].screw.freeplay_deg) for i in m], sp.size)
        fr = {k: np.repeat([float(getattr(vparams[i].friction, k)) for i in m], sp.size) for k in LUGRE_NAMES}
        fr["enabled"] = np.repeat([1.0 if vparams[i].friction.enabled else 0.0 for i in m], sp.size)
        kp = np.array([(i, float(s)) in keep_set for i in m for s in sp])
        pts, hist = _run_batch(g.system, speeds_b, d0, e, fr, duration, window,
                               math.radians(delta_limit_deg), kp, tick)
        for slot, i in enumerate(m):
            points[i] = pts[slot * sp.size:(slot + 1) * sp.size]
        for j, (t, d) in hist.items():
            i = m[j // sp.size]
            histories[i].append({"speed_m_s": float(speeds_b[j]), "t_s": t.tolist(),
                                 "delta_deg": np.degrees(d).tolist()})
    return points, histories


def _reference_point(r: dict, window: float, duration: float) -> dict:
    """A study point from one ``run_release`` result (growth rate from the amplitude ratio)."""
    ratio = r["amplitude_ratio"]
    ratio_ok = ratio is not None and math.isfinite(ratio)
    rate = math.log(ratio) / (0.5 * min(window, 0.5 * duration)) if ratio_ok and ratio > 0 else None
    keys = ("classification", "amplitude_deg", "amplitude_over_e", "frequency_hz", "mean_deg", "t_diverged_s")
    return {k: r[k] for k in keys} | {"amplitude_ratio": ratio if ratio_ok else None,
                                      "growth_rate_per_s": rate}


def _run_reference(variants: Sequence[Variant], vparams: list[SystemParams], sp: np.ndarray, integ: str,
                   duration: float, window: float, delta_limit_deg: float, jobs: int,
                   tick: Callable[[float], None]) -> list[list[dict]]:
    """Every (variant, speed) as one ``run_release`` in a process pool."""
    from flutter_env.sim.release import ReleaseCase

    work = [(vparams[i], ReleaseCase(speed=float(s), duration=duration, delta0_deg=v.delta0_deg,
                                     integrator=integ, delta_limit_deg=delta_limit_deg, window=window))
            for i, v in enumerate(variants) for s in sp]
    points: list[list[dict]] = [[] for _ in variants]
    for k, r in enumerate(_pool_runs(work, jobs, tick)):
        points[k // sp.size].append(_reference_point(r, window, duration))
    return points


def _study_line(v: Variant, base: SystemParams, sp: np.ndarray, pts: list[dict], hist: list[dict], integ: str,
                duration: float, window: float, delta_limit_deg: float) -> dict:
    """One variant's result dict (see the module docstring)."""
    cls = [q["classification"] for q in pts]
    on, last = onset(sp.tolist(), cls)
    d = {"schema": STUDY_SCHEMA, **v.describe(base), "integrator": integ, "duration_s": float(duration),
         "window_s": float(min(window, 0.5 * duration)), "delta_limit_deg": float(delta_limit_deg),
         "speeds_m_s": sp.tolist(), "classification": cls,
         **{k: [_none(q[k]) for q in pts] for k in ("amplitude_deg", "amplitude_over_e", "frequency_hz",
                                                    "mean_deg", "amplitude_ratio", "growth_rate_per_s",
                                                    "t_diverged_s")},
         "onset_speed_m_s": on, "last_converged_speed_m_s": last}
    if hist:
        d["histories"] = hist
    return d


def run_study(base: SystemParams, variants: Sequence[Variant], speeds: Sequence[float], *,
              duration: float = 3.0, window: float = 0.5, delta_limit_deg: float = 10.0,
              integrator: str = "auto", jobs: int = 0, progress: bool = True, desc: str = "study",
              keep: Iterable[tuple[int, float]] = (), bar=None) -> list[dict]:
    """Release every variant at every speed; classify; per variant arrays and onset speed.

    Args:
        base: parameter set the variants modify.
        variants: the study lines.
        speeds: flight speeds [m/s] (every variant runs all of them, sorted ascending).
        duration: simulated time per run [s]; window: analysis window [s] (the last
            ``min(window, duration/2)`` seconds, as :class:`~flutter_env.sim.release.ReleaseCase`).
        delta_limit_deg: |δ| beyond which a run stops as diverged [deg].
        integrator: ``auto`` (fast when available), ``fast`` (batched) or ``reference``
            (process pool of ``run_release``).
        jobs: worker processes for the reference pool (0: all cores).
        progress: show a tqdm bar on stderr (unless ``bar`` is given: then it is advanced).
        keep: ``(variant index, speed)`` pairs whose full δ(t) history is returned under
            ``histories`` of that variant (``{"speed_m_s", "t_s", "delta_deg"}``; fast only).

    Returns:
        One dict per variant (see the module docstring), in the order given.
    """
    sp = _check_study(variants, speeds, duration, window, delta_limit_deg)
    integ = _resolve_integrator(integrator)
    vparams = [v.params(base) for v in variants]
    n_runs = len(variants) * sp.size
    own_bar = bar is None
    if own_bar:
        from tqdm import tqdm

        bar = tqdm(total=n_runs, desc=desc, unit="run", file=sys.stderr, disable=not progress)
    prog = _Progress(bar, n_runs)
    try:
        if integ == "fast":
            keep_set = {(int(i), float(s)) for i, s in keep}
            points, histories = _run_fast(variants, vparams, sp, keep_set, duration, window, delta_limit_deg,
                                          prog.tick)
        else:
            points = _run_reference(variants, vparams, sp, integ, duration, window, delta_limit_deg, jobs,
                                    prog.tick)
            histories = [[] for _ in variants]
        prog.finish()
    finally:
        if own_bar:
            bar.close()
    return [_study_line(v, base, sp, points[i], histories[i], integ, duration, window, delta_limit_deg)
            for i, v in enumerate(variants)]


def growth_zero_speed(study: dict) -> float | None:
    """Speed [m/s] where the envelope growth rate of a (linear) study line crosses zero.

    Linear interpolation between the last speed with a negative and the next with a
    non-negative growth rate; a diverged run counts as growing. None without a crossing.
    """
    v = study["speeds_m_s"]
    g = [(math.inf if (c == "diverged" and r is None) else r)
         for c, r in zip(study["classification"], study["growth_rate_per_s"], strict=True)]
    for k in range(len(v) - 1):
        a, b = g[k], g[k + 1]
        if a is None or b is None:
            continue
        if a < 0 <= b:
            if not math.isfinite(b):
                return float(v[k + 1])
            return float(v[k] + (v[k + 1] - v[k]) * (-a) / (b - a))
    return None
