"""Describing functions: the closed-form freeplay DF against numerically computed first
harmonics, and the numerical LuGre DF against its limits and an independent integration."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flutter_env.analysis.describing import (
    coulomb_df,
    first_harmonic,
    freeplay_bias,
    freeplay_df,
    freeplay_df_numeric,
    freeplay_mean,
    lugre_df,
)
from flutter_env.errors import ParameterError
from flutter_env.model.friction import LuGreParams, friction_torque

E = math.radians(0.2)


@pytest.mark.parametrize("a_over_e", [1.0, 1.01, 1.3, 2.0, 5.0, 40.0])
def test_freeplay_df_matches_numeric_first_harmonic(a_over_e):
    A = a_over_e * E
    assert float(freeplay_df(A, E)) == pytest.approx(freeplay_df_numeric(A, E).real, abs=1e-7)
    assert abs(freeplay_df_numeric(A, E).imag) < 1e-12  # symmetric, memoryless: no phase


def test_freeplay_df_textbook_form_and_limits():
    r = np.array([1.2, 2.0, 10.0])
    u = 1.0 / r
    textbook = 1 - (2 / math.pi) * (np.arcsin(u) + u * np.sqrt(1 - u * u))
    assert np.allclose(freeplay_df(r * E, E), textbook, rtol=0, atol=1e-14)
    assert float(freeplay_df(0.5 * E, E)) == 0.0  # inside the gap: no contact
    assert float(freeplay_df(1e4 * E, E)) == pytest.approx(1.0, abs=2e-4)
    assert float(freeplay_df(0.3, 0.0)) == 1.0
    assert np.all(np.diff(freeplay_df(np.linspace(1, 20, 50) * E, E)) > 0)  # stiffens with amplitude
    with pytest.raises(ParameterError):
        freeplay_df(-1.0, E)


@pytest.mark.parametrize(("A", "B"), [(2.0, 0.5), (1.0, 1.0), (0.5, 1.5), (3.0, -0.7), (0.15, 0.1)])
def test_biased_freeplay_df_and_mean_match_numeric(A, B):
    A, B = A * E, B * E
    assert float(freeplay_df(A, E, B)) == pytest.approx(freeplay_df_numeric(A, E, B).real, abs=1e-7)
    phi = 2 * math.pi * np.arange(1 << 15) / (1 << 15)
    x = B + A * np.cos(phi)
    dz = np.sign(x) * np.maximum(np.abs(x) - E, 0.0)
    assert float(freeplay_mean(A, E, B)) == pytest.approx(dz.mean(), abs=1e-6 * E)
    if abs(B) + A > E:  # the DC balance determines the bias whenever the motion touches the contact
        assert freeplay_bias(A, E, float(freeplay_mean(A, E, B))) == pytest.approx(B, abs=1e-9 * E)


def test_first_harmonic_convention():
    t = np.arange(64) / 64
    c = first_harmonic(3.0 * np.cos(2 * math.pi * t - 0.4) + 0.7 + np.cos(6 * math.pi * t))
    assert c == pytest.approx(3.0 * np.exp(-0.4j), abs=1e-12)


def test_lugre_presliding_limit_is_bristle_spring_and_damper():
    p = LuGreParams()
    w = 2 * math.pi * 60.0
    N = complex(lugre_df(p, 1e-7, w))
    assert N.real == pytest.approx(p.sigma0, rel=1e-3)
    assert N.imag == pytest.approx(w * (p.sigma1 + p.sigma2), rel=1e-3)


def test_lugre_coulomb_limit():
    """Stiff bristles, no damping, F_s = F_c: the Coulomb DF i·4F_c/(πA). The residual real part
    comes from the pre-sliding transition after each reversal and shrinks like σ0^(-1/2)."""
    p = replace(LuGreParams(), sigma0=1e6, sigma1=1e-9, sigma2=1e-9, Fs=1.2565)
    A = np.radians([0.5, 1.0, 2.0])
    w = 2 * math.pi * 60.0
    N = lugre_df(p, A, w, steps_per_period=8192)
    ref = coulomb_df(A, p.Fc)
    assert np.allclose(N.imag, ref.imag, rtol=5e-3)
    assert np.all(np.abs(N.real) < 0.02 * np.abs(ref))
    N10 = lugre_df(replace(p, sigma0=1e7), A, w, steps_per_period=8192)
    assert np.allclose(N.real / N10.real, math.sqrt(10.0), rtol=0.1)


def test_lugre_df_matches_independent_time_integration():
    """Radau integration of Eq. 13 over many periods, first harmonic of the last one."""
    p = LuGreParams()
    A, w = math.radians(0.8), 2 * math.pi * 55.0
    T = 2 * math.pi / w

    def rhs(t, z):
        v = -A * w * math.sin(w * t)
        g = p.Fc + (p.Fs - p.Fc) * math.exp(-((v / p.Vs) ** 2))
        return [v - p.sigma0 * abs(v) * z[0] / g]

    n = 512
    t_eval = 7 * T + T * np.arange(n) / n
    sol = solve_ivp(rhs, (0.0, 8 * T), [0.0], method="Radau", rtol=1e-10, atol=1e-14, t_eval=t_eval,
                    max_step=T / 400)
    v = -A * w * np.sin(w * t_eval)
    tf = np.array([friction_torque(p, z, vi) for z, vi in zip(sol.y[0], v, strict=True)])
    ref = first_harmonic(tf) * np.exp(-1j * w * 7 * T) / A
    N = complex(lugre_df(p, A, w, steps_per_period=4096))
    assert abs(N - ref) < 2e-3 * abs(ref)
    assert abs(complex(lugre_df(p, A, w, steps_per_period=1024)) - N) < 2e-3 * abs(N)  # step converged


def _dissipation_per_cycle(p: LuGreParams, amplitude: float, omega: float) -> float:
    """Energy the sheet takes per cycle of δ = A cos ωt [J]: π A² Im N_f."""
    return math.pi * amplitude ** 2 * complex(lugre_df(p, amplitude, omega)).imag


def test_stuck_sheet_outdissipates_any_slipping_one_with_table3_values():
    """Row P7's mechanism (docs/model.md): with Table 3's σ0, σ1, at the flutter frequency and a 1°
    cycle, the dissipation rises with F_c up to the stuck limit π (σ1 + σ2) ω A² (no interior
    optimum); with σ1 ×0.1 (π σ1 ω/σ0 < 1) it peaks at an interior F_c, as a friction damper does."""
    p, w, A = LuGreParams(), 2 * math.pi * 55.1, math.radians(1.0)
    factors = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0)
    w_printed = [_dissipation_per_cycle(replace(p, Fc=f * p.Fc), A, w) for f in factors]
    assert all(b > a for a, b in zip(w_printed, w_printed[1:], strict=False)), w_printed
    stuck = math.pi * (p.sigma1 + p.sigma2) * w * A ** 2
    assert w_printed[-1] == pytest.approx(stuck, rel=0.03)
    assert stuck > 9 * p.sigma0 * A ** 2  # a slipping Jenkins element dissipates at most σ0 A²
    light = replace(p, sigma1=0.1 * p.sigma1)
    w_light = [_dissipation_per_cycle(replace(light, Fc=f * p.Fc), A, w) for f in factors]
    peak = int(np.argmax(w_light))
    assert 0 < peak < len(factors) - 1, w_light
