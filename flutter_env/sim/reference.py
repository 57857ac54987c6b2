"""Reference simulator: scipy ``solve_ivp`` (Radau) with located non-smooth points.

Slow and trusted; the yardstick for the fast integrator. The right-hand side is
smooth inside a *mode* ``(freeplay regime, saturation mode, sign of δ̇)``; every
non-smooth point of the model is a terminal event with a direction, so the solver
stops exactly there, switches mode and restarts:

* freeplay corners ``δ = ±e`` (paper Eq. 11);
* ``δ̇ = 0``, the kink of ``|δ̇|`` in the LuGre bristle equation (Eq. 13);
* the voltage clip ``u_m = clip(u_cmd, lo, hi)`` entering or leaving the supply
  (``±u_max``) or current-limit (``C_e ω0 ± (R+K_i) i_max``) bound;
* ``|δ| = delta_limit``: divergence, the run stops and says when.

The Jacobian is analytic (linear part plus the partials of the nonlinear terms).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from flutter_env.model.assembly import IN_DF, IN_DU, IN_TB, INPUTS, FinActuatorSystem
from flutter_env.model.friction import bristle_rate_partials
from flutter_env.model.motor import mode_bound, saturation_mode, terminal_voltage, voltage_limits
from flutter_env.model.screw_fork import has_tan_correction, initial_regime, tan_correction_partials
from flutter_env.sim import _kernels as kr

# saturation modes: 0 linear, +1/-1 at the supply limit, +2/-2 at the current limit
SAT_MODES = (-2, -1, 0, 1, 2)


@dataclass
class Trajectory:
    """A simulated time history and how the run ended.

    Attributes:
        t: output times [s].
        states: (len(t), n_full) state vectors (layout of ``system.layout``).
        delta: fin shaft angle [rad]; ``delta_dot`` [rad/s]; ``current`` [A];
        voltage: motor terminal voltage ``u_m`` [V]; ``friction_torque`` ``T_f`` [N·m];
        friction_power: ``T_f·δ̇`` dissipated in the friction sheet [W].
        diverged: True if the fin left ``±delta_limit`` or the state turned non-finite.
        t_diverged: time of divergence [s] or None.
        n_events: number of located switches; wall_time [s].
        friction_work: cumulative ``∫T_f δ̇ dt`` [J] at each output time as the integrator
            applied it (fast integrator), or None (then summaries integrate
            ``friction_power`` by the trapezoidal rule).
    """

    t: np.ndarray
    states: np.ndarray
    delta: np.ndarray
    delta_dot: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    friction_torque: np.ndarray
    friction_power: np.ndarray
    diverged: bool = False
    t_diverged: float | None = None
    n_events: int = 0
    wall_time: float = 0.0
    info: dict = field(default_factory=dict)
    friction_work: np.ndarray | None = None


def output_signals(system: FinActuatorSystem, states: np.ndarray, cmd: np.ndarray,
                   u_aug: np.ndarray) -> dict[str, np.ndarray]:
    """Derived signals at each row of ``states`` (voltage after the clip, friction, power)."""
    idx = system.idx
    cu, du = system.u_cmd_row
    nl = system.layout.n_lin
    u_cmd = states[:, :nl] @ cu + du[0] * cmd + du[1] * u_aug
    mo = system.params.motor
    volt = terminal_voltage(np.ascontiguousarray(u_cmd), np.ascontiguousarray(states[:, idx["omega0"]]),
                            mo.u_max, mo.current_headroom, mo.Ce)
    v = np.ascontiguousarray(states[:, idx["delta_dot"]])
    z = np.ascontiguousarray(states[:, -1])
    params = kr.params_vector(system.e, system.friction_coefficients, system.friction_on)
    tf = kr.friction_torques(z, v, params[None, :])
    return {"delta": states[:, idx["delta"]], "delta_dot": v, "current": states[:, idx["i"]],
            "voltage": volt, "friction_torque": tf, "friction_power": tf * v}


class _ModeRHS:
    """Right-hand side, Jacobian and events of one smooth mode."""

    def __init__(self, sys: FinActuatorSystem, V: float, fp: int, sat: int, vs: float,
                 cmd: float, u_aug: float, t_ext: Callable[[float], float] | float):
        self.sys, self.fp, self.sat, self.vs = sys, fp, sat, vs
        self.A, self.B = sys.linear_system(V, fp)
        self.cmd, self.u_aug, self.t_ext = cmd, u_aug, t_ext
        self.n = sys.layout.n_lin
        self.id, self.iv, self.iw0 = sys.i_delta, sys.i_delta_dot, sys.idx["omega0"]
        self.cu, self.du_row = sys.u_cmd_row
        mo = sys.params.motor
        self.U, self.head, self.Ce = mo.u_max, mo.current_headroom, mo.Ce
        self.fr = sys.friction_coefficients

    def _text(self, t: float) -> float:
        return float(self.t_ext(t)) if callable(self.t_ext) else float(self.t_ext)

    def u_cmd(self, y: np.ndarray) -> float:
        return float(self.cu @ y[: self.n] + self.du_row[0] * self.cmd + self.du_row[1] * self.u_aug)

    def bound(self, y: np.ndarray) -> float:
        """The active voltage bound of the saturation mode."""
        return mode_bound(self.sat, y[self.iw0], self.U, self.head, self.Ce)

    def inputs(self, t: float, y: np.ndarray) -> tuple[np.ndarray, float]:
        sys = self.sys
        u = np.zeros(len(INPUTS))
        u[0], u[1], u[2], u[-1] = self.cmd, self.u_aug, self._text(t), 1.0
        v = y[self.iv]
        tb, zd = sys.bristle(y[-1], v, self.vs)
        u[IN_TB] = tb
        u[IN_DF] = sys.tan_correction(y[self.id], v, self.fp)
        if self.sat != 0:
            u[IN_DU] = self.u_cmd(y) - self.bound(y)
        return u, zd

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        u, zd = self.inputs(t, y)
        out = np.empty_like(y)
        out[: self.n] = self.A @ y[: self.n] + self.B @ u
        out[-1] = zd
        return out

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        n, sys = self.n, self.sys
        J = np.zeros((n + 1, n + 1))
        J[:n, :n] = self.A
        v, z, d = y[self.iv], y[-1], y[self.id]
        if sys.friction_on:
            fr = self.fr
            dzd_dz, dzd_dv = bristle_rate_partials(z, v, self.vs, fr["sigma0"], fr["Fc"], fr["Fs"], fr["Vs"])
            J[n, n] = dzd_dz
            J[n, self.iv] = dzd_dv
            J[:n, n] += self.B[:, IN_TB] * (fr["sigma0"] + fr["sigma1"] * dzd_dz)
            J[:n, self.iv] += self.B[:, IN_TB] * (fr["sigma1"] * dzd_dv)
        sc = sys.params.screw
        if has_tan_correction(sc) and self.fp != 0:
            ddf_dd, ddf_dv = tan_correction_partials(d, v, self.fp, sys.e, sc.kc * sc.Lbc, sc.cc * sc.Lbc)
            J[:n, self.id] += self.B[:, IN_DF] * ddf_dd
            J[:n, self.iv] += self.B[:, IN_DF] * ddf_dv
        if self.sat != 0:
            grad = self.cu.copy()
            if abs(self.sat) == 2:
                grad[self.iw0] -= self.Ce
            J[:n, :n] += np.outer(self.B[:, IN_DU], grad)
        return J

    def events(self, delta_limit: float) -> list:
        """Terminal events leaving this mode; each carries ``.change = (kind, new)``."""
        sys, ev = self.sys, []
        e = sys.e

        def make(fun, direction, change):
            fun.terminal, fun.direction, fun.change = True, direction, change
            ev.append(fun)

        if e > 0:
            cs, n = sys.switch_row, self.n

            def sw(y):
                return float(cs @ y[:n])

            if self.fp == 1:
                make(lambda t, y: sw(y) - e, -1, ("fp", 0))
            elif self.fp == -1:
                make(lambda t, y: sw(y) + e, 1, ("fp", 0))
            else:
                make(lambda t, y: sw(y) - e, 1, ("fp", 1))
                make(lambda t, y: sw(y) + e, -1, ("fp", -1))
        if sys.friction_on:
            make(lambda t, y: y[self.iv], -self.vs, ("vs", -self.vs))
        U, head, Ce, w0 = self.U, self.head, self.Ce, self.iw0
        s = self.sat
        if s == 0:
            make(lambda t, y: self.u_cmd(y) - voltage_limits(y[w0], U, head, Ce)[1], 1, ("sat", "up"))
            make(lambda t, y: self.u_cmd(y) - voltage_limits(y[w0], U, head, Ce)[0], -1, ("sat", "down"))
        else:
            # leave the bound (back to linear), or hand over between the supply (±1) and the
            # current limit (±2) where the two bounds cross
            sg = 1 if s > 0 else -1

            def bound(m, y):
                return mode_bound(m, y[w0], U, head, Ce)

            make(lambda t, y: self.u_cmd(y) - bound(s, y), -sg, ("sat", 0))
            # the current-limit bound C_e ω ± headroom moves inside the supply bound ±u_max (from the
            # supply: s = ±1), or out beyond it (from the current limit: s = ±2)
            make(lambda t, y: bound(2 * sg, y) - bound(sg, y), -sg if abs(s) == 1 else sg,
                 ("sat", 3 * sg - s))
        make(lambda t, y: abs(y[self.id]) - delta_limit, 1, ("diverged", None))
        return ev


def _sat_mode(sys: FinActuatorSystem, u_cmd: float, w0: float) -> int:
    mo = sys.params.motor
    return int(saturation_mode(float(u_cmd), float(w0), mo.u_max, mo.current_headroom, mo.Ce))


def simulate_reference(system: FinActuatorSystem, speed: float, duration: float, delta0: float = 0.0,
                       *, cmd: float = 0.0, u_aug: float = 0.0,
                       t_ext: Callable[[float], float] | float = 0.0, x0: np.ndarray | None = None,
                       rtol: float = 1e-9, atol_scale: float = 1e-9, output_dt: float = 1e-4,
                       delta_limit: float = math.radians(10.0), max_step: float = np.inf) -> Trajectory:
    """Integrate the full nonlinear model from release at ``delta0`` [rad] for ``duration`` [s].

    ``cmd`` [rad] and ``u_aug`` [V] are held constant; ``t_ext(t)`` is an external
    torque on the fin shaft [N·m]. Absolute tolerances are ``atol_scale`` times the
    state scales of :meth:`FinActuatorSystem.state_scales` (for a 1 mrad motion).
    """
    t0_wall = time.perf_counter()
    y = system.initial_state(delta0) if x0 is None else np.array(x0, dtype=float)
    atol = atol_scale * system.state_scales()
    fp = int(initial_regime(system.switch_value(y), system.e))
    sat = _sat_mode(system, system.u_cmd(y, cmd, u_aug), y[system.idx["omega0"]])
    v = y[system.i_delta_dot]
    if v != 0.0:
        vs = math.copysign(1.0, v)
    else:
        probe = _ModeRHS(system, speed, fp, sat, 1.0, cmd, u_aug, t_ext)(0.0, y)
        vs = -1.0 if probe[system.i_delta_dot] < 0 else 1.0
    t_out = np.arange(0.0, duration + 0.5 * output_dt, output_dt)
    ts, ys = [], []
    t, n_events, diverged, t_div = 0.0, 0, False, None
    while t < duration:
        mode = _ModeRHS(system, speed, fp, sat, vs, cmd, u_aug, t_ext)
        sel = t_out[(t_out >= t) & (t_out <= duration)]
        if sel.size and ts and sel[0] <= ts[-1][-1]:
            sel = sel[1:]
        events = mode.events(delta_limit)
        sol = solve_ivp(mode, (t, duration), y, method="Radau", jac=mode.jac, rtol=rtol, atol=atol,
                        events=events, t_eval=sel if sel.size else None,
                        max_step=max_step)
        # scipy returns plain empty lists when a terminal event fires before the first t_eval
        sol_t = np.asarray(sol.t, dtype=float)
        sol_y = np.asarray(sol.y, dtype=float).reshape(len(y), sol_t.size)
        if sel.size and sol_t.size:
            ts.append(sol_t)
            ys.append(sol_y.T)
        if not sol.success or not np.all(np.isfinite(sol_y)):
            diverged, t_div = True, float(sol_t[-1]) if sol_t.size else t
            break
        if sol.status == 0:
            break
        fired = [k for k, te in enumerate(sol.t_events) if te.size]
        k = fired[0]
        t = float(sol.t_events[k][0])
        y = sol.y_events[k][0].copy()
        kind, new = events[k].change
        n_events += 1
        if kind == "diverged":
            diverged, t_div = True, t
            break
        if kind == "fp":
            fp = new
        elif kind == "vs":
            vs = new
        elif new in ("up", "down"):
            sat = _sat_mode(system, mode.u_cmd(y) + (1e-12 if new == "up" else -1e-12), y[mode.iw0])
            if sat == 0:
                sat = 1 if new == "up" else -1
        else:
            sat = new
    t_arr = np.concatenate(ts) if ts else np.zeros(0)
    s_arr = np.vstack(ys) if ys else np.zeros((0, system.layout.n_full))
    sig = output_signals(system, s_arr, np.full(t_arr.size, cmd), np.full(t_arr.size, u_aug))
    return Trajectory(t=t_arr, states=s_arr, diverged=diverged, t_diverged=t_div, n_events=n_events,
                      wall_time=time.perf_counter() - t0_wall, **sig)
