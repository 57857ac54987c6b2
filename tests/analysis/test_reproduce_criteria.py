"""The verdict criteria of `flutter-env reproduce` that read a paper statement as a whole
(D3/D4: differences only at the start of oscillation; P6: the range of interest of Fig. 20),
and the measured reasons of P7 and P9.

Each test builds study lines by hand, so a criterion that stopped measuring what it says
would fail here without a full reproduction run."""

from __future__ import annotations

import math

import pytest

from flutter_env.analysis.reproduce.claims_friction import (
    _equal_speed_note,
    _fc_why,
    _stick_ratio,
    range_of_interest,
)
from flutter_env.analysis.reproduce.measure import confined_to_start, ordering
from flutter_env.model.friction import LUGRE_NAMES


def _line(speeds, classes, amps):
    return {"speeds_m_s": list(speeds), "classification": list(classes), "amplitude_deg": list(amps),
            "amplitude_over_e": [a / 0.2 for a in amps]}


SPEEDS = [600.0, 602.0, 604.0, 606.0, 608.0, 610.0]


def test_differences_at_the_start_only():
    lo = _line(SPEEDS, ["LCO"] * 6, [1.0, 1.1, 1.2, 1.3, 1.4, 1.5])
    hi = _line(SPEEDS, ["LCO"] * 6, [1.5, 1.4, 1.2, 1.3, 1.4, 1.5])  # larger at 600, 602 only
    o = ordering([lo, hi], "amplitude_deg")
    assert o["counts"] == {"increasing": 2, "decreasing": 0, "equal": 4, "mixed": 0}
    assert confined_to_start(o, "increasing")
    assert not confined_to_start(o, "decreasing")


def test_differences_late_or_against_the_paper_fail():
    lo = _line(SPEEDS, ["LCO"] * 6, [1.0, 1.1, 1.2, 1.3, 1.4, 1.5])
    late = _line(SPEEDS, ["LCO"] * 6, [1.0, 1.1, 1.2, 1.3, 1.6, 1.8])  # differs at the end
    assert not confined_to_start(ordering([lo, late], "amplitude_deg"), "increasing")
    smaller = _line(SPEEDS, ["LCO"] * 6, [1.0, 1.1, 1.2, 1.3, 1.4, 1.2])  # once smaller
    both = _line(SPEEDS, ["LCO"] * 6, [1.5, 1.1, 1.2, 1.3, 1.4, 1.5])
    assert not confined_to_start(ordering([lo, smaller], "amplitude_deg"), "increasing")
    # differing at most speeds is not "only at the beginning"
    mostly = _line(SPEEDS, ["LCO"] * 6, [1.5, 1.6, 1.7, 1.8, 1.4, 1.5])
    assert not confined_to_start(ordering([lo, mostly], "amplitude_deg"), "increasing")
    assert confined_to_start(ordering([lo, both], "amplitude_deg"), "increasing")
    same = ordering([lo, lo], "amplitude_deg")
    assert not confined_to_start(same, "increasing")  # no difference at all: not the paper's claim


def _studies(div_at: dict[str, float | None], s1_onset: float | None):
    speeds = [700.0 + 10 * i for i in range(41)]  # 700-1100 m/s

    def line(div, onset=None):
        cl = ["converged"] * len(speeds)
        if onset is not None:
            for i, v in enumerate(speeds):
                if v >= onset:
                    cl[i] = "LCO"
        if div is not None:
            for i, v in enumerate(speeds):
                if v >= div:
                    cl[i] = "diverged"
        return {"speeds_m_s": speeds, "classification": cl}

    st = {"nominal": line(800.0, 750.0)}
    for name in LUGRE_NAMES:
        for f in ("0.1", "10"):
            key = f"{name}x{f}"
            st[key] = line(div_at.get(key, 800.0), 740.0)
    st["sigma1x10"] = line(s1_onset, s1_onset)
    return st


def test_range_of_interest_is_the_last_other_runaway():
    st = _studies({"sigma0x0.1": 850.0}, 1000.0)
    assert range_of_interest(st) == 850.0  # σ1 ×10 itself does not count
    st = _studies({"Fcx10": None}, 1000.0)  # a line that never runs away: the whole grid
    assert range_of_interest(st) == 1100.0


TABLE3 = {"sigma0": 300.0, "sigma1": 2.5, "sigma2": 0.02, "Fc": 1.2565, "Fs": 0.774, "Vs": 1.0}


def test_p7_reason_is_the_stick_over_slip_dissipation_ratio():
    res = {"linear": {"eig": {"flutter_frequency_hz": 55.1}, "stick_eig": {"flutter_speed_m_s": 870.4}}}
    assert _stick_ratio(res, TABLE3) == pytest.approx(math.pi * 2.5 * 2 * math.pi * 55.1 / 300.0)
    why = _fc_why(res, TABLE3)
    assert "9.1" in why and "870 m/s" in why and "0.24°" in why and "2.40°" in why
    assert _stick_ratio({"linear": {"eig": {"flutter_frequency_hz": None}}}, TABLE3) is None


def test_equal_speed_note_measures_each_line_from_its_own_onset():
    speeds = [750.0, 752.0, 754.0, 756.0, 758.0, 760.0]
    nom = {"speeds_m_s": speeds, "classification": ["LCO"] * 4 + ["diverged"] * 2, "onset_speed_m_s": 750.0}
    late = {"speeds_m_s": speeds, "classification": ["converged"] * 3 + ["LCO"] * 2 + ["diverged"],
            "onset_speed_m_s": 756.0}
    note = _equal_speed_note(nom, late)
    assert "only at 756 m/s, 0 m/s past the ×10 onset and 6 m/s past the ×1 onset" in note
    assert "from 758 m/s" in note and "from 760 m/s" in note
    never = {"speeds_m_s": speeds, "classification": ["converged"] * 4 + ["LCO", "diverged"],
             "onset_speed_m_s": 758.0}
    assert _equal_speed_note(nom, never).startswith("no speed has an LCO on both lines (×10 starts at 758")
