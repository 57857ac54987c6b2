"""Tests of the .npz modal-fin format (flutter_env.model.fin_io)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from flutter_env.errors import ParameterError
from flutter_env.model.fin import FinStructure
from flutter_env.model.fin_io import load_modal_fin, save_modal_fin
from flutter_env.model.fin_plate import PlateFinParams, build_plate_fin


@pytest.fixture(scope="module")
def fin() -> FinStructure:
    return build_plate_fin(PlateFinParams(pitch_inertia=0.03, n_modes=3, quad_points=6))


def _arrays(fin: FinStructure) -> dict[str, np.ndarray]:
    return {
        "mass": fin.mass,
        "stiffness": fin.stiffness,
        "damping": fin.damping,
        "points": fin.points,
        "weights": fin.weights,
        "shapes": fin.shapes,
        "slopes": fin.slopes,
        "half_chord": np.asarray(fin.half_chord),
    }


def test_round_trip(fin: FinStructure, tmp_path: Path) -> None:
    path = tmp_path / "fin.npz"
    assert save_modal_fin(fin, path) == path
    assert [p.name for p in tmp_path.iterdir()] == ["fin.npz"]  # no temp file left
    back = load_modal_fin(path)
    for f in dataclasses.fields(FinStructure):
        a, b = getattr(fin, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
        else:
            assert a == b, f.name
    # overwrite in place, path without .npz suffix is kept as given
    other = tmp_path / "fin.data"
    save_modal_fin(back, other)
    save_modal_fin(back, other)
    assert load_modal_fin(str(other)).names == fin.names


def test_optional_arrays(fin: FinStructure, tmp_path: Path) -> None:
    arrays = _arrays(fin)
    del arrays["damping"]
    path = tmp_path / "min.npz"
    np.savez(path, **arrays)
    back = load_modal_fin(path)
    np.testing.assert_array_equal(back.damping, 0.0)
    assert back.half_thickness_slope is None
    assert back.names == ("q1", "q2", "q3", "delta")
    np.testing.assert_allclose(back.frequencies_hz, fin.frequencies_hz, rtol=1e-9)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="file not found"):
        load_modal_fin(tmp_path / "nope.npz")


def test_not_an_npz(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_text("hello")
    with pytest.raises(ParameterError, match="npz"):
        load_modal_fin(bad)
    npy = tmp_path / "one.npy"
    np.save(npy, np.eye(2))
    with pytest.raises(ParameterError, match="npz"):
        load_modal_fin(npy)


def _bad(fin: FinStructure, tmp_path: Path, **changes: object) -> Path:
    arrays: dict[str, object] = dict(_arrays(fin))
    for k, v in changes.items():
        if v is None:
            arrays.pop(k)
        else:
            arrays[k] = v
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize(
    ("changes", "word"),
    [
        ({"mass": None}, "'mass'"),
        ({"slopes": None, "points": None}, "'points'"),
        ({"mass": np.eye(3)}, "'stiffness'"),
        ({"mass": np.ones(4)}, "'mass'"),
        ({"stiffness": np.zeros((4, 5))}, "'stiffness'"),
        ({"shapes": np.zeros((5, 4))}, "'shapes'"),
        ({"weights": np.ones(3)}, "'weights'"),
        ({"points": np.zeros((36, 3))}, "'points'"),
        ({"half_chord": np.array([0.1, 0.2])}, "'half_chord'"),
        ({"half_chord": np.asarray(-0.1)}, "'half_chord'"),
        ({"half_thickness_slope": np.zeros(5)}, "'half_thickness_slope'"),
        ({"names": np.array(["a", "b"])}, "'names'"),
        ({"names": np.array([1, 2, 3, 4])}, "'names'"),
        ({"mass": np.full((4, 4), np.nan)}, "'mass'"),
        ({"mass": -np.eye(4)}, "'mass'"),
        ({"mass": np.triu(np.ones((4, 4)))}, "'mass'"),
        ({"damping": np.array([["a"] * 4] * 4)}, "'damping'"),
        ({"weights": -np.ones(36)}, "'weights'"),
        ({"frequencies_hz": np.ones(2)}, "'frequencies_hz'"),
    ],
)
def test_malformed_arrays_raise(fin: FinStructure, tmp_path: Path, changes: dict, word: str) -> None:
    path = _bad(fin, tmp_path, **changes)
    with pytest.raises(ParameterError, match=word) as exc:
        load_modal_fin(path)
    msg = str(exc.value)
    assert "\n" not in msg and "fin.file" in msg


def test_object_array_refused(fin: FinStructure, tmp_path: Path) -> None:
    arrays = _arrays(fin)
    arrays["names"] = np.array([object()] * 4, dtype=object)
    path = tmp_path / "obj.npz"
    np.savez(path, **arrays)
    with pytest.raises(ParameterError, match="'names'"):
        load_modal_fin(path)
