"""Two-storey column rig (chapter 7, Figure 7.1, Eq. 7.1, Figure 7.8)."""

import numpy as np
import pytest

from vlab.core import ScenarioError
from vlab.rigs.column import ColumnRig, ColumnRigConfig


@pytest.fixture(scope="module")
def rig():
    return ColumnRig()


def _hold(rig, x1, x2, n=5000):
    rig.reset()
    rig.prescribe("act1", x1)
    rig.prescribe("act2", x2)
    rig.step(n)
    return rig.measure()


def test_eq_7_1_perfect_connection_stiffness():
    assert ColumnRigConfig().perfect_storey_stiffness_N_m == pytest.approx(801e3, rel=0.002)


def test_coupling_and_storey_stiffness(rig):
    m = _hold(rig, 0.001, 0.0)
    coupling = -m["act2.force_N"] / m["act1.disp_m"]
    assert 600e3 <= coupling <= 800e3
    m = _hold(rig, 0.001, 0.001)
    k1 = (m["act1.force_N"] + m["act2.force_N"]) / m["storey1.drift_m"]
    assert k1 == pytest.approx(702e3, rel=0.02)
    m = _hold(rig, 0.0, 0.001)
    assert m["act2.force_N"] / m["storey2.drift_m"] == pytest.approx(693e3, rel=0.02)


def _ramp_first_yield(rig):
    rig.reset()
    n = 15000
    for i in range(n):
        rig.prescribe("act1", 0.02 * i / n)
        rig.step(1)
        if rig.read("max_plastic_rotation_rad") > 0.0:
            return rig.read("act1.force_N")
    return None


def test_first_yield_near_8_kN_at_actuator_1(rig):
    f_y = _ramp_first_yield(rig)
    assert f_y is not None and 7.5e3 <= f_y <= 9.0e3


def _cycle_energy(rig, amp_m, f_hz=1.0):
    rig.reset()
    n = int(2.0 / f_hz / rig.timestep_s)
    F, X = np.empty(n), np.empty(n)
    for i in range(n):
        rig.prescribe("act1", amp_m * np.sin(2 * np.pi * f_hz * i * rig.timestep_s))
        rig.step(1)
        F[i], X[i] = rig.read("act1.force_N"), rig.read("act1.disp_m")
    return np.trapezoid(F[n // 2:], X[n // 2:]), np.abs(F).max()


def test_hysteresis_energy_grows_past_yield(rig):
    e_el, _ = _cycle_energy(rig, 0.008)
    e1, f1 = _cycle_energy(rig, 0.016)
    e2, f2 = _cycle_energy(rig, 0.02)
    assert e_el < 1.0  # elastic: viscous only
    assert e1 > 20 * e_el and e2 > 1.5 * e1
    assert 9e3 < f1 < f2 < 12.5e3  # narrow loops around 10-11 kN (Figure 7.8)


def test_column_config_validation_and_names(rig):
    with pytest.raises(ScenarioError):
        ColumnRigConfig(storey_stiffness_N_m=(900e3, 693e3))
    with pytest.raises(ScenarioError):
        ColumnRigConfig(n_segments=1)
    with pytest.raises(ScenarioError):
        rig.apply_actuator_force("act3", 1.0)
    with pytest.raises(ScenarioError):
        rig.read("act1.velocity")


def test_prescribe_has_the_carriage_kinematics_through_the_beam_servo():
    """``prescribe(a, x0, v0, a0)``: set point x0 + v0 t + a0 t^2 / 2, as on the carriage rig.

    The beams follow through the 2e8 N/m servo, so within the servo's error
    (the column's 1.4 kN/mm against 2e8 N/m: ~0.7 %), not exactly.
    """
    rig = ColumnRig()
    rig.prescribe("act1", 1e-4, 0.0, 2.0)
    rig.prescribe("act2", 0.0, 0.01)
    rig.step(400)
    T = rig.time_s
    assert T == pytest.approx(0.04, rel=1e-9)
    assert rig.read("act1.disp_m") == pytest.approx(1e-4 + T * T, rel=0.02)
    assert rig.read("act2.disp_m") == pytest.approx(0.01 * T, rel=0.02)
    rig.release("act1")
    rig.reset()
    assert rig.read("act1.disp_m") == 0.0
    with pytest.raises(ScenarioError, match="prescribe.acc_m_s2"):
        rig.prescribe("act1", 0.0, 0.0, float("nan"))
