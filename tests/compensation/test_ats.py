"""ATS, the adaptive time series compensator (Chae, Kazemibidokhti & Ricles 2013)."""

import numpy as np
import pytest

from vlab.compensation.ats import make_ats
from vlab.core.errors import ScenarioError

DT = 1.0 / 4096.0


def _close_loop(ctrl, delay_s, gain, seconds=8.0, noise_m=0.0, seed=0):
    """The outer loop around a pure delay with a gain (the plant ATS assumes), multi-sine demand."""
    rng = np.random.default_rng(seed)
    lag = int(round(delay_s / DT))
    n = int(seconds / DT)
    t = np.arange(1, n + 1) * DT
    r = 2e-3 * (np.sin(2 * np.pi * 1.1 * t) + 0.6 * np.sin(2 * np.pi * 3.7 * t + 1.0)
                + 0.3 * np.sin(2 * np.pi * 7.3 * t + 2.0))
    u, y = np.zeros(n), np.zeros(n)
    for k in range(n):
        y_prev = y[k - 1] + noise_m * rng.standard_normal() if k else 0.0
        u[k] = ctrl.modify(t[k], r[k:k + 1], np.array([y_prev]))[0]
        y[k] = gain * u[k - lag] if k >= lag else 0.0
    return t, r, y


@pytest.mark.parametrize("noise_m", [0.0, 16e-6])  # the RTHS benchmark's displacement noise
def test_coefficients_converge_to_the_delay_and_gain_of_the_plant(noise_m):
    """Started from a wrong guess (10 ms, gain 1) on a 20 ms, 0.8 plant: a0 -> 1/g and
    a1 -> tau/g (the Taylor series of the inverse delay), tracking error falls tenfold."""
    ctrl = make_ats({"delay_ms": 10.0}, 1, 4 * DT, np.zeros(1))
    t, r, y = _close_loop(ctrl, 20e-3, 0.8, noise_m=noise_m)
    a0, a1, a2 = ctrl.a[0]
    assert a0 == pytest.approx(1 / 0.8, rel=0.03)
    assert a1 == pytest.approx(20e-3 / 0.8, rel=0.1)
    assert 0.0 <= a2 <= 0.005
    early = (t > 0.2) & (t < 1.0)
    late = t > 6.0
    err = lambda sel: np.sqrt(np.mean((y[sel] - r[sel]) ** 2) / np.mean(r[sel] ** 2))  # noqa: E731
    assert err(late) < 0.1 * err(early)


def test_linear_model_is_the_frozen_three_term_law():
    ctrl = make_ats({"delay_ms": 25.0}, 1, 4 * DT, np.zeros(1))
    ctrl.modify(DT, np.zeros(1), np.zeros(1))
    m = ctrl.linear_model()
    a0, a1, a2 = ctrl.a[0]
    assert (a0, a1, a2) == pytest.approx((1.0, 25e-3, 0.5 * 25e-3 ** 2))
    for f in (0.5, 5.0, 20.0):
        z = np.exp(1j * 2 * np.pi * f * DT)
        h = (m.C @ np.linalg.solve(z * np.eye(2) - m.A, m.B) + m.D)[0, 0]
        zi = 1 / z
        want = a0 + a1 * (1 - zi) / DT + a2 * (1 - 2 * zi + zi * zi) / DT ** 2
        assert h == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize("key,value", [("ats_window_s", 0.0), ("ats_update_every", 2.5),
                                       ("ats_filter_hz", -1.0)])
def test_bad_parameters_name_their_key(key, value):
    with pytest.raises(ScenarioError) as exc:
        make_ats({key: value}, 1, 4 * DT, np.zeros(1))
    assert exc.value.key == f"compensation.{key}"
