"""MCSmd outer-loop controller (section 5.2.4) on a first-order-plus-delay actuator and the rig."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from vlab.compensation import make_estimator
from vlab.compensation.mcsmd import MCSmdController, actuator_model, erzberger_gains
from vlab.core.errors import ScenarioError

SUB_S = 2e-4
LAG_S, DEAD_S = 3.4e-3, 1.4e-3  # 4.8 ms low-frequency delay, as the vlab actuator


def _actuator(ctrl, *, f_hz=2.0, amp_m=3e-3, duration_s=3.0, gain=1.0):
    """Closed loop with a first-order lag plus pure delay; returns (rms error %, K_R history)."""
    n = round(duration_s / SUB_S)
    dead = round(DEAD_S / SUB_S)
    e = np.exp(-SUB_S / LAG_S)
    t = np.arange(1, n + 1) * SUB_S
    des = amp_m * np.sin(2 * np.pi * f_hz * t)
    act = np.zeros(n)
    buf = np.zeros(dead + 1)
    kr = np.zeros(n)
    x = 0.0
    for k in range(n):
        c = des[k] if ctrl is None else ctrl.modify(t[k], des[k:k + 1], np.array([x]))[0]
        buf = np.roll(buf, 1)
        buf[0] = c
        x = e * x + (1 - e) * gain * buf[dead]  # exact first-order step, command held
        act[k] = x
        if ctrl is not None:
            kr[k] = ctrl.K_R[0]
    keep = t > 1.0
    err = np.sqrt(np.mean((act[keep] - des[keep]) ** 2) / np.mean(des[keep] ** 2))
    return 100 * err, kr


def test_erzberger_gains_make_the_actuator_model_follow_the_reference():
    tau_a, tau_m = 4.8e-3, 3.0e-3
    A, B = actuator_model(1, tau_a)
    Am, Bm = actuator_model(1, tau_m)
    K, KR = erzberger_gains(A, B, Am, Bm)
    assert K[0] == pytest.approx(1 - tau_a / tau_m)
    assert KR == pytest.approx(tau_a / tau_m)
    np.testing.assert_allclose(A + B @ K[None, :], Am, rtol=1e-12)
    w_m = 2 * 0.7 / tau_m  # second order, state [x, v / w_m]
    A2, B2 = actuator_model(2, tau_a, 0.7, scale_w=w_m)
    Am2, Bm2 = actuator_model(2, tau_m, 0.7)
    K2, KR2 = erzberger_gains(A2, B2, Am2, Bm2)
    np.testing.assert_allclose(A2 + B2 @ K2[None, :], Am2, atol=1e-9 * np.abs(Am2).max())
    np.testing.assert_allclose(B2[:, 0] * KR2, Bm2[:, 0], rtol=1e-12)


@pytest.mark.parametrize("order", [1, 2])
def test_mcsmd_removes_most_of_the_tracking_error_on_a_2hz_sine(order):
    base, _ = _actuator(None)
    assert base == pytest.approx(100 * 2 * np.sin(np.pi * 2.0 * 4.8e-3), rel=0.05)  # ~6 %
    ctrl = MCSmdController(1, actuator_s=4.8e-3, reference_s=4.8e-3, order=order, alpha=10.0)
    err, _ = _actuator(ctrl)
    assert err < base / 20
    assert ctrl.clipped_substeps == 0


def test_adaptation_corrects_an_amplitude_error_and_stays_bounded():
    """Actuator gain 0.9: K_R rises above its Erzberger value; alpha = 0 keeps it."""
    fixed = MCSmdController(1, actuator_s=4.8e-3, reference_s=4.8e-3, alpha=0.0)
    err0, kr0 = _actuator(fixed, gain=0.9, duration_s=4.0)
    np.testing.assert_array_equal(kr0, 1.0)
    assert np.all(fixed.gain_state[0] == fixed.K_E) and fixed.K_E[0, 0] == 0.0
    ctrl = MCSmdController(1, actuator_s=4.8e-3, reference_s=4.8e-3, alpha=300.0)
    err, kr = _actuator(ctrl, gain=0.9, duration_s=4.0)
    assert err0 > 8.0 and err < 0.5 * err0
    assert 1.03 < kr[-1] < 1.0 + ctrl.gain_limit
    assert np.all(np.isfinite(kr)) and ctrl.clipped_substeps == 0


def test_diverging_adaptation_is_clipped_and_reported_never_nan():
    ctrl = MCSmdController(1, actuator_s=4.8e-3, reference_s=1.0e-3, alpha=1e5,
                           beta_ratio=1.0, gain_limit=0.3)
    with pytest.warns(RuntimeWarning, match="mcsmd_gain_limit"):
        err, kr = _actuator(ctrl, duration_s=1.5)
    assert ctrl.diverged and ctrl.clipped_substeps > 0
    assert np.all(np.isfinite(kr)) and np.isfinite(err)
    K, KR = ctrl.gain_state
    assert np.all(np.abs(K - ctrl.K_E) <= 0.3 + 1e-12) and np.all(np.abs(KR - ctrl.K_RE) <= 0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = ctrl.modify(10.0, np.array([1e-3]), np.array([np.nan]))
    assert np.all(np.isfinite(out))


def test_each_actuator_runs_its_own_controller():
    """Two identical actuators give the single-actuator result (vector and scalar paths)."""
    one = MCSmdController(1, actuator_s=4.8e-3, reference_s=3e-3, alpha=30.0)
    two = MCSmdController(2, actuator_s=4.8e-3, reference_s=3e-3, alpha=30.0)
    rng = np.random.default_rng(1)
    t = np.arange(1, 3001) * SUB_S
    d = 3e-3 * np.sin(2 * np.pi * 2.0 * t)
    y = 0.95 * np.roll(d, 20) + 1e-5 * rng.standard_normal(t.size)
    for k in range(t.size):
        o1 = one.modify(t[k], d[k:k + 1], y[k:k + 1])
        o2 = two.modify(t[k], np.repeat(d[k], 2), np.repeat(y[k], 2))
        np.testing.assert_allclose(o2, o1[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(two.gain_state[1], one.gain_state[1][0], rtol=1e-12)
    assert abs(one.gain_state[1][0] - one.K_RE[0]) > 1e-3  # the gains did adapt


def test_registry_builds_mcsmd_from_the_compensation_table():
    est = make_estimator("mcsmd", {"delay_ms": 5.0, "mcsmd_reference_ms": 2.5,
                                   "mcsmd_lead_ms": 1.0}, 2, 5e-3)
    assert est.rate == "outer"
    np.testing.assert_allclose(est.actuator_s, 5e-3)
    np.testing.assert_allclose(est.delay_s, 1e-3)  # predictor lead, not the actuator delay
    np.testing.assert_allclose(est.K_E[:, 0], 1 - 5.0 / 2.5)
    np.testing.assert_allclose(est.K_RE, 2.0)
    assert make_estimator("mcsmd", {}, 1, 5e-3).actuator_s[0] == pytest.approx(4.8e-3)


@pytest.mark.parametrize(("key", "value"), [
    ("mcsmd_alpha", -1.0), ("mcsmd_order", 3), ("mcsmd_actuator_ms", 0.0),
    ("mcsmd_reference_ms", -2.0), ("mcsmd_gain_limit", 0.0), ("mcsmd_zeta", "high"),
    ("mcsmd_lead_ms", -1.0), ("mcsmd_unit_mm", 0.0), ("mcsmd_actuator_ms", 500.0),
])
def test_bad_parameters_name_the_key(key, value):
    with pytest.raises(ScenarioError) as err:
        make_estimator("mcsmd", {key: value}, 1, 5e-3)
    assert err.value.key == f"compensation.{key}"


def _rig(*sets):
    from vlab.analysis.metrics import rms_crit
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    exp = build_experiment(load_scenario("mdof10", ["duration_s=8", *sets]))
    res = exp.executive.run(exp.duration_s)
    keep = res.time_s > 1.0
    return res, rms_crit(res.d_act[keep, 0], res.d_des[keep, 0])


@pytest.fixture(scope="module")
def rig_mcsmd():
    pytest.importorskip("mujoco")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no gain clipping on the rig
        return _rig("compensation.estimator=mcsmd")


def test_mcsmd_keeps_the_mdof10_rig_test_stable_and_synchronised(rig_mcsmd):
    """On the MuJoCo rig: stable where the uncompensated run aborts, and far closer."""
    res, err = rig_mcsmd
    assert res.status == "completed"
    assert np.all(np.isfinite(res.d_com))
    none, err_none = _rig("compensation.predictor=none", "compensation.delay_ms=0")
    assert none.status == "aborted"
    assert err < 0.1 * err_none


@pytest.mark.slow
def test_poly3_with_modified_darby_ends_closer_than_mcsmd(rig_mcsmd):
    """Table 5.2's ordering: the MCSmd error is larger than the direct schemes' (8 s run)."""
    _, err = rig_mcsmd
    md, err_md = _rig("compensation.estimator=modified-darby")
    assert md.status == "completed"
    assert err_md < err < 2 * err_md
