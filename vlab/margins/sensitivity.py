"""Which assumed input decides a stability margin: a one-at-a-time tornado.

vlab pins what the reference thesis (Oxford, multi-axis real-time
substructure testing) gives in its text and *assumes* the rest
(``docs/actuator-calibration.md``, "What is pinned, what is assumed";
:mod:`vlab.rigs.params` for the rig's bearings and springs, whose measured
values are only in Figure 3.9).  A margin that hinges on an assumed value is
a property of the assumption, not of the test.  :func:`tornado` perturbs each
assumed value down and up, one at a time, asks an edge function for the
stability edge at each, and sorts the rows by swing.

``ASSUMED`` lists the assumed inputs with their scenario keys
(``--set``), documented default, perturbation and the documentation row
they come from.  Keys that do not apply to a scenario (another plant, or a
rig whose configuration fixes the value itself) are skipped.

:data:`FIDELITY_WARNINGS` carries, per scenario, what is known about the
measured edge against the reference's (kept with the margins output).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from vlab.core.errors import ScenarioError
from vlab.rigs.params import BEARING_DAMPING_N_S_M, BEARING_FRICTION_N, SPRING_DAMPING_N_S_M

__all__ = ["AssumedParam", "ASSUMED", "TornadoRow", "tornado", "format_tornado",
           "applicable", "base_value", "FIDELITY_WARNINGS"]

_ACT = "docs/actuator-calibration.md, assumed"
_RIG = "vlab/rigs/params.py (Figure 3.9 not in the text), assumed"
_COL = "docs/rigs.md, column rig, assumed"


@dataclass(frozen=True)
class AssumedParam:
    """An assumed model input and how far to move it.

    Parameters
    ----------
    key : str
        Scenario key (``--set KEY=VALUE``), in the unit its name says.
    default : float
        The documented default (used when neither the scenario nor the
        rig configuration gives the value).
    relative : float or None
        Perturbation as a fraction of the base value (``0.5``: x0.5 and x1.5).
    absolute : float or None
        Perturbation in the key's unit (``base -/+ absolute``); exactly one of
        ``relative``/``absolute``.
    source : str
        The documentation row it comes from.
    plants : tuple of str
        Plant kinds it applies to (``scenario.plant``).
    rigs : tuple of str
        Rig kinds it applies to: ``"carriage"`` (a named carriage
        configuration), ``"specimen"`` (a Chapter 4 specimen), ``"column"``;
        ``()`` for every rig.
    minimum : float
        Lowest physical value (the low side is clipped to it).
    """

    key: str
    default: float
    relative: float | None = None
    absolute: float | None = None
    source: str = ""
    plants: tuple[str, ...] = ("mujoco",)
    rigs: tuple[str, ...] = ()
    minimum: float = 0.0

    def __post_init__(self) -> None:
        if (self.relative is None) == (self.absolute is None):
            raise ScenarioError(f"assumed.{self.key}", (self.relative, self.absolute),
                                "give exactly one of relative and absolute")
        step = self.relative if self.relative is not None else self.absolute
        if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
            raise ScenarioError(f"assumed.{self.key}", step, "perturbation must be > 0")

    def values(self, base: float) -> tuple[float, float]:
        """Low and high perturbed values around ``base`` (low clipped to ``minimum``)."""
        d = abs(base) * self.relative if self.relative is not None else float(self.absolute)
        return max(base - d, self.minimum), base + d


_CARRIAGE = ("carriage",)
_CARRIAGE_KEYS = ("rig.bearing_damping_N_s_m", "rig.coulomb_N", "rig.spring_damping_N_s_m")

#: The assumed inputs of the servo-hydraulic MuJoCo plant and its rigs.
ASSUMED: tuple[AssumedParam, ...] = (
    AssumedParam("rig.bearing_damping_N_s_m", BEARING_DAMPING_N_S_M, relative=0.5,
                 source=f"{_RIG}: bearing viscous damping (per kg of carriage)", rigs=_CARRIAGE),
    AssumedParam("rig.coulomb_N", BEARING_FRICTION_N, relative=0.5,
                 source=f"{_RIG}: bearing Coulomb friction (per kg of carriage)", rigs=_CARRIAGE),
    AssumedParam("rig.spring_damping_N_s_m", SPRING_DAMPING_N_S_M, relative=0.5,
                 source=f"{_RIG}: spring relative damping (Table 6.2)", rigs=_CARRIAGE),
    AssumedParam("actuator.seal_coulomb_N", 60.0, relative=0.5, source=f"{_ACT}: seal friction"),
    AssumedParam("actuator.seal_static_N", 120.0, relative=0.5, minimum=60.0,
                 source=f"{_ACT}: seal friction (break-away)"),
    AssumedParam("actuator.stribeck_velocity_m_s", 0.005, relative=0.5,
                 source=f"{_ACT}: seal friction (Stribeck velocity)", minimum=1e-4),
    AssumedParam("actuator.seal_viscous_N_s_m", 200.0, relative=0.5,
                 source=f"{_ACT}: seal friction (viscous)"),
    AssumedParam("controller.dp_gain", 0.45, relative=0.5, source=f"{_ACT}: delta-P stabilisation"),
    AssumedParam("controller.dp_highpass_hz", 40.0, relative=0.5, minimum=1.0,
                 source=f"{_ACT}: delta-P stabilisation (high-pass corner)"),
    AssumedParam("actuator.valve_bandwidth_hz", 200.0, relative=0.25, minimum=1.0,
                 source=f"{_ACT}: spool dynamics"),
    AssumedParam("actuator.valve_damping_ratio", 0.7, relative=0.25, minimum=0.05,
                 source=f"{_ACT}: spool dynamics (damping ratio)"),
    AssumedParam("actuator.leakage_m3_s_Pa", 2.0e-13, relative=0.5, source=f"{_ACT}: leakage"),
    AssumedParam("controller.lvdt_noise_m", 2.0e-6, relative=0.5, source=f"{_ACT}: noise (LVDT)"),
    AssumedParam("controller.load_cell_noise_N", 2.0, relative=0.5,
                 source=f"{_ACT}: noise (load cell)"),
    AssumedParam("rig.bearing_friction_N", 2.0, relative=0.5,
                 source=f"{_COL}: ball bearing under beam 2", rigs=("column",)),
    AssumedParam("rig.hinge_damping_s", 1.2e-4, relative=0.5,
                 source=f"{_COL}: hinge damping (about 1 % in the storey mode)", rigs=("column",)),
)


@dataclass(frozen=True)
class TornadoRow:
    """One assumed input moved down and up, and the edges found.

    ``edge_lo``/``edge_hi`` are in the edge function's unit, ``None`` where it
    found no edge.
    """

    key: str
    base_value: float
    value_lo: float
    value_hi: float
    edge_lo: float | None
    edge_hi: float | None
    source: str = ""

    @property
    def swing(self) -> float:
        """``|edge_hi - edge_lo|``; infinite when either side has no edge."""
        if self.edge_lo is None or self.edge_hi is None:
            return math.inf
        return abs(self.edge_hi - self.edge_lo)

    def to_dict(self) -> dict:
        """JSON-ready dictionary (``swing`` ``None`` when infinite)."""
        s = self.swing
        return {"key": self.key, "base_value": self.base_value, "value_lo": self.value_lo,
                "value_hi": self.value_hi, "edge_lo": self.edge_lo, "edge_hi": self.edge_hi,
                "swing": s if math.isfinite(s) else None, "source": self.source}


def _rig_kind(config: str | None) -> str | None:
    from vlab.rigs.configs import CONFIGS
    from vlab.rigs.specimens import SPECIMENS

    if config in CONFIGS:
        return "carriage"
    if config in SPECIMENS:
        return "specimen"
    return "column" if config == "column" else None


def _fixed_by_config(config: str, key: str) -> bool:
    """True when the configuration has no element the rig key would change."""
    from vlab.rigs.configs import CONFIGS

    cfg = CONFIGS[config]()
    if key == "rig.spring_damping_N_s_m":
        return not any(s is not None for s in cfg.springs)
    return not cfg.carriages


def applicable(param: AssumedParam, scenario) -> bool:
    """Whether ``param`` applies to a loaded :class:`~vlab.scenarios.Scenario`."""
    if scenario.get("plant") not in param.plants:
        return False
    kind = _rig_kind(scenario.get("rig.config"))
    if param.rigs and kind not in param.rigs:
        return False
    if param.key in _CARRIAGE_KEYS and kind == "carriage":
        return not _fixed_by_config(scenario.get("rig.config"), param.key)
    return True


def base_value(param: AssumedParam, scenario=None) -> float:
    """The value of ``param`` in ``scenario``: its own, its rig configuration's, or the default."""
    if scenario is None:
        return float(param.default)
    v = scenario.get(param.key)
    if isinstance(v, list) and v:
        v = v[0]
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    if param.key in _CARRIAGE_KEYS and _rig_kind(scenario.get("rig.config")) == "carriage":
        from vlab.rigs.configs import CONFIGS

        cfg = CONFIGS[scenario.get("rig.config")]()
        if param.key == "rig.spring_damping_N_s_m":
            return float(next(s for s in cfg.springs if s is not None).damping_N_s_m)
        c = cfg.carriages[0]
        return float(c.damping_N_s_m if param.key == "rig.bearing_damping_N_s_m"
                     else c.friction_N)
    return float(param.default)


