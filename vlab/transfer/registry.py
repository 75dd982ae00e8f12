"""The plant registry: the ``plant`` scenario key (section 6.2 of the reference).

* ``mujoco`` -- :class:`~vlab.transfer.servo.ServoHydraulicPlant`, the
  servo-hydraulic actuators and 8800 inner loops on a MuJoCo rig (chapter 4);
* ``ideal`` -- :class:`~vlab.transfer.plants.IdealPlant`, perfect actuators
  on a linear numerical physical substructure (no transfer-system dynamics);
* ``none`` -- :class:`~vlab.transfer.plants.NoPlant`, a purely numerical
  test (zero interface force).

The ``mujoco`` factory imports MuJoCo only when called, so the registry is
cheap to import.
"""

from __future__ import annotations

from vlab.core.protocols import Plant
from vlab.core.registry import Registry
from vlab.transfer.plants import IdealPlant, NoPlant

__all__ = ["PLANTS"]

PLANTS = Registry("plant", key="plant", protocol=Plant)


def _servo_hydraulic(*args, **kwargs):
    """Servo-hydraulic actuators on a MuJoCo rig (chapter 4): ``ServoHydraulicPlant(...)``."""
    from vlab.transfer.servo import ServoHydraulicPlant

    return ServoHydraulicPlant(*args, **kwargs)


PLANTS.register("mujoco", _servo_hydraulic,
                doc="servo-hydraulic actuators + 8800 inner loops on a MuJoCo rig (chapter 4)")
PLANTS.register("ideal", IdealPlant,
                doc="perfect actuators on a linear numerical physical substructure")
PLANTS.register("none", NoPlant, doc="no physical substructure: a purely numerical test")
