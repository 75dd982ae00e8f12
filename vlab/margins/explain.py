"""Why a measured margin differs from the predicted one: switch each missing effect off.

The linear loop (:mod:`vlab.margins.loop`) leaves out what a linear model
cannot hold: dry friction (seals, bearings, sliders), the non-linearity of
the numerical model (yielding springs: the analysis takes the initial
stiffness) and the frequency dependence of the actuator's delay and
amplitude with the specimen attached (control--structure interaction; the
pure-delay transfer model has none).  When the measured edge and the
analytical one differ by more than :data:`THRESHOLD`, :func:`explain`
repeats the measurement with each effect switched off in the simulation and
reports which one moves the measured edge to the analytical one.
Control--structure interaction cannot be switched off in the MuJoCo plant;
the analysis carries it instead with the identified transfer model
(``transfer = "identified"``, :mod:`vlab.margins.identify`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from vlab.scenarios import load_scenario

__all__ = ["EFFECTS", "THRESHOLD", "differs", "explain", "switch_offs"]

#: Relative difference between measured and analytical edges that calls for an explanation.
THRESHOLD = 0.20

#: effect -> overrides that switch it off in the simulation (where the scenario has it)
EFFECTS: dict[str, tuple[str, ...]] = {
    "friction": ("actuator.seal_coulomb_N=0.0", "actuator.seal_static_N=0.0",
                 "rig.bearing_friction_N=0.0"),
    "non-linearity": ("numerical.nonlinear=false",),
}


def differs(measured: float | None, analytical: float | None,
            threshold: float = THRESHOLD) -> bool:
    """``True`` when both edges exist and differ by more than ``threshold`` (relative)."""
    if measured is None or analytical is None or analytical == 0:
        return False
    return abs(measured - analytical) > threshold * abs(analytical)


def switch_offs(scenario: str, overrides: Sequence[str] = ()) -> dict[str, list[str]]:
    """The effects present in ``scenario`` and the overrides that remove each."""
    sc = load_scenario(scenario, list(overrides))
    out = {}
    if sc.get("plant") == "mujoco":
        out["friction"] = list(EFFECTS["friction"])
    if sc.values.get("numerical.nonlinear", False):
        out["non-linearity"] = list(EFFECTS["non-linearity"])
    return out


def explain(scenario: str, overrides: Sequence[str], measured: float | None,
            analytical: float | None, edge_fn: Callable[[list[str]], float | None]
            ) -> list[dict]:
    """Re-measure the edge with each missing effect off; which one closes the gap.

    Parameters
    ----------
    scenario, overrides
        The scenario and its ``--set`` overrides.
    measured, analytical : float or None
        The two edges (the key's unit).
    edge_fn : callable
        ``edge_fn(overrides) -> edge or None``: the measured edge for extra
        overrides (full runs).

    Returns
    -------
    list of dict
        One row per effect: ``effect``, ``overrides``, ``measured`` (the edge
        with it off), ``gap_before``, ``gap_after`` (``|measured - analytical|``),
        ``explains`` (the gap shrinks to within the threshold).  Empty when
        the edges agree within :data:`THRESHOLD`.
    """
    if not differs(measured, analytical):
        return []
    rows = []
    for effect, extra in switch_offs(scenario, overrides).items():
        edge = edge_fn([*overrides, *extra])
        after = None if edge is None else abs(edge - analytical)
        rows.append({"effect": effect, "overrides": extra, "measured": edge,
                     "gap_before": abs(measured - analytical), "gap_after": after,
                     "explains": after is not None and not differs(edge, analytical)})
    return rows
