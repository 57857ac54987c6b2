"""Position-loop quality of the actuator at zero flight speed (used to design the PID).

Linear model (e = 0, no friction) at V = 0: command-to-fin-angle bandwidth, step
overshoot, and the eigenvalues (stability, lowest damping ratio below 200 Hz).
"""

from __future__ import annotations

import math

import numpy as np

from flutter_env.model.assembly import IN_CMD, FinActuatorSystem


def command_response(system: FinActuatorSystem, freqs_hz: np.ndarray, V: float = 0.0) -> np.ndarray:
    """Complex frequency response δ/δ_cmd of the linear model at ``freqs_hz``."""
    A, B = system.linear_system(V, 1)
    b = B[:, IN_CMD]
    c = np.zeros(A.shape[0])
    c[system.i_delta] = 1.0
    eye = np.eye(A.shape[0])
    return np.array([c @ np.linalg.solve(2j * math.pi * f * eye - A, b) for f in freqs_hz])


def step_response(system: FinActuatorSystem, duration: float = 0.3, dt: float = 2e-4,
                  V: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Unit command step response of the linear model (exact zero-order-hold propagation)."""
    from flutter_env.sim.matrices import hold_maps

    A, B = system.linear_system(V, 1)
    Phi, Gamma, _ = hold_maps(A, B[:, [IN_CMD]], dt)
    x = np.zeros(A.shape[0])
    t = np.arange(1, int(round(duration / dt)) + 1) * dt
    y = np.empty(t.size)
    for k in range(t.size):
        x = Phi @ x + Gamma[:, 0]
        y[k] = x[system.i_delta]
    return t, y


def loop_metrics(system: FinActuatorSystem) -> dict:
    """Bandwidth [Hz], overshoot [-], lowest damping ratio < 200 Hz, max Re(eig) [1/s], peak [dB]."""
    A, _ = system.linear_system(0.0, 1)
    lam = np.linalg.eigvals(A)
    osc = lam[(np.abs(lam.imag) > 1.0) & (np.abs(lam) < 2 * math.pi * 200.0)]
    zmin = float(np.min(-osc.real / np.abs(osc))) if osc.size else 1.0
    f = np.geomspace(0.5, 200.0, 400)
    mag = np.abs(command_response(system, f))
    mag = mag / mag[0]
    below = np.nonzero(mag < 1 / math.sqrt(2))[0]
    _, y = step_response(system)
    return {"bandwidth_hz": float(f[below[0]]) if below.size else float("inf"),
            "overshoot": float(y.max() - 1.0), "min_zeta": zmin, "max_real": float(lam.real.max()),
            "peak_db": float(20 * np.log10(mag.max()))}


def freeplay_robustness(system: FinActuatorSystem, n_points: int = 12, V: float = 0.0) -> float:
    """Largest real part [1/s] of the oscillatory eigenvalues over softened contacts.

    The describing function of a freeplay of half-width e on the fork contact is a
    contact stiffness ``N(A) k_c`` with ``0 < N <= 1``. If the linear loop is stable for
    every N (checked on a geometric grid from 0.01 to 1, contact damping scaled
    alike) at speed ``V``, the freeplay cannot sustain a servo limit cycle there.
    """
    from dataclasses import replace

    p = system.params
    worst = -math.inf
    for N in np.geomspace(0.01, 1.0, n_points):
        sc = replace(p.screw, kc=p.screw.kc * N, cc=p.screw.cc * N, freeplay_deg=0.0)
        s = FinActuatorSystem(replace(p, screw=sc), fin=system.fin, aero=system.aero)
        A, _ = s.linear_system(V, 1)
        lam = np.linalg.eigvals(A)
        osc = lam[np.abs(lam.imag) > 1.0]
        if osc.size:
            worst = max(worst, float(osc.real.max()))
    return worst
