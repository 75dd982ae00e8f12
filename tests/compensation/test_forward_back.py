"""Forward-then-back interpolation (section 2.3.2, Darby et al. 2001) against Eq. (5.1).

The open-loop numbers are exact functions of the sine; the closed-loop test
runs the delay-estimate scenario (T = 10 ms) for a few seconds.
"""

import numpy as np
import pytest

from vlab.compensation.predictors import (
    forward_back_extrapolate,
    make_predictor,
    poly3_extrapolate,
)
from vlab.core.errors import ScenarioError


def max_error(name, f_hz, T, delay, n_s=2.0):
    w = 2 * np.pi * f_hz
    p = make_predictor(name, T, 1, [0.0])
    k = np.arange(round(n_s / T))
    pred = np.array([p.command(np.array([np.sin(w * i * T)]), delay, 1.0)[0] for i in k])
    err = pred - np.sin(w * (k * T + delay))
    return np.max(np.abs(err[20:]))


def test_cubic_back_interpolation_is_eq_5_1():
    # every one-step forward point lies on the cubic: order 3 reproduces Eq. (5.1)
    rng = np.random.default_rng(1)
    h = rng.normal(size=(4, 5))
    r = np.array([0.0, 0.3, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(forward_back_extrapolate(h, r, order=3),
                               poly3_extrapolate(h, r), atol=1e-12)
    # linear back interpolation: delta = 0 is d^{n+1}; delta = T is the one-step rule
    lin = forward_back_extrapolate(h, r, order=1)
    np.testing.assert_allclose(lin[0], h[3, 0])
    np.testing.assert_allclose(lin[2], 4 * h[3, 2] - 6 * h[2, 2] + 4 * h[1, 2] - h[0, 2])
    # two forward steps for T < delta <= 2T: linear between e^{n+2} and e^{n+3}
    e2, e3 = poly3_extrapolate(h, 1.0), poly3_extrapolate(h, 2.0)
    np.testing.assert_allclose(lin[3], 0.5 * (e2[3] + e3[3]))


@pytest.mark.parametrize("f_hz", [5.0, 10.0])
def test_large_main_step_direct_extrapolation_is_more_accurate(f_hz):
    # T = 10 ms, delay 3-5 ms (wT = 0.31-0.63): forward-back loses to Eq. (5.1)
    T = 0.010
    for delay in (0.003, 0.005):
        e_p3 = max_error("poly3", f_hz, T, delay)
        e_fb1 = max_error("poly3-fb", f_hz, T, delay)
        e_fb2 = max_error("poly3-fb2", f_hz, T, delay)
        assert e_p3 < e_fb2 < e_fb1
        assert e_fb1 > 2.5 * e_p3
    # identical when the delay is one whole main step
    for name in ("poly3-fb", "poly3-fb2"):
        assert max_error(name, f_hz, T, T) == pytest.approx(max_error("poly3", f_hz, T, T),
                                                            rel=1e-9)


def test_leading_error_is_the_back_interpolation():
    # small wT: linear interpolation error (wT)^2 r (1 - r) / 2 of the amplitude
    T, delay = 0.010, 0.0047
    r = delay / T
    wT = 2 * np.pi * 0.5 * T
    assert max_error("poly3-fb", 0.5, T, delay, n_s=4.0) == pytest.approx(
        wT**2 * r * (1 - r) / 2, rel=0.03)
    # quadratic through d^n, d^{n+1}, e^{n+2}: third order, 8x per frequency doubling
    ratio = max_error("poly3-fb2", 0.5, T, delay, n_s=4.0) / max_error(
        "poly3-fb2", 0.25, T, delay, n_s=8.0)
    assert 7.5 < ratio < 9.0
    assert max_error("poly3", 0.5, T, delay, n_s=4.0) / max_error(
        "poly3", 0.25, T, delay, n_s=8.0) == pytest.approx(16, rel=0.05)


def test_phase_lead_of_forward_back():
    # steady-state gain and phase on exp(i w t) at T = 10 ms, delta = 4.7 ms, 10 Hz:
    # the linear form leads by more than the cubic (over-compensates) and loses amplitude
    T, delay, f = 0.010, 0.0047, 10.0
    z = np.exp(1j * 2 * np.pi * f * T * np.arange(-3, 1))[:, None]
    ideal = np.exp(1j * 2 * np.pi * f * delay)
    h_p3 = poly3_extrapolate(z.real, delay / T) + 1j * poly3_extrapolate(z.imag, delay / T)
    h_fb = (forward_back_extrapolate(z.real, delay / T, 1)
            + 1j * forward_back_extrapolate(z.imag, delay / T, 1))
    ph_p3, ph_fb = np.degrees(np.angle(h_p3[0] / ideal)), np.degrees(np.angle(h_fb[0] / ideal))
    assert 0 < ph_p3 < ph_fb
    assert abs(h_fb[0]) < abs(h_p3[0]) < 1.0


def test_per_actuator_delays_use_their_own_forward_steps():
    T, w = 0.01, 2 * np.pi * 2.0
    delays = np.array([0.0, 0.004, 0.015])  # 1, 1 and 2 forward steps
    p = make_predictor("poly3-fb2", T, 3, np.zeros(3))
    for i in range(100):
        c = p.command(np.full(3, np.sin(w * i * T)), delays, np.array([1.0, 2.0, 1.0]))
    target = np.sin(w * (99 * T + delays)) / np.array([1.0, 2.0, 1.0])
    np.testing.assert_allclose(c, target, atol=3e-3)


def test_unknown_name_rejected():
    with pytest.raises(ScenarioError, match="compensation.predictor"):
        make_predictor("poly3-fb9", 0.01, 1)


def test_closed_loop_delay_estimate_scenario():
    # delay-estimate: T = 10 ms, constant 4.7 ms, 8 s of the 0-10 Hz sweep (0-2 Hz here)
    from vlab.scenarios.build import build_experiment
    from vlab.scenarios.loader import load_scenario

    rms = {}
    for name in ("poly3", "poly3-fb"):
        sc = load_scenario("delay-estimate", ["duration_s=8", f'compensation.predictor="{name}"'])
        exp = build_experiment(sc)
        res = exp.executive.run(exp.duration_s)
        assert res.status == "completed"
        e = res.d_des[:, 0] - res.d_act[:, 0]
        rms[name] = np.sqrt(np.mean(e**2)) / np.sqrt(np.mean(res.d_des[:, 0] ** 2))
    assert rms["poly3"] < rms["poly3-fb"]
