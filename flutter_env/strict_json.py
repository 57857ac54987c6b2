"""Standard JSON only: every writer of the project goes through :func:`dumps`.

JSON has no NaN or Infinity. Python's ``json`` writes them anyway (``NaN``,
``Infinity``), which strict parsers reject and others silently turn into 1.8e308.
Here an undefined number — NaN, ±inf, from Python or numpy — becomes ``null``
(docs/cli.md), numpy scalars and arrays become plain numbers and lists, and the
encoder runs with ``allow_nan=False`` so a non-finite value cannot slip through.
"""

from __future__ import annotations

import json
import math
from pathlib import PurePath
from typing import Any

import numpy as np


def json_ready(obj: Any) -> Any:
    """``obj`` with non-finite floats as ``None`` and numpy values as Python ones."""
    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, PurePath):
        return str(obj)
    return obj


def dumps(obj: Any, **kwargs: Any) -> str:
    """Standard JSON text of ``obj`` (undefined numbers as ``null``)."""
    return json.dumps(json_ready(obj), allow_nan=False, **kwargs)
