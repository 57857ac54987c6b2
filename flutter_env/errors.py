"""Errors raised for bad input.

Every user-facing error is a :class:`ParameterError` whose message is one line that
names the offending parameter and its allowed range. The CLI prints it and exits 2.
"""

from __future__ import annotations

import math


class ParameterError(ValueError):
    """Invalid parameter value, unknown parameter path or malformed configuration."""


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as float, or raise if it is not a finite real number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a finite number (got {value!r})") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be a finite number (got {value!r})")
    return v


def check_positive(name: str, value: float) -> float:
    """Raise unless ``value`` is finite and > 0."""
    v = check_finite(name, value)
    if v <= 0.0:
        raise ParameterError(f"{name} must be > 0 (got {v:g})")
    return v


def check_nonnegative(name: str, value: float) -> float:
    """Raise unless ``value`` is finite and >= 0."""
    v = check_finite(name, value)
    if v < 0.0:
        raise ParameterError(f"{name} must be >= 0 (got {v:g})")
    return v


def check_range(name: str, value: float, lo: float, hi: float, *, lo_open: bool = False,
                hi_open: bool = False) -> float:
    """Raise unless ``lo <= value <= hi`` (with open ends where asked)."""
    v = check_finite(name, value)
    bad_lo = v <= lo if lo_open else v < lo
    bad_hi = v >= hi if hi_open else v > hi
    if bad_lo or bad_hi:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ParameterError(f"{name} must be in {lb}{lo:g}, {hi:g}{rb} (got {v:g})")
    return v


class OutputError(ParameterError):
    """A result file cannot be written (read-only folder, disk full, not a regular file, ...)."""
