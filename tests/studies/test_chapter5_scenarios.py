"""The Chapter 5 scenarios on the MuJoCo rig through the modelled actuators (sections 5.3.2-5.3.4).

Section 3.3 (``preliminary``), section 4.2 (``delay-estimate``) and tests A, B
and C of section 5.3.  The properties the thesis leaves open are chosen in the
scenario files; the fast tests run shortened sweeps, the full-length
comparisons are ``slow``.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import scipy.linalg as sl
from scipy.optimize import least_squares

from vlab.rigs.configs import test_c as rig_test_c
from vlab.scenarios import load_scenario
from vlab.scenarios.build import build_experiment


@functools.cache
def _run(name: str, *sets: str):
    exp = build_experiment(load_scenario(name, list(sets)))
    return exp.executive.run(exp.duration_s)


def _rms(res, i=0):
    """rms_crit (Eq. 5.10, own denominator) of actuator ``i``, percent."""
    e = res.d_act[:, i] - res.d_des[:, i]
    return 100.0 * float(np.sqrt(np.mean(e**2) / np.mean(res.d_des[:, i] ** 2)))


def _chain_freqs_hz(masses_kg, springs_N_m):
    """Undamped frequencies of a fixed-fixed (or fixed-free) chain, Hz."""
    n = len(masses_kg)
    K = np.zeros((n, n))
    k = list(springs_N_m)
    for i in range(n):
        K[i, i] += k[i]
        if i + 1 < len(k):
            K[i, i] += k[i + 1]
        if i + 1 < n:
            K[i, i + 1] = K[i + 1, i] = -k[i + 1]
    return np.sqrt(sl.eigh(K, np.diag(masses_kg), eigvals_only=True)) / (2 * np.pi)


# ---------------------------------------------------------------- properties

def test_preliminary_emulated_system_has_the_section_3_3_frequencies():
    sc = load_scenario("preliminary")
    m1, k1 = sc.get("numerical.masses_kg")[0], sc.get("numerical.springs_N_mm")[0] * 1e3
    f = _chain_freqs_hz([m1, 45.0], [k1, 62.0e3])  # physical: 62 N/mm, 45 kg, free
    np.testing.assert_allclose(f, [3.3, 7.9], atol=0.05)


def test_test_c_coupling_and_least_squares_masses():
    """Test C: 1.02 kN/mm actuator to actuator; numerical masses are the LSQ optimum."""
    cfg = rig_test_c()
    k2, k3 = (s.stiffness_N_m for s in cfg.springs)
    assert k2 * k3 / (k2 + k3) == pytest.approx(1.02e6, rel=0.01)
    carriage = cfg.carriages[0].mass_kg
    sc = load_scenario("test-c")
    m1, m3 = sc.get("numerical.masses_kg")
    k1, _, k4 = (1e3 * k for k in sc.get("numerical.springs_N_mm"))
    target = np.array([10.3, 19.5, 27.2])
    fit = least_squares(
        lambda p: _chain_freqs_hz([p[0], carriage, p[1]], [k1, k2, k3, k4]) - target,
        [100.0, 100.0], bounds=([1.0, 1.0], [1e4, 1e4]))
    np.testing.assert_allclose([m1, m3], fit.x, rtol=0.01)
    f = _chain_freqs_hz([m1, carriage, m3], [k1, k2, k3, k4])
    # the documented residual: no chain with these springs and a rig carriage matches
    np.testing.assert_allclose(f - target, [-1.33, -2.31, 7.47], atol=0.05)


# ---------------------------------------------------------------- stability verdicts

@pytest.mark.parametrize(("name", "sets"), [
    ("test-a", ("duration_s=20",)),
    ("test-b", ("duration_s=10",)),
    ("test-c", ("duration_s=3",)),
])
def test_every_test_is_unstable_without_compensation(name, sets):
    res = _run(name, *sets, "compensation.predictor=none")
    assert res.status == "aborted"
    assert any(w in res.abort_reason for w in ("force", "velocity", "stroke", "instab"))


@pytest.mark.parametrize(("name", "sets"), [
    ("test-a", ("duration_s=10",)),
    ("test-b", ("duration_s=10",)),
    ("test-c", ("duration_s=3",)),
])
def test_every_test_is_stable_with_poly3_and_the_right_constant_delay(name, sets):
    res = _run(name, *sets)
    assert res.status == "completed"
    for i in range(res.d_des.shape[1]):
        assert _rms(res, i) < 8.0  # percent of the desired output


# ---------------------------------------------------------------- estimators

@pytest.mark.parametrize("estimator", ["modified-darby", "darby"])
def test_adaptive_estimators_beat_the_constant_estimate_in_test_a(estimator):
    const = _run("test-a", "duration_s=10")
    res = _run("test-a", "duration_s=10", f"compensation.estimator={estimator}")
    assert res.status == "completed"
    assert _rms(res) < 0.5 * _rms(const)


# ---------------------------------------------------------------- delay estimate (4.2)

def test_delay_estimate_sensitivity_section_4_2():
    """4.7 ms tracks; a too-short estimate degrades; a much too short one goes unstable.

    The short estimate is 3.0 ms: over the first 10 s of the sweep (0-2.5 Hz) it stays
    stable.  Over the full 40 s sweep it goes unstable at the second mode, as in the
    reference (the edge is 3.15 ms, docs/actuator-calibration.md).  2.0 ms, used here
    before the bearing recalibration, now sets off the lightly damped second mode by
    itself and trips the velocity interlock at 9.98 s.
    """
    good = _run("delay-estimate", "duration_s=10", "compensation.delay_ms=4.7")
    short = _run("delay-estimate", "duration_s=10", "compensation.delay_ms=3.0")
    none = _run("delay-estimate", "duration_s=10", "compensation.delay_ms=0.0")
    assert good.status == "completed" and short.status == "completed"
    assert _rms(short) > 2.0 * _rms(good)
    assert none.status == "aborted"


# ---------------------------------------------------------------- full length (slow)

@pytest.mark.slow
def test_preliminary_full_sweep_poly3_at_5_3_ms_tracks_the_desired_output():
    res = _run("preliminary")
    assert res.status == "completed"
    assert _rms(res) < 3.0
    assert _run("preliminary", "compensation.predictor=none").status == "aborted"


@pytest.mark.slow
@pytest.mark.parametrize("estimator", ["modified-darby", "darby", "zero-crossing"])
def test_adaptive_estimators_in_test_b_track_the_second_resonance_into_the_interlock(estimator):
    """With test B's gains (a fifth of test A's, below the gap harmonics) and one amplitude
    factor per side of the compression-only gapped spring (scenario file).  Since the
    mass-scaled bearings (docs/actuator-calibration.md) the second resonance's *desired*
    motion is faster than the 1.67 m/s velocity interlock: the adaptive schemes follow it
    and trip at 25 s, while the constant 5 ms estimate lags it and stays just below."""
    const = _run("test-b")
    res = _run("test-b", f"compensation.estimator={estimator}")
    assert const.status == "completed"
    assert res.status == "aborted" and "velocity" in res.abort_reason
    assert 24.5 < res.abort_time_s < 25.5
    t, d_des = res.time_s, res.d_des[:, 0]
    assert np.max(np.abs(np.gradient(d_des, t))) > 1.67  # the demand itself, not a divergence


@pytest.mark.slow
@pytest.mark.parametrize("estimator,ratio", [("darby", 0.95), ("zero-crossing", 0.95),
                                             ("modified-darby", 1.05)])
def test_adaptive_estimators_against_the_constant_estimate_in_test_b(estimator, ratio):
    """The same runs with the velocity interlock at 2 m/s: Darby and zero-crossing beat the
    constant 5 ms by more than 5 % (1.44 and 1.53 % against 1.81 %); modified Darby, which
    beat it before the bearing recalibration, is now level with it (1.82 %)."""
    const = _run("test-b", "interlock.velocity_m_s=2.0")
    res = _run("test-b", f"compensation.estimator={estimator}", "interlock.velocity_m_s=2.0")
    assert res.status == "completed" and _rms(res) < ratio * _rms(const)
    if estimator == "modified-darby":
        assert _rms(res) > 0.95 * _rms(const)


@pytest.mark.slow
def test_test_a_gains_are_too_high_for_test_b():
    """Section 5.3.3: the Darby gains "can not be set as high as they were for test A"."""
    res = _run("test-b", "compensation.estimator=modified-darby", "compensation.darby_gain=0.5",
               "compensation.darby_cp_s_per_m=0.5")
    assert res.status == "aborted" or _rms(res) > _rms(_run("test-b"))


@pytest.mark.slow
@pytest.mark.xfail(reason="vlab: adaptive updates in test C are worse than the constant "
                          "9 ms estimate (docs/scenarios.md)", strict=True)
def test_modified_darby_gives_the_lowest_error_in_test_c():
    errs = {}
    for est in ("constant", "modified-darby", "darby", "zero-crossing"):
        res = _run("test-c", "duration_s=10", f"compensation.estimator={est}")
        errs[est] = np.inf if res.status != "completed" else max(_rms(res, 0), _rms(res, 1))
    assert min(errs, key=errs.get) == "modified-darby"
