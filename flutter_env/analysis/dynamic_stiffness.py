"""Actuator dynamic stiffness ``k_δδ(ω)`` (paper Section 4.1.1, Eq. 16-17, Fig. 10, 14a, 16a, 17).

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

H1 estimate (Eq. 17)
    Constant-amplitude swept sine: a periodic linear chirp ``T_ext = T0 + T_a sin φ(t)``
    sweeping ``f_a -> f_b`` (15 % beyond the band on each side) over each period ``T_p``.
    After ``n_settle`` periods the next ``n_avg`` periods are split into whole-period
    segments (``scipy.signal.csd``/``welch``, boxcar window, no overlap) and
    ``H1 = P_xy/P_xx`` with ``x = T_ext`` and ``y = δ``. Eq. 17 as printed calls this ratio the
    stiffness; it is the compliance ``δ/T``, so ``k = 1/H1 + ω² J_out``. Whole periods of a
    periodic steady state make the estimate free of leakage (bins at ``m/T_p``; the result
    is interpolated to the requested frequencies with a cubic spline of ``k``). The
    coherence (``scipy.signal.coherence``, same segments) flags what does not repeat from
    period to period (unsettled transients, subharmonic or chaotic response); a
    deterministic nonlinear response to the periodic sweep repeats and keeps it at 1, so
    for the nonlinear actuator H1 is its best linear approximation under that sweep.

Stepped sine with least squares
    For each frequency a separate run ``T_ext = T0 + T_a sin ωt`` from the static preload
    state; after a settling time the last ``n_cycles`` whole cycles of the input and of
    ``δ`` are fitted by least squares with ``{sin ωt, cos ωt, 1, t}`` (the constant and the
    trend absorb the slow integrator transient), ``H = Ŷ/X̂``. ``fit_coherence`` is the
    share of the response's AC power explained by the fitted first harmonic.

Describing-function quasi-linear model
    Freeplay (closed form, :func:`~flutter_env.analysis.describing.freeplay_df`): in the
    paper's model (``screw.freeplay_model = "paper"``) the dead zone acts on the absolute
    shaft angle in the fork force ``F = k_c(ρθ3 - L δ_e) + c_c(...)``; the quasi-linear
    actuator is the linear one with the δ-coupling of the contact stiffness and damper
    scaled by ``N``: ``A(N) = A_gap + N (A_contact - A_gap)`` (exact, because the assembly is
    linear in the contact indicator). In the ``"relative"`` model the whole contact is
    scaled the same way and the DF argument is ``s = δ - ρθ3/L``, whose amplitude follows
    from the quasi-linear response by a fixed-point iteration. Friction (numerical
    first-harmonic DF :func:`~flutter_env.analysis.describing.lugre_df`) adds ``N_f(A, ω)`` to
    the stiffness of the friction-free quasi-linear actuator. The response amplitude ``A`` for
    a load amplitude ``T_a`` is solved by harmonic balance ``A |k(ω, A) - ω² J_out| = T_a``
    (the smallest root, i.e. the branch reached from small loads), or taken as given.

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

Time simulation backends (``integrator``)
    ``"reference"``: :func:`flutter_env.sim.reference.simulate_reference` (Radau with
    located switches; works for every nonlinearity). ``"exact"``: matrix exponentials of
    the linear actuator, allowed only when it is linear (``e = 0`` and friction off):
    first-order hold of the sampled chirp for H1 (amplitude error ``(ωh)²/12``, 5e-4 at
    120 Hz and 10 kHz sampling) and an exactly integrated sine (augmented oscillator) for
    the stepped sine. ``"auto"`` picks ``exact`` for a linear actuator, else ``reference``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.linalg import expm

from flutter_env.analysis.numerics import first_upcrossing
from flutter_env.errors import ParameterError, check_finite, check_positive
from flutter_env.model.assembly import IN_DF, IN_ONE, IN_TEXT, FinActuatorSystem
from flutter_env.model.fin import AeroMatrices, FinStructure
from flutter_env.model.parameters import SystemParams

__all__ = ["DEFAULT_J_OUT", "METHODS", "NoAero", "rigid_shaft", "ActuatorModel", "StiffnessResult",
           "exact_stiffness", "h1_estimate", "h1_stiffness", "stepped_sine_stiffness", "df_stiffness",
           "quasi_linear_stiffness", "dynamic_stiffness", "frequency_grid"]

#: Inertia of the rigid output shaft that replaces the fin [kg·m²] (1 % of the fin's 0.0105).
DEFAULT_J_OUT = 1.0e-4
METHODS = ("exact", "h1", "stepped-sine", "df")
INTEGRATORS = ("auto", "exact", "reference")
#: Divergence guard of the actuator-only runs [rad]: far beyond any sensible load response.
_DELTA_LIMIT = math.radians(60.0)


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


def _check_freqs(freqs_hz) -> np.ndarray:
    f = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ParameterError("frequencies must be a non-empty list of finite values > 0 Hz")
    return f


def _model(source, j_out: float) -> ActuatorModel:
    if isinstance(source, ActuatorModel):
        return source
    return ActuatorModel(source, j_out)


def _integrator(model: ActuatorModel, integrator: str) -> str:
    if integrator not in INTEGRATORS:
        raise ParameterError(f"--integrator must be one of {INTEGRATORS} (got {integrator!r})")
    if integrator == "auto":
        return "exact" if model.is_linear else "reference"
    if integrator == "exact" and not model.is_linear:
        raise ParameterError("--integrator exact needs a linear actuator (freeplay 0 and friction none); "
                             "use reference")
    return integrator


def exact_stiffness(source, freqs_hz, torque_amplitude: float | None = None,
                    j_out: float = DEFAULT_J_OUT) -> StiffnessResult:
    """Exact ``k_δδ(ω)`` of the linear actuator: freeplay removed (contact regime), no friction sheet."""
    m = _model(source, j_out)
    f = _check_freqs(freqs_hz)
    w = 2 * math.pi * f
    k = m.stiffness(w, plain=True)
    amp = (np.abs(torque_amplitude / (k - w * w * m.j_out)) if torque_amplitude
           else np.full(f.size, np.nan))
    return StiffnessResult("exact", f, k, amp, None, torque_amplitude, 0.0, 0.0, m.j_out,
                           {"linear_model": True})


# ------------------------------------------------------------ simulations
def _foh_matrices(A: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x⁺ = Φx + Γ1 u_k + Γ2 (u_{k+1} - u_k)`` for a piecewise-linear scalar input."""
    n = A.shape[0]
    F = np.zeros((n + 2, n + 2))
    F[:n, :n] = A * h
    F[:n, n] = b * h
    F[n, n + 1] = 1.0
    E = expm(F)
    return E[:n, :n], E[:n, n], E[:n, n + 1]


