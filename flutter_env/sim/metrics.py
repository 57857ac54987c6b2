"""Oscillation metrics of a fin-angle time history: class, amplitude, frequency.

Release classification (:func:`classify`, used by ``simulate``, ``sweep``, the studies and
the benchmark): the analysis window is the last ``window_s`` seconds of the run. The
signal is detrended (least-squares line over the window) and the window is split into
``n_segments`` equal segments; each segment's amplitude is half its peak-to-peak value.
With ``floor = max(relative_floor·max(|δ0|, e), absolute_floor_deg)``:

* ``diverged``: the run left the angle limit or turned non-finite (``t_diverged`` says
  when), or it oscillates with **sustained growth** — the segment amplitudes rise from
  each segment to the next and the last exceeds the first by more than ``growth_tol``;
* ``converged``: the last segment's amplitude is below the floor and the fin does not
  drift, or the oscillation decays steadily (segment amplitudes fall from each segment
  to the next, by more than ``growth_tol`` in all);
* ``LCO``: a sustained oscillation — at least ``min_cycles`` full cycles of the
  detrended signal in the window (counted with a hysteresis band of ± the floor, so
  noise below the floor does not count as cycles), amplitude above the floor, neither growing nor
  decaying steadily (a beating or irregular cycle is an LCO);
* ``drift``: no oscillation, but the trend line moves by more than the floor over the
  window (a monotone creep, e.g. a fin sliding against friction).

Callers cut the window to half the run for short runs
(:meth:`ClassificationRules.for_duration`). A run shorter than its window, a window shorter
than ``min_window_s``, or one with fewer than ``min_samples`` samples, raises
:class:`RunTooShortError` instead of guessing (unless it diverged). The frequency is the
rate of the hysteresis-confirmed upward crossings and the mean is that of the last whole
cycle (of the last segment without oscillation); the frequency and the amplitude ratio are
``None`` where undefined (no oscillation; a run that left the limit).

:func:`summarize` is the classification rule of evaluation protocol v1 (two halves of
the window, 5 % growth), kept unchanged so that v1 numbers reproduce.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from flutter_env.errors import ParameterError, check_nonnegative, check_positive
from flutter_env.model._fields import param

CLASSES = ("converged", "LCO", "diverged", "drift")
#: Classes that mark the onset of flutter / LCO in a speed sweep.
ONSET_CLASSES = ("LCO", "diverged")


@dataclass(frozen=True)
class OscillationSummary:
    """Steady oscillation of a run (all angles in degrees)."""

    classification: str
    amplitude_deg: float
    amplitude_over_e: float | None
    frequency_hz: float
    amplitude_ratio: float
    mean_deg: float
    t_diverged: float | None

    def to_dict(self) -> dict:
        return asdict(self)


def crossing_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Frequency [Hz] from upward crossings of the mean of ``x(t)``; 0 if < 2 crossings."""
    y = x - np.mean(x)
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    if up.size < 2:
        return 0.0
    # linear interpolation of the crossing instants
    tc = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    return float((tc.size - 1) / (tc[-1] - tc[0]))


def summarize(t: np.ndarray, delta: np.ndarray, *, freeplay: float, delta0: float,
              diverged: bool = False, t_diverged: float | None = None, window: float = 0.5,
              growth_tol: float = 0.05, settle_tol: float = 0.01) -> OscillationSummary:
    """Classify the run and measure its final oscillation (angles in rad in, deg out)."""
    e_deg = math.degrees(freeplay)
    if diverged or t.size < 8 or not np.all(np.isfinite(delta)):
        amp = float(np.nanmax(np.abs(delta))) if delta.size else float("nan")
        return OscillationSummary("diverged", math.degrees(amp), math.degrees(amp) / e_deg
                                  if e_deg > 0 else None, 0.0, float("inf"), 0.0, t_diverged)
    t_end = t[-1]
    sel = t >= t_end - window
    tw, dw = t[sel], delta[sel]
    half = tw.size // 2
    a1 = 0.5 * float(np.ptp(dw[:half]))
    a2 = 0.5 * float(np.ptp(dw[half:]))
    ratio = a2 / a1 if a1 > 0 else 0.0
    freq = crossing_frequency(tw[half:], dw[half:])
    ref = max(abs(delta0), freeplay, 1e-6)
    if ratio > 1.0 + growth_tol and a2 > settle_tol * ref:
        cls = "diverged"
    elif a2 < settle_tol * ref or ratio < 1.0 - growth_tol:
        cls = "converged"
    else:
        cls = "LCO"
    amp_deg = math.degrees(a2)
    return OscillationSummary(cls, amp_deg, amp_deg / e_deg if e_deg > 0 else None, freq, ratio,
                              math.degrees(float(np.mean(dw[half:]))), None)


