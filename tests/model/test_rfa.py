"""Tests of the Roger rational-function approximation (flutter_env.model.rfa)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flutter_env.errors import ParameterError
from flutter_env.model.fin import AeroMatrices
from flutter_env.model.rfa import RogerFit, fit_roger, load_gaf_table, save_gaf_table

B = 0.08      # half chord [m]
RHO = 0.41    # air density [kg/m³]


def _piston_table(n_k: int = 20, mach: float = 3.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    E = rng.normal(size=(3, 3))
    D = rng.normal(size=(3, 3)) * 0.05
    k = np.linspace(0.0, 1.5, n_k)
    Q = -(4.0 / mach) * (E[None] + (1j * k[:, None, None] / B) * D[None])
    return k, Q, E, D


def _roger_table(lags: np.ndarray, n: int = 3, seed: int = 2) -> tuple[np.ndarray, np.ndarray, RogerFit]:
    rng = np.random.default_rng(seed)
    true = RogerFit(A0=rng.normal(size=(n, n)), A1=rng.normal(size=(n, n)), A2=0.3 * rng.normal(size=(n, n)),
                    lag_matrices=rng.normal(size=(lags.size, n, n)), lags=lags, half_chord=B, rho=RHO)
    k = np.linspace(0.0, 2.0, 30)
    return k, true.evaluate(k), true


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def test_piston_theory_quasi_steady_exact() -> None:
    mach = 3.0
    k, Q, E, D = _piston_table(mach=mach)
    fit = fit_roger(k, Q, half_chord=B, rho=RHO, n_lags=0)
    assert fit.n_lags == 0 and fit.n_lag == 0
    assert _rel(fit.A0, -4.0 * E / mach) < 1e-10
    assert _rel(fit.A1, -4.0 * D / (mach * B)) < 1e-10
    assert np.linalg.norm(fit.A2) < 1e-10 * np.linalg.norm(fit.A0)
    assert fit.rms_error < 1e-12
    m = fit.matrices(900.0)
    assert m.n_lag == 0 and m.lag_out.shape == (3, 0) and m.lag_rate.shape == (0, 0)


def test_piston_theory_with_lags_and_no_mass() -> None:
    k, Q, E, D = _piston_table()
    fit = fit_roger(k, Q, half_chord=B, rho=RHO, n_lags=2)
    assert fit.rms_error < 1e-9
    assert fit.lags.shape == (2,) and np.all(fit.lags > 0)
    fit0 = fit_roger(k, Q, half_chord=B, rho=RHO, n_lags=0, fit_mass=False)
    assert np.all(fit0.A2 == 0.0) and fit0.rms_error < 1e-12


def test_match_steady_pins_A0() -> None:
    k, Q, true = _roger_table(np.array([0.3, 1.2]))
    noisy = Q + 1e-3 * np.random.default_rng(5).normal(size=Q.shape)
    fit = fit_roger(k, noisy, half_chord=B, rho=RHO, n_lags=1, match_steady=True)
    np.testing.assert_array_equal(fit.A0, noisy[0].real)
    free = fit_roger(k, noisy, half_chord=B, rho=RHO, n_lags=1, match_steady=False)
    assert not np.allclose(free.A0, noisy[0].real, rtol=0, atol=1e-12)
    assert free.rms_error <= fit.rms_error + 1e-12   # unconstrained fit is never worse


def test_lag_recovery_from_wrong_guess() -> None:
    lags = np.array([0.3, 1.2])
    k, Q, true = _roger_table(lags)
    fit = fit_roger(k, Q, half_chord=B, rho=RHO, n_lags=2, lags0=np.array([0.04, 6.0]))
    assert np.max(np.abs(fit.lags - lags) / lags) < 1e-4
    assert fit.rms_error < 1e-8
    assert _rel(fit.A0, true.A0) < 1e-6 and _rel(fit.lag_matrices, true.lag_matrices) < 1e-4
    # default initial guess too
    fit_d = fit_roger(k, Q, half_chord=B, rho=RHO, n_lags=2)
    assert np.max(np.abs(fit_d.lags - lags) / lags) < 1e-4 and fit_d.rms_error < 1e-8
    # fixed (wrong) lags: the linear fit alone cannot reach the exact table
    fixed = fit_roger(k, Q, half_chord=B, rho=RHO, n_lags=2, lags0=np.array([0.04, 6.0]),
                      optimize_lags=False)
    np.testing.assert_allclose(fixed.lags, [0.04, 6.0])
    assert fixed.rms_error > 1e-4


def _harmonic_force(m: AeroMatrices, xhat: np.ndarray, omega: float) -> np.ndarray:
    """Aero force amplitude for x = xhat exp(iωt), lag states in steady state."""
    s = 1j * omega
    xa = np.linalg.solve(s * np.eye(m.n_lag) - m.lag_rate, m.lag_in @ (s * xhat)) if m.n_lag else np.zeros(0)
    return -(s**2 * m.mass + s * m.damping + m.stiffness) @ xhat + m.lag_out @ xa


@pytest.mark.parametrize("V", [300.0, 1100.0])
@pytest.mark.parametrize("omega", [2 * np.pi * 15.0, 2 * np.pi * 140.0])
def test_state_space_reproduces_harmonic_gaf(V: float, omega: float) -> None:
    lags = np.array([0.25, 0.9, 2.0])
    _, _, true = _roger_table(lags, n=4, seed=7)
    m = true.matrices(V)
    n = 4
    assert m.n_lag == true.n_lag == n * lags.size
    assert m.lag_out.shape == (n, n * lags.size) and m.lag_in.shape == (n * lags.size, n)
    xhat = np.random.default_rng(3).normal(size=n) + 1j * np.random.default_rng(4).normal(size=n)
    kr = omega * B / V
    # independent evaluation of Q(ik) from the Roger formula
    s = 1j * kr
    Q = true.A0 + s * true.A1 + s**2 * true.A2 + sum(A * s / (s + g)
                                                       for g, A in zip(lags, true.lag_matrices, strict=True))
    expected = 0.5 * RHO * V**2 * Q @ xhat
    np.testing.assert_allclose(true.evaluate(kr)[0], Q, rtol=1e-13, atol=1e-13)
    got = _harmonic_force(m, xhat, omega)
    assert _rel(got, expected) < 1e-12


def test_fitted_model_state_space_matches_table() -> None:
    k, Q, _ = _roger_table(np.array([0.3, 1.2]))
    fit = fit_roger(k, Q, half_chord=B, rho=RHO, n_lags=2)
    V = 650.0
    xhat = np.array([1.0, -0.5j, 0.2])
    for i in (5, 17, 29):
        omega = k[i] * V / B
        expected = 0.5 * RHO * V**2 * Q[i] @ xhat
        assert _rel(_harmonic_force(fit.matrices(V), xhat, omega), expected) < 1e-7


def test_bad_inputs() -> None:
    k, Q, _ = _roger_table(np.array([0.3, 1.2]))
    kw = {"half_chord": B, "rho": RHO}
    bad = [
        (k[:-1], Q, kw),                                       # length mismatch
        (k, Q[:, :2, :], kw),                                  # non-square
        (k, Q[0], kw),                                         # 2-D Q
        (k.reshape(5, 6), Q, kw),                              # 2-D k
        (np.where(np.arange(30) == 3, np.nan, k), Q, kw),      # non-finite k
        (k, np.where(np.arange(30)[:, None, None] == 3, np.inf, Q), kw),
        (k[::-1], Q, kw),                                      # decreasing k
        (np.r_[k[:3], k[2], k[4:]], Q, kw),                    # repeated k
        (k - 0.5, Q, kw),                                      # negative k
        (k[:2], Q[:2], kw),                                    # too few points for 4 lags
        (k, Q, {"half_chord": 0.0, "rho": RHO}),
        (k, Q, {"half_chord": B, "rho": -1.0}),
        (k, Q, {**kw, "n_lags": -1}),
        (k, Q, {**kw, "n_lags": 1.5}),
        (k, Q, {**kw, "n_lags": 2, "lags0": np.array([0.1])}),
        (k, Q, {**kw, "n_lags": 2, "lags0": np.array([0.1, -1.0])}),
    ]
    for kk, QQ, kws in bad:
        with pytest.raises(ParameterError) as exc:
            fit_roger(kk, QQ, **kws)
        assert "\n" not in str(exc.value) and "rfa." in str(exc.value)
    with pytest.raises(ParameterError, match="n_lags must be >= 0"):
        fit_roger(k, Q, half_chord=B, rho=RHO, n_lags=-1)
    # enough points for the quasi-steady fit, not for lags
    fit_roger(k[:3], Q[:3], **kw, n_lags=0)
    with pytest.raises(ParameterError, match="too few points"):
        fit_roger(k[:3], Q[:3], **kw, n_lags=2)
    fit = fit_roger(k, Q, **kw, n_lags=0)
    with pytest.raises(ParameterError, match="V must be >= 0"):
        fit.matrices(-1.0)
    with pytest.raises(ParameterError):
        fit.evaluate(np.array([np.nan]))


def test_save_load_round_trip(tmp_path: Path) -> None:
    k, Q, _ = _roger_table(np.array([0.3, 1.2]))
    path = tmp_path / "gaf.npz"
    save_gaf_table(path, k, Q, B)
    save_gaf_table(path, k, Q, B)    # overwrite in place
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gaf.npz"]   # no temp files left
    k2, Q2, b2 = load_gaf_table(path)
    np.testing.assert_array_equal(k2, k)
    np.testing.assert_array_equal(Q2, Q)
    assert b2 == B and Q2.dtype == complex


def test_load_bad_files(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="not found"):
        load_gaf_table(tmp_path / "missing.npz")
    p = tmp_path / "partial.npz"
    np.savez(p, k=np.arange(3.0), Q_real=np.zeros((3, 2, 2)))
    with pytest.raises(ParameterError, match="Q_imag, half_chord"):
        load_gaf_table(p)
    p2 = tmp_path / "garbage.npz"
    p2.write_text("not a zip")
    with pytest.raises(ParameterError):
        load_gaf_table(p2)
    p3 = tmp_path / "decreasing.npz"
    np.savez(p3, k=np.array([1.0, 0.5]), Q_real=np.zeros((2, 2, 2)), Q_imag=np.zeros((2, 2, 2)),
             half_chord=0.1)
    with pytest.raises(ParameterError, match="strictly increasing"):
        load_gaf_table(p3)
    with pytest.raises(ParameterError, match="directory"):
        save_gaf_table(tmp_path / "nodir" / "x.npz", np.array([0.0]), np.zeros((1, 2, 2)), 0.1)
