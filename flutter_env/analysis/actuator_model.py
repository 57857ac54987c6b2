"""The actuator alone, as the dynamic-stiffness estimates see it (paper Section 4.1.1, Eq. A7).

The actuator alone
    The assembly is reused with the fin replaced by a rigid output shaft: a one-DOF
    :class:`~flutter_env.model.fin.FinStructure` (``delta``) of inertia ``J_out``
    (default :data:`DEFAULT_J_OUT` = 1e-4 kg·m², 1 % of the fin's pitch inertia, which puts
    the shaft-on-actuator resonance near 1.2 kHz, far above the 40–120 Hz band) with no
    stiffness, no damping and no air (:class:`NoAero`). Every actuator element (motor,
    gears, screw, fork contact and freeplay, friction sheet, sensor, PID holding
    ``δ_cmd = 0``) is the assembly's, with the parameters as given (the sensor reads
    ``sensor.location``). With a load torque ``T_ext`` on the shaft::

        J_out δ̈ = M_t + T_ext,   M_t = -k_δδ(ω) δ   (Eq. A7)
        k_δδ(ω) = T̂_ext/δ̂ + ω² J_out                                   [N·m/rad]

    i.e. the shaft inertia is subtracted exactly, so ``k_δδ`` is the torque the actuator
    itself needs per radian of output motion and does not depend on ``J_out`` (for the
    nonlinear actuator it depends on the motion amplitude, which ``J_out`` and the load
    amplitude set). Complex convention ``x(t) = Re(x̂ e^{iωt})``: ``|k|`` is the paper's
    gain and ``arg k`` its phase ``φ`` (Eq. 16).

Exact transfer function of the linear actuator (contact regime, no bristles)
    ``H(iω) = c (iωI - A)^{-1} b``, ``c = e_δᵀ``, ``b = B[:, T_ext]``, and
    ``k_δδ = 1/H + ω² J_out``.

Initial deflection δ0 (the paper's Fig. 14a)
    δ0 is the *mean* (preload) deflection of the output shaft, held by a constant load
    ``T0`` from the static equilibrium of the actuator (PID integrator at rest, fork held at
    zero by the loop, fin pressed by ``|δ0| - e`` into the contact spring); the sinusoidal
    load of amplitude ``T_a`` oscillates about it. This is the preload of the paper's
    Ref. [55], to which the paper likens δ0. A larger preload keeps the shaft in contact for
    a larger part of the cycle, so the DF gain and the stiffness rise with δ0 with little
    change of phase (the freeplay DF is real), as in Fig. 14a, and reach the linear value
    once the shaft never leaves the contact. The preload enters the time-domain methods as
    ``T0`` and the initial state. In the DF it is a dual-input (bias + sine) describing
    function: the constant ``T0`` fixes the *mean contact force*, i.e. the mean dead-zone
    output ``dz(δ0)``, and the mean angle ``B`` under the oscillation follows from that DC
    balance (it differs from δ0 once the motion enters the gap), then ``N = N(A, B)``.
    With ``e = 0`` δ0 has no effect (superposition). A preload needs
    ``sensor.location = "fork"`` (with the sensor on the fin the integrator would null any
    static deflection).

The estimates: :mod:`~flutter_env.analysis.dynamic_stiffness`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from flutter_env.errors import ParameterError, check_finite, check_positive
from flutter_env.model.assembly import IN_DF, IN_ONE, IN_TEXT, FinActuatorSystem
from flutter_env.model.fin import AeroMatrices, FinStructure
from flutter_env.model.parameters import SystemParams

#: Inertia of the rigid output shaft that replaces the fin [kg·m²] (1 % of the fin's 0.0105).
DEFAULT_J_OUT = 1.0e-4
METHODS = ("exact", "h1", "stepped-sine", "df")
INTEGRATORS = ("auto", "exact", "reference")
#: Divergence guard of the actuator-only runs [rad]: far beyond any sensible load response.
DELTA_LIMIT = math.radians(60.0)


class NoAero:
    """Zero aerodynamics for the rigid output shaft (an :class:`~flutter_env.model.aero.AeroModel`)."""

    n_lag = 0
    half_chord = 1.0
    rho = 0.0

    def __init__(self, n_dof: int = 1) -> None:
        self._n = int(n_dof)

    def matrices(self, V: float) -> AeroMatrices:
        z = np.zeros((self._n, self._n))
        return AeroMatrices.without_lags(z, z.copy(), z.copy())

    def gaf(self, k: np.ndarray) -> np.ndarray:
        kk = np.atleast_1d(np.asarray(k, dtype=float))
        return np.zeros((kk.size, self._n, self._n), dtype=complex)


def rigid_shaft(j_out: float = DEFAULT_J_OUT) -> FinStructure:
    """One-DOF ``FinStructure``: a rigid output shaft of inertia ``j_out`` [kg·m²], nothing else."""
    J = check_positive("j_out", j_out)
    z = np.zeros((1, 1))
    return FinStructure(mass=np.array([[J]]), stiffness=z, damping=z.copy(), points=np.zeros((1, 2)),
                        weights=np.ones(1), shapes=np.zeros((1, 1)), slopes=np.zeros((1, 1)),
                        half_chord=1.0, names=("delta",))


def frequency_grid(f_min: float = 40.0, f_max: float = 120.0, n: int = 82) -> np.ndarray:
    """``n`` equally spaced frequencies [Hz] from ``f_min`` to ``f_max`` (the paper: 82 in 40–120 Hz)."""
    a = check_positive("--f-min", f_min)
    b = check_finite("--f-max", f_max)
    if b <= a:
        raise ParameterError(f"--f-max must be > --f-min (got {b:g} <= {a:g})")
    if isinstance(n, bool) or int(n) != n or not 2 <= int(n) <= 10000:
        raise ParameterError(f"--n-freq must be an integer in [2, 10000] (got {n!r})")
    return np.linspace(a, b, int(n))


def _params_of(source: SystemParams | FinActuatorSystem) -> SystemParams:
    if isinstance(source, FinActuatorSystem):
        return source.params
    if isinstance(source, SystemParams):
        return source
    raise ParameterError(f"expected SystemParams or FinActuatorSystem (got {type(source).__name__})")


class ActuatorModel:
    """The actuator alone: the assembly with a rigid output shaft instead of the fin.

    Attributes:
        params: the parameter set (freeplay, friction, sensor location as given).
        j_out: shaft inertia [kg·m²].
        system: the full nonlinear actuator-only :class:`FinActuatorSystem` (simulations).
        plain: the same with the friction sheet removed (base of the describing-function model).
    """

    def __init__(self, source: SystemParams | FinActuatorSystem, j_out: float = DEFAULT_J_OUT) -> None:
        self.params = _params_of(source)
        self.j_out = check_positive("j_out", j_out)
        shaft, air = rigid_shaft(self.j_out), NoAero(1)
        self.system = FinActuatorSystem(self.params, fin=shaft, aero=air)
        nofr = replace(self.params, friction=replace(self.params.friction, enabled=False))
        self.plain = FinActuatorSystem(nofr, fin=shaft, aero=air)
        self._c = np.zeros(self.system.layout.n_lin)
        self._c[self.system.i_delta] = 1.0

    @property
    def e(self) -> float:
        """Freeplay half-width [rad]."""
        return self.system.e

    @property
    def friction_on(self) -> bool:
        return self.system.friction_on

    @property
    def is_linear(self) -> bool:
        """True when the actuator is linear (no freeplay, no friction sheet)."""
        return self.e == 0.0 and not self.friction_on

    def matrix(self, N: float = 1.0, plain: bool = False) -> np.ndarray:
        """State matrix with the contact scaled by the describing gain ``N`` (1: contact regime).

        ``plain`` drops the friction sheet (σ2 included), as the DF model adds friction by its
        own describing function.
        """
        s = self.plain if plain else self.system
        Ac, _ = s.linear_system(0.0, 1)
        if N == 1.0:
            return np.array(Ac)
        Ag, _ = s.linear_system(0.0, 0)
        return Ag + float(N) * (Ac - Ag)

    def _b(self) -> np.ndarray:
        return self.system.linear_system(0.0, 1)[1][:, IN_TEXT]

    def response(self, omega: np.ndarray, N: float = 1.0, plain: bool = False) -> np.ndarray:
        """Complex state response per unit load torque at ``omega`` [rad/s] -> (len(omega), n)."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        A = self.matrix(N, plain)
        n = A.shape[0]
        M = 1j * w[:, None, None] * np.eye(n)[None] - A[None]
        rhs = np.broadcast_to(self._b().astype(complex), (w.size, n))[..., None]
        return np.linalg.solve(M, rhs)[..., 0]

    def compliance(self, omega: np.ndarray, N: float = 1.0, plain: bool = False) -> np.ndarray:
        """``H = δ̂/T̂_ext`` [rad/(N·m)] of the shaft-loaded actuator (shaft inertia included)."""
        return self.response(omega, N, plain)[:, self.system.i_delta]

    def stiffness(self, omega: np.ndarray | float, N: float = 1.0, plain: bool = False) -> np.ndarray:
        """``k_δδ(ω) = 1/H + ω² J_out`` [N·m/rad] of the (quasi-)linear actuator."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        k = 1.0 / self.compliance(w, N, plain) + w * w * self.j_out
        return k if np.ndim(omega) else k[0]

    def stiffness_function(self, N: float = 1.0, plain: bool = False) -> Callable[[float], complex]:
        """``ω -> k_δδ(ω)`` for the V–g and p–k solvers."""
        return lambda w: complex(self.stiffness(float(w), N, plain))

    # ------------------------------------------------------------- preload
    def static_state(self, delta0: float) -> tuple[float, np.ndarray]:
        """Static equilibrium with the shaft at mean angle ``delta0`` [rad] -> ``(T0 [N·m], x0)``.

        Solves ``A x + B u = 0`` in the freeplay regime of ``delta0`` with ``δ = δ0``, ``δ̇ = 0``
        and the load ``T0`` as the extra unknown (bristles relaxed, ``z = 0``; the ``tan δ_e``
        correction is exact since δ is fixed).
        """
        d0 = check_finite("--delta0-deg", delta0)
        sysm = self.system
        x0 = np.zeros(sysm.layout.n_full)
        if d0 == 0.0:
            return 0.0, x0
        if self.params.sensor.location != "fork":
            raise ParameterError("--delta0-deg must be 0 unless sensor.location = fork (with the sensor "
                                 "on the fin the PID integrator nulls any static shaft deflection)")
        n = sysm.layout.n_lin
        regime = sysm.regime_of(d0)
        A, B = sysm.linear_system(0.0, regime)
        dF = sysm.tan_correction(d0, 0.0, regime)
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = B[:, IN_TEXT]
        M[n, sysm.i_delta] = 1.0
        rhs = np.zeros(n + 1)
        rhs[:n] = -(B[:, IN_ONE] + B[:, IN_DF] * dF)
        rhs[n] = d0
        sol = np.linalg.solve(M, rhs)
        x0[:n] = sol[:n]
        return float(sol[n]), x0

    def switch_bias(self, delta0: float) -> float:
        """Mean dead-zone argument ``s`` [rad] at the static preload ``delta0``."""
        _, x0 = self.static_state(delta0)
        return float(self.system.switch_row @ x0[: self.system.layout.n_lin]) if delta0 else 0.0


# ------------------------------------------------------------------ results
@dataclass
class StiffnessResult:
    """Dynamic stiffness at a set of frequencies.

    Attributes:
        method: ``exact``, ``h1``, ``stepped-sine`` or ``df``.
        frequencies_hz: (n,) frequencies [Hz].
        stiffness: (n,) complex ``k_δδ`` [N·m/rad].
        response_amplitude: (n,) shaft oscillation amplitude ``A`` [rad] (NaN if not defined).
        coherence: (n,) coherence (h1), fitted-harmonic power share (stepped sine), or None.
        torque_amplitude: load amplitude ``T_a`` [N·m] (None when an angle amplitude was imposed).
        delta0: mean (preload) shaft deflection [rad]; preload_torque ``T0`` [N·m].
        j_out: shaft inertia [kg·m²]; info: method details (integrator, durations, ...).
    """

    method: str
    frequencies_hz: np.ndarray
    stiffness: np.ndarray
    response_amplitude: np.ndarray
    coherence: np.ndarray | None
    torque_amplitude: float | None
    delta0: float
    preload_torque: float
    j_out: float
    info: dict = field(default_factory=dict)

    @property
    def magnitude(self) -> np.ndarray:
        """``|k_δδ|`` [N·m/rad]."""
        return np.abs(self.stiffness)

    @property
    def phase_deg(self) -> np.ndarray:
        """``arg k_δδ`` [deg]."""
        return np.degrees(np.angle(self.stiffness))

    def errors_against(self, ref: StiffnessResult) -> dict:
        """Max magnitude error [%] and phase error [deg] against ``ref`` at the same frequencies."""
        if ref.frequencies_hz.shape != self.frequencies_hz.shape or not np.allclose(
                ref.frequencies_hz, self.frequencies_hz):
            raise ParameterError("stiffness results compared at different frequencies")
        mag = 100.0 * np.abs(self.magnitude / ref.magnitude - 1.0)
        ph = np.abs(np.degrees(np.angle(self.stiffness / ref.stiffness)))
        return {"max_magnitude_error_pct": float(np.max(mag)), "max_phase_error_deg": float(np.max(ph))}

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "frequencies_hz": self.frequencies_hz.tolist(),
            "magnitude_n_m_per_rad": self.magnitude.tolist(),
            "phase_deg": self.phase_deg.tolist(),
            "real_n_m_per_rad": self.stiffness.real.tolist(),
            "imag_n_m_per_rad": self.stiffness.imag.tolist(),
            "response_amplitude_deg": np.degrees(self.response_amplitude).tolist(),
            "coherence": None if self.coherence is None else self.coherence.tolist(),
            "torque_amplitude_n_m": self.torque_amplitude,
            "delta0_deg": math.degrees(self.delta0),
            "preload_torque_n_m": self.preload_torque,
            "j_out_kg_m2": self.j_out,
            **{k: v for k, v in self.info.items() if not isinstance(v, np.ndarray)},
        }


def check_frequencies(freqs_hz) -> np.ndarray:
    f = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ParameterError("frequencies must be a non-empty list of finite values > 0 Hz")
    return f


def actuator_model_of(source, j_out: float) -> ActuatorModel:
    if isinstance(source, ActuatorModel):
        return source
    return ActuatorModel(source, j_out)


def resolve_integrator(model: ActuatorModel, integrator: str) -> str:
    if integrator not in INTEGRATORS:
        raise ParameterError(f"--integrator must be one of {INTEGRATORS} (got {integrator!r})")
    if integrator == "auto":
        return "exact" if model.is_linear else "reference"
    if integrator == "exact" and not model.is_linear:
        raise ParameterError("--integrator exact needs a linear actuator (freeplay 0 and friction none); "
                             "use reference")
    return integrator


def check_load_amplitude(torque_amplitude: float) -> float:
    return check_positive("--amplitude", torque_amplitude)