# ---------------------------------------------------------------- release classification
class RunTooShortError(ParameterError):
    """The run is too short for its class to be told."""


@dataclass(frozen=True)
class ClassificationRules:
    """Window, thresholds and floors of :func:`classify` (documented in the module docstring)."""

    window_s: float = param(0.5, "s", "final window that is classified (at most half the run)",
                            "chosen: 25 cycles at 50 Hz, as the v1 window")
    min_window_s: float = param(0.1, "s", "shortest window that can be classified",
                                "chosen: 5 cycles at 50 Hz")
    n_segments: int = param(4, "-", "segments of the window for the envelope trend",
                          "chosen: 3 steps of the envelope, each 6 cycles at 50 Hz")
    relative_floor: float = param(0.01, "-", "amplitude floor relative to max(|δ0|, e)",
                                  "chosen: 1 %, as the v1 settle tolerance")
    absolute_floor_deg: float = param(1e-3, "deg", "absolute amplitude floor",
                                      "chosen: below any physical LCO, above round-off")
    growth_tol: float = param(0.05, "-", "first-to-last segment change that counts as growth/decay",
                              "chosen: 5 %, as v1")
    min_cycles: int = param(2, "-", "full cycles in the window for an oscillation",
                         "chosen: two periods tell a cycle from a transient")
    min_samples: int = param(32, "-", "samples in the window to tell anything",
                          "chosen: 8 per segment")

    def for_duration(self, duration: float) -> ClassificationRules:
        """These rules with the window cut to half of a run of ``duration`` [s] if that is shorter."""
        return replace(self, window_s=min(self.window_s, 0.5 * duration))

    def __post_init__(self) -> None:
        check_positive("classification.window_s", self.window_s)
        check_positive("classification.min_window_s", self.min_window_s)
        check_nonnegative("classification.absolute_floor_deg", self.absolute_floor_deg)
        check_nonnegative("classification.relative_floor", self.relative_floor)
        check_positive("classification.growth_tol", self.growth_tol)
        for name in ("n_segments", "min_cycles", "min_samples"):
            if int(getattr(self, name)) < 2:
                raise ParameterError(f"classification.{name} must be an integer >= 2 "
                                     f"(got {getattr(self, name)!r})")


@dataclass(frozen=True)
class ReleaseClass:
    """Class and final oscillation of a run (angles in degrees; ``None`` where undefined)."""

    classification: str
    amplitude_deg: float
    amplitude_over_e: float | None
    frequency_hz: float | None
    amplitude_ratio: float | None
    growth_rate_per_s: float | None
    mean_deg: float
    drift_deg: float
    n_cycles: int
    t_diverged: float | None

    def to_dict(self) -> dict:
        return asdict(self)


def hysteresis_upcrossings(t: np.ndarray, y: np.ndarray, band: float) -> np.ndarray:
    """Instants [s] where ``y`` rises through ``+band`` after having been below ``-band``.

    Each instant is linearly interpolated; a noise ripple smaller than the band never
    counts as a cycle.
    """
    armed = False
    times = []
    for j in range(1, y.size):
        if y[j] < -band:
            armed = True
        elif armed and y[j] >= band > y[j - 1]:
            times.append(t[j - 1] + (band - y[j - 1]) * (t[j] - t[j - 1]) / (y[j] - y[j - 1]))
            armed = False
    return np.asarray(times)


def _diverged_class(t: np.ndarray, delta: np.ndarray, e_deg: float, t_diverged: float | None) -> ReleaseClass:
    finite = np.isfinite(delta)
    amp = math.degrees(float(np.max(np.abs(delta[finite])))) if finite.any() else math.inf
    if t_diverged is None and t.size:
        t_diverged = float(t[int(np.argmin(finite))]) if not finite.all() else float(t[-1])
    return ReleaseClass("diverged", amp, amp / e_deg if e_deg > 0 else None, None, None, None,
                        math.nan, math.nan, 0, t_diverged)


