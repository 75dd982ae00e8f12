"""The column rig as a hybrid plant: the 20-storey building under El Centro (chapter 7)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import eigh

from vlab.numerical.buildings import building_20storey
from vlab.rigs.column import ColumnRig
from vlab.scenarios import load_scenario
from vlab.scenarios.build import build_experiment
from vlab.transfer.servo import ServoHydraulicPlant


def _push(rig, f1_N, f2_N, n=20000, settle=6000):
    """Quasi-static force ramp on the two piston rods, then hold (force control)."""
    for i in range(n):
        rig.apply_actuator_force("act1", f1_N * (i + 1) / n)
        rig.apply_actuator_force("act2", f2_N * (i + 1) / n)
        rig.step(1)
    rig.step(settle)


def test_handle_load_cell_is_the_rig_force_readout_and_the_column_stiffness():
    rig = ColumnRig()
    rig.reset()
    _push(rig, 3.0e3, 1.5e3)  # storey-1 shear 4.5 kN: elastic (first yield ~8 kN)
    d = rig.data
    assert rig.read("max_plastic_rotation_rad") == 0.0
    K, _ = rig.interface_stiffness(["act1", "act2"])
    x = np.array([rig.read("act1.disp_m"), rig.read("act2.disp_m")])
    for j, (name, f_applied) in enumerate((("act1", 3.0e3), ("act2", 1.5e3))):
        h = rig.actuator_handle(name)
        f_lc = h.load_cell(d)
        assert f_lc == pytest.approx(rig.read(f"{name}.force_N"), rel=1e-12)
        assert f_lc == pytest.approx(f_applied, rel=2e-3)  # rod in equilibrium: cell = motor
        linear = h.load_cell_mass_kg * d.qacc[h.dof] + h.wq @ d.qpos + h.wv @ d.qvel
        assert linear == pytest.approx(f_lc, rel=0.01)  # small-rotation linearisation
        assert (K @ x)[j] == pytest.approx(f_lc, rel=0.03)  # 702 / 693 N/mm storeys
    # past first yield the linear column over-predicts; the load cell still reads the force
    rig.reset()
    _push(rig, 6.0e3, 3.0e3)
    assert rig.read("max_plastic_rotation_rad") > 0.0
    x = np.array([rig.read("act1.disp_m"), rig.read("act2.disp_m")])
    assert rig.actuator_handle("act1").load_cell(rig.data) == pytest.approx(6.0e3, rel=2e-3)
    assert (K @ x)[0] > 1.05 * 6.0e3


def test_servo_plant_reads_the_rig_load_cell():
    rig = ColumnRig()
    plant = ServoHydraulicPlant(rig, ("act1", "act2"), sub_step_s=2e-4)
    plant.reset()
    for i in range(500):
        plant.command(np.array([1e-3, 2e-3]) * min(1.0, i / 250))
        plant.advance()
    for name in ("act1", "act2"):
        st = plant.channel_state(name)
        assert st["load_cell_N"] == pytest.approx(rig.read(f"{name}.load_cell_N"), rel=1e-12)
    assert abs(plant.channel_state("act2")["load_cell_N"]) > 300.0  # 693 N/mm x ~1 mm drift


def _emulated_first_frequency_hz() -> float:
    b = building_20storey(0.4)
    K = b.numerical.K0.copy()
    K[:2, :2] += b.physical_stiffness_N_m
    return float(np.sqrt(eigh(K, b.numerical.M, eigvals_only=True)[0]) / (2 * np.pi))


@pytest.fixture(scope="module")
def short_run():
    exp = build_experiment(load_scenario("column-elcentro", ["duration_s=3"]))
    return exp, exp.executive.run(exp.duration_s)


def test_short_hybrid_run_is_stable_and_tracks(short_run):
    exp, res = short_run
    assert res.status == "completed" and res.stable
    assert exp.notes["rig"]["interface"] == ["act1", "act2"]
    ref = build_experiment(load_scenario("column-elcentro", ["duration_s=3", "plant=none"]))
    ref_res = ref.executive.run(3.0)
    peak = np.abs(res.d_act).max(axis=0)
    peak_ref = np.abs(ref_res.main_disp_m[:, :2]).max(axis=0)
    assert 1e-3 < peak[0] < peak[1] < 2e-2  # floors 1 and 2: millimetres
    np.testing.assert_allclose(peak, peak_ref, rtol=0.1)  # all-numerical building
    keep = res.time_s > 0.5
    err = res.d_act[keep] - res.d_des[keep]
    rel = np.sqrt((err**2).mean(0) / (res.d_des[keep] ** 2).mean(0))
    assert np.all(rel < 0.03)
    # the fed-back force is the column's: -4 K_col d (second-floor actuator carries it)
    K = 4 * ColumnRig().interface_stiffness(["act1", "act2"])[0]
    f_col = -(res.d_act[keep] @ K.T)
    f2_err = np.sqrt(((res.force_N[keep, 1] - f_col[:, 1]) ** 2).mean())
    assert f2_err < 0.15 * np.sqrt((f_col[:, 1] ** 2).mean())


def test_first_mode_in_the_interface_spectrum():
    """A 12 s run: the floor-2 response peaks at the emulated first frequency (~0.47 Hz)."""
    exp = build_experiment(load_scenario("column-elcentro", ["duration_s=12"]))
    res = exp.executive.run(exp.duration_s)
    assert res.status == "completed"
    dt = float(res.time_s[1] - res.time_s[0])
    y = res.d_act[:, 1] - res.d_act[:, 1].mean()
    spec = np.abs(np.fft.rfft(y * np.hanning(y.size), 1 << 19))
    f = np.fft.rfftfreq(1 << 19, dt)
    band = (f > 0.2) & (f < 5.0)
    f_peak = f[band][np.argmax(spec[band])]
    f1 = _emulated_first_frequency_hz()
    assert 0.45 < f1 < 0.5
    assert f_peak == pytest.approx(f1, abs=0.03)
