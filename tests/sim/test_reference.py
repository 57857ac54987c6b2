"""The reference simulator against exact solutions and its own convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from flutter_env.model.assembly import IN_CMD, IN_ONE
from flutter_env.sim.metrics import summarize
from flutter_env.sim.reference import simulate_reference
from tests.conftest import make_system


def test_linear_case_matches_matrix_exponential(params):
    """e = 0, no friction, no saturation: the reference equals exp(A t) x0 exactly."""
    sys_ = make_system(params, **{"screw.freeplay_deg": 0.0, "friction.enabled": False,
                                  "screw.fork_kinematics": "linear"})
    V, d0 = 500.0, math.radians(0.02)
    tr = simulate_reference(sys_, V, 0.1, d0, rtol=1e-10, atol_scale=1e-10, output_dt=1e-3)
    A, _ = sys_.linear_system(V, 1)
    x0 = sys_.initial_state(d0)[:-1]
    n = A.shape[0]
    assert np.max(np.abs(tr.voltage)) < sys_.params.motor.u_max * 0.9  # linear regime indeed
    exact = np.array([(expm(A * t) @ x0)[sys_.i_delta] for t in tr.t])
    assert np.max(np.abs(tr.delta - exact)) < 1e-6 * d0
    assert tr.n_events == 0 and n == sys_.layout.n_lin


def test_freeplay_lco_converges_with_tolerance(params):
    sys_ = make_system(params, **{"screw.freeplay_deg": 0.2, "friction.enabled": False})
    res = []
    for rtol in (1e-7, 1e-9):
        tr = simulate_reference(sys_, 800.0, 0.4, math.radians(1.0), rtol=rtol, atol_scale=rtol)
        s = summarize(tr.t, tr.delta, freeplay=sys_.e, delta0=math.radians(1), window=0.2)
        res.append(s)
        assert tr.n_events > 10
    assert res[0].amplitude_deg == pytest.approx(res[1].amplitude_deg, rel=1e-4)
    assert res[0].frequency_hz == pytest.approx(res[1].frequency_hz, rel=1e-4)


def test_freeplay_regime_offset_is_continuous(params):
    """At the corners δ = ±e the contact force is continuous: the affine offset of the
    contact regimes cancels the stiffness term there."""
    sys_ = make_system(params, **{"screw.freeplay_deg": 0.2, "screw.cc": 0.0})
    e = sys_.e
    x = np.zeros(sys_.layout.n_lin)
    for r in (1, -1):
        x[sys_.i_delta] = r * e
        A_c, B_c = sys_.linear_system(300.0, r)
        A_g, B_g = sys_.linear_system(300.0, 0)
        f_c = A_c @ x + B_c[:, IN_ONE]
        f_g = A_g @ x + B_g[:, IN_ONE]
        np.testing.assert_allclose(f_c, f_g, atol=1e-9 * np.abs(f_c).max())
    assert IN_CMD == 0


def test_divergence_is_reported_with_time(params):
    sys_ = make_system(params, **{"screw.freeplay_deg": 0.0, "friction.enabled": False})
    tr = simulate_reference(sys_, 900.0, 3.0, math.radians(1.0), rtol=1e-7, atol_scale=1e-7,
                            delta_limit=math.radians(10.0))
    assert tr.diverged and tr.t_diverged is not None and 0 < tr.t_diverged < 3.0
    assert abs(abs(tr.delta[-1]) - math.radians(10.0)) < math.radians(0.5)


def test_saturation_bounds_and_antiwindup(params):
    """A 5° command step saturates the 28 V supply / current limit; the voltage stays
    inside the bounds and the anti-windup keeps the overshoot small."""
    sys_ = make_system(params, **{"screw.freeplay_deg": 0.0, "friction.enabled": False})
    cmd = math.radians(5.0)
    tr = simulate_reference(sys_, 0.0, 0.8, 0.0, cmd=cmd, rtol=1e-7, atol_scale=1e-7)
    mo = sys_.params.motor
    assert np.max(np.abs(tr.voltage)) <= mo.u_max + 1e-9
    assert np.max(np.abs(tr.voltage)) > 0.8 * mo.resistance_total * mo.i_max  # it did saturate
    assert tr.n_events >= 2
    assert tr.delta[-1] == pytest.approx(cmd, rel=0.005)
    assert np.max(tr.delta) < 1.05 * cmd
