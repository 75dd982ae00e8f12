"""``plant = "mujoco"`` from scenario files: open-loop Chapter 4 tests and the hybrid mdof10."""

from __future__ import annotations

import numpy as np
import pytest

from vlab.analysis.metrics import zero_crossing_delays
from vlab.cli import main
from vlab.core.errors import ScenarioError
from vlab.scenarios import load_scenario
from vlab.scenarios.build import build_experiment


def _run(name, *sets):
    exp = build_experiment(load_scenario(name, list(sets)))
    return exp, exp.executive.run(exp.duration_s)


def _zc_ms(res, t_min):
    keep = res.time_s > t_min
    d = zero_crossing_delays(res.time_s[keep], res.d_des[keep, 0], res.d_act[keep, 0])
    return 1e3 * float(np.mean(d))


def test_bare_actuator_scenario_delay_is_a_few_ms():
    exp, res = _run("actuator-bare", "duration_s=4.0")
    assert exp.actuator_names == ["act1"] and res.status == "completed"
    assert 3.5 < _zc_ms(res, 1.0) < 6.5


def test_stiffer_specimen_scenario_is_slower():
    sets = ("duration_s=3.0", "excitation.f_start_hz=1.0")
    _, soft = _run("actuator-stiffness", *sets, "rig.spring_N_mm=0")
    _, stiff = _run("actuator-stiffness", *sets, "rig.spring_N_mm=1500")
    assert _zc_ms(stiff, 0.5) > _zc_ms(soft, 0.5) + 0.5
    # the load cell reads the spring: |F| ~ k |x|
    assert np.max(np.abs(stiff.force_N)) == pytest.approx(1.5e6 * 3e-3, rel=0.1)


def test_mdof10_on_the_rig_prediction_reduces_synchronisation_error():
    """Section 5.2: forward prediction by about the actuator delay shrinks the error."""
    base = ("duration_s=4.0",)
    _, plain = _run("mdof10", *base, "compensation.delay_ms=0")
    _, comp = _run("mdof10", *base, "compensation.delay_ms=5")
    assert plain.status == comp.status == "completed"

    def err(r):
        keep = r.time_s > 1.0
        return float(np.sqrt(np.mean((r.d_act[keep, 0] - r.d_des[keep, 0]) ** 2)))
    assert err(comp) < 0.6 * err(plain)


@pytest.mark.parametrize(("sets", "key"), [
    (["rig.config=nowhere"], "rig.config"),
    (['rig.interface=["act9"]'], "rig.interface"),
    (["controller.p_gain=-1.0"], "controller.p_gain"),
    (["actuator.supply_pressure_Pa=-5.0"], "actuator.supply_pressure_Pa"),
    (["rig.spring_N_mm=-3"], "rig.spring_N_mm"),
    (["experiment=closed"], "experiment"),
])
def test_bad_mujoco_keys_name_the_key(sets, key):
    with pytest.raises(ScenarioError) as err:
        build_experiment(load_scenario("actuator-bare", sets))
    assert err.value.key == key


def test_cli_exit_2_on_bad_controller_value(tmp_path, capsys):
    rc = main(["run", "actuator-bare", "--set", "controller.bits=99", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "controller.bits" in err[0]


def test_offset_command_ramps_to_the_mean_position_then_sweeps():
    exp, res = _run("actuator-bare", "duration_s=3.0", "excitation.offset_mm=20",
                    "excitation.ramp_s=1.0")
    assert exp.notes["rig"]["centre_m"] == pytest.approx(0.02)
    at = np.searchsorted(res.time_s, 1.0)
    assert res.d_com[at, 0] == pytest.approx(0.02, abs=1e-4)
    assert np.all(np.abs(res.d_com[: at, 0]) <= 0.02 + 1e-12)
    late = res.time_s > 1.5
    assert np.mean(res.d_act[late, 0]) == pytest.approx(0.02, abs=1e-3)


def test_unused_rig_actuator_is_held_under_control():
    exp, res = _run("actuator-opposition", "duration_s=1.0")
    assert exp.notes["rig"]["held"] == ["act2"]
    held = exp.executive.plant.channel_state("act2")
    assert abs(held["disp_m"]) < 2e-4  # pushed by the specimen, it stays near its position


def test_triangle_wave_is_piecewise_linear():
    from vlab.hybrid.excitation import TriangleWave

    w = TriangleWave(6e-3, 2.0, 10.0)
    assert float(w(0.0)[0][0]) == pytest.approx(0.0, abs=1e-15)
    assert float(w(0.125)[0][0]) == pytest.approx(6e-3)
    assert float(w(0.375)[0][0]) == pytest.approx(-6e-3)
    assert float(w(0.0625)[1][0]) == pytest.approx(4 * 6e-3 * 2.0)


def test_discrepancy_rig_keys_reach_the_rig_and_nowhere_else():
    sets = ["rig.config=discrepancy_rig", "rig.coulomb_N=25.0", "duration_s=1.0"]
    exp = build_experiment(load_scenario("actuator-opposition", sets))
    rig = exp.executive.plant.rig
    assert [c.friction_N for c in rig.config.carriages] == [25.0, 25.0, 25.0]
    with pytest.raises(ScenarioError) as err:
        build_experiment(load_scenario("actuator-opposition", ["rig.coulomb_N=25.0"]))
    assert err.value.key == "rig.coulomb_N"
