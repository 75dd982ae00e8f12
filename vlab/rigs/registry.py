"""The rig registry: every ``rig.config`` name and the MuJoCo rig it builds.

Entries, in order: the carriage-rig configurations of
:data:`vlab.rigs.configs.CONFIGS` (sections 3.2-3.3, 5.3 and 6.5 of the
reference), the actuator-characterisation specimens of
:data:`vlab.rigs.specimens.SPECIMENS` (section 4.4) and ``column``, the
two-storey column rig of chapter 7.  The names are the scenario's
``rig.config`` values.  Every factory takes the configuration's keyword
arguments (``timestep_s`` for all) and returns a
:class:`~vlab.core.protocols.Rig`; carriage rigs are built without meshes
unless ``meshes=True``.
"""

from __future__ import annotations

from collections.abc import Callable

from vlab.core.protocols import Rig
from vlab.core.registry import Registry
from vlab.rigs.carriage import CarriageRig
from vlab.rigs.column import ColumnRig, ColumnRigConfig
from vlab.rigs.configs import CONFIGS
from vlab.rigs.params import CarriageRigConfig
from vlab.rigs.specimens import SPECIMENS

__all__ = ["COLUMN", "RIGS"]

#: ``rig.config`` of the chapter 7 column rig
COLUMN = "column"

RIGS = Registry("rig", key="rig.config", prefix="rig.", protocol=Rig)


def _first_line(fn: Callable) -> str:
    """The head of ``fn``'s first sentence (up to its first colon or semicolon), one line."""
    para = " ".join((fn.__doc__ or "").strip().split("\n\n")[0].split())
    return para.split(". ")[0].split(": ")[0].split("; ")[0].rstrip(".")


def _carriage(build: Callable[..., CarriageRigConfig]) -> Callable[..., CarriageRig]:
    def make(*, meshes: bool = False, **kw) -> CarriageRig:
        return CarriageRig(build(**kw), meshes=meshes)

    make.__doc__ = f"Carriage rig of :func:`{build.__module__}.{build.__name__}`."
    return make


def _column(**kw) -> ColumnRig:
    """The two-storey column rig of chapter 7 (Figure 7.1), ``ColumnRigConfig(**kw)``."""
    return ColumnRig(ColumnRigConfig(**kw))


for _name, _build in CONFIGS.items():
    RIGS.register(_name, _carriage(_build), doc=_first_line(_build))
for _name, (_build, _keys) in SPECIMENS.items():
    RIGS.register(_name, _carriage(_build), doc=_first_line(_build))
RIGS.register(COLUMN, _column, doc="Two-storey column of the 20-storey building test "
              "(chapter 7, Figure 7.1)")
