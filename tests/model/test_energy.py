"""Energy balance of the assembled model along reference trajectories.

    dE/dt = u_m i - (R+K_i) i² - P_viscous - T_f δ̇ + P_aero + T_ext δ̇
            + (K_m - C_e) i ω0                 Table 3 prints K_m ≠ C_e (SI motors have K_m = C_e)
            - (1/η - 1) ρ F ω3                 Eq. 11 divides by η in both power-flow directions
            + L F (δ̇ - sec²δ_e · dδ_e/dt)       Eq. 11: T_d = L F with x_f = L tan δ_e, and the
                                                fork force still acting on the fin in the gap

E is the electrical + kinetic + elastic energy. The last three lines are the
non-conservative features of the paper's equations, kept as printed; the test
shows that nothing else creates or loses energy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flutter_env.sim.reference import simulate_reference
from tests.conftest import make_system


def _energy_terms(sys_, tr, V):
    p = sys_.params
    mo, ge, sc = p.motor, p.gears, p.screw
    X = tr.states
    ix = sys_.idx
    g = lambda n: X[:, ix[n]]  # noqa: E731
    nf = sys_.fin.n_dof
    names = list(sys_.layout.names[5:5 + nf])
    q = np.column_stack([g(n) for n in names])
    qd = np.column_stack([g(n + "_dot") for n in names])
    i, w = g("i"), [g(f"omega{k}") for k in range(4)]
    th = [g(f"theta{k}") for k in range(4)]
    delta, dd = q[:, -1], qd[:, -1]
    e = sys_.e
    regime = np.where(delta > e, 1, np.where(delta < -e, -1, 0)) if e > 0 else np.ones_like(delta)
    de = np.where(regime != 0, delta - e * regime, 0.0)
    dde = np.where(regime != 0, dd, 0.0)
    tan = sc.fork_kinematics == "tan"
    xf = sc.Lbc * (np.tan(de) if tan else de)
    sec2 = 1 + np.tan(de) ** 2 if tan else np.ones_like(de)
    dx = sc.lead_ratio * th[3] - xf
    dxd = sc.lead_ratio * w[3] - sc.Lbc * sec2 * dde
    F = sc.kc * dx + sc.cc * dxd
    aero = sys_.aero.matrices(V)
    Mf = sys_.fin.mass + aero.mass
    E = (0.5 * mo.L * i**2 + 0.5 * (mo.Jm * w[0] ** 2 + ge.J1 * w[1] ** 2 + ge.J2 * w[2] ** 2
                                     + sc.Jsg * w[3] ** 2)
         + 0.5 * np.einsum("ti,ij,tj->t", qd, Mf, qd)
         + 0.5 * np.einsum("ti,ij,tj->t", q, sys_.fin.stiffness, q)
         + 0.5 * ge.km * (th[1] - th[0]) ** 2 + 0.5 * ge.kg * (ge.r1 * th[1] - ge.r2 * th[2]) ** 2
         + 0.5 * sc.kz * (th[2] - th[3]) ** 2 + 0.5 * sc.kc * dx**2)
    P_visc = (mo.bm * w[0] ** 2 + ge.b1 * w[1] ** 2 + ge.b2 * w[2] ** 2 + sc.b3 * w[3] ** 2
              + ge.cm * (w[1] - w[0]) ** 2 + ge.cg * (ge.r1 * w[1] - ge.r2 * w[2]) ** 2
              + sc.cz * (w[2] - w[3]) ** 2 + sc.cc * dxd**2
              + np.einsum("ti,ij,tj->t", qd, sys_.fin.damping, qd))
    P_aero = -np.einsum("ti,ij,tj->t", qd, aero.damping, qd) - np.einsum("ti,ij,tj->t", qd, aero.stiffness, q)
    P = (tr.voltage * i - mo.resistance_total * i**2 - P_visc - tr.friction_torque * dd + P_aero
         + (mo.Km - mo.Ce) * i * w[0] - (1 / sc.eta - 1) * sc.lead_ratio * F * w[3]
         + sc.Lbc * F * (dd - sec2 * dde))
    scale = np.trapezoid(np.abs(tr.voltage * i) + mo.resistance_total * i**2 + P_visc
                         + np.abs(tr.friction_torque * dd) + np.abs(P_aero), tr.t)
    return E, P, scale


@pytest.mark.parametrize("case", [
    {"screw.freeplay_deg": 0.0, "friction.enabled": False, "screw.fork_kinematics": "linear"},
    {"screw.freeplay_deg": 0.2, "friction.enabled": True, "screw.fork_kinematics": "tan"},
])
def test_energy_balance(params, case):
    sys_ = make_system(params, **case)
    V = 650.0
    tr = simulate_reference(sys_, V, 0.06, math.radians(1.0), rtol=1e-10, atol_scale=1e-10,
                            output_dt=5e-6)
    assert not tr.diverged
    E, P, scale = _energy_terms(sys_, tr, V)
    balance = (E[-1] - E[0]) - np.trapezoid(P, tr.t)
    assert abs(balance) < 1e-5 * scale, (balance, scale, E[-1] - E[0])
    # and the balance closes along the whole run, not just at the end
    cum = E - E[0] - np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(tr.t))])
    assert np.max(np.abs(cum)) < 2e-5 * scale