def tornado(edge_fn: Callable[[list[str]], float | None], base_overrides: Sequence[str],
            assumed: Sequence[AssumedParam] = ASSUMED, *, scenario=None) -> list[TornadoRow]:
    """One-at-a-time sensitivity of a stability edge to the assumed inputs.

    Parameters
    ----------
    edge_fn : callable
        ``edge_fn(overrides) -> edge`` (``None`` when none is found), e.g. a
        measured bisection on full runs with ``overrides`` added to the
        scenario's.
    base_overrides : sequence of str
        ``KEY=VALUE`` overrides of every call; each row adds one more.
    assumed : sequence of AssumedParam
        The inputs to move (default :data:`ASSUMED`).
    scenario : str, optional
        Scenario name or path: keys that do not apply to it are skipped and
        the base values read from it.  ``None``: every input, at its default.

    Returns
    -------
    list of TornadoRow
        Sorted by decreasing swing (no edge on a side counts as the largest).
    """
    sc = None
    if scenario is not None:
        from vlab.scenarios.loader import load_scenario

        sc = load_scenario(scenario, list(base_overrides))
    rows = []
    for p in assumed:
        if sc is not None and not applicable(p, sc):
            continue
        base = base_value(p, sc)
        lo, hi = p.values(base)
        e_lo = edge_fn([*base_overrides, f"{p.key}={lo!r}"])
        e_hi = edge_fn([*base_overrides, f"{p.key}={hi!r}"])
        rows.append(TornadoRow(p.key, base, lo, hi, e_lo, e_hi, p.source))
    return sorted(rows, key=lambda r: -r.swing)


