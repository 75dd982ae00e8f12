"""Every plant and every rig honours its protocol (vlab.contracts.physical).

Runs :func:`check_plant` over every :data:`vlab.transfer.PLANTS` entry
(small instances) and :func:`check_rig` over every :data:`vlab.rigs.RIGS`
entry, and shows that the checkers catch the broken promises they are for:
a plant whose ``reset`` does not rewind its transducer noise (the defect the
servo-hydraulic plant had), a ``measure`` with side effects, a rig whose
``reset`` forgets a state.
"""

import numpy as np
import pytest

from vlab.contracts import ContractError
from vlab.contracts.physical import check_plant, check_rig
from vlab.numerical.benchmark_problem import nominal_params
from vlab.rigs import RIGS
from vlab.transfer import PLANTS, NoPlant, physical_chain
from vlab.transfer.controller import Transducer

SUB_S = 2e-4

#: small instances of every plant entry (the column rig behind the servo-hydraulic plant too)
PLANT_CASES = {
    "mujoco": lambda: PLANTS.make("mujoco", RIGS.make("sdof"), ("act1",), sub_step_s=SUB_S),
    "mujoco-column": lambda: PLANTS.make("mujoco", RIGS.make("column"), ("act1", "act2"),
                                         sub_step_s=SUB_S, force_scale=4.0),
    "ideal": lambda: PLANTS.make("ideal", physical_chain([151.0], [317e3, 290e3], 10.0), SUB_S),
    "none": lambda: PLANTS.make("none", 2, SUB_S),
    "benchmark": lambda: PLANTS.make("benchmark", nominal_params(), 1.0 / 4096.0),
}

#: the column's beams follow the prescribed set point through a 2e8 N/m servo
#: (tracking error ~5 um after the 1 mm step of the check); the carriage rods exactly
RIG_TOLERANCE_M = {"column": 2e-5}


def test_every_plant_entry_has_a_contract_case():
    assert {case.split("-")[0] for case in PLANT_CASES} == set(PLANTS.names())


@pytest.mark.parametrize("case", sorted(PLANT_CASES))
def test_plant_honours_the_plant_contract(case):
    report = check_plant(PLANT_CASES[case]())
    assert report["linear_model"] in ("ok", "not yet")


@pytest.mark.parametrize("name", RIGS.names())
def test_rig_honours_the_rig_contract(name):
    check_rig(RIGS.make(name), tolerance_m=RIG_TOLERANCE_M.get(name, 1e-9))


def test_rig_entries_are_every_rig_config_name():
    from vlab.rigs.configs import CONFIGS
    from vlab.rigs.specimens import SPECIMENS

    assert RIGS.names() == [*CONFIGS, *SPECIMENS, "column"]
    assert RIGS.key == "rig.config"


# ------------------------------------------------------------- the checkers catch defects
def test_check_plant_fails_when_reset_does_not_rewind_the_noise(monkeypatch):
    plant = PLANT_CASES["mujoco"]()  # 2 um LVDT and 2 N load-cell noise by default
    monkeypatch.setattr(Transducer, "reset", lambda self: None)  # the old reset()
    with pytest.raises(ContractError, match="second run after reset"):
        check_plant(plant)


class _PeekingPlant(NoPlant):
    """A plant whose measure() advances its clock: a side effect."""

    def measure(self):
        self.time_s += 1e-12
        return super().measure()


def test_check_plant_fails_on_a_measure_with_side_effects():
    with pytest.raises(ContractError, match="measure"):
        check_plant(_PeekingPlant(1, SUB_S))


def test_check_rig_fails_when_reset_keeps_a_state(monkeypatch):
    rig = RIGS.make("sdof")
    reset = type(rig).reset

    def leaky_reset(self):
        reset(self)
        self.data.qpos[0] += 1e-9

    monkeypatch.setattr(type(rig), "reset", leaky_reset)
    with pytest.raises(ContractError):
        check_rig(rig)


def test_check_rig_fails_when_the_rod_does_not_follow_the_prescription(monkeypatch):
    rig = RIGS.make("sdof")
    prescribe = type(rig).prescribe
    monkeypatch.setattr(type(rig), "prescribe",
                        lambda self, n, x, v=0.0, a=0.0: prescribe(self, n, x, v))  # drops acc
    with pytest.raises(ContractError, match="prescribed"):
        check_rig(rig)


def test_servo_plant_second_run_after_reset_repeats_the_noisy_measurements():
    plant = PLANT_CASES["mujoco"]()
    runs = []
    for _ in range(2):
        plant.reset(np.zeros(1))
        out = []
        for k in range(10):
            plant.command(np.array([1e-4 * k]))
            plant.advance()
            m = plant.measure()
            out.append((m.disp_m[0], m.force_N[0]))
        runs.append(out)
    assert runs[0] == runs[1]
    assert len({f for _, f in runs[0]}) > 5  # noisy load-cell readings, not a constant
