"""Main step / sub-step interplay of the command (section 5.2.1, vlab/studies/interplay.py)."""

import numpy as np
import pytest

from vlab.core.errors import ScenarioError
from vlab.studies.interplay import command_errors, slope_jump_theory


def test_interpolation_error_grows_as_omega_T_to_the_fourth():
    # cubic Lagrange remainder: doubling T (or f) multiplies the error by 16
    a = command_errors(5.0, 0.005, 0.0002)
    b = command_errors(5.0, 0.010, 0.0002)
    c = command_errors(10.0, 0.005, 0.0002)
    assert b.interpolation_error / a.interpolation_error == pytest.approx(16, rel=0.05)
    assert c.interpolation_error / a.interpolation_error == pytest.approx(16, rel=0.05)
    # rms of the remainder (wT)^4 x(x-1)(x-2)(x-3)/24 over the middle interval x in [2, 3]
    x = np.linspace(2, 3, 2001)
    rem = np.sqrt(np.mean((x * (x - 1) * (x - 2) * (x - 3) / 24) ** 2))
    assert a.interpolation_error == pytest.approx(a.omega_T**4 * rem / np.sqrt(2), rel=0.05)


def test_error_at_the_substeps_does_not_depend_on_the_substep():
    fine = command_errors(5.0, 0.010, 0.0001, 0.005)
    coarse = command_errors(5.0, 0.010, 0.0005, 0.005)
    assert coarse.substep_error == pytest.approx(fine.substep_error, rel=0.02)
    assert coarse.interpolation_error == pytest.approx(fine.interpolation_error, rel=0.02)


def test_velocity_jump_at_main_points_and_acceleration_spike():
    # the sliding cubic is only C0: slope jump (wT)^3 / 3 of wA, spike (wT)^2 (T/t) / 3
    for T in (0.005, 0.010):
        r = command_errors(5.0, T, 0.0001)
        assert r.slope_jump == pytest.approx(slope_jump_theory(5.0, T), rel=0.06)
        assert r.accel_spike == pytest.approx(r.omega_T**2 * (T / 1e-4) / 3, rel=0.06)
    # halving the sub-step (same T) sharpens the spike about twice, the jump stays
    a = command_errors(5.0, 0.010, 0.0002)
    b = command_errors(5.0, 0.010, 0.0001)
    assert b.accel_spike / a.accel_spike == pytest.approx(2.0, rel=0.06)
    assert b.slope_jump == pytest.approx(a.slope_jump, rel=0.05)


def test_main_step_extrapolation_dominates_with_a_delay():
    # T = 5 ms, delta = 5 ms (r = 1): Eq. (5.1) remainder 1 x (wT)^4 (peak) against
    # the interpolation's 0.023 x (wT)^4: the sub-step error is the main-step error
    r = command_errors(5.0, 0.005, 0.0002, 0.005)
    assert r.main_error > 20 * r.interpolation_error
    assert r.substep_error == pytest.approx(r.main_error, rel=0.1)
    assert r.main_error == pytest.approx(r.omega_T**4 / np.sqrt(2), rel=0.05)
    # ordering in the delay: r (r+1)(r+2)(r+3)
    e = [command_errors(5.0, 0.005, 0.0002, d).substep_error for d in (0.0, 0.0025, 0.005, 0.01)]
    assert e[0] < e[1] < e[2] < e[3]


def test_late_results_add_extrapolation_error():
    # results arriving 10 sub-steps late: the generator extrapolates (section 6.2.4)
    r = [command_errors(5.0, 0.005, 0.0002, 0.005, latency_substeps=n) for n in (0, 10, 20)]
    assert r[0].substep_error < r[1].substep_error < r[2].substep_error
    assert r[1].substep_error > 1.05 * r[0].substep_error
    # the transition from extrapolated to interpolated sub-steps kinks the command more
    assert r[0].accel_spike < r[1].accel_spike


def test_bad_steps_rejected():
    with pytest.raises(ScenarioError, match="main_step_s"):
        command_errors(5.0, 0.0025, 0.0002)
    with pytest.raises(ScenarioError, match="latency_substeps"):
        command_errors(5.0, 0.005, 0.0002, latency_substeps=25)
