"""Actuator dynamic stiffness: the three estimators against the exact transfer function of
the linear actuator (1 % / 1 deg over 40–120 Hz), H1 on a known filter, the preload, the
describing-function model against time simulations of the nonlinear actuator, and the CLI."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import freqz, lfilter

from flutter_env.analysis.dynamic_stiffness import (
    ActuatorModel,
    df_stiffness,
    exact_stiffness,
    frequency_grid,
    h1_estimate,
    h1_stiffness,
    stepped_sine_stiffness,
)
from flutter_env.analysis.flutter_eig import linear_params
from flutter_env.cli import main
from flutter_env.errors import ParameterError

FREQS = frequency_grid(40.0, 120.0, 82)


@pytest.fixture(scope="module")
def lin_act(params):
    return ActuatorModel(linear_params(params))


@pytest.fixture(scope="module")
def lin_exact(lin_act):
    return exact_stiffness(lin_act, FREQS, 10.0)


@pytest.fixture(scope="module")
def freeplay_params(params):
    return replace(params, friction=replace(params.friction, enabled=False))


def test_h1_recovers_a_known_linear_filter():
    """Periodic multisine-like chirp through a known IIR filter: H1 equals freqz at the bins."""
    fs, n = 1000.0, 1000
    t = np.arange(4 * n) / fs
    x = np.sin(2 * math.pi * (20 * np.mod(t, 1.0) + 0.5 * 200 * np.mod(t, 1.0) ** 2))
    b, a = [0.05, 0.1, 0.05], [1.0, -1.2, 0.5]
    y = lfilter(b, a, x)
    f, H, coh = h1_estimate(x[n:], y[n:], fs, n)  # first period discarded (transient)
    band = (f >= 30) & (f <= 200)
    _, Hx = freqz(b, a, worN=f[band], fs=fs)
    assert np.max(np.abs(H[band] / Hx - 1)) < 1e-6
    assert np.min(coh[band]) > 1 - 1e-9


def test_exact_stiffness_does_not_depend_on_the_shaft_inertia(params):
    k1 = exact_stiffness(ActuatorModel(linear_params(params), 1e-4), FREQS).stiffness
    k2 = exact_stiffness(ActuatorModel(linear_params(params), 3e-3), FREQS).stiffness
    assert np.max(np.abs(k2 / k1 - 1)) < 1e-8
    kc_l2 = params.screw.kc * params.screw.Lbc ** 2
    assert 0.9 * kc_l2 < np.min(np.abs(k1)) and np.max(np.abs(k1)) < 1.1 * kc_l2  # fork contact dominates


@pytest.mark.parametrize("method", ["h1", "stepped-sine", "df"])
def test_three_methods_agree_with_exact_transfer_function(lin_act, lin_exact, method):
    """Acceptance: 1 % in magnitude and 1 deg in phase over 40–120 Hz (82 points)."""
    if method == "h1":
        r = h1_stiffness(lin_act, FREQS, 10.0)
        assert r.info["integrator"] == "exact" and np.min(r.coherence) > 0.9999
    elif method == "stepped-sine":
        r = stepped_sine_stiffness(lin_act, FREQS, 10.0)
    else:
        r = df_stiffness(lin_act, FREQS, 10.0)
    err = r.errors_against(lin_exact)
    assert err["max_magnitude_error_pct"] < 1.0 and err["max_phase_error_deg"] < 1.0
    # measured: h1 0.046 % / 2e-4 deg (first-order hold of the sampled sweep), stepped sine
    # 2e-6 % / 7e-6 deg, df exact
    assert err["max_magnitude_error_pct"] < 0.1 and err["max_phase_error_deg"] < 0.01
    assert np.allclose(r.response_amplitude, lin_exact.response_amplitude, rtol=1e-2)


def test_reference_integrator_h1_and_stepped_sine_on_linear_actuator(lin_act, lin_exact):
    """The simulate_reference path (used for the nonlinear actuator) on short runs."""
    r = h1_stiffness(lin_act, FREQS, 10.0, period=0.25, n_avg=2, integrator="reference")
    err = r.errors_against(lin_exact)
    assert err["max_magnitude_error_pct"] < 0.1 and err["max_phase_error_deg"] < 0.05
    f3 = np.array([40.0, 120.0])
    r = stepped_sine_stiffness(lin_act, f3, 10.0, n_cycles=6, integrator="reference")
    err = r.errors_against(exact_stiffness(lin_act, f3))
    assert err["max_magnitude_error_pct"] < 0.01 and err["max_phase_error_deg"] < 0.01


def test_static_preload_state(freeplay_params):
    m = ActuatorModel(freeplay_params)
    sc = freeplay_params.screw
    d0 = math.radians(1.0)
    T0, x0 = m.static_state(d0)
    assert T0 == pytest.approx(sc.kc * sc.Lbc**2 * math.tan(d0 - sc.freeplay), rel=1e-6)
    assert x0[m.system.i_delta] == pytest.approx(d0)
    assert abs(x0[m.system.idx["ys"]]) < 1e-12  # the loop holds the fork at zero
    assert m.static_state(0.5 * sc.freeplay)[0] == pytest.approx(0.0, abs=1e-9)  # free inside the gap
    with pytest.raises(ParameterError):
        ActuatorModel(replace(freeplay_params, sensor=replace(freeplay_params.sensor, location="fin"))
                      ).static_state(d0)


def test_preloaded_freeplay_in_permanent_contact_is_linear(freeplay_params, params):
    """δ0 = 1 deg, e = 0.2 deg, small load: the shaft never leaves the contact (reference sim)."""
    m = ActuatorModel(freeplay_params)
    f = np.array([60.0])
    r = stepped_sine_stiffness(m, f, 5.0, math.radians(1.0), n_cycles=5)
    assert r.info["integrator"] == "reference"
    err = r.errors_against(exact_stiffness(ActuatorModel(linear_params(params)), f))
    assert err["max_magnitude_error_pct"] < 0.2 and err["max_phase_error_deg"] < 0.1
    df = df_stiffness(m, f, 5.0, math.radians(1.0))
    assert df.info["freeplay_gain"][0] == 1.0


def test_df_freeplay_trends_of_the_paper(freeplay_params):
    """Fig. 14a/16a: stiffness rises with δ0 and falls with e, the phase barely moves."""
    f = np.array([50.0, 100.0])
    base = ActuatorModel(freeplay_params)
    k = [df_stiffness(base, f, 20.0, math.radians(d)).magnitude for d in (0.0, 0.5, 1.0)]
    assert np.all(k[0] < k[1]) and np.all(k[1] < k[2])
    ks = [df_stiffness(ActuatorModel(replace(freeplay_params, screw=replace(freeplay_params.screw,
                                                                             freeplay_deg=e))),
                       f, 20.0).magnitude for e in (0.1, 0.2, 0.5)]
    assert np.all(ks[0] > ks[1]) and np.all(ks[1] > ks[2])
    lin = exact_stiffness(base, f)
    ph = df_stiffness(base, f, 20.0).phase_deg
    assert np.max(np.abs(ph - lin.phase_deg)) < 1e-9  # the freeplay DF is real


def test_df_matches_stepped_sine_on_the_nonlinear_actuator(freeplay_params):
    """Freeplay, shaft inertia of the fin (sinusoidal shaft motion): DF within 1 % / 0.5 deg of
    the reference simulation (measured 0.04 % / 0.16 deg at 50 Hz, A/e = 5.9, N = 0.785)."""
    m = ActuatorModel(freeplay_params, j_out=0.0105)
    f = np.array([50.0])
    ss = stepped_sine_stiffness(m, f, 10.0, n_cycles=6)
    df = df_stiffness(m, f, 10.0)
    err = df.errors_against(ss)
    assert err["max_magnitude_error_pct"] < 1.0 and err["max_phase_error_deg"] < 0.5
    assert df.response_amplitude[0] == pytest.approx(ss.response_amplitude[0], rel=0.01)
    assert 0.5 < df.info["freeplay_gain"][0] < 0.95  # well inside the nonlinear range


def test_df_with_friction_adds_damping(params):
    lin = exact_stiffness(ActuatorModel(linear_params(params)), np.array([60.0]))
    fr = df_stiffness(ActuatorModel(replace(params, screw=replace(params.screw, freeplay_deg=0.0))),
                      np.array([60.0]), 20.0)
    assert fr.phase_deg[0] > lin.phase_deg[0] + 5.0  # the sheet dissipates: phase lead of k


def test_bad_inputs_are_parameter_errors(params, lin_act):
    with pytest.raises(ParameterError):
        h1_stiffness(ActuatorModel(params), FREQS, 1.0, integrator="exact")  # nonlinear actuator
    with pytest.raises(ParameterError):
        df_stiffness(lin_act, FREQS)  # neither amplitude given
    with pytest.raises(ParameterError):
        frequency_grid(120.0, 40.0)


def test_cli_stiffness_json_and_plot(capsys, tmp_path):
    png = tmp_path / "bode.png"
    code = main(["stiffness", "--method", "stepped-sine", "--freeplay-deg", "0", "--friction", "none",
                 "--n-freq", "5", "--cycles", "4", "--plot", str(png), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["schema"] == "flutter_env.stiffness/1"
    assert len(data["magnitude_n_m_per_rad"]) == 5 and data["integrator"] == "exact"
    assert data["max_magnitude_error_pct_vs_linear"] < 0.01 and data["max_phase_error_deg_vs_linear"] < 0.01
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"


def test_cli_stiffness_errors_are_one_line(capsys):
    assert main(["stiffness", "--f-min", "100", "--f-max", "50"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("flutter-env: error: --f-max")
    assert main(["stiffness", "--amplitude", "-1"]) == 2
    assert "--amplitude" in capsys.readouterr().err


@pytest.mark.slow
def test_study_three_methods_reference_integrator_full_band(lin_act, lin_exact):
    """All three estimators through simulate_reference over the paper's 82 points."""
    for r in (h1_stiffness(lin_act, FREQS, 10.0, integrator="reference"),
              stepped_sine_stiffness(lin_act, FREQS, 10.0, integrator="reference")):
        err = r.errors_against(lin_exact)
        assert err["max_magnitude_error_pct"] < 0.1 and err["max_phase_error_deg"] < 0.05