def classify(t: np.ndarray, delta: np.ndarray, *, freeplay: float, delta0: float, diverged: bool = False,
             t_diverged: float | None = None, rules: ClassificationRules | None = None) -> ReleaseClass:
    """Class of a release run from its fin angle ``delta(t)`` [rad] (module docstring)."""
    rules = rules if rules is not None else ClassificationRules()
    e_deg = math.degrees(freeplay)
    if diverged or not np.all(np.isfinite(delta)):
        return _diverged_class(t, delta, e_deg, t_diverged)
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    window = rules.window_s
    sel = t >= t[-1] - window if t.size else np.zeros(0, bool)
    if window < rules.min_window_s or duration < 0.999 * window or int(sel.sum()) < rules.min_samples:
        raise RunTooShortError(f"--duration must be >= {2 * rules.min_window_s:g} s with >= "
                               f"{rules.min_samples} samples in the final window to classify the run "
                               f"(got {duration:g} s, {int(sel.sum())} samples, window {window:g} s)")
    tw, dw = t[sel], np.degrees(delta[sel])
    floor = max(rules.relative_floor * math.degrees(max(abs(delta0), freeplay)), rules.absolute_floor_deg)
    trend = np.polyfit(tw, dw, 1)
    ups = hysteresis_upcrossings(tw, dw - np.polyval(trend, tw), floor)
    if ups.size >= 3:
        # a line fitted to a non-integer number of cycles is biased: fit the cycle means
        trend, last_mean = _cycle_trend(tw, dw, ups)
        ups = hysteresis_upcrossings(tw, dw - np.polyval(trend, tw), floor)
    y = dw - np.polyval(trend, tw)
    drift = float(trend[0] * (tw[-1] - tw[0]))
    amps = np.array([0.5 * float(np.ptp(seg)) for seg in np.array_split(y, rules.n_segments)])
    n_cycles = max(ups.size - 1, 0)
    oscillating = n_cycles >= rules.min_cycles and amps[-1] >= floor
    ratio = float(amps[-1] / amps[0]) if amps[0] > 0 else None
    steps = np.diff(amps)
    span = (tw[-1] - tw[0]) * (rules.n_segments - 1) / rules.n_segments
    rate = math.log(ratio) / span if ratio and span > 0 else None
    if not oscillating:
        cls = "drift" if abs(drift) >= floor else "converged"
    elif np.all(steps > 0) and ratio is not None and ratio > 1.0 + rules.growth_tol:
        cls = "diverged"
    elif np.all(steps < 0) and ratio is not None and ratio < 1.0 - rules.growth_tol:
        cls = "converged"
    else:
        cls = "LCO"
    freq = float(n_cycles / (ups[-1] - ups[0])) if oscillating else None
    mean = last_mean if oscillating else float(np.mean(np.array_split(dw, rules.n_segments)[-1]))
    return ReleaseClass(cls, float(amps[-1]), float(amps[-1]) / e_deg if e_deg > 0 else None, freq, ratio,
                        rate, mean, drift, n_cycles, None)


def _cycle_trend(t: np.ndarray, x: np.ndarray, ups: np.ndarray) -> tuple[np.ndarray, float]:
    """Line through the means of the whole cycles between upcrossings ``ups``; last cycle's mean."""
    idx = np.searchsorted(t, ups)
    mids = 0.5 * (ups[:-1] + ups[1:])
    means = np.array([np.mean(x[a:b]) for a, b in zip(idx[:-1], idx[1:], strict=True)])
    line = np.polyfit(mids, means, 1) if mids.size >= 2 else np.array([0.0, means[0]])
    return line, float(means[-1])


def onset(speeds: Sequence[float], classes: Sequence[str]) -> tuple[float | None, float | None]:
    """(lowest speed classified LCO or diverged, highest speed below it that is not) [m/s]."""
    last = None
    for v, c in sorted(zip(speeds, classes, strict=True)):
        if c in ONSET_CLASSES:
            return float(v), last
        last = float(v)
    return None, last
