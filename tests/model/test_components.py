"""Closed-form checks of each component module and of their assembly."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flutter_env.model import friction as lugre
from flutter_env.model.assembly import IN_CMD, IN_DF, IN_DU, IN_ONE, IN_TB, IN_TEXT, IN_UAUG, INPUTS
from flutter_env.model.gears import mesh_force
from flutter_env.model.motor import (
    DCMotorParams,
    current_rate,
    steady_no_load_speed,
    steady_stall_current,
    voltage_bounds,
)
from flutter_env.model.screw_fork import ScrewForkParams, contact_force, dead_zone, freeplay_regime
from flutter_env.model.sensor import SensorParams, sensor_response
from tests.conftest import make_system


# ----------------------------------------------------------------- motor
def test_motor_steady_no_load_speed_matches_ode():
    p = DCMotorParams()
    u = 12.0

    def rhs(t, y):
        i, w = y
        return [current_rate(p, i, u, w), (p.Km * i - p.bm * w) / p.Jm]

    sol = solve_ivp(rhs, (0, 0.5), [0.0, 0.0], method="Radau", rtol=1e-10, atol=1e-12)
    w_ss = steady_no_load_speed(p, u)
    assert sol.y[1, -1] == pytest.approx(w_ss, rel=1e-6)
    # back-EMF balance: (R+Ki) i = u - Ce w  with  Km i = bm w
    assert p.Km * sol.y[0, -1] == pytest.approx(p.bm * w_ss, rel=1e-5)
    assert steady_stall_current(p, u) == pytest.approx(u / (p.R + p.Ki))


def test_voltage_bounds_supply_and_current_limit():
    p = DCMotorParams()
    head = (p.R + p.Ki) * p.i_max
    lo, hi = voltage_bounds(p, 0.0)  # at rest the 24 V current headroom is inside the 28 V supply
    assert hi == pytest.approx(min(p.u_max, head)) and lo == pytest.approx(max(-p.u_max, -head))
    w = 400.0  # fast rotor: the current limit shifts with back-EMF
    lo, hi = voltage_bounds(p, w)
    assert lo == pytest.approx(p.Ce * w - head) and hi == pytest.approx(p.u_max)


# ----------------------------------------------------------------- gears, screw, freeplay
def test_dead_zone_and_regimes():
    e = math.radians(0.2)
    d = np.radians([-1.0, -0.2, -0.1, 0.0, 0.1, 0.2, 0.5])
    expect = np.sign(d) * np.maximum(np.abs(d) - e, 0)
    np.testing.assert_allclose(dead_zone(d, e), expect)
    assert dead_zone(math.radians(0.15), e) == 0.0
    assert [freeplay_regime(x, e) for x in np.radians([-1, 0, 1])] == [-1, 0, 1]


def test_fork_force_kinematics():
    p = ScrewForkParams(freeplay_deg=0.2, cc=0.0)
    e = p.freeplay
    delta = math.radians(1.0)
    th3 = p.Lbc * math.tan(delta - e) / p.lead_ratio  # nut exactly at the fork: no force
    assert contact_force(p, th3, delta) == pytest.approx(0.0, abs=1e-9)
    assert contact_force(p, 1e-3, math.radians(0.1)) == pytest.approx(p.kc * p.lead_ratio * 1e-3)
    assert p.lead_ratio * 2 * math.pi == pytest.approx(2e-3, rel=1e-4)  # 2 mm lead


def test_static_torque_chain_gear_ratio_screw_and_efficiency(no_friction_params):
    """Motor clamped, fin loaded: the equilibrium of the assembled stiffness matrix gives the
    closed-form chain ratios: fork force T/L, screw torque ρF/η, gear torques by r2/r1."""
    sys_ = make_system(no_friction_params, **{"screw.freeplay_deg": 0.0})
    M, C, K, f_i, G, lag_out, _ = sys_.second_order(0.0, 1)
    T = 10.0
    nm = K.shape[0]
    free = np.arange(1, nm)  # θ0 clamped
    f = np.zeros(nm)
    f[-1] = T
    q = np.zeros(nm)
    q[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    ge, sc = sys_.params.gears, sys_.params.screw
    F = sc.kc * (sc.lead_ratio * q[3] - sc.Lbc * q[-1])
    assert -F * sc.Lbc == pytest.approx(T, rel=1e-9)  # the fork carries the load
    T3 = sc.kz * (q[2] - q[3])
    assert T3 == pytest.approx(sc.lead_ratio * F / sc.eta, rel=1e-9)  # Eq. 11 statics
    Fg = mesh_force(ge, q[1], q[2])
    assert Fg * ge.r2 == pytest.approx(T3, rel=1e-9)  # gear 2 balance, Eq. 9
    T1 = ge.km * (q[0] - q[1])
    assert T1 == pytest.approx(Fg * ge.r1, rel=1e-9)  # gear 1 balance, Eq. 8
    assert T1 == pytest.approx(T3 / ge.ratio, rel=1e-9)  # torque divided by the ratio r2/r1


# ----------------------------------------------------------------- LuGre
def test_lugre_steady_sliding_friction():
    p = lugre.LuGreParams()
    for v in [-3.0, -0.4, 0.05, 0.7, 2.5]:
        z = 0.0
        for _ in range(2000):
            z = lugre.bristle_update(p, z, v, 1e-2)
        assert lugre.friction_torque(p, z, v) == pytest.approx(
            float(lugre.stribeck(p, v)) * math.copysign(1, v) + p.sigma2 * v, rel=1e-9)
    assert lugre.steady_friction(p, 1.0) == pytest.approx(p.Fc + (p.Fs - p.Fc) / math.e + p.sigma2)


def test_lugre_presliding_stiffness():
    """Small displacement x from rest: z ≈ x, so T_f / x → σ0 (plus vanishing terms)."""
    p = lugre.LuGreParams()
    v, h, n = 1e-4, 1e-5, 100  # 1e-7 rad total displacement
    z = 0.0
    for _ in range(n):
        z = lugre.bristle_update(p, z, v, h)
    x = v * h * n
    assert z == pytest.approx(x, rel=1e-4)
    assert (lugre.friction_torque(p, z, 0.0)) / x == pytest.approx(p.sigma0, rel=1e-4)


def test_bristle_update_is_exact_for_frozen_velocity():
    p = lugre.LuGreParams(sigma0=6.5e4)  # top of Table 4
    v, z0, h = 0.8, -1e-3, 2e-4
    sol = solve_ivp(lambda t, z: [lugre.bristle_rate(p, z[0], v)], (0, h), [z0], rtol=1e-12, atol=1e-15,
                    method="Radau")
    assert lugre.bristle_update(p, z0, v, h) == pytest.approx(sol.y[0, -1], rel=1e-8)
    assert abs(lugre.bristle_update(p, 0.1, v, 1.0)) <= float(lugre.stribeck(p, v)) / p.sigma0 * 1.0001


def test_table4_ranges_contain_defaults():
    p = lugre.LuGreParams()
    for name in ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "Vs"):
        lo, hi = lugre.TABLE4_RANGES[name]
        assert lo <= getattr(p, name) <= hi
        assert lo <= 0.1 * getattr(p, name) and 10 * getattr(p, name) <= hi  # paper: ×0.1, ×10 stay inside


# ----------------------------------------------------------------- sensor
def test_sensor_dc_gain_and_response(system):
    A, B = system.linear_system(0.0, 1)
    ys, ysd = system.idx["ys"], system.idx["ys_dot"]
    sc = system.params.screw
    assert system.params.sensor.location == "fork"  # reads the fork angle ρ θ3 / L_bc
    sub = A[np.ix_([ys, ysd], [ys, ysd])]
    bin_ = A[[ys, ysd], system.idx["theta3"]] * sc.Lbc / sc.lead_ratio
    for f in [0.0, 55.0, 1000.0, 3000.0]:
        w = 2 * math.pi * f
        h = np.linalg.solve(1j * w * np.eye(2) - sub, bin_)[0]
        assert h == pytest.approx(sensor_response(system.params.sensor, w), rel=1e-12)
    assert sensor_response(SensorParams(), 0.0) == 1.0


# ----------------------------------------------------------------- assembly vs components
def _direct_rhs(sys_, x, u):
    """Paper equations written component by component (independent of the assembly code)."""
    p = sys_.params
    mo, ge, sc, fr, pid, se = p.motor, p.gears, p.screw, p.friction, p.pid, p.sensor
    ix = sys_.idx
    g = lambda n: x[ix[n]]  # noqa: E731
    nf = sys_.fin.n_dof
    names_q = list(sys_.layout.names[5:5 + nf])
    q = np.array([g(n) for n in names_q])
    qd = np.array([g(n + "_dot") for n in names_q])
    delta, ddelta = q[-1], qd[-1]
    u_cmd = pid.kp * (u[IN_CMD] - g("ys")) + pid.ki * g("xi") - pid.kd * (g("ys") - g("xd")) / pid.tau_d \
        + u[IN_UAUG]
    u_m = u_cmd - u[IN_DU]
    di = current_rate(mo, g("i"), u_m, g("omega0"))
    T0 = ge.km * (g("theta1") - g("theta0")) + ge.cm * (g("omega1") - g("omega0"))
    Fg = mesh_force(ge, g("theta1"), g("theta2")) + ge.cg * (ge.r1 * g("omega1") - ge.r2 * g("omega2"))
    T3 = sc.kz * (g("theta2") - g("theta3")) + sc.cz * (g("omega2") - g("omega3"))
    lin = replace(sc, fork_kinematics="linear")
    F = contact_force(lin, g("theta3"), delta, g("omega3"), ddelta) + u[IN_DF]
    aero = sys_.aero.matrices(sys_._V)
    Mf = sys_.fin.mass + aero.mass
    tf = u[IN_TB] + (fr.sigma2 * ddelta if sys_.friction_on else 0.0)
    rhs_f = -(sys_.fin.damping + aero.damping) @ qd - (sys_.fin.stiffness + aero.stiffness) @ q
    rhs_f[-1] += sc.Lbc * F - tf + u[IN_TEXT]
    qdd = np.linalg.solve(Mf, rhs_f)
    out = {
        "i": di,
        "omega0": (mo.Km * g("i") - mo.bm * g("omega0") + T0) / mo.Jm,
        "omega1": (-ge.b1 * g("omega1") - T0 - Fg * ge.r1) / ge.J1,
        "omega2": (-ge.b2 * g("omega2") - T3 + Fg * ge.r2) / ge.J2,
        "omega3": (-sc.b3 * g("omega3") + T3 - F * sc.lead_ratio / sc.eta) / sc.Jsg,
        "ys_dot": se.omega**2 * ((delta if se.location == "fin" else g("theta3") * sc.lead_ratio / sc.Lbc)
                                 - g("ys")) - 2 * se.damping * se.omega * g("ys_dot"),
        "xi": u[IN_CMD] - g("ys") - u[IN_DU] / (pid.ki * pid.t_aw),
        "xd": (g("ys") - g("xd")) / pid.tau_d,
    }
    for k in range(4):
        out[f"theta{k}"] = g(f"omega{k}")
    for n, a, b in zip(names_q, qd, qdd, strict=True):
        out[n] = a
        out[n + "_dot"] = b
    out["ys"] = g("ys_dot")
    return np.array([out[n] for n in sys_.layout.names[:-1]])


@pytest.mark.parametrize("freeplay,delta_deg,sensor", [(0.0, 0.7, "fork"), (0.2, 0.7, "fork"),
                                                       (0.2, 0.1, "fin"), (0.2, -0.9, "fork")])
def test_assembly_matches_component_equations(params, freeplay, delta_deg, sensor):
    sys_ = make_system(params, **{"screw.freeplay_deg": freeplay, "screw.fork_kinematics": "linear",
                                  "sensor.location": sensor})
    rng = np.random.default_rng(1)
    sys_._V = 650.0
    x = rng.normal(size=sys_.layout.n_lin) * sys_.state_scales()[:-1]
    x[sys_.i_delta] = math.radians(delta_deg)
    u = rng.normal(size=len(INPUTS))
    u[IN_ONE] = 1.0
    A, B = sys_.linear_system(650.0, sys_.regime_of(x[sys_.i_delta]))
    got = A @ x + B @ u
    want = _direct_rhs(sys_, x, u)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.max(np.abs(want)))


def test_tan_correction_completes_eq11(params):
    sys_ = make_system(params, **{"screw.freeplay_deg": 0.2})
    sc = sys_.params.screw
    delta, dd, th3, w3 = math.radians(2.0), 3.0, 0.4, 1.0
    lin = replace(sc, fork_kinematics="linear")
    full = contact_force(sc, th3, delta, w3, dd)
    assert contact_force(lin, th3, delta, w3, dd) + sys_.tan_correction(delta, dd, 1) == pytest.approx(full)
    assert sys_.tan_correction(0.0, dd, 0) == 0.0
    assert IN_TB != IN_DF
