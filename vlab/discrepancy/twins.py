"""The registry of discrepancy twins (``discrepancy.twin``; docs/discrepancy.md).

Each entry is a twin of one lab rig, built from a scenario by its factory
(``Twin.from_scenario``), and satisfies :class:`vlab.core.protocols.Twin`.
:func:`run_discrepancy` is the whole ``vlab discrepancy`` command below its
argument parsing: build the twin the scenario names, run its workflow, write
``findings.json``, ``report.html`` and ``model.toml``.
"""

from __future__ import annotations

from collections.abc import Callable

from vlab.core.errors import ScenarioError
from vlab.core.protocols import Twin as TwinProtocol
from vlab.core.registry import Registry
from vlab.discrepancy.actuator_twin import ActuatorTwin
from vlab.discrepancy.column_twin import ColumnTwin
from vlab.discrepancy.twin import Twin

__all__ = ["TWINS", "run_discrepancy", "twin_from_scenario"]

#: The twins of ``vlab discrepancy``, chosen by the scenario key ``discrepancy.twin``.
TWINS = Registry("twin", key="discrepancy.twin", prefix="discrepancy.", protocol=TwinProtocol)


def twin_from_scenario(sc) -> Twin:
    """The nominal carriage :class:`~vlab.discrepancy.twin.Twin` of a scenario's ``rig.*`` keys."""
    return Twin.from_scenario(sc)


def _column_from_scenario(sc) -> ColumnTwin:
    """The nominal :class:`ColumnTwin` (``rig.config`` must be ``column``)."""
    if sc.get("rig.config", "column") != "column":
        raise ScenarioError("rig.config", sc.get("rig.config"),
                            "discrepancy.twin = column needs rig.config = column")
    return ColumnTwin.from_scenario(sc)


TWINS.register("carriages", twin_from_scenario,
               doc="three-carriage rig driven by actuator 1 (sections 3.2.5, 5.3.3)")
TWINS.register("actuator", ActuatorTwin.from_scenario,
               doc="servo-hydraulic actuator alone, open loop (chapter 4)")
TWINS.register("column", _column_from_scenario,
               doc="two-storey column rig, both beams prescribed (chapter 7)")


def _workflows() -> dict[type, Callable]:
    """Twin class -> ``run_cli(sc, twin, measured_path, out_dir, max_effects, log)``."""
    from vlab.discrepancy import actuator, column, workflow

    return {Twin: workflow.run_cli, ActuatorTwin: actuator.run_cli, ColumnTwin: column.run_cli}


def run_discrepancy(sc, measured_path, out_dir, max_effects: int | None = None,
                    log: Callable[[str], None] | None = None) -> dict:
    """Run the discrepancy workflow of the scenario's twin on a lab record.

    Parameters
    ----------
    sc : Scenario
        Names the twin (``discrepancy.twin``, default ``carriages``), its
        nominal values and the workflow settings (``discrepancy.*``).
    measured_path : path
        The lab CSV (SI units).
    out_dir : path
        Folder of ``findings.json``, ``report.html``, ``model.toml`` (written
        only when everything succeeded).
    max_effects : int, optional
        ``--max-effects`` (overrides ``discrepancy.max_effects``).
    log : callable, optional
        One-line progress messages.

    Returns
    -------
    dict
        The findings.

    Raises
    ------
    ScenarioError
        Naming the bad key, column or value (nothing is written).
    """
    entry = TWINS.entry(sc.get("discrepancy.twin", "carriages"))
    if max_effects is not None and max_effects < 0:
        raise ScenarioError("--max-effects", max_effects, "must be >= 0")
    twin = entry.factory(sc)
    return _workflows()[type(twin)](sc, twin, measured_path, out_dir, max_effects,
                                    log or (lambda _m: None))