def _simulate_exact_samples(model: ActuatorModel, u: np.ndarray, h: float, x0: np.ndarray) -> np.ndarray:
    """Shaft angle at the sample instants for input samples ``u`` (first-order hold)."""
    A, B = model.system.linear_system(0.0, 1)
    Phi, G1, G2 = _foh_matrices(np.array(A), B[:, IN_TEXT], h)
    i_d = model.system.i_delta
    x = np.array(x0[: A.shape[0]], dtype=float)
    out = np.empty(u.size)
    out[0] = x[i_d]
    du = np.diff(u)
    for k in range(u.size - 1):
        x = Phi @ x + G1 * u[k] + G2 * du[k]
        out[k + 1] = x[i_d]
    return out


def _simulate_reference(model: ActuatorModel, torque: Callable[[float], float], duration: float, dt: float,
                        x0: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    from flutter_env.sim.reference import simulate_reference

    tr = simulate_reference(model.system, 0.0, duration, x0=x0, t_ext=torque, rtol=rtol, output_dt=dt,
                            delta_limit=_DELTA_LIMIT)
    if tr.diverged:
        raise ParameterError(f"the actuator response left ±{math.degrees(_DELTA_LIMIT):g} deg "
                             "(reduce --amplitude)")
    return tr.t, tr.delta


def _check_amplitude(torque_amplitude: float) -> float:
    return check_positive("--amplitude", torque_amplitude)


def h1_estimate(x: np.ndarray, y: np.ndarray, fs: float,
                nperseg: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """H1 frequency response ``P_xy/P_xx`` and coherence of input ``x`` and output ``y``.

    ``scipy.signal.csd``/``welch``/``coherence`` with the same segments: boxcar window of
    ``nperseg`` samples, no overlap, mean removed. With a periodic input whose period is
    ``nperseg`` samples and a periodic steady state this is leakage-free at the bins
    ``m·fs/nperseg``. Returns ``(f [Hz], H, coherence)``.
    """
    from scipy.signal import coherence, csd, welch

    kw = dict(fs=fs, window="boxcar", nperseg=int(nperseg), noverlap=0, detrend="constant")
    f, pxy = csd(x, y, **kw)
    _, pxx = welch(x, **kw)
    _, coh = coherence(x, y, **kw)
    with np.errstate(invalid="ignore", divide="ignore"):
        return f, pxy / pxx, coh


def h1_stiffness(source, freqs_hz, torque_amplitude: float, delta0: float = 0.0, *, period: float = 1.0,
                 n_settle: int = 1, n_avg: int = 2, fs: float = 10000.0, margin: float = 0.15,
                 integrator: str = "auto", rtol: float = 1e-6,
                 j_out: float = DEFAULT_J_OUT) -> StiffnessResult:
    """H1 estimate ``P_xy/P_xx`` from a periodic constant-amplitude swept sine (Eq. 17).

    Args:
        source: parameters, a system, or an :class:`ActuatorModel`.
        freqs_hz: frequencies [Hz] where the estimate is reported (interpolated between bins).
        torque_amplitude: sweep amplitude ``T_a`` [N·m]; delta0: mean shaft deflection [rad].
        period: sweep period ``T_p`` [s] (bin spacing 1/T_p); n_settle, n_avg: periods
            discarded and averaged; fs: sampling rate [Hz]; margin: sweep extension beyond
            the band, as a fraction of its width; integrator: ``auto|exact|reference``;
            rtol: reference-integrator tolerance; j_out: shaft inertia [kg·m²].
    """
    m = _model(source, j_out)
    f = _check_freqs(freqs_hz)
    Ta = _check_amplitude(torque_amplitude)
    Tp = check_positive("period", period)
    if int(n_avg) < 1 or int(n_settle) < 0:
        raise ParameterError("n_avg must be >= 1 and n_settle >= 0")
    integ = _integrator(m, integrator)
    N = int(round(check_positive("fs", fs) * Tp))
    h = Tp / N
    span = f.max() - f.min()
    fa = max(f.min() - margin * span, 2.0 / Tp)
    fb = f.max() + margin * max(span, f.max() * 0.1)
    if fb >= 0.25 / h:
        raise ParameterError(f"fs must exceed 4x the highest swept frequency (got {fs:g} Hz)")
    # whole number of cycles per period: the periodic sweep is continuous in value
    cycles = math.ceil(0.5 * (fa + fb) * Tp)
    fb = 2.0 * cycles / Tp - fa
    T0, x0 = m.static_state(delta0)

    def chirp(t):
        tau = np.mod(t, Tp)
        return T0 + Ta * np.sin(2 * math.pi * (fa * tau + 0.5 * (fb - fa) * tau * tau / Tp))

    n_tot = (int(n_settle) + int(n_avg)) * N
    t = np.arange(n_tot + 1) * h
    if integ == "exact":
        y = _simulate_exact_samples(m, chirp(t), h, x0)
    else:
        ts, y = _simulate_reference(m, lambda s: float(chirp(s)), float(t[-1]), h, x0, rtol)
        if ts.size != t.size:
            y = np.interp(t, ts, y)
    x = chirp(t)
    sel = slice(int(n_settle) * N, n_tot)
    fb_bins, H, coh = h1_estimate(x[sel], y[sel], 1.0 / h, N)
    keep = (fb_bins >= f.min() - 3.0 / Tp) & (fb_bins <= f.max() + 3.0 / Tp) & (fb_bins > 0)
    fk = fb_bins[keep]
    Hk = H[keep]
    wk = 2 * math.pi * fk
    kk = 1.0 / Hk + wk * wk * m.j_out
    k = _interp_complex(fk, kk, f)
    Hf = _interp_complex(fk, Hk, f)
    return StiffnessResult("h1", f, k, np.abs(Hf) * Ta, np.interp(f, fk, coh[keep]), Ta, float(delta0), T0,
                           m.j_out, {"integrator": integ, "sweep_period_s": Tp, "sweep_f_start_hz": fa,
                                     "sweep_f_stop_hz": fb, "n_settle_periods": int(n_settle),
                                     "n_avg_periods": int(n_avg), "sample_rate_hz": 1.0 / h,
                                     "simulated_time_s": float(t[-1]), "bin_spacing_hz": 1.0 / Tp})


def _interp_complex(x: np.ndarray, y: np.ndarray, xi: np.ndarray) -> np.ndarray:
    if x.size < 2:
        raise ParameterError("too few frequency bins in the band: lengthen the sweep period")
    if x.size < 4:
        return np.interp(xi, x, y.real) + 1j * np.interp(xi, x, y.imag)
    return CubicSpline(x, y.real)(xi) + 1j * CubicSpline(x, y.imag)(xi)


def _sine_run_exact(model: ActuatorModel, w: float, T0: float, Ta: float, x0: np.ndarray, h: float,
                    n_steps: int) -> np.ndarray:
    """Exact response to ``T0 + Ta sin ωt`` sampled every ``h``: oscillator states appended to A."""
    A, B = model.system.linear_system(0.0, 1)
    n = A.shape[0]
    b = B[:, IN_TEXT]
    F = np.zeros((n + 3, n + 3))
    F[:n, :n] = A
    F[:n, n] = b * Ta      # sin state
    F[:n, n + 2] = b * T0  # constant state
    F[n, n + 1] = w        # d/dt sin = ω cos
    F[n + 1, n] = -w       # d/dt cos = -ω sin
    Phi = expm(F * h)
    z = np.zeros(n + 3)
    z[:n] = x0[:n]
    z[n + 1] = 1.0
    z[n + 2] = 1.0
    i_d = model.system.i_delta
    out = np.empty(n_steps + 1)
    out[0] = z[i_d]
    for k in range(n_steps):
        z = Phi @ z
        out[k + 1] = z[i_d]
    return out


def stepped_sine_stiffness(source, freqs_hz, torque_amplitude: float, delta0: float = 0.0, *,
                           n_cycles: int = 10, settle_time: float = 0.15, settle_cycles: int = 5,
                           samples_per_cycle: int = 64, integrator: str = "auto", rtol: float = 1e-6,
                           j_out: float = DEFAULT_J_OUT) -> StiffnessResult:
    """Stepped-sine FRF with least-squares first-harmonic estimation at each frequency.

    Args:
        n_cycles: whole cycles fitted; settle_time [s] / settle_cycles: settling before them
            (the longer of the two, rounded up to whole cycles); samples_per_cycle: output
            rate. Other arguments as :func:`h1_stiffness`.
    """
    m = _model(source, j_out)
    f = _check_freqs(freqs_hz)
    Ta = _check_amplitude(torque_amplitude)
    if int(n_cycles) < 1 or int(samples_per_cycle) < 8:
        raise ParameterError("n_cycles must be >= 1 and samples_per_cycle >= 8")
    integ = _integrator(m, integrator)
    T0, x0 = m.static_state(delta0)
    spc, nc = int(samples_per_cycle), int(n_cycles)
    k = np.empty(f.size, dtype=complex)
    amp = np.empty(f.size)
    share = np.empty(f.size)
    sim_time = 0.0
    for j, fj in enumerate(f):
        w = 2 * math.pi * fj
        n_settle = max(int(settle_cycles), math.ceil(settle_time * fj))
        h = 1.0 / (fj * spc)
        n_steps = (n_settle + nc) * spc
        t = np.arange(n_steps + 1) * h
        if integ == "exact":
            y = _sine_run_exact(m, w, T0, Ta, x0, h, n_steps)
        else:
            load = lambda s, w=w: T0 + Ta * math.sin(w * s)  # noqa: E731
            ts, y = _simulate_reference(m, load, float(t[-1]), h, x0, rtol)
            if ts.size != t.size:
                y = np.interp(t, ts, y)
        sim_time += float(t[-1])
        sel = slice(n_settle * spc, n_steps)  # whole cycles, endpoint excluded
        ts_, ys = t[sel], y[sel]
        xs = T0 + Ta * np.sin(w * ts_)
        tm = ts_ - ts_.mean()
        R = np.column_stack([np.sin(w * ts_), np.cos(w * ts_), np.ones_like(ts_), tm])
        cy, *_ = np.linalg.lstsq(R, ys, rcond=None)
        cx, *_ = np.linalg.lstsq(R, xs, rcond=None)
        Y = cy[1] - 1j * cy[0]   # a sin + b cos = Re((b - ia) e^{iωt})
        X = cx[1] - 1j * cx[0]
        H = Y / X
        k[j] = 1.0 / H + w * w * m.j_out
        amp[j] = abs(Y)
        ac = ys - R[:, 2:] @ cy[2:]
        share[j] = float((0.5 * abs(Y) ** 2) / max(np.mean(ac * ac), 1e-300))
    return StiffnessResult("stepped-sine", f, k, amp, np.minimum(share, 1.0), Ta, float(delta0), T0, m.j_out,
                           {"integrator": integ, "n_cycles": nc, "settle_time_s": float(settle_time),
                            "samples_per_cycle": spc, "simulated_time_s": sim_time})


# ------------------------------------------------------ describing function
def quasi_linear_stiffness(model: ActuatorModel, omega: float, amplitude: float, preload: float = 0.0,
                           lugre: Callable[[float, float], complex] | None = None,
                           n_iter: int = 20) -> tuple[complex, float, float]:
    """DF stiffness ``k(ω; A)`` [N·m/rad] at shaft amplitude ``A`` [rad] -> ``(k, N, B)``.

    ``preload`` is the mean dead-zone *output* [rad] that the constant preload torque holds
    (``dz(s0)`` of the static preload angle); the mean dead-zone argument ``B`` under the
    oscillation follows from the DC balance (:func:`~flutter_env.analysis.describing.freeplay_bias`),
    and ``N = N(A, B)``. ``lugre(A, ω)`` returns the friction DF (used when the friction sheet
    is on). For the relative freeplay model the DF argument's amplitude ``|ŝ/δ̂| A`` is iterated
    to a fixed point.
    """
    from flutter_env.analysis.describing import freeplay_bias, freeplay_df

    e = model.e
    N, B = 1.0, 0.0
    if e > 0:
        relative = model.params.screw.freeplay_model == "relative"
        A_s = amplitude
        for _ in range(n_iter if relative else 1):
            B = freeplay_bias(A_s, e, preload)
            N_new = float(freeplay_df(A_s, e, B))
            done = abs(N_new - N) < 1e-12
            N = N_new
            if not relative or done:
                break
            X = model.response(np.array([omega]), N, plain=True)[0]
            A_s = max(abs(model.system.switch_row @ X) / abs(X[model.system.i_delta]) * amplitude, 1e-300)
    k = complex(model.stiffness(float(omega), N, plain=True))
    if lugre is not None and model.friction_on:
        k += complex(lugre(amplitude, omega))
    return k, N, B


def df_stiffness(source, freqs_hz, torque_amplitude: float | None = None, delta0: float = 0.0, *,
                 amplitude: float | None = None, lugre_steps: int = 1024,
                 j_out: float = DEFAULT_J_OUT) -> StiffnessResult:
    """Describing-function dynamic stiffness of the quasi-linear actuator.

    Exactly one of ``torque_amplitude`` (load ``T_a`` [N·m]: the shaft amplitude is solved by
    harmonic balance at each frequency) and ``amplitude`` (shaft amplitude ``A`` [rad]
    imposed) must be given. ``delta0`` is the mean preload deflection [rad].
    """
    from flutter_env.analysis.describing import lugre_df

    m = _model(source, j_out)
    f = _check_freqs(freqs_hz)
    if (torque_amplitude is None) == (amplitude is None):
        raise ParameterError("give exactly one of the load torque amplitude and the shaft angle amplitude")
    T0, _ = m.static_state(delta0)
    s0 = m.switch_bias(delta0)
    preload = math.copysign(max(abs(s0) - m.e, 0.0), s0)
    fr = m.params.friction

    def lugre(A, w):
        return complex(lugre_df(fr, float(A), float(w), steps_per_period=lugre_steps))

    k = np.empty(f.size, dtype=complex)
    amp = np.empty(f.size)
    Ns = np.empty(f.size)
    Bs = np.empty(f.size)
    for j, fj in enumerate(f):
        w = 2 * math.pi * fj
        if amplitude is not None:
            A = check_positive("amplitude", amplitude)
        else:
            A = _harmonic_balance(m, w, _check_amplitude(torque_amplitude), preload, fr, lugre_steps)
        k[j], Ns[j], Bs[j] = quasi_linear_stiffness(m, w, A, preload, lugre)
        amp[j] = A
    return StiffnessResult("df", f, k, amp, None, torque_amplitude, float(delta0), T0, m.j_out,
                           {"freeplay_gain": Ns.tolist(), "dead_zone_mean_deg": np.degrees(Bs).tolist()})


def _harmonic_balance(m: ActuatorModel, w: float, Ta: float, preload: float, fr, lugre_steps: int) -> float:
    """Smallest shaft amplitude ``A`` with ``A |k(ω; A) - ω² J| = T_a`` [rad]."""
    from flutter_env.analysis.describing import lugre_df

    J = m.j_out
    k_lin = complex(m.stiffness(w, 1.0, plain=True))
    if m.is_linear:
        return Ta / abs(k_lin - w * w * J)
    A_lin = Ta / max(abs(k_lin - w * w * J), 1e-300)
    A_free = Ta / (w * w * J)
    grid = np.geomspace(min(A_lin, A_free) * 1e-3, max(A_lin, A_free) * 10.0, 80)
    nf = None
    if m.friction_on:
        nf = lugre_df(fr, grid, w, steps_per_period=max(256, lugre_steps // 2))

    def resid(A, Nf=None):
        k, _, _ = quasi_linear_stiffness(m, w, A, preload, None)
        if m.friction_on:
            k += Nf if Nf is not None else complex(lugre_df(fr, float(A), w, steps_per_period=lugre_steps))
        return A * abs(k - w * w * J) - Ta

    r = np.array([resid(a, None if nf is None else nf[i]) for i, a in enumerate(grid)])
    A = first_upcrossing(resid, grid, r, xtol=1e-14, rtol=1e-10)
    if A is None:
        raise ParameterError(f"no harmonic-balance amplitude found at {w / (2 * math.pi):.4g} Hz "
                             "(check --amplitude)")
    return A


def dynamic_stiffness(source, method: str, freqs_hz, torque_amplitude: float | None = None,
                      delta0: float = 0.0, **kwargs) -> StiffnessResult:
    """Dispatch by ``method`` to the exact, H1, stepped-sine or describing-function estimate."""
    if method == "exact":
        return exact_stiffness(source, freqs_hz, torque_amplitude, **kwargs)
    if method == "h1":
        return h1_stiffness(source, freqs_hz, torque_amplitude, delta0, **kwargs)
    if method == "stepped-sine":
        return stepped_sine_stiffness(source, freqs_hz, torque_amplitude, delta0, **kwargs)
    if method == "df":
        return df_stiffness(source, freqs_hz, torque_amplitude, delta0, **kwargs)
    raise ParameterError(f"--method must be one of {METHODS} (got {method!r})")
