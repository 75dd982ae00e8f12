"""Physical substructures of vlab: MuJoCo models of the laboratory rigs.

* :class:`CarriageRig` -- the three-carriage development rig (sections
  3.2-3.3, 5.3 and 6.5 of the reference thesis), with named configurations in
  :mod:`vlab.rigs.configs`;
* :class:`ColumnRig` -- the two-storey column rig of the 20-storey building
  test (chapter 7, Figure 7.1);
* :data:`RIGS` -- the registry of every ``rig.config`` name;
* :mod:`vlab.rigs.measure` -- virtual property measurements (section 3.2.5).

The rigs are reached by names (interface points and readouts), never by raw
MuJoCo indices.  This layer imports MuJoCo, numpy, scipy, trimesh and
:mod:`vlab.core` only.
"""

from vlab.rigs.carriage import CarriageRig, mj_step_cost_us
from vlab.rigs.column import ColumnRig, ColumnRigConfig
from vlab.rigs.configs import CONFIGS, make_rig
from vlab.rigs.params import CarriageRigConfig, CarriageSpec, EndSpec, SpringSpec
from vlab.rigs.registry import RIGS

__all__ = [
    "CONFIGS",
    "RIGS",
    "CarriageRig",
    "CarriageRigConfig",
    "CarriageSpec",
    "ColumnRig",
    "ColumnRigConfig",
    "EndSpec",
    "SpringSpec",
    "make_rig",
    "mj_step_cost_us",
]
