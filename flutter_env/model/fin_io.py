"""User-supplied branch-mode fin models in a NumPy ``.npz`` file.

A fin from any FE code (e.g. NASTRAN SOL 103 with the shaft rotation held, plus the
rigid rotation about the shaft) can replace the parametric plate of
:mod:`flutter_env.model.fin_plate`. The file holds these arrays (``n = r + 1``
generalized coordinates, ``P`` quadrature points on the planform):

=======================  ========  =======================================================
array                    shape     meaning [unit]
=======================  ========  =======================================================
``mass``                 (n, n)    generalized mass, symmetric positive definite
                                   [kg for q-q, kg·m for q-δ, kg·m² for δ-δ, per unit q]
``stiffness``            (n, n)    generalized stiffness, ``diag(K_qq, 0)`` normally
                                   [N/m per unit q²; the δ row/column is 0: the actuator
                                   supplies the shaft stiffness]
``damping`` (optional)   (n, n)    generalized structural damping, ``diag(C_qq, 0)``;
                                   zeros when absent [N·s/m per unit q²]
``points``               (P, 2)    quadrature points ``(x, y)`` on the planform [m];
                                   ``x`` chordwise downstream, ``y`` spanwise from the root
``weights``              (P,)      area element of each point, ``>= 0`` [m²]
``shapes``               (P, n)    out-of-plane displacement ``w`` (positive up) of each
                                   coordinate at each point [m per unit]
``slopes``               (P, n)    chordwise slope ``∂w/∂x`` of each coordinate [1 per unit]
``half_chord``           ()        reference half chord ``b`` for ``k = ωb/V`` [m]
``half_thickness_slope`` (P,)      ``dh/dx`` of the section half thickness (third-order
  (optional)                       piston theory only; absent = flat plate) [-]
``names`` (optional)     (n,)      coordinate names (strings)
``frequencies_hz``       (r,)      elastic branch frequencies [Hz]; computed from the
  (optional)                       ``q`` blocks of ``stiffness`` and ``mass`` when absent
=======================  ========  =======================================================

DOF order convention: the ``r`` elastic branch modes come first, the rigid shaft
rotation ``delta`` (nose-up positive, shape ``w = -(x - x_axis)`` [m/rad]) is last, so
``mass[-1, -1]`` is the fin's moment of inertia about the shaft [kg·m²].

All arrays must be real and finite; files are read with ``allow_pickle=False``.
"""

from __future__ import annotations

import math
import os
import zipfile
from pathlib import Path

import numpy as np
import scipy.linalg

from flutter_env.errors import ParameterError
from flutter_env.io import atomic_savez
from flutter_env.model.fin import FinStructure

__all__ = ["load_modal_fin", "save_modal_fin"]

_REQUIRED = ("mass", "stiffness", "points", "weights", "shapes", "slopes", "half_chord")
_OPTIONAL = ("damping", "half_thickness_slope", "names", "frequencies_hz")


def _raw(tag: str, name: str, data: np.lib.npyio.NpzFile) -> np.ndarray:
    """Array ``name`` of the archive, refusing pickled object arrays."""
    try:
        return data[name]
    except ValueError:  # object arrays with allow_pickle=False
        raise ParameterError(f"{tag}: array '{name}' is an object array (pickles are not read)") from None
    except (OSError, zipfile.BadZipFile, EOFError) as exc:
        raise ParameterError(f"{tag}: array '{name}' is unreadable ({type(exc).__name__})") from None


def _shape_str(shape: tuple[int | None, ...]) -> str:
    parts = ["?" if s is None else str(s) for s in shape]
    return "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"


def _real_array(tag: str, name: str, data: np.lib.npyio.NpzFile, shape: tuple[int | None, ...]) -> np.ndarray:
    """Read array ``name`` as a finite float array of ``shape`` (``None`` = any length)."""
    a = _raw(tag, name, data)
    if a.dtype.kind not in "biuf":
        raise ParameterError(f"{tag}: array '{name}' must be real numeric (got dtype {a.dtype})")
    ok = a.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, a.shape, strict=True))
    if not ok:
        raise ParameterError(f"{tag}: array '{name}' must have shape {_shape_str(shape)} (got {a.shape})")
    a = a.astype(float)
    if not np.all(np.isfinite(a)):
        raise ParameterError(f"{tag}: array '{name}' must be finite")
    return a


def _half_chord(tag: str, data) -> float:
    hc = _raw(tag, "half_chord", data)
    if hc.dtype.kind not in "biuf" or hc.size != 1:
        raise ParameterError(f"{tag}: array 'half_chord' must be a real scalar (got {hc.dtype} {hc.shape})")
    half_chord = float(hc.reshape(()))
    if not math.isfinite(half_chord):
        raise ParameterError(f"{tag}: array 'half_chord' must be finite")
    if half_chord <= 0:
        raise ParameterError(f"{tag}: array 'half_chord' must be > 0 (got {half_chord:g})")
    return half_chord


def _names(tag: str, data, n: int) -> tuple[str, ...]:
    names_a = _raw(tag, "names", data)
    if names_a.dtype.kind not in "US" or names_a.shape != (n,):
        raise ParameterError(f"{tag}: array 'names' must be ({n},) strings "
                             f"(got {names_a.dtype} {names_a.shape})")
    return tuple(str(s.decode() if isinstance(s, bytes) else s) for s in names_a.tolist())


