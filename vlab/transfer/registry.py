"""The plant registry: the ``plant`` scenario key (section 6.2 of the reference).

* ``mujoco`` -- :class:`~vlab.transfer.servo.ServoHydraulicPlant`, the
  servo-hydraulic actuators and 8800 inner loops on a MuJoCo rig (chapter 4);
* ``ideal`` -- :class:`~vlab.transfer.plants.IdealPlant`, perfect actuators
  on a linear numerical physical substructure (no transfer-system dynamics);
* ``none`` -- :class:`~vlab.transfer.plants.NoPlant`, a purely numerical
  test (zero interface force);
* ``benchmark`` -- :class:`~vlab.transfer.benchmark.BenchmarkPlant`, the RTHS
  benchmark's published linear transfer system and specimen (Silva et al. 2020).

The ``mujoco`` factory imports MuJoCo only when called, so the registry is
cheap to import.
"""

from __future__ import annotations

from dataclasses import dataclass

from vlab.core.params import param
from vlab.core.protocols import Plant
from vlab.core.registry import Registry
from vlab.transfer.actuator import STROKE_M, ActuatorParams
from vlab.transfer.controller import ControllerParams
from vlab.transfer.plants import IdealPlant, NoPlant

__all__ = ["MUJOCO_PLANT_TABLES", "PLANTS", "BenchmarkPlantParams", "InterlockParams",
           "MujocoRigParams"]

PLANTS = Registry("plant", key="plant", protocol=Plant)


def _servo_hydraulic(*args, **kwargs):
    """Servo-hydraulic actuators on a MuJoCo rig (chapter 4): ``ServoHydraulicPlant(...)``."""
    from vlab.transfer.servo import ServoHydraulicPlant

    return ServoHydraulicPlant(*args, **kwargs)




@dataclass(frozen=True)
class MujocoRigParams:
    """``rig.*`` of the MuJoCo plant: which rig, which actuators are the interface (chapter 3)."""

    config: str | None = param(None, doc="rig configuration (vlab.rigs.configs.CONFIGS name, "
                                         "a specimen, or column)")
    interface: list[str] = param(default_factory=lambda: ["act1"],
                                 doc="rig actuators on the numerical interface DOFs, in order")
    excitation_actuator: str | None = param(
        None, doc="rig actuator applying a physical-side sine sweep (default: a spare one)")
    spring_N_mm: float | None = param(
        None, unit="N/mm", doc="specimen spring (spring_test: 0 = bare actuator; sdof)")
    spring_hardening_N_m3: float | None = param(
        None, unit="N/m^3", doc="cubic stiffening of the spring_test specimen")
    mass_kg: float | None = param(None, unit="kg", doc="specimen mass (sdof, opposed_sdof)")
    damping_N_s_m: float | None = param(None, unit="N s/m",
                                        doc="specimen absolute damping (sdof)")
    timestep_ms: float = param(0.1, unit="ms", lo=0.0, lo_open=True,
                               doc="MuJoCo physics step (divides the 0.2 ms controller period)")




@dataclass(frozen=True)
class InterlockParams:
    """``interlock.*``: the servo-hydraulic plant's interlocks (trip the hydraulics; 3.1)."""

    stroke_mm: float = param(STROKE_M * 1e3, unit="mm", doc="stroke interlock")
    force_kN: float = param(12.5, unit="kN", doc="load-cell force interlock")
    velocity_m_s: float = param(1.67, unit="m/s", doc="piston velocity interlock")


#: the scenario tables of ``plant = "mujoco"`` (``actuator.*`` / ``controller.*``: every
#: field of ActuatorParams / ControllerParams, shared by every actuator)
MUJOCO_PLANT_TABLES = {"rig.": MujocoRigParams, "actuator.": ActuatorParams,
                       "controller.": ControllerParams, "interlock.": InterlockParams}

PLANTS.register("mujoco", _servo_hydraulic, params=MUJOCO_PLANT_TABLES,
                doc="servo-hydraulic actuators + 8800 inner loops on a MuJoCo rig (chapter 4)")
PLANTS.register("ideal", IdealPlant,
                doc="perfect actuators on a linear numerical physical substructure")
PLANTS.register("none", NoPlant, doc="no physical substructure: a purely numerical test")


@dataclass(frozen=True)
class BenchmarkPlantParams:
    """``benchmark.*``: the RTHS benchmark's plant and its evaluation (Silva et al. 2020)."""

    noise: bool = param(True, doc="the benchmark's sensor noise (16 um and 2.2 N rms at 4096 Hz)")
    perturbed_plants: int = param(20, lo=0, doc="perturbed plants of the J1-J9 robustness set "
                                                "(seeded draws; 0: the nominal plant only)")


def _benchmark(*args, **kwargs):
    """The RTHS benchmark's transfer system and specimen: ``BenchmarkPlant(...)``."""
    from vlab.transfer.benchmark import BenchmarkPlant

    return BenchmarkPlant(*args, **kwargs)


PLANTS.register("benchmark", _benchmark, params={"benchmark.": BenchmarkPlantParams},
                doc="the RTHS benchmark's linear transfer system and specimen (Silva et al. 2020)")
