"""Tests of the Rayleigh–Ritz trapezoidal plate fin (flutter_env.model.fin_plate)."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest

from flutter_env.errors import ParameterError
from flutter_env.model.fin_plate import (
    PlateFinParams,
    build_plate_fin,
    mean_aerodynamic_chord,
    plate_pitch_inertia,
)

# The default geometry's bare plate (0.0218 kg m^2) is heavier than the default target
# inertia (0.0105), so tests that need a valid fin raise the target.
VALID = PlateFinParams(pitch_inertia=0.03)


def _trapezoid_moment(p: PlateFinParams, power: int) -> float:
    """∬ (x - axis_x)^power dA by an independent 1-D Gauss rule over the exact chord integral."""
    s, w = np.polynomial.legendre.leggauss(40)
    y = 0.5 * (s + 1.0) * p.span
    wy = 0.5 * w * p.span
    le = p.sweep * y / p.span - p.axis_x
    te = le + p.root_chord + (p.tip_chord - p.root_chord) * y / p.span
    return float(np.sum(wy * (te ** (power + 1) - le ** (power + 1)) / (power + 1)))


def test_defaults_and_metadata() -> None:
    p = PlateFinParams()
    assert (p.root_chord, p.tip_chord, p.span, p.sweep, p.thickness) == (0.40, 0.20, 0.30, 0.10, 0.008)
    assert (p.youngs_modulus, p.poisson, p.density, p.axis_x, p.pitch_inertia) == (
        71e9,
        0.33,
        2800.0,
        0.15,
        0.0105,
    )
    assert (p.n_modes, p.modal_damping, p.poly_order, p.thickness_ratio, p.quad_points) == (
        2,
        0.02,
        7,
        0.03,
        16,
    )
    for f in dataclasses.fields(PlateFinParams):
        assert "unit" in f.metadata and "doc" in f.metadata


@pytest.mark.parametrize(
    ("field", "value", "word"),
    [
        ("thickness", -1.0, "fin.thickness must be > 0"),
        ("root_chord", 0.0, "fin.root_chord"),
        ("tip_chord", -0.1, "fin.tip_chord"),
        ("span", float("nan"), "fin.span"),
        ("poisson", 0.5, "fin.poisson"),
        ("poisson", -0.1, "fin.poisson"),
        ("youngs_modulus", 0.0, "fin.youngs_modulus"),
        ("density", -5.0, "fin.density"),
        ("axis_x", 0.5, "fin.axis_x"),
        ("pitch_inertia", 0.0, "fin.pitch_inertia"),
        ("n_modes", 0, "fin.n_modes"),
        ("n_modes", 1000, "fin.n_modes"),
        ("n_modes", 1.5, "fin.n_modes"),
        ("modal_damping", -0.01, "fin.modal_damping"),
        ("poly_order", 0, "fin.poly_order"),
        ("poly_order", True, "fin.poly_order"),
        ("thickness_ratio", -0.01, "fin.thickness_ratio"),
        ("quad_points", 1, "fin.quad_points"),
        ("sweep", float("inf"), "fin.sweep"),
    ],
)
def test_invalid_parameters_raise(field: str, value: object, word: str) -> None:
    with pytest.raises(ParameterError, match=word.replace(".", r"\.")) as exc:
        PlateFinParams(**{field: value})
    assert "\n" not in str(exc.value)


def test_negative_sweep_allowed() -> None:
    fin = build_plate_fin(dataclasses.replace(VALID, sweep=-0.05))
    assert fin.points[:, 0].min() < 0


def test_default_plate_heavier_than_target_raises() -> None:
    p = PlateFinParams()
    j_plate = plate_pitch_inertia(p)
    assert j_plate > p.pitch_inertia
    with pytest.raises(ParameterError, match=r"fin\.pitch_inertia") as exc:
        build_plate_fin(p)
    assert f"{j_plate:.6g}" in str(exc.value)
    assert "\n" not in str(exc.value)


def test_rigid_inertia_closed_form() -> None:
    for p in (
        VALID,
        dataclasses.replace(VALID, sweep=-0.07, tip_chord=0.31, axis_x=0.22, pitch_inertia=0.05),
    ):
        rho_t = p.density * p.thickness
        ref = rho_t * _trapezoid_moment(p, 2)
        assert plate_pitch_inertia(p) == pytest.approx(ref, rel=1e-12)
        fin = build_plate_fin(p)
        w_d = fin.shapes[:, -1]
        assert rho_t * np.sum(fin.weights * w_d**2) == pytest.approx(ref, rel=1e-12)
        assert fin.mass[-1, -1] == pytest.approx(p.pitch_inertia, rel=1e-14)
        assert np.sum(fin.weights) == pytest.approx(p.area, rel=1e-13)
        np.testing.assert_allclose(fin.shapes[:, -1], -(fin.points[:, 0] - p.axis_x))
        np.testing.assert_allclose(fin.slopes[:, -1], -1.0)
    # default plate inertia: ρt/3 ∫ [(x_te - x_a)^3 - (x_le - x_a)^3] dy = 0.02184 kg m^2
    assert plate_pitch_inertia(PlateFinParams()) == pytest.approx(0.02184, rel=1e-12)


def test_mass_stiffness_structure() -> None:
    fin = build_plate_fin(dataclasses.replace(VALID, n_modes=4))
    r = fin.n_elastic
    assert fin.n_dof == 5 and r == 4
    np.testing.assert_allclose(fin.mass, fin.mass.T, atol=0)
    assert np.all(np.linalg.eigvalsh(fin.mass) > 0)
    np.testing.assert_allclose(fin.mass[:r, :r], np.eye(r), atol=1e-10)
    assert np.count_nonzero(fin.stiffness - np.diag(np.diag(fin.stiffness))) == 0
    assert fin.stiffness[-1, -1] == 0.0 and fin.damping[-1, -1] == 0.0
    omega = 2 * np.pi * np.array(fin.frequencies_hz)
    np.testing.assert_allclose(np.diag(fin.stiffness)[:r], omega**2, rtol=1e-12)
    np.testing.assert_allclose(np.diag(fin.damping)[:r], 2 * 0.02 * omega, rtol=1e-12)
    assert np.all(np.diff(omega) > 0)
    assert fin.names == ("q1", "q2", "q3", "q4", "delta")
    # the mass-normalised shapes reproduce M_qq = I and M_qδ on the output grid
    rho_t = VALID.density * VALID.thickness
    m_grid = rho_t * (fin.shapes * fin.weights[:, None]).T @ fin.shapes
    np.testing.assert_allclose(m_grid[:r, : r + 1], fin.mass[:r, : r + 1], atol=1e-10)
    # elastic shapes are clamped at the root (w = 0 for y -> 0 along the grid is ~ y^2)
    assert fin.points.shape == (16 * 16, 2)


def test_sign_convention_tip_leading_edge_positive() -> None:
    p = dataclasses.replace(VALID, n_modes=3, quad_points=20)
    fin = build_plate_fin(p)
    # points nearest the tip leading edge: largest y, smallest x at that station
    y_max = fin.points[:, 1].max()
    row = np.flatnonzero(np.isclose(fin.points[:, 1], y_max))
    le = row[np.argmin(fin.points[row, 0])]
    assert np.all(fin.shapes[le, :3] > 0)
    # deterministic
    np.testing.assert_array_equal(build_plate_fin(p).shapes, fin.shapes)


def test_cantilever_beam_limit() -> None:
    """Narrow rectangular plate, ν = 0: Euler–Bernoulli cantilever with EI = D c, m = ρ t c."""
    p = PlateFinParams(
        root_chord=0.1,
        tip_chord=0.1,
        span=1.0,
        sweep=0.0,
        thickness=0.002,
        poisson=0.0,
        axis_x=0.05,
        pitch_inertia=1.0,
        n_modes=2,
    )
    fin = build_plate_fin(p)
    D = p.youngs_modulus * p.thickness**3 / 12.0
    EI, m = D * p.root_chord, p.density * p.thickness * p.root_chord
    f1 = 1.8751**2 / (2 * math.pi) * math.sqrt(EI / (m * p.span**4))
    f2 = 4.6941**2 / (2 * math.pi) * math.sqrt(EI / (m * p.span**4))
    assert fin.frequencies_hz[0] == pytest.approx(f1, rel=0.015)
    assert fin.frequencies_hz[1] == pytest.approx(f2, rel=0.015)


def test_square_cantilever_plate_leissa() -> None:
    a = 0.5
    p = PlateFinParams(
        root_chord=a,
        tip_chord=a,
        span=a,
        sweep=0.0,
        thickness=0.005,
        poisson=0.3,
        axis_x=0.25,
        pitch_inertia=10.0,
        n_modes=2,
        poly_order=8,
    )
    fin = build_plate_fin(p)
    lam = 2 * math.pi * fin.frequencies_hz[0] * a**2 * math.sqrt(p.areal_density / p.bending_stiffness)
    assert lam == pytest.approx(3.47, rel=0.01)
    assert p.bending_stiffness == pytest.approx(p.youngs_modulus * p.thickness**3 / (12 * (1 - 0.09)))


def test_convergence_in_poly_order() -> None:
    f6 = np.array(build_plate_fin(dataclasses.replace(VALID, poly_order=6, n_modes=3)).frequencies_hz)
    f8 = np.array(build_plate_fin(dataclasses.replace(VALID, poly_order=8, n_modes=3)).frequencies_hz)
    assert np.all(np.abs(f6 / f8 - 1.0) < 0.005)
    assert np.all(f6 >= f8 * (1 - 1e-9))  # Ritz: upper bounds, monotone in the basis


def test_quadrature_independent_of_output_grid() -> None:
    a = build_plate_fin(dataclasses.replace(VALID, quad_points=4))
    b = build_plate_fin(dataclasses.replace(VALID, quad_points=16))
    np.testing.assert_allclose(a.frequencies_hz, b.frequencies_hz, rtol=1e-10)
    np.testing.assert_allclose(a.mass, b.mass, rtol=1e-9, atol=1e-12)
    assert a.points.shape == (16, 2)


def test_half_chord_and_thickness_slope() -> None:
    p = VALID
    fin = build_plate_fin(p)
    lam = p.tip_chord / p.root_chord
    mac = 2 / 3 * p.root_chord * (1 + lam + lam**2) / (1 + lam)
    assert mean_aerodynamic_chord(p) == pytest.approx(mac)
    assert fin.half_chord == pytest.approx(mac / 2)
    x, y = fin.points.T
    chord = p.root_chord + (p.tip_chord - p.root_chord) * y / p.span
    xi = (x - p.sweep * y / p.span) / chord
    assert np.all((xi > 0) & (xi < 1))
    np.testing.assert_allclose(fin.half_thickness_slope, 2 * p.thickness_ratio * (1 - 2 * xi))
    flat = build_plate_fin(dataclasses.replace(p, thickness_ratio=0.0))
    np.testing.assert_array_equal(flat.half_thickness_slope, 0.0)


def test_fast_enough() -> None:
    build_plate_fin(VALID)
    t0 = time.perf_counter()
    for _ in range(10):
        build_plate_fin(VALID)
    assert (time.perf_counter() - t0) / 10 < 0.05
