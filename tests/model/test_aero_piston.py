"""Tests of piston-theory aerodynamics (flutter_env.model.aero)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flutter_env.errors import ParameterError
from flutter_env.model.aero import AeroModel, PistonTheoryAero
from flutter_env.model.fin import FinStructure
from flutter_env.model.fin_plate import PlateFinParams, build_plate_fin

PLATE = PlateFinParams(pitch_inertia=0.03, n_modes=2)
RECT = PlateFinParams(root_chord=0.3, tip_chord=0.3, span=0.25, sweep=0.0, axis_x=0.1, pitch_inertia=0.05)


@pytest.fixture(scope="module")
def fin() -> FinStructure:
    return build_plate_fin(PLATE)


def _moments(p: PlateFinParams) -> tuple[float, float]:
    """Closed forms ∬ (x - x_a) dA and ∬ (x - x_a)^2 dA for the trapezoid (linear edges)."""
    L = p.span
    le0, le1 = -p.axis_x, p.sweep - p.axis_x
    te0, te1 = p.root_chord - p.axis_x, p.sweep + p.tip_chord - p.axis_x

    def sq(a0: float, a1: float) -> float:  # ∫_0^L a(y)^2 dy
        return L * (a0 * a0 + a0 * a1 + a1 * a1) / 3

    def cube(a0: float, a1: float) -> float:  # ∫_0^L a(y)^3 dy
        return L * (a0**3 + a0**2 * a1 + a0 * a1**2 + a1**3) / 4

    first = (sq(te0, te1) - sq(le0, le1)) / 2
    second = (cube(te0, te1) - cube(le0, le1)) / 3
    return first, second


def test_rigid_pitch_integrals_closed_form(fin: FinStructure) -> None:
    aero = PistonTheoryAero(fin, mach=2.5, rho=1.225)
    first, second = _moments(PLATE)
    # cross-check the first moment: S (x_centroid - x_a)
    p = PLATE
    S = p.area
    cr, ct, s, L = p.root_chord, p.tip_chord, p.sweep, p.span
    x_c = (
        L * (cr**2 + cr * ct + ct**2 + s * (cr + 2 * ct)) / 6 / S  # ∬ x dA / S for the trapezoid
    )
    assert first == pytest.approx(S * (x_c - p.axis_x), rel=1e-12)
    assert aero.E[-1, -1] == pytest.approx(first, rel=1e-12)
    assert aero.D[-1, -1] == pytest.approx(second, rel=1e-12)


def test_properties_and_protocol(fin: FinStructure) -> None:
    aero = PistonTheoryAero(fin, mach=2.5, rho=1.225)
    assert isinstance(aero, AeroModel)
    assert aero.n_lag == 0 and aero.mach == 2.5 and aero.rho == 1.225 and aero.order == 1
    assert aero.half_chord == fin.half_chord
    np.testing.assert_allclose(aero.D, aero.D.T, rtol=1e-12, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(aero.D) > 0)
    with pytest.raises(ValueError):
        aero.D[0, 0] = 1.0  # read-only


def test_gaf_definition(fin: FinStructure) -> None:
    aero = PistonTheoryAero(fin, mach=2.5, rho=1.225)
    k = np.array([0.0, 0.05, 0.3, 1.2])
    Q = aero.gaf(k)
    n = fin.n_dof
    assert Q.shape == (4, n, n) and np.iscomplexobj(Q)
    b = fin.half_chord
    for i, kk in enumerate(k):
        np.testing.assert_allclose(Q[i], -(4 / 2.5) * (aero.E + 1j * kk / b * aero.D), rtol=1e-14)
    assert aero.gaf(0.3).shape == (1, n, n)


def test_matrices_consistent_with_gaf(fin: FinStructure) -> None:
    rho, mach, V = 1.225, 2.5, 700.0
    aero = PistonTheoryAero(fin, mach=mach, rho=rho)
    am = aero.matrices(V)
    assert am.n_lag == 0
    np.testing.assert_array_equal(am.mass, 0.0)
    np.testing.assert_allclose(am.damping, 2 * rho * V / mach * aero.D)
    np.testing.assert_allclose(am.stiffness, 2 * rho * V**2 / mach * aero.E)
    q = 0.5 * rho * V**2
    b = fin.half_chord
    rng = np.random.default_rng(0)
    x = rng.normal(size=fin.n_dof) + 1j * rng.normal(size=fin.n_dof)
    for omega in (10.0, 300.0, 2000.0):
        k = omega * b / V
        f_freq = q * aero.gaf(np.array([k]))[0] @ x
        f_time = -(am.stiffness + 1j * omega * am.damping) @ x
        np.testing.assert_allclose(f_freq, f_time, rtol=1e-12)
    zero = aero.matrices(0.0)
    np.testing.assert_array_equal(zero.stiffness, 0.0)


def test_generalized_force_from_pressure(fin: FinStructure) -> None:
    """Q_i = ∬ φ_i Δp dA with Δp = -2ρa(ẇ + V w_x), evaluated point by point."""
    rho, mach, V = 1.0, 3.0, 900.0
    aero = PistonTheoryAero(fin, mach=mach, rho=rho)
    rng = np.random.default_rng(1)
    x, xd = rng.normal(size=fin.n_dof), rng.normal(size=fin.n_dof)
    a = V / mach
    dp = -2 * rho * a * (fin.shapes @ xd + V * fin.slopes @ x)
    Q = fin.shapes.T @ (fin.weights * dp)
    am = aero.matrices(V)
    np.testing.assert_allclose(Q, -(am.damping @ xd + am.stiffness @ x), rtol=1e-12)


def test_third_order_zero_thickness_equals_first_order() -> None:
    flat = build_plate_fin(dataclasses.replace(PLATE, thickness_ratio=0.0))
    a1 = PistonTheoryAero(flat, mach=2.5, rho=1.225, order=1)
    a3 = PistonTheoryAero(flat, mach=2.5, rho=1.225, order=3)
    np.testing.assert_array_equal(a1.D, a3.D)
    np.testing.assert_array_equal(a1.E, a3.E)
    no_h = dataclasses.replace(flat, half_thickness_slope=None)
    np.testing.assert_array_equal(PistonTheoryAero(no_h, 2.5, 1.225, order=3).E, a1.E)


def test_third_order_thickness_terms_closed_form() -> None:
    """Rectangular biconvex fin, rigid pitch: h_x = 2τ(1 - 2ξ)."""
    tau, mach, gamma = 0.04, 2.5, 1.4
    p = dataclasses.replace(RECT, thickness_ratio=tau)
    fin = build_plate_fin(p)
    a1 = PistonTheoryAero(fin, mach, 1.225, order=1)
    a3 = PistonTheoryAero(fin, mach, 1.225, order=3, gamma=gamma)
    c, L, xa = p.root_chord, p.span, p.axis_x
    int_hx = -tau * L * c**2 / 3  # ∬ h_x (x - x_a) dA
    int_hx2 = 4 * tau**2 * L * c * (c / 6 - xa / 3)  # ∬ h_x^2 (x - x_a) dA
    g1 = gamma + 1
    expect = a1.E[-1, -1] + g1 / 2 * mach * int_hx + g1 / 4 * mach**2 * int_hx2
    assert a3.E[-1, -1] == pytest.approx(expect, rel=1e-12)
    np.testing.assert_allclose(
        a3.pressure_factor,
        1 + g1 / 2 * mach * fin.half_thickness_slope + g1 / 4 * mach**2 * fin.half_thickness_slope**2,
    )


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"mach": 1.0}, r"aero\.mach must be > 1"),
        ({"mach": 0.8}, r"aero\.mach must be > 1"),
        ({"mach": float("nan")}, r"aero\.mach"),
        ({"rho": 0.0}, r"aero\.rho must be > 0"),
        ({"order": 2}, r"aero\.order"),
        ({"gamma": 1.0}, r"aero\.gamma"),
    ],
)
def test_invalid_inputs_raise(fin: FinStructure, kwargs: dict, word: str) -> None:
    args = {"mach": 2.5, "rho": 1.225, "order": 1, "gamma": 1.4} | kwargs
    with pytest.raises(ParameterError, match=word):
        PistonTheoryAero(fin, **args)


def test_negative_speed_raises(fin: FinStructure) -> None:
    aero = PistonTheoryAero(fin, mach=2.5, rho=1.225)
    with pytest.raises(ParameterError, match=r"aero\.V"):
        aero.matrices(-1.0)
