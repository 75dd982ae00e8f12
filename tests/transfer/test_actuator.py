"""Servo-hydraulic actuator physics, inner loop and interlocks (sections 3.1 and 4.4)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from vlab.analysis.metrics import amplitude_spectrum, zero_crossing_delays
from vlab.core.errors import ScenarioError
from vlab.hybrid.excitation import SineSweep
from vlab.hybrid.openloop import run_open_loop
from vlab.rigs import CarriageRig
from vlab.rigs.configs import spring_test
from vlab.rigs.params import SpringSpec
from vlab.transfer.actuator import ActuatorParams, HydraulicActuator, fit_oil_column_stiffness
from vlab.transfer.controller import ControllerParams, quantise
from vlab.transfer.servo import InterlockLimits, ServoHydraulicPlant

SUB = 2e-4


def _plant(spring_N_m=None, p_gain=11.5, **kw):
    spring = None if spring_N_m is None else SpringSpec(spring_N_m, damping_N_s_m=0.0)
    rig = CarriageRig(spring_test(spring), meshes=False)
    return ServoHydraulicPlant(rig, ("act1",), sub_step_s=SUB,
                               controller=ControllerParams(p_gain=p_gain), **kw)


def _delay_ms(res, t_min=0.5):
    keep = res.time_s > t_min
    d = zero_crossing_delays(res.time_s[keep], res.d_com[keep, 0], res.d_act[keep, 0])
    return 1e3 * float(np.mean(d)), 1e3 * float(np.std(d))


def test_bore_sized_from_stall_rating():
    p = ActuatorParams()
    assert p.area_m2 == pytest.approx(13e3 / 210e5, rel=1e-12)
    # annulus + rod 44.5 mm -> bore
    assert p.bore_m == pytest.approx(math.sqrt(4 * p.area_m2 / math.pi + 0.0445**2), rel=1e-9)
    assert 0.050 < p.bore_m < 0.056


@pytest.mark.parametrize(("added_kg", "measured_hz"), [(0.0, 130.0), (9.0, 99.0), (120.0, 38.0)])
def test_oil_column_frequencies_match_section_3_1_1(added_kg, measured_hz):
    p = ActuatorParams()
    assert p.oil_column_frequency_hz(11.0 + added_kg) == pytest.approx(measured_hz, rel=0.05)


def test_oil_column_fit_is_least_squares_on_the_three_points():
    k = fit_oil_column_stiffness()
    pts = ((0.0, 130.0), (9.0, 99.0), (120.0, 38.0))

    def res(kk):  # the relative frequency error the fit minimises
        return sum((math.sqrt(kk / (11.0 + a)) / (2 * math.pi * f) - 1.0) ** 2 for a, f in pts)
    assert res(k) < res(1.01 * k) and res(k) < res(0.99 * k)
    assert ActuatorParams().oil_column_stiffness_N_m == pytest.approx(k, rel=1e-9)


def _free_decay_hz(added_kg: float) -> float:
    """Oil-column free vibration of the MuJoCo piston body with the valve at null."""
    rig = CarriageRig(spring_test(None), meshes=False)
    h = rig.actuator_handle("act1")
    rig.model.body_mass[rig.model.dof_bodyid[h.dof]] += added_kg
    rig.model.dof_frictionloss[h.dof] = 0.0
    p = ActuatorParams(seal_coulomb_N=0.0, seal_static_N=0.0, seal_viscous_N_s_m=0.0)
    hyd = HydraulicActuator(p, rig.model.opt.timestep)
    hyd.reset(0.0)
    rig.data.qvel[h.dof] = 0.01
    n = 4000
    x = np.zeros(n)
    for i in range(n):
        rig.data.ctrl[h.ctrl] = hyd.step(0.0, rig.data.qpos[h.qpos], rig.data.qvel[h.dof])
        mujoco.mj_step(rig.model, rig.data)
        x[i] = rig.data.qpos[h.qpos]
    t = np.arange(n) * rig.model.opt.timestep
    f, a = amplitude_spectrum(t, x - x.mean())
    return float(f[np.argmax(a[1:]) + 1])


def test_oil_column_emerges_in_mujoco_free_decay():
    bare, loaded = _free_decay_hz(0.0), _free_decay_hz(9.0)
    assert bare == pytest.approx(130.0, rel=0.1)
    assert loaded == pytest.approx(99.0, rel=0.1)
    assert loaded < bare


def test_open_valve_no_load_velocity_from_rated_flow():
    p = ActuatorParams(seal_coulomb_N=0.0, seal_static_N=0.0, seal_viscous_N_s_m=0.0)
    # 40 L/min at 35 bar per land -> at 105 bar per land (no load) flow x sqrt(3)
    expected = (40e-3 / 60) * math.sqrt(105 / 35) / p.area_m2
    assert p.no_load_velocity_m_s == pytest.approx(expected, rel=1e-6)
    # a massless-load integration: piston velocity settles where the force vanishes
    hyd = HydraulicActuator(p, 1e-5)
    hyd.reset(0.0)
    m, x, v = 11.0, 0.0, 0.0
    for _ in range(5000):
        f = hyd.step(1.0, x, v)
        v += f / m * 1e-5
        x += v * 1e-5
    assert v == pytest.approx(expected, rel=0.05)


def test_closed_loop_bare_actuator_delay_and_amplitude():
    plant = _plant()
    cmd = SineSweep(5e-3, 1.0, 10.0, 3.0)
    res = run_open_loop(plant, [lambda t: float(cmd(t)[0][0])], 3.0, SUB)
    assert res.status == "completed"
    mean_ms, std_ms = _delay_ms(res)
    assert 3.5 < mean_ms < 6.5  # Chapter 4: a few ms at the DSP
    assert std_ms < 1.0
    late = res.time_s > 1.0
    ratio = np.max(np.abs(res.d_act[late, 0])) / np.max(np.abs(res.d_com[late, 0]))
    assert ratio == pytest.approx(1.0, abs=0.05)
    assert np.all(np.isfinite(res.d_act))


def test_delay_falls_with_proportional_gain():
    cmd = SineSweep(3e-3, 1.0, 5.0, 2.0)
    delays = []
    for gain in (8.0, 11.5, 16.0):
        res = run_open_loop(_plant(p_gain=gain), [lambda t: float(cmd(t)[0][0])], 2.0, SUB)
        delays.append(_delay_ms(res)[0])
    assert delays[0] > delays[1] > delays[2]


def test_delay_grows_with_specimen_stiffness():
    """Section 4.4.4: a stiffer specimen needs more flow to build load -> more delay."""
    cmd = SineSweep(3e-3, 0.5, 3.0, 2.0)
    ks = (None, 0.5e6, 2.0e6)
    delays = [
        _delay_ms(run_open_loop(_plant(k), [lambda t: float(cmd(t)[0][0])], 2.0, SUB))[0]
        for k in ks
    ]
    assert delays[0] < delays[1] < delays[2]
    slope_ms_per_kN_mm = (delays[2] - delays[0]) / 2.0
    assert 0.4 < slope_ms_per_kN_mm < 2.5


def test_stroke_interlock_trips_and_records_reason():
    plant = _plant()
    res = run_open_loop(plant, [lambda t: 0.2 * t], 1.0, SUB)  # ramps past 75 mm at 0.375 s
    assert res.status == "aborted"
    assert "stroke" in res.abort_reason and "act1" in res.abort_reason
    assert 0.35 < res.abort_time_s < 0.5
    assert np.all(np.isfinite(res.d_act))


def test_force_interlock_on_stiff_specimen():
    plant = _plant(2.0e6, limits=InterlockLimits(force_N=5e3))
    res = run_open_loop(plant, [lambda t: min(t, 0.005)], 0.5, SUB)  # 5 mm into 2 kN/mm = 10 kN
    assert res.status == "aborted"
    assert "force" in res.abort_reason
    assert np.max(np.abs(res.force_N)) < 6e3


def test_measured_force_is_the_load_cell_reading_of_the_spring():
    plant = _plant(1.0e6)
    res = run_open_loop(plant, [lambda t: 2e-3 * min(t / 0.2, 1.0)], 0.6, SUB)
    # quasi-static at the end: force on the numerical side = -k x
    assert res.force_N[-1, 0] == pytest.approx(-1.0e6 * res.d_act[-1, 0], rel=0.02)


def test_quantisation_16_bits():
    lsb = 20.0 / 2**16  # +/-10 V span
    assert abs(quantise(1.23456, 10.0, 16) - 1.23456) <= lsb / 2 + 1e-12
    # codes are multiples of the LSB; nothing is clipped (the interlocks trip first)
    q = quantise(7.777, 10.0, 16)
    assert q / lsb == pytest.approx(round(q / lsb), abs=1e-9)
    assert quantise(12.0, 10.0, 16) == pytest.approx(12.0, abs=lsb)


@pytest.mark.parametrize(("kw", "key"), [
    ({"p_gain": 0.0}, "controller.p_gain"),
    ({"mode": "velocity"}, "controller.mode"),
    ({"bits": 40}, "controller.bits"),
])
def test_bad_controller_values_name_the_key(kw, key):
    with pytest.raises(ScenarioError) as err:
        ControllerParams(**kw)
    assert err.value.key == key


def test_bad_actuator_value_names_the_key():
    with pytest.raises(ScenarioError) as err:
        ActuatorParams(supply_pressure_Pa=-1.0)
    assert "supply_pressure" in err.value.key


def test_sub_step_must_be_whole_physics_steps():
    rig = CarriageRig(spring_test(None), meshes=False)
    with pytest.raises(ScenarioError) as err:
        ServoHydraulicPlant(rig, ("act1",), sub_step_s=2.5e-4)
    assert err.value.key == "sub_step_ms"


def test_dsp_step_need_not_be_a_multiple_of_the_controller_period():
    """Tests A and B run the DSP at 0.5 ms against the 0.2 ms 8800 loop (section 5.3)."""
    cmd = SineSweep(3e-3, 1.0, 5.0, 2.0)
    out = {}
    for sub in (2e-4, 5e-4):
        rig = CarriageRig(spring_test(None), meshes=False)
        plant = ServoHydraulicPlant(rig, ("act1",), sub_step_s=sub)
        res = run_open_loop(plant, [lambda t: float(cmd(t)[0][0])], 2.0, sub)
        assert plant._j == int(round(2.0 / 1e-4))  # every physics step ran
        out[sub] = _delay_ms(res)[0]
    # the command for t_k leaves the DSP at t_k - t (as in the executive), so the
    # recorded delay is the delay from output minus one sub-step; from output, the
    # longer zero-order hold adds half the extra step: (0.5 - 0.2) / 2 = 0.15 ms
    from_output = {sub: out[sub] + 1e3 * sub for sub in out}
    assert from_output[5e-4] - from_output[2e-4] == pytest.approx(0.15, abs=0.12)


def test_step_response_settles_without_steady_error():
    plant = _plant()
    res = run_open_loop(plant, [lambda t: 1e-3 if t >= 0.01 else 0.0], 0.2, SUB)
    x = res.d_act[:, 0]
    t = res.time_s
    settled = t > 0.06
    assert np.all(np.abs(x[settled] - 1e-3) < 0.05e-3)  # within 5 % after 50 ms
    assert np.max(x) < 1.4e-3                            # overshoot bounded
    t10 = t[np.argmax(x > 0.1e-3)]
    assert 0.0105 < t10 < 0.016                          # command path + loop lag: a few ms


def test_input_filter_cut_off_sets_the_command_path_delay():
    """Section 3.1.3: 1000 Hz analogue input filter ~1.5 ms, 20 Hz ~10 ms of delay."""
    cmd = SineSweep(3e-3, 1.0, 4.0, 2.0)
    delays = {}
    for fc in (1000.0, 20.0):
        rig = CarriageRig(spring_test(None), meshes=False)
        plant = ServoHydraulicPlant(rig, ("act1",), sub_step_s=SUB,
                                    controller=ControllerParams(input_filter_hz=fc))
        delays[fc] = _delay_ms(run_open_loop(plant, [lambda t: float(cmd(t)[0][0])], 2.0, SUB))[0]
    extra = delays[20.0] - delays[1000.0]
    # first-order group delay 1/(2 pi fc): 7.96 ms at 20 Hz minus 0.16 ms at 1000 Hz
    assert extra == pytest.approx(7.8, abs=1.5)


def test_force_control_follows_a_force_command_on_a_spring():
    """Section 3.1.2: the 8800 closes the loop on the load cell in force control."""
    rig = CarriageRig(spring_test(SpringSpec(1.0e6, damping_N_s_m=0.0)), meshes=False)
    plant = ServoHydraulicPlant(rig, ("act1",), sub_step_s=SUB,
                                controller=ControllerParams(mode="force", p_gain=3.0))
    cmd = SineSweep(2.0e3, 0.5, 2.0, 2.0)  # N
    res = run_open_loop(plant, [lambda t: float(cmd(t)[0][0])], 2.0, SUB)
    assert res.status == "completed"
    f_lc = -res.force_N[:, 0]  # load-cell reading (the DSP sees -F_lc)
    late = res.time_s > 0.5
    err = f_lc[late] - res.d_com[late, 0]
    assert np.sqrt(np.mean(err**2)) < 0.1 * 2.0e3 / np.sqrt(2)
    # the piston moves F / k
    assert np.max(np.abs(res.d_act[late, 0])) == pytest.approx(2.0e-3, rel=0.1)


def test_fast_actuator_step_equals_the_reference():
    rng = np.random.default_rng(0)
    fast = HydraulicActuator(ActuatorParams(), 1e-4)
    ref = HydraulicActuator(ActuatorParams(), 1e-4)
    for i in range(20000):
        if i % 500 == 0:  # jump to arbitrary (also saturated) chamber states
            fast.p1 = ref.p1 = float(rng.uniform(-5e5, 215e5))
            fast.p2 = ref.p2 = float(rng.uniform(-5e5, 215e5))
        u, v = float(rng.normal(0, 0.7)), float(rng.normal(0, 0.5))
        x = float(rng.uniform(-0.07, 0.07))
        assert fast.step(u, x, v) == pytest.approx(ref.step_reference(u, x, v), rel=1e-12, abs=1e-9)
        assert (fast.p1, fast.p2, fast.xv) == pytest.approx((ref.p1, ref.p2, ref.xv), rel=1e-12)
