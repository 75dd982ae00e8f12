"""The transfer system identified from vlab's own plant (vlab.margins.identify, vlab.margins.frf).

Checked against answers not produced by the identification code: the ideal
plant (perfect transfer: unit gain, zero delay), a synthetic delay plus
second-order system simulated by :func:`scipy.signal.lsim`, and the
Chapter 4 characterisation of vlab's actuator (docs/actuator-calibration.md:
the bare actuator's delay at the DSP is 4.85 ms on a 5 mm 0-15 Hz sweep, and
a stiffer specimen gives a longer delay, section 4.4.4).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy import signal

from vlab.core.errors import ScenarioError
from vlab.margins.frf import (
    discrete_delay_model,
    discrete_frf,
    fit_delay_gain,
    fit_error,
    fit_rational,
    frf_ratio,
)
from vlab.margins.identify import identify_transfer, sweep_command
from vlab.scenarios.build import build_numerical, build_physical
from vlab.scenarios.loader import load_scenario

#: the Chapter 4 number vlab's actuator is calibrated to (docs/actuator-calibration.md)
BARE_DELAY_S = 4.85e-3


def _synthetic(dt=2e-4, tau=4.3e-3, fn=35.0, zeta=0.6, gain=0.97, amp=2e-3):
    """A delay + 2nd-order system driven by the identification sweep, simulated by scipy."""
    u = sweep_command(amp, (0.5, 20.0), 10.0, dt)
    t = np.arange(len(u)) * dt
    wn = 2 * np.pi * fn
    _, y, _ = signal.lsim(signal.lti([gain * wn ** 2], [1, 2 * zeta * wn, wn ** 2]), u, t,
                          interp=True)
    return u, np.interp(t - tau, t, y, left=0.0), dt


def test_synthetic_delay_second_order_returns_its_parameters():
    u, y, dt = _synthetic()
    f, H = frf_ratio(u, y, dt, (0.5, 20.0))
    fit = fit_rational(f, H, (0, 2), (0.5, 20.0))
    pole = fit.poles_rad_s()[0]
    assert fit.delay_s == pytest.approx(4.3e-3, abs=2e-5)
    assert fit.gain == pytest.approx(0.97, rel=1e-4)
    assert abs(pole) / (2 * np.pi) == pytest.approx(35.0, rel=2e-3)
    assert -pole.real / abs(pole) == pytest.approx(0.6, rel=2e-3)
    assert fit_error(H, fit.response(f), f, (0.5, 20.0)).max < 1e-3


def test_discrete_model_keeps_the_fitted_response_and_the_time_history():
    u, y, dt = _synthetic()
    f, H = frf_ratio(u, y, dt, (0.5, 20.0))
    fit = fit_rational(f, H, (0, 2), (0.5, 20.0))
    A, B, C, D = discrete_delay_model(fit, dt)
    Hd = discrete_frf(A, B, C, D, dt, f)[0, 0]
    assert np.max(np.abs(Hd - fit.response(f)) / np.abs(fit.response(f))) < 1e-3
    # 21 whole sub-steps + 0.5 fraction: the delay line has 22 states, the rational part 2
    assert A.shape == (24, 24)
    _, yd, _ = signal.dlsim((A, B, C, D, dt), u)
    assert np.max(np.abs(yd[:, 0] - y)) < 2e-3 * np.max(np.abs(y))


def test_pure_delay_gain_fit_of_a_pure_delay():
    f = np.linspace(0.5, 10.0, 50)
    H = 0.98 * np.exp(-2j * np.pi * f * 6.1e-3)
    tau, amp = fit_delay_gain(f, H, (0.5, 10.0))
    assert tau == pytest.approx(6.1e-3, abs=1e-9)
    assert amp == pytest.approx(0.98, abs=1e-9)


@pytest.mark.parametrize("scenario", ["mdof10", "mdof50"])
def test_ideal_plant_is_identified_as_perfect(scenario):
    fit = identify_transfer(scenario, ["plant=ideal"], duration_s=4.0)
    tau, amp = fit.delay_amplitude()
    assert abs(fit.delay_s) < 1e-4 and abs(tau) < 1e-4
    assert fit.amplitude == pytest.approx(1.0, abs=0.01)
    assert amp == pytest.approx(1.0, abs=0.01)
    assert fit.parameters["order"] == [0, 0]
    assert fit.fit_error.max < 1e-6
    model = fit.to_linear_model()
    assert model.D[0, 0] == pytest.approx(1.0, abs=0.01) and model.A.shape == (0, 0)


def test_ideal_plant_force_is_the_physical_substructure_seen_through_the_actuator():
    """Command -> interface force of mdof10's ideal plant against vlab's physical model.

    151 kg between 290 and 317 N/mm: ``-(K_uu - K_ux (K_xx - w^2 M + j w C_xx)^-1 K_xu)``
    (with the damping terms), the force on the numerical substructure.  The
    mass rings for 1/(zeta w) = 1.7 s, so the quiet tail is 8 s.
    """
    sc = load_scenario("mdof10", ["plant=ideal"])
    ph = build_physical(sc, build_numerical(sc)[1])
    fit = identify_transfer("mdof10", ["plant=ideal"], duration_s=4.0, settle_s=8.0)
    f = fit.frequencies_hz
    s = 2j * np.pi * f[:, None, None]
    Z = ph.K + s * ph.C  # (frequency, dof, dof); u = 0, internal DOFs 1..nx, support last
    ix = slice(1, 1 + ph.n_x)
    Zxx = Z[:, ix, ix] + s * s * np.diag(ph.m_x)
    k_dyn = Z[:, 0, 0] - (Z[:, 0:1, ix] @ np.linalg.solve(Zxx, Z[:, ix, 0:1]))[:, 0, 0]
    F = fit.channels[0].force_measured
    err = np.abs(F + ph.force_scale * k_dyn) / np.abs(k_dyn)
    assert np.median(err) < 2e-3 and np.max(err) < 0.05
    k = fit.channels[0].specimen_stiffness()
    assert -k[0].real == pytest.approx(151.45e3, rel=0.01)  # 290 and 317 N/mm in series


def test_bare_actuator_delay_matches_the_chapter4_characterisation():
    """The DSP command -> LVDT path of actuator-bare, 5 mm over 0.5-15 Hz (the sweep's band)."""
    fit = identify_transfer("actuator-bare", band_hz=(0.5, 15.0), fit_band_hz=(0.5, 15.0))
    tau, amp = fit.delay_amplitude()
    print(f"\nactuator-bare: delay {tau * 1e3:.3f} ms, amplitude {amp:.4f}, "
          f"fit max {fit.fit_error.max:.4f} rms {fit.fit_error.rms:.4f}, wall {fit.wall_s:.1f} s")
    assert fit.amplitude_m == pytest.approx(5e-3)  # the scenario's own sweep amplitude
    assert tau == pytest.approx(BARE_DELAY_S, abs=0.7e-3)
    assert amp == pytest.approx(0.993, abs=0.01)  # the characterisation's amplitude factor
    assert fit.fit_error.max < 0.02
    assert fit.wall_s < 30.0  # < 20 s on an idle machine (2 cores shared here)
    json.dumps(fit.to_dict())


def test_stiffer_specimen_gives_a_longer_delay():
    """Section 4.4.4: 0 -> 1 kN/mm (actuator-stiffness), same 3 mm sweep over 0.5-10 Hz."""
    kw = {"amplitude_m": 3e-3, "band_hz": (0.5, 10.0), "duration_s": 4.0, "settle_s": 0.5}
    bare = identify_transfer("actuator-stiffness", ["rig.spring_N_mm=0.0"], **kw)
    stiff = identify_transfer("actuator-stiffness", **kw)
    tau0, tau1 = bare.delay_amplitude()[0], stiff.delay_amplitude()[0]
    print(f"\nactuator-stiffness: 0 kN/mm {tau0 * 1e3:.3f} ms, 1 kN/mm {tau1 * 1e3:.3f} ms")
    assert tau1 > tau0 + 0.5e-3


def test_delay_estimate_rig_fit():
    """The carriage rig of delay-estimate (preliminary_3_3), its own 2 mm, 0.5-20 Hz."""
    fit = identify_transfer("delay-estimate")
    tau, amp = fit.delay_amplitude()
    ch = fit.channels[0]
    print(f"\ndelay-estimate: model order {ch.parameters['order']}, delay "
          f"{fit.delay_s * 1e3:.3f} ms, gain {fit.amplitude:.4f}; option (a) {tau * 1e3:.3f} ms, "
          f"{amp:.4f}; fit error 0.5-10 Hz max {fit.fit_error.max:.4f} rms "
          f"{fit.fit_error.rms:.4f}; 0.5-20 Hz max {ch.band_error.max:.4f}; wall "
          f"{fit.wall_s:.1f} s")
    assert fit.fit_error.band_hz == (0.5, 10.0)
    assert fit.fit_error.max < 0.03 and fit.fit_error.rms < 0.015
    assert 4.0e-3 < fit.delay_s < 6.0e-3
    assert fit.amplitude == pytest.approx(1.0, abs=0.02)
    # the 45 kg on 62 N/mm specimen resonates at 5.9 Hz: the force peaks there
    f = fit.frequencies_hz
    assert abs(f[np.argmax(np.abs(ch.force_measured))] - 5.9) < 0.5
    assert fit.wall_s < 30.0  # < 20 s on an idle machine (2 cores shared here)
    # a higher order follows the control-structure interaction: a pole/zero pair at 5.9 Hz
    dipole = fit_rational(f, ch.measured, (2, 3), (0.5, 10.0)).pruned(np.pi / fit.sub_step_s)
    assert dipole.order == (2, 2) and dipole.stable
    assert np.allclose(np.abs(dipole.poles_rad_s()) / (2 * np.pi), 5.9, atol=0.3)
    assert fit_error(ch.measured, dipole.response(f), f, (0.5, 10.0)).max < 0.01
    model = fit.to_linear_model()
    assert model.inputs == ("act1_com_m",) and model.outputs == ("act1_disp_m",)
    Hd = discrete_frf(model.A, model.B, model.C, model.D, model.dt_s, f)[0, 0]
    assert np.max(np.abs(Hd - ch.fitted) / np.abs(ch.fitted)) < 2e-3


def test_identification_is_deterministic():
    """The plant's LVDT and load-cell noise is seeded: two identifications are bit-identical."""
    kw = {"band_hz": (5.0, 20.0), "fit_band_hz": (5.0, 20.0), "duration_s": 0.5,
          "settle_s": 0.2}
    a = identify_transfer("actuator-bare", **kw)
    b = identify_transfer("actuator-bare", **kw)
    assert np.array_equal(a.disp_frf, b.disp_frf) and np.array_equal(a.force_frf, b.force_frf)
    c = identify_transfer("actuator-bare", ["seed=7"], **kw)
    assert not np.array_equal(a.disp_frf, c.disp_frf)


@pytest.mark.parametrize("kwargs, key", [
    ({"amplitude_m": -1e-3}, "amplitude_m"),
    ({"amplitude_m": float("nan")}, "amplitude_m"),
    ({"band_hz": (5.0, 1.0)}, "band_hz"),
    ({"band_hz": (0.5, 5000.0)}, "band_hz"),
    ({"fit_band_hz": (0.1, 10.0)}, "fit_band_hz"),
    ({"duration_s": 1.0}, "duration_s"),
    ({"order": "cubic"}, "order"),
    ({"order": (3, 2)}, "order"),
    ({"tolerance": 0.0}, "tolerance"),
    ({"settle_s": -1.0}, "settle_s"),
])
def test_bad_arguments_name_the_argument(kwargs, key):
    with pytest.raises(ScenarioError) as exc:
        identify_transfer("mdof10", ["plant=ideal"], **kwargs)
    assert exc.value.key == key


def test_no_plant_has_nothing_to_identify():
    with pytest.raises(ScenarioError) as exc:
        identify_transfer("mdof10", ["plant=none"])
    assert exc.value.key == "plant"


def test_several_actuators_need_a_channel_and_give_a_block_diagonal_model():
    one = identify_transfer("delay-estimate", ["plant=ideal", "physical.springs_N_mm=[62.0]"],
                            duration_s=4.0, order=(0, 2))
    ch = one.channels[0]
    two = dataclasses.replace(one, actuators=("a", "b"), channels=(ch, ch))
    with pytest.raises(ScenarioError) as exc:
        _ = two.delay_s
    assert exc.value.key == "channel"
    m1, m2 = one.to_linear_model(), two.to_linear_model()
    assert m2.A.shape == (2 * m1.A.shape[0],) * 2 and m2.D.shape == (2, 2)
    H = discrete_frf(m2.A, m2.B, m2.C, m2.D, m2.dt_s, one.frequencies_hz)
    assert np.allclose(H[0, 0], H[1, 1]) and np.allclose(H[0, 1], 0.0)


@pytest.mark.slow
def test_two_actuator_rig_channels_and_coupling():
    """test-c's rig (act1 - 2.0 kN/mm - 105 kg - 2.1 kN/mm - act2): both channels and coupling.

    Each actuator sees the 2.0 * 2.1 / 4.1 = 1.02 kN/mm coupling when the other holds.
    """
    fit = identify_transfer("test-c", amplitude_m=0.5e-3, band_hz=(0.5, 4.0),
                            fit_band_hz=(0.5, 4.0))
    for ch in fit.channels:
        print(f"\n{ch.actuator}: delay {ch.delay_s * 1e3:.3f} ms gain {ch.amplitude:.4f} "
              f"fit max {ch.fit_error.max:.4f}")
    print("coupling", fit.coupling)
    assert fit.actuators == ("act1", "act2")
    for ch in fit.channels:
        assert 5.0e-3 < ch.delay_amplitude()[0] < 8.0e-3  # stiffer than actuator-stiffness
        assert ch.fit_error.max < 0.02
        k1 = np.abs(ch.force_measured[np.argmin(np.abs(ch.frequencies_hz - 1.0))])
        assert k1 == pytest.approx(2.0e6 * 2.1e6 / 4.1e6, rel=0.05)
    assert 0.01 < fit.coupling[0, 1] < 0.1 and 0.01 < fit.coupling[1, 0] < 0.1
    model = fit.to_linear_model()
    assert model.inputs == ("act1_com_m", "act2_com_m") and model.D.shape == (2, 2)


@pytest.mark.slow
def test_a_sweep_that_trips_the_plant_is_a_typed_error():
    """test-c at its own 3 mm: the held actuator's loop goes unstable and trips an interlock."""
    with pytest.raises(ScenarioError) as exc:
        identify_transfer("test-c", band_hz=(0.5, 4.0), fit_band_hz=(0.5, 4.0))
    assert exc.value.key == "amplitude_m" and "force limit" in exc.value.reason
