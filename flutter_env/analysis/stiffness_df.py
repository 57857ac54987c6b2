"""Dynamic stiffness of the describing-function quasi-linear actuator (paper Section 4.1.1).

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
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from flutter_env.analysis.actuator_model import (
    DEFAULT_J_OUT,
    ActuatorModel,
    StiffnessResult,
    actuator_model_of,
    check_frequencies,
    check_load_amplitude,
)
from flutter_env.analysis.numerics import first_upcrossing
from flutter_env.errors import ParameterError, check_positive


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

    m = actuator_model_of(source, j_out)
    f = check_frequencies(freqs_hz)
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
            A = _harmonic_balance(m, w, check_load_amplitude(torque_amplitude), preload, fr, lugre_steps)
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


