"""Assembly of the fin–actuator system (paper Section 3.4.5, Fig. 9).

Composes the component models into one object that every simulator and analysis
tool uses. It exposes

* the state layout (:class:`StateLayout`);
* the linear part, per freeplay regime: ``dx/dt = A x + B u`` with the input vector
  ``u = [cmd, u_aug, T_ext, T_bristle, dF, du, 1]`` (:data:`INPUTS`), where the last
  column holds the regime's affine offset;
* the nonlinear elements as functions of the state: LuGre bristle torque and
  ``dz/dt``, the ``tan δ_e`` kinematic correction ``dF`` and the voltage-saturation
  excess ``du`` (:meth:`FinActuatorSystem.nonlinear_terms`).

State vector (linear part, then the LuGre bristle state ``z`` last)::

    i | θ0 θ1 θ2 θ3 q_1..q_r δ | ω0 ω1 ω2 ω3 q̇_1..q̇_r δ̇ | x_a (m) | y_s ẏ_s | x_i x_d | z

Mechanical equations (second order, ``c = 1`` in contact, 0 in the gap)::

    J_m θ̈0 = K_m i - b_m ω0 + k_m(θ1-θ0) + c_m(ω1-ω0)                         (5), (7)
    J_1 θ̈1 = -b_1 ω1 + k_m(θ0-θ1) + c_m(ω0-ω1) - r_1 F_g                       (8)
    J_2 θ̈2 = -b_2 ω2 - k_z(θ2-θ3) - c_z(ω2-ω3) + r_2 F_g                       (9), (12)
    J_sg θ̈3 = -b_3 ω3 + k_z(θ2-θ3) + c_z(ω2-ω3) - (ρ/η) F                      (11)
    F_g = k_g(r_1θ1 - r_2θ2) + c_g(r_1ω1 - r_2ω2)                               (10)
    F = k_c(ρθ3 - c L δ + L e_r) + c_c(ρω3 - c L δ̇) + dF,   ρ = r_sg tanλ        (11)
    (M+M_a) ẍ + (C+C_a+σ2 e_δe_δᵀ) ẋ + (K+K_a) x = D̄ x_a + e_δ (L F - T_bristle + T_ext)
                                                                   (A8, A12, 13, 14)

with ``e_r = +e, 0, -e`` in the regimes +1, 0, -1 (the dead zone δ_e = δ - e_r).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from flutter_env.errors import ParameterError
from flutter_env.model import friction as friction_model
from flutter_env.model import gears as gear_model
from flutter_env.model import motor as motor_model
from flutter_env.model import pid as pid_model
from flutter_env.model import screw_fork as screw_model
from flutter_env.model import sensor as sensor_model
from flutter_env.model.aero import PistonTheoryAero
from flutter_env.model.fin import AeroMatrices, FinStructure
from flutter_env.model.fin_plate import build_plate_fin
from flutter_env.model.parameters import SystemParams

#: Names of the columns of ``B``.
INPUTS = ("cmd", "u_aug", "T_ext", "T_bristle", "dF", "du", "one")
IN_CMD, IN_UAUG, IN_TEXT, IN_TB, IN_DF, IN_DU, IN_ONE = range(len(INPUTS))
#: Freeplay regimes in the order used by arrays indexed by regime: -1, 0 (gap), +1.
REGIMES = (-1, 0, 1)


@dataclass(frozen=True)
class StateLayout:
    """Names and positions of the state variables."""

    names: tuple[str, ...]
    n_fin: int
    n_lag: int

    @property
    def n_lin(self) -> int:
        """Size of the linear state (all but the LuGre ``z``)."""
        return len(self.names) - 1

    @property
    def n_full(self) -> int:
        """Size of the full state including ``z``."""
        return len(self.names)

    def index(self, name: str) -> int:
        """Position of a named state."""
        return self.names.index(name)

    @property
    def n_mech(self) -> int:
        """Number of mechanical degrees of freedom (4 actuator + fin)."""
        return 4 + self.n_fin

    @property
    def pos(self) -> slice:
        """Mechanical positions."""
        return slice(1, 1 + self.n_mech)

    @property
    def vel(self) -> slice:
        """Mechanical velocities."""
        return slice(1 + self.n_mech, 1 + 2 * self.n_mech)


def build_fin(params: SystemParams) -> FinStructure:
    """The fin structure: the parametric plate, or a user modal fin file."""
    if params.fin_file:
        from flutter_env.model.fin_io import load_modal_fin

        return load_modal_fin(params.fin_file)
    return build_plate_fin(params.fin)


def build_aero(params: SystemParams, fin: FinStructure):
    """The aerodynamic model named by ``params.aero.theory``."""
    a = params.aero
    if a.theory in ("piston1", "piston3"):
        return PistonTheoryAero(fin, mach=a.mach, rho=a.rho, order=1 if a.theory == "piston1" else 3)
    from flutter_env.model.rfa import fit_roger, load_gaf_table

    k, Q, b = load_gaf_table(a.gaf_file)
    if Q.shape[1] != fin.n_dof:
        raise ParameterError(f"aero.gaf_file has {Q.shape[1]} DOFs but the fin has {fin.n_dof}")
    return fit_roger(k, Q, half_chord=b, rho=a.rho, n_lags=a.n_lags)


class FinActuatorSystem:
    """The coupled fin–actuator model; the single source of truth for all tools."""

    def __init__(self, params: SystemParams, fin: FinStructure | None = None, aero=None):
        self.params = params
        self.fin = fin if fin is not None else build_fin(params)
        self.aero = aero if aero is not None else build_aero(params, self.fin)
        nf = self.fin.n_dof
        m = int(self.aero.n_lag)
        fin_names = list(self.fin.names) if len(self.fin.names) == nf else [
            *(f"q{j + 1}" for j in range(nf - 1)), "delta"]
        fin_names[-1] = "delta"
        names = (["i", "theta0", "theta1", "theta2", "theta3", *fin_names,
                  "omega0", "omega1", "omega2", "omega3", *(f"{n}_dot" for n in fin_names),
                  *(f"xa{j + 1}" for j in range(m)), "ys", "ys_dot", "xi", "xd", "z"])
        self.layout = StateLayout(tuple(names), nf, m)
        self._cache: dict[tuple[float, int], tuple[np.ndarray, np.ndarray]] = {}
        self.friction_on = bool(params.friction.enabled)
        #: Bristle-model coefficients of the selected friction law (what every simulator uses).
        self.friction_coefficients: dict[str, float] = params.friction.coefficients()

    # ------------------------------------------------------------------ indices
    @cached_property
    def idx(self) -> dict[str, int]:
        """Map from state name to position."""
        return {n: k for k, n in enumerate(self.layout.names)}

    @property
    def i_delta(self) -> int:
        return self.idx["delta"]

    @property
    def i_delta_dot(self) -> int:
        return self.idx["delta_dot"]

    @property
    def e(self) -> float:
        """Freeplay half-width [rad]."""
        return self.params.screw.freeplay

    @cached_property
    def u_cmd_row(self) -> tuple[np.ndarray, np.ndarray]:
        """``u_cmd = c·x + d·u``: the PID output plus augmentation before saturation."""
        terms = pid_model.output_terms(self.params.pid)
        c = np.zeros(self.layout.n_lin)
        d = np.zeros(len(INPUTS))
        for name in ("ys", "xi", "xd"):
            c[self.idx[name]] = terms[name]
        d[IN_CMD] = terms["cmd"]
        d[IN_UAUG] = terms["u_aug"]
        return c, d

    # ------------------------------------------------------------ linear part
    def second_order(self, V: float, regime: int):
        """Mechanical matrices ``M, C, K`` and input/coupling maps at speed ``V``.

        Returns ``(M, C, K, f_i, G, lag_out, aero)``: ``f_i`` maps the current to
        generalized forces, ``G`` maps :data:`INPUTS` to generalized forces, and
        ``lag_out`` maps aero lag states to generalized forces.
        """
        p = self.params
        mo, ge, sc = p.motor, p.gears, p.screw
        nf = self.fin.n_dof
        nm = 4 + nf
        idl = 4 + nf - 1  # delta among mechanical DOFs
        aero: AeroMatrices = self.aero.matrices(float(V))
        M = np.zeros((nm, nm))
        C = np.zeros((nm, nm))
        K = np.zeros((nm, nm))
        M[4:, 4:] = self.fin.mass + aero.mass
        C[4:, 4:] = self.fin.damping + aero.damping
        K[4:, 4:] = self.fin.stiffness + aero.stiffness
        # the actuator chain θ0 (rotor) - θ1 (gear 1) - θ2 (gear 2) - θ3 (screw), each component's terms
        f_i = np.zeros(nm)
        screw_model.add_screw_terms(sc, M, K, C, gear2=2, screw=3)
        gear_model.add_gear_terms(ge, M, K, C, rotor=0, gear1=1, gear2=2)
        motor_model.add_rotor_terms(mo, M, C, f_i, rotor=0)
        # fork, Eq. (11): F = k_c Δx + c_c dΔx/dt + ...; screw gets -(ρ/η) F, fin gets +L F
        react = screw_model.add_fork_terms(sc, K, C, regime)
        if self.friction_on:
            C[idl, idl] += self.friction_coefficients["sigma2"]
        G = np.zeros((nm, len(INPUTS)))
        G[idl, IN_TEXT] = 1.0
        G[idl, IN_TB] = -1.0
        G[:, IN_DF] = react
        G[:, IN_ONE] = react * sc.kc * sc.Lbc * self.e * regime
        lag_out = np.zeros((nm, aero.n_lag))
        lag_out[4:, :] = aero.lag_out
        return M, C, K, f_i, G, lag_out, aero

    def linear_system(self, V: float, regime: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of the linear part in freeplay ``regime`` at flight speed ``V`` [m/s].

        With ``e = 0`` the regimes ±1 coincide and 0 is never visited. Cached per
        ``(V, regime)``.
        """
        key = (float(V), int(regime))
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        p = self.params
        lay = self.layout
        M, C, K, f_i, G, lag_out, aero = self.second_order(V, regime)
        nm, m = lay.n_mech, lay.n_lag
        n = lay.n_lin
        A = np.zeros((n, n))
        B = np.zeros((n, len(INPUTS)))
        ii = 0
        pos, vel = lay.pos, lay.vel
        xa = slice(vel.stop, vel.stop + m)
        ys, ysd, xi, xd = (self.idx[k] for k in ("ys", "ys_dot", "xi", "xd"))
        mo, pid, se = p.motor, p.pid, p.sensor
        cu, du = self.u_cmd_row
        # motor winding, Eq. (6); u_m = u_cmd - du
        motor_model.add_winding_row(mo, A[ii], B[ii], cu, du, current=ii, speed=vel.start, clip_input=IN_DU)
        # mechanics
        Minv = np.linalg.inv(M)
        A[pos, vel] = np.eye(nm)
        A[vel, pos] = -Minv @ K
        A[vel, vel] = -Minv @ C
        A[vel, ii] = Minv @ f_i
        A[vel, xa] = Minv @ lag_out
        B[vel, :] = Minv @ G
        # aero lags: x_a' = E ẋ_fin + R̄ x_a
        if m:
            A[xa, vel.start + 4: vel.stop] = aero.lag_in
            A[xa, xa] = aero.lag_rate
        # sensor, Eq. (15): the fin angle δ, or the fork angle ρ θ3 / L_bc (the actuator output)
        if se.location == "fin":
            sensor_model.add_sensor_rows(se, A, ys, ysd, reads=self.i_delta)
        else:
            sensor_model.add_sensor_rows(se, A, ys, ysd, reads=self.idx["theta3"],
                                         gain=p.screw.lead_ratio, length=p.screw.Lbc)
        # PID states and anti-windup
        pid_model.add_pid_rows(pid, A, B, ys, xi, xd, cmd_input=IN_CMD, clip_input=IN_DU)
        A.setflags(write=False)
        B.setflags(write=False)
        if len(self._cache) > 256:
            self._cache.clear()
        self._cache[key] = (A, B)
        return A, B

    @cached_property
    def switch_row(self) -> np.ndarray:
        """``s = switch_row · x``: the dead-zone argument whose corners ``±e`` switch regimes.

        ``s = δ`` for the paper's model, ``s = δ - ρ θ3 / L_bc`` (fin relative to the fork
        position set by the nut) for the relative model.
        """
        c = np.zeros(self.layout.n_lin)
        c[self.i_delta] = 1.0
        sc = self.params.screw
        if sc.freeplay_model == "relative":
            c[self.idx["theta3"]] = -sc.lead_ratio / sc.Lbc
        c.setflags(write=False)
        return c

    def switch_value(self, x: np.ndarray) -> float:
        """Dead-zone argument ``s`` [rad] of state ``x``."""
        return float(self.switch_row @ x[: self.layout.n_lin])

    def regime_of(self, s: float) -> int:
        """Freeplay regime (+1, 0, -1) of dead-zone argument ``s`` [rad] (``screw_fork.freeplay_regime``)."""
        return int(screw_model.freeplay_regime(float(s), self.e))

    # -------------------------------------------------------- nonlinear terms
    def voltage_bounds(self, omega0: float) -> tuple[float, float]:
        """Admissible motor voltage interval at rotor speed ``omega0``."""
        return motor_model.voltage_bounds(self.params.motor, omega0)

    def u_cmd(self, x: np.ndarray, cmd: float, u_aug: float) -> float:
        """PID output plus augmentation before saturation [V]."""
        c, d = self.u_cmd_row
        return float(c @ x[: self.layout.n_lin] + d[IN_CMD] * cmd + d[IN_UAUG] * u_aug)

    def tan_correction(self, delta: float, delta_dot: float, regime: int) -> float:
        """``dF`` [N]: Eq. (11) with ``tan δ_e`` minus its linear form (:func:`screw_fork.tan_correction`)."""
        sc = self.params.screw
        return float(screw_model.tan_correction(float(delta), float(delta_dot), int(regime), self.e,
                                                sc.kc * sc.Lbc, sc.cc * sc.Lbc,
                                                screw_model.has_tan_correction(sc)))

    def bristle(self, z: float, v: float, sign: float | None = None) -> tuple[float, float]:
        """Friction ``(T_bristle, dz/dt)`` = ``(σ0 z + σ1 ż, ż)``; ``|v|`` taken as ``sign·v`` if given."""
        if not self.friction_on:
            return 0.0, 0.0
        c = self.friction_coefficients
        speed = abs(v) if sign is None else sign * v
        zd = float(friction_model.bristle_rate_branch(z, v, speed, c["sigma0"], c["Fc"], c["Fs"], c["Vs"]))
        return c["sigma0"] * z + c["sigma1"] * zd, zd

    def friction_torque(self, z: float, v: float) -> float:
        """Friction torque ``T_f = σ0 z + σ1 ż + σ2 v`` [N·m] (Eq. 13 with the law's coefficients)."""
        if not self.friction_on:
            return 0.0
        return float(friction_model.friction_torque_of(z, v, *self.friction_coefficients.values()))

    def initial_state(self, delta0: float) -> np.ndarray:
        """Full state at rest with the fin deflected by ``delta0`` [rad] (the paper's release).

        The actuator stays at zero (the fin is released from a deflection against the
        contact spring or inside the gap), the sensor and the derivative filter have
        settled on what the sensor reads (the fork angle 0, or δ0 for a fin sensor),
        bristles relaxed.
        """
        x = np.zeros(self.layout.n_full)
        x[self.i_delta] = delta0
        if self.params.sensor.location == "fin":  # the sensor has settled on what it reads
            x[self.idx["ys"]] = delta0
            x[self.idx["xd"]] = delta0
        return x

    def state_scales(self, delta_scale: float = 1e-3) -> np.ndarray:
        """Characteristic magnitude of each state for a fin motion of ``delta_scale`` rad.

        Used for absolute tolerances and for normalised errors.
        """
        p = self.params
        n_fin_ratio = p.screw.fin_ratio
        g = p.gears.ratio
        w = 2 * math.pi * 100.0
        s = np.empty(self.layout.n_full)
        ang = {"theta0": n_fin_ratio * g, "theta1": n_fin_ratio * g, "theta2": n_fin_ratio,
               "theta3": n_fin_ratio}
        qscale = delta_scale * math.sqrt(self.fin.mass[-1, -1])
        for k, name in enumerate(self.layout.names):
            if name in ang:
                s[k] = ang[name] * delta_scale
            elif name in ("omega0", "omega1", "omega2", "omega3"):
                s[k] = ang["theta" + name[-1]] * delta_scale * w
            elif name in ("delta", "ys", "xd"):
                s[k] = delta_scale
            elif name in ("delta_dot", "ys_dot"):
                s[k] = delta_scale * w
            elif name == "xi":
                s[k] = delta_scale / w
            elif name == "i":
                s[k] = 1e-2
            elif name == "z":
                s[k] = 1e-2 * delta_scale
            elif name.endswith("_dot"):
                s[k] = qscale * w
            else:
                s[k] = qscale
        return s