def _check_structure(tag: str, mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray,
                     weights: np.ndarray) -> None:
    for nm, a in (("mass", mass), ("stiffness", stiffness), ("damping", damping)):
        if not np.allclose(a, a.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.max(np.abs(a))))):
            raise ParameterError(f"{tag}: array '{nm}' must be symmetric")
    if np.any(weights < 0):
        raise ParameterError(f"{tag}: array 'weights' must be >= 0")
    if mass[-1, -1] <= 0:
        raise ParameterError(f"{tag}: array 'mass' pitch inertia mass[-1,-1] must be > 0")
    try:
        np.linalg.cholesky(mass)
    except np.linalg.LinAlgError:
        raise ParameterError(f"{tag}: array 'mass' must be positive definite") from None


def load_modal_fin(path: str | os.PathLike[str]) -> FinStructure:
    """Load a branch-mode fin from an ``.npz`` file (format in the module docstring).

    Raises:
        ParameterError: missing file, not an ``.npz`` archive, a missing required array,
            or an array of the wrong shape, type or value.
    """
    p = Path(path)
    tag = f"fin.file '{p}'"
    if not p.is_file():
        raise ParameterError(f"{tag}: file not found")
    try:
        data = np.load(p, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ParameterError(f"{tag}: not a readable .npz archive ({type(exc).__name__})") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise ParameterError(f"{tag}: not an .npz archive (a single .npy array?)")
    with data:
        keys = set(data.files)
        missing = [k for k in _REQUIRED if k not in keys]
        if missing:
            raise ParameterError(f"{tag}: missing array(s) {', '.join(repr(m) for m in missing)}")
        mass0 = _real_array(tag, "mass", data, (None, None))
        n = mass0.shape[0]
        if n < 1 or mass0.shape != (n, n):
            raise ParameterError(f"{tag}: array 'mass' must be square (got {mass0.shape})")
        points = _real_array(tag, "points", data, (None, 2))
        P = points.shape[0]
        if P < 1:
            raise ParameterError(f"{tag}: array 'points' must have at least one row")
        mass = mass0
        stiffness = _real_array(tag, "stiffness", data, (n, n))
        damping = _real_array(tag, "damping", data, (n, n)) if "damping" in keys else np.zeros((n, n))
        weights = _real_array(tag, "weights", data, (P,))
        shapes = _real_array(tag, "shapes", data, (P, n))
        slopes = _real_array(tag, "slopes", data, (P, n))
        half_chord = _half_chord(tag, data)
        hts = _real_array(tag, "half_thickness_slope", data, (P,)) if "half_thickness_slope" in keys else None
        default_names = tuple(f"q{i + 1}" for i in range(n - 1)) + ("delta",)
        names = _names(tag, data, n) if "names" in keys else default_names
        if "frequencies_hz" in keys:
            freqs = tuple(float(f) for f in _real_array(tag, "frequencies_hz", data, (n - 1,)))
        else:
            freqs = None

    _check_structure(tag, mass, stiffness, damping, weights)
    if freqs is None:
        r = n - 1
        if r > 0:
            lam = scipy.linalg.eigvalsh(stiffness[:r, :r], mass[:r, :r])
            freqs = tuple(math.sqrt(max(float(v), 0.0)) / (2.0 * math.pi) for v in lam)
        else:
            freqs = ()
    try:
        return FinStructure(
            mass=mass,
            stiffness=stiffness,
            damping=damping,
            points=points,
            weights=weights,
            shapes=shapes,
            slopes=slopes,
            half_chord=half_chord,
            half_thickness_slope=hts,
            names=names,
            frequencies_hz=freqs,
        )
    except ParameterError as exc:
        raise ParameterError(f"{tag}: {exc}") from None


def save_modal_fin(fin: FinStructure, path: str | os.PathLike[str]) -> Path:
    """Write ``fin`` to ``path`` in the format of :func:`load_modal_fin`, atomically.

    The archive is written to a temporary file in the same folder and moved over
    ``path`` with :func:`os.replace`, so readers never see a partial file. ``path`` is
    used as given (no ``.npz`` suffix is appended). Returns the path written.
    """
    dest = Path(path)
    arrays: dict[str, np.ndarray] = {
        "mass": np.asarray(fin.mass, dtype=float),
        "stiffness": np.asarray(fin.stiffness, dtype=float),
        "damping": np.asarray(fin.damping, dtype=float),
        "points": np.asarray(fin.points, dtype=float),
        "weights": np.asarray(fin.weights, dtype=float),
        "shapes": np.asarray(fin.shapes, dtype=float),
        "slopes": np.asarray(fin.slopes, dtype=float),
        "half_chord": np.asarray(float(fin.half_chord)),
    }
    if fin.half_thickness_slope is not None:
        arrays["half_thickness_slope"] = np.asarray(fin.half_thickness_slope, dtype=float)
    if len(fin.names) == fin.n_dof:
        arrays["names"] = np.asarray([str(s) for s in fin.names], dtype=str)
    if len(fin.frequencies_hz) == fin.n_elastic:
        arrays["frequencies_hz"] = np.asarray(fin.frequencies_hz, dtype=float)
    atomic_savez(dest, **arrays)
    return dest
