"""Linear flutter with the friction sheet stuck (``flutter_eig(..., friction="stick")``).

In stick ż = δ̇, so the bristles are a spring σ0 and a damper σ1 + σ2 on the shaft. The
linearisation must have no spurious zero mode (carrying z as a state adds the conserved z − δ,
whose rounding read as a 0 Hz instability at 365 m/s on v1), must reduce to the frictionless
model as the bristles vanish, and must predict where a release with a sheet too strong to slip
starts to grow.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from flutter_env.analysis.flutter_eig import flutter_eig, linear_params, state_matrix
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.model.parameters import SystemParams
from flutter_env.sim.release import ReleaseCase, run_release


@pytest.fixture(scope="module")
def stick_point():
    lin = FinActuatorSystem(linear_params(SystemParams()))
    return lin, flutter_eig(lin, friction="stick"), flutter_eig(lin)


def test_stick_is_an_oscillatory_flutter_above_the_frictionless_one(stick_point):
    lin, stick, free = stick_point
    assert state_matrix(lin, 0.0, "stick").shape == state_matrix(lin, 0.0).shape
    assert stick.growth_at_zero_speed < 0
    assert stick.frequency_hz > 40.0  # the shaft-bending flutter mode, not a 0 Hz artefact
    # the bristle damper σ1 = 2.5 N·m·s/rad is ~30 % of the shaft mode's critical damping
    assert stick.speed > free.speed + 50.0


def test_vanishing_bristles_give_the_frictionless_flutter(stick_point):
    lin, _, free = stick_point
    p = lin.params
    tiny = replace(p, friction=replace(p.friction, sigma0=1e-6, sigma1=1e-9, sigma2=1e-9))
    fp = flutter_eig(FinActuatorSystem(tiny), friction="stick")
    assert fp.speed == pytest.approx(free.speed, abs=0.05)
    assert fp.frequency_hz == pytest.approx(free.frequency_hz, abs=1e-3)


def test_a_sheet_too_strong_to_slip_grows_where_the_stick_model_does(stick_point):
    """F_c, F_s ×30 (pre-sliding range ≥ 4°) and a 0.2° release, no freeplay: the sheet stays stuck."""
    lin, stick, _ = stick_point
    p = SystemParams()
    fr = p.friction
    stuck = replace(p, screw=replace(p.screw, freeplay_deg=0.0),
                    friction=replace(fr, enabled=True, Fc=30 * fr.Fc, Fs=30 * fr.Fs))
    below, _ = run_release(stuck, ReleaseCase(speed=0.97 * stick.speed, duration=2.0, delta0_deg=0.2))
    above, _ = run_release(stuck, ReleaseCase(speed=1.03 * stick.speed, duration=2.0, delta0_deg=0.2))
    assert below["classification"] == "converged"
    assert above["classification"] == "diverged"
