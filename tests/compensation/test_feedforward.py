"""ff-pi: model-based feedforward plus PI feedback (the RTHS benchmark's controller structure)."""

import control
import numpy as np
import pytest

from vlab.compensation.feedforward import FeedforwardPI, inverse_model_filter, make_ff_pi
from vlab.core.errors import ScenarioError
from vlab.numerical.benchmark_problem import nominal_params
from vlab.transfer.benchmark import transfer_function

DT = 1.0 / 4096.0


def _dfrf(b, a, f_hz):
    z = np.exp(1j * 2 * np.pi * np.asarray(f_hz) * DT)
    return np.polyval(b, z) / np.polyval(a, z) * z ** 0  # b, a in descending powers of z


def test_filter_is_the_inverse_of_the_double_pole_model_with_its_lowpass():
    """F(s) = (1 + s tau'/2)^2 / (g (1 + s/w)^2), tau' = tau + 2/w: bilinear at 4096 Hz."""
    tau, g, f_lp = 25e-3, 1.1, 100.0
    b, a = inverse_model_filter(tau, g, f_lp, DT)
    w = 2 * np.pi * f_lp
    for f in (0.5, 2.0, 5.0, 10.0):
        s = 1j * 2 * np.pi * f
        want = (1 + s * (tau + 2 / w) / 2) ** 2 / (g * (1 + s / w) ** 2)
        assert abs(_dfrf(b, a, f) / want - 1) < 1e-3
    lead_s = np.angle(_dfrf(b, a, 0.5)) / (2 * np.pi * 0.5)
    assert lead_s == pytest.approx(tau, abs=0.2e-3)  # the net low-frequency lead is tau
    assert abs(_dfrf(b, a, 1e-3)) == pytest.approx(1 / g, rel=1e-6)


def test_feedforward_inverts_the_benchmark_plant_over_the_structures_band():
    """Composed with the benchmark's nominal plant (25 ms, 0.85 at 5 Hz, 0.63 at 10 Hz) the
    feedforward leaves less than 2 ms of delay and 6 % of gain error from 0.5 to 5 Hz."""
    b, a = inverse_model_filter(25e-3, 1.0, 100.0, DT)
    G = transfer_function(nominal_params())
    for f in (0.5, 1.0, 2.0, 3.6, 5.0):
        h = complex(_dfrf(b, a, f) * G(1j * 2 * np.pi * f))
        assert abs(abs(h) - 1) < 0.06
        assert abs(np.angle(h) / (2 * np.pi * f)) < 2e-3


def test_pi_feedback_keeps_a_gain_margin_on_the_benchmark_plant():
    """The scenario's K_p = 0.3, K_i = 5 /s around the nominal plant: gain margin above 3."""
    G = transfer_function(nominal_params())
    s = control.tf("s")
    gm, pm, _, _ = control.margin((0.3 + 5.0 / s) * G)
    assert gm > 3.0 and pm > 45.0


def test_modify_tracks_a_ramp_and_the_integral_is_clipped():
    ctrl = make_ff_pi({"delay_ms": 25.0, "ff_ki": 100.0, "ff_integral_limit_mm": 1.0}, 1,
                      4 * DT, np.zeros(1))
    assert isinstance(ctrl, FeedforwardPI)
    for k in range(1, 4096):
        u = ctrl.modify(k * DT, np.array([1e-3 * k * DT]), np.zeros(1))  # actuator stuck
    # feedforward of a 1 mm/s ramp leads it by 25 ms; the integral sits at its 1 mm clip
    assert ctrl.gains()["ffpi_integral_m"][0] == pytest.approx(1e-3)
    assert u[0] == pytest.approx(1e-3 * (4095 * DT + 25e-3) + 1e-3, rel=1e-3)
    assert np.all(ctrl.delay_s == 0) and np.all(ctrl.amplitude_factor == 1)


@pytest.mark.parametrize("key,value", [("ff_lowpass_hz", 0.0), ("ff_kp", -1.0), ("ff_ki", -2.0)])
def test_bad_parameters_name_their_key(key, value):
    with pytest.raises(ScenarioError) as exc:
        make_ff_pi({key: value}, 1, 4 * DT, np.zeros(1))
    assert exc.value.key == f"compensation.{key}"
