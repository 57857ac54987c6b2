"""What every ``flutter-env`` subcommand shares: parameters from the flags, bounds, output.

Used by :mod:`flutter_env.cli` (the parser, the release commands, errors) and
:mod:`flutter_env.cli_analysis` (the frequency-domain, reproduction, sensitivity and
benchmark commands).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from flutter_env.errors import ParameterError

#: Bounds on work that cannot be useful beyond them (each error message names the bound).
MAX_SPEED = 3000.0  # m/s: piston theory, and the env's speed range (flutter_env.envs.randomization)
MAX_DURATION = 100.0  # s of simulated time per release: ~25 MB of trajectory at 1 kHz
MAX_SPEED_POINTS = 10_000  # speeds of a sweep or of the p-k grid
MAX_H1_TIME = 1000.0  # s: h1 sweep period times averages
MAX_CYCLES = 10_000  # stepped-sine cycles per frequency


def resolve_cli_params(args):
    """The parameter set of ``--config``, ``--set``, ``--scale``, ``--freeplay-deg`` and ``--friction``."""
    from flutter_env.config import resolve_params

    return resolve_params(args.config, args.sets, args.scales, args.freeplay_deg, args.friction)


def integrator_choice(name: str) -> str:
    """``--integrator`` resolved: ``auto`` is the fast one where it is available."""
    from flutter_env.sim.release import fast_available

    if name == "auto":
        return "fast" if fast_available() else "reference"
    if name == "fast" and not fast_available():
        raise ParameterError("--integrator fast is not available in this build (use reference)")
    return name


def check_out(path: str | None, folder: bool = False) -> None:
    """Refuse an output path that cannot be written before the work starts."""
    if path:
        from flutter_env.io import check_writable

        check_writable(path, folder=folder)


def emit(args, data: dict, lines: list[str]) -> None:
    """Standard JSON of ``data`` on stdout with ``--json``, else the text ``lines``."""
    if args.json:
        from flutter_env.strict_json import dumps

        sys.stdout.write(dumps(data, indent=2) + "\n")
    else:
        print("\n".join(lines))

def fmt_num(value: float | None, fmt: str, missing: str = "-") -> str:
    """``value`` formatted, or ``missing`` where it is undefined (JSON null)."""
    return missing if value is None or not math.isfinite(value) else format(value, fmt)


def parse_speeds(text: str) -> np.ndarray:
    """``START:STOP:STEP`` (inclusive) or ``a,b,c`` speeds [m/s]."""
    try:
        if ":" in text:
            a, b, c = (float(x) for x in text.split(":"))
            if not (c > 0 and b >= a and math.isfinite(a) and math.isfinite(b)):
                raise ValueError
            n = (b - a) / c + 1
            v = np.arange(a, b + 0.5 * c, c) if n <= MAX_SPEED_POINTS else np.zeros(MAX_SPEED_POINTS + 1)
        else:
            v = np.array([float(x) for x in text.split(",") if x.strip()])
    except ValueError:
        raise ParameterError(f"--speeds must be START:STOP:STEP with STEP > 0 and STOP >= START, "
                             f"or a comma list (got {text!r})") from None
    if v.size == 0 or v.size > MAX_SPEED_POINTS or np.any(v < 0) or np.any(v > MAX_SPEED) \
            or not np.all(np.isfinite(v)):
        raise ParameterError(f"--speeds must be 1 to {MAX_SPEED_POINTS} speeds in [0, {MAX_SPEED:g}] m/s "
                             f"(got {text!r})")
    return v