def _fmt(x: float | None) -> str:
    return "none" if x is None else f"{x:.4g}"


def format_tornado(rows: Sequence[TornadoRow], base_edge: float | None = None,
                   unit: str = "") -> str:
    """A plain-text tornado table (one row per input, largest swing first)."""
    head = ["key", "base", "low", "high", "edge(low)", "edge(high)", "swing"]
    body = [[r.key, _fmt(r.base_value), _fmt(r.value_lo), _fmt(r.value_hi), _fmt(r.edge_lo),
             _fmt(r.edge_hi), "inf" if math.isinf(r.swing) else f"{r.swing:.3g}"] for r in rows]
    widths = [max(len(x) for x in col) for col in zip(head, *body, strict=True)]
    lines = []
    if base_edge is not None or unit:
        lines.append(f"base edge: {_fmt(base_edge)} {unit}".rstrip())
    for line in [head, *body]:
        lines.append("  ".join(x.ljust(w) for x, w in zip(line, widths, strict=True)).rstrip())
    return "\n".join(lines)


#: Per scenario: what is known about its measured edge against the reference (the margins
#: output carries it; docs/actuator-calibration.md, "Section 4.2 stability edge").
FIDELITY_WARNINGS: dict[str, str] = {
    "delay-estimate": (
        "the compensation.delay_ms edge (3.1-3.15 ms measured; the reference thesis, "
        "section 4.2: between 3.0 and 3.1 ms) rests on the assumed damping of the 45 kg "
        "carriage's bearings (mass-scaled from Table 6.2; Figure 3.9 is not in the text) and "
        "springs: +/-50 % of either moves the edge between 2.94 and 3.26 ms"),
}
