"""The scenario schema, generated from parameter dataclasses and registries.

Every scenario key is declared once, as a field made with
:func:`vlab.core.params.param` (type, default, unit, bounds, one-line doc):

* the scenario layer's own sections below (:class:`TopLevel`,
  :class:`PhysicalSection`, :class:`ExcitationSection`, ...);
* the parameters dataclass of every entry of every registry in
  :data:`vlab.core.registry.REGISTRIES` (key ``registry.prefix + field``),
  and the registry's selector key (``numerical.model``,
  ``excitation.kind``, ...) with the registered names as its choices;
* the sources in :func:`_legacy_sources`, until their component's
  registry declares them.

From these, :data:`SCHEMA` (dotted key -> (types, description), what the
loader checks), :data:`FIELD_DEFAULTS` (the value
:meth:`~vlab.scenarios.loader.Scenario.get` falls back to when a key is
unset) and :data:`DEFAULTS` (the defaults written into every run's
``scenario.toml``) are generated, and :func:`markdown_table` renders the
key table of ``docs/scenarios.md`` (``python -m vlab.scenarios.schema
--markdown``).

Two notions of default are kept apart: :data:`DEFAULTS` is the fixed set of
keys every scenario carries (:data:`WRITTEN`); :data:`FIELD_DEFAULTS` is the
default of every field that has one.  A key whose default depends on other
keys (``numerical.right``, ``excitation.ramp_s``, ...) has none here: the
builder states that logic and the field's doc says so.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib
import json
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from vlab.core.params import ParamInfo, param, param_info
from vlab.core.registry import REGISTRIES, Registry
from vlab.transfer.actuator import STROKE_M
from vlab.transfer.layout import COMPILED, KERNELS
from vlab.transfer.registry import PLANTS as TRANSFER_PLANTS

__all__ = [
    "DEFAULTS",
    "FIELD_DEFAULTS",
    "KEYS",
    "PLANTS",
    "SCHEMA",
    "STRING_LISTS",
    "WRITTEN",
    "CompensationSection",
    "ExcitationSection",
    "Key",
    "NumericalSection",
    "OppositionSection",
    "PhysicalSection",
    "SafetySection",
    "TasksSection",
    "TopLevel",
    "markdown_table",
    "unused_setting",
]

#: modules whose import fills the registries below
_COMPONENT_MODULES = (
    "vlab.numerical.builders",
    "vlab.numerical.buildings",
    "vlab.numerical.benchmark_problem",
    "vlab.numerical.integrators",
    "vlab.hybrid.excitation",
    "vlab.hybrid.generator",
    "vlab.hybrid.taskcost",
    "vlab.compensation",
    "vlab.transfer.registry",
)

#: roles of the registries the schema is generated from -- an explicit list, so the
#: schema does not depend on what else happens to be imported (the rig and twin
#: registries import MuJoCo: ``rig.config`` is the MuJoCo plant's key, the twins'
#: keys come from the legacy source below)
_SCHEMA_ROLES = ("integrator", "numerical model", "excitation", "plant", "predictor",
                 "estimator", "outer loop", "generator", "cost model")

#: plants of ``plant`` (:data:`vlab.transfer.registry.PLANTS`)
PLANTS = tuple(TRANSFER_PLANTS.names())

_POSITIVE = {"lo": 0.0, "lo_open": True}


# ----------------------------------------------------------- scenario sections
@dataclass(frozen=True)
class TopLevel:
    """Top-level keys: clocks, duration, what is tested (section 6.2 clocks)."""

    name: str | None = param(None, doc="scenario name (default: the file's stem)")
    description: str | None = param(None, doc="one-line description")
    integrator: str = param("newmark-explicit", doc="time integrator")
    main_step_ms: float = param(5.0, unit="ms", **_POSITIVE, doc="main (integration) step T")
    sub_step_ms: float = param(0.2, unit="ms", **_POSITIVE,
                               doc="sub-step t (controller rate; divides T)")
    duration_s: float = param(10.0, unit="s", **_POSITIVE, doc="experiment duration")
    plant: str = param("mujoco", choices=PLANTS,
                       doc="physical substructure and transfer system")
    experiment: str = param("hybrid", choices=("hybrid", "open-loop"),
                            doc="hybrid test, or commands straight to the actuators")
    seed: int = param(0, doc="measurement-noise seed")
    kernels: str = param(COMPILED, choices=KERNELS,
                         doc="hot path: compiled kernels (numba), or the plain-Python reference "
                             "(same results)")


@dataclass(frozen=True)
class NumericalSection:
    """``numerical.*``: the model (its parameters come from its registry entry)."""

    model: str | None = param(None, doc="numerical substructure")


@dataclass(frozen=True)
class PhysicalSection:
    """``physical.*``: the linear physical chain of ``plant = "ideal"``.

    With neither ``masses_kg`` nor ``springs_N_mm`` set, an ``emulated-mdof``
    scenario takes the emulated system's physical part; else ``masses_kg``
    defaults to none (a spring-only chain).
    """

    model: str = param("chain", choices=("chain",),
                       doc="masses between springs from the interface to the support")
    masses_kg: list[float] | None = param(None, unit="kg", lo=0.0, lo_open=True,
                                          doc="physical masses")
    springs_N_mm: list[float] | None = param(
        None, unit="N/mm", lo=0.0, doc="physical spring rates from the interface side")
    spring_damping_N_s_m: float = param(0.0, unit="N s/m", lo=0.0,
                                        doc="relative damping per physical spring")
    absolute_damping_N_s_m: float = param(0.0, unit="N s/m", lo=0.0,
                                          doc="absolute damping per physical mass")
    force_scale: float = param(1.0, lo=0.0, lo_open=True,
                               doc="interface force multiplier (e.g. 4 columns)")


@dataclass(frozen=True)
class ExcitationSection:
    """``excitation.*`` beside the waveform's own parameters (open-loop centring).

    ``ramp_s`` defaults to 1 s with an ``offset_mm`` and 0 s without.
    """

    kind: str = param("none", doc="excitation")
    offset_mm: float = param(0.0, unit="mm", doc="mean piston position of an open-loop test")
    ramp_s: float | None = param(None, unit="s", lo=0.0,
                                 doc="time to ramp to the offset before the waveform "
                                     "(default 1 with an offset, else 0)")


@dataclass(frozen=True)
class CompensationSection:
    """``compensation.*`` shared by every scheme (section 2.3 delay compensation)."""

    predictor: str = param("poly3", doc="delay-compensation predictor")
    estimator: str = param("constant", doc="delay / amplitude estimator")
    delay_ms: float = param(0.0, unit="ms", doc="delay estimate for forward prediction")
    amplitude_factor: float = param(1.0, lo=0.0, lo_open=True, doc="amplitude factor")


@dataclass(frozen=True)
class SafetySection:
    """``safety.*``: the executive's abort limits."""

    stroke_mm: float = param(STROKE_M * 1e3, unit="mm", lo=0.0, lo_open=True,
                             doc="actuator stroke limit")
    max_displacement_m: float = param(5.0, unit="m", lo=0.0, lo_open=True,
                                      doc="divergence limit on numerical displacements")


@dataclass(frozen=True)
class OppositionSection:
    """``opposition.*``: a second actuator opposing an open-loop test (section 4.4.9)."""

    actuator: str | None = param(None, doc="opposing rig actuator")
    amplitude_mm: float | None = param(None, unit="mm", lo=0.0,
                                       doc="opposing sine-sweep amplitude")
    f_start_hz: float = param(0.0, unit="Hz", lo=0.0, doc="opposing sine-sweep start frequency")
    f_end_hz: float | None = param(None, unit="Hz", lo=0.0,
                                   doc="opposing sine-sweep end frequency")


@dataclass(frozen=True)
class TasksSection:
    """``tasks.*`` selectors (section 6.2); each model's parameters come from its registry entry."""

    cost_model: str = param("none", doc="task-cost model (none alias zero)")
    generator: str = param("continuity", doc="sub-step generator (Eq. 6.1-6.3, 6.2.5)")


_SECTIONS: tuple[tuple[str, type], ...] = (
    ("", TopLevel), ("numerical.", NumericalSection), ("physical.", PhysicalSection),
    ("excitation.", ExcitationSection), ("compensation.", CompensationSection),
    ("safety.", SafetySection),
    ("opposition.", OppositionSection), ("tasks.", TasksSection),
)

#: keys written with their default into every scenario (``Scenario.nested``)
WRITTEN = ("integrator", "main_step_ms", "sub_step_ms", "duration_s", "plant",
           "compensation.predictor", "compensation.estimator", "compensation.delay_ms",
           "compensation.amplitude_factor", "excitation.kind")

#: list-valued keys that hold names, not numbers
STRING_LISTS = frozenset({"rig.interface"})


# -------------------------------------------------------------- legacy sources
_NUM = (int, float)
_LIST = (list,)


def _discrepancy_keys() -> dict[str, tuple[tuple[type, ...], str]]:
    """``rig.*`` of the discrepancy twins and ``discrepancy.*`` (docs/discrepancy.md)."""
    out: dict[str, tuple[tuple[type, ...], str]] = {
        f"rig.{key}": ((int, float, list), desc) for key, desc in (
            ("masses_kg", "carriage moving masses, kg (one or 3 numbers)"),
            ("springs_N_m", "spring rates k0..k3 from actuator 1, N/m (one or 4 numbers)"),
            ("spring_damping_N_s_m", "relative damping per spring, N s/m (one or 4; one or one per "
                                     "spring slot on any carriage configuration)"),
            ("bearing_damping_N_s_m", "absolute (bearing) damping per carriage, N s/m (one or 3; "
                                      "any carriage configuration)"),
            ("coulomb_N", "bearing Coulomb friction per carriage, N (one or 3; any carriage "
                          "configuration)"),
            ("hardening_N_m3", "cubic spring hardening k3, N/m^3 (one or 4)"),
            ("backlash_m", "total free play per spring, m (one or 4)"),
            ("hysteresis_k_N_m", "Jenkins element stiffness per spring, N/m (one or 4)"),
            ("hysteresis_fy_N", "Jenkins element slip force per spring, N (one or 4)"),
            ("gap_m", "gapped stop free travel per carriage, m (< 0: none; one or 3)"),
            ("gap_k_N_m", "gapped stop stiffness per carriage, N/m (one or 3)"),
            ("gap_side", "gapped stop side per carriage: +1, -1 or 0 (one or 3)"))}
    out.update({
        "rig.stiffness_scale": (_NUM, "factor on every spring rate of a named carriage "
                                      "configuration (-; 1 = as built; the physical stiffness "
                                      "ratio)"),
        "rig.storey_stiffness_N_m": (_LIST, "column: linear storey stiffnesses, N/m "
                                            "(two; 702e3, 693e3)"),
        "rig.ei_factor": (_LIST, "column: factor on the column EI per storey (two; 1 = nominal)"),
        "rig.connection_stiffness_Nm_rad": (_LIST, "column: extra end-connection rotational "
                                            "stiffness per storey, N m/rad (two; 1e30 = none)"),
        "rig.storey_fy_MPa": (_LIST, "column: yield stress per storey, MPa (two)"),
        "rig.fy_MPa": (_NUM, "column: yield stress of both storeys, MPa (340)"),
        "rig.bearing_friction_N": (_NUM, "column: ball-bearing friction under the beam 2, N (2)"),
        "rig.beam_mass_kg": (_NUM, "column: floor-beam mass, kg (14)"),
        "rig.hinge_damping_s": (_NUM, "column: stiffness-proportional hinge damping time, s"),
        "discrepancy.twin": ((str,), "twin kind: carriages (default) | actuator | column"),
        "discrepancy.max_effects": ((int,), "most effects the workflow adds"),
        "discrepancy.noise_gap": (_NUM, "gap at or below which the residual is noise (~1.3)"),
        "discrepancy.min_improvement": (_NUM, "least relative gap reduction to add an effect"),
        "discrepancy.fit_window_s": (_NUM, "replay window of the parameter fits, s"),
        "discrepancy.fit_timestep_ms": (_NUM, "MuJoCo step of the parameter fits, ms"),
        "discrepancy.final_timestep_ms": (_NUM, "MuJoCo step of the full-record replays, ms"),
        "discrepancy.n_fit": ((int,), "screened candidates fitted by replay per round"),
        "discrepancy.max_evaluations": ((int,), "replays per candidate fit"),
        "discrepancy.actuator.command_delay_s": (_NUM, "extra command-path latency of act1, s"),
        "discrepancy.actuator.command_gain": (_NUM, "amplitude factor of the act1 command "
                                                    "path (-)"),
        "discrepancy.actuator.valve_v_max_m_s": (_NUM, "valve flow limit of act1 as no-load "
                                                       "piston speed, m/s"),
    })
    sensors = {ch: "SI" for ch in ("act1_force", "c1_disp", "c2_disp", "c3_disp", "c1_acc",
                                   "c2_acc", "c3_acc")}
    sensors.update(act1_disp="m", act2_force="N")
    for ch, offset_unit in sensors.items():
        for p, unit in (("delay_s", "s"), ("gain", "-"), ("offset", offset_unit)):
            out[f"discrepancy.sensor.{ch}.{p}"] = (_NUM, f"{p} of the {ch} sensor ({unit})")
    return out


def _legacy_sources() -> list[tuple[str, Any]]:
    """LEGACY: keys declared by hand until their component's registry declares them.

    Left: the discrepancy twins' ``rig.*`` and ``discrepancy.*`` keys (the twin
    registry imports MuJoCo, and the carriage-rig keys take one number or one
    per part).  Each item is ``(until, source)``; ``source`` is ``(prefix,
    dataclass)`` or a dict ``key -> (types, description)``.  A key also declared
    by a registry must have the same types (checked at import).
    """
    return [
        ("until the discrepancy-twin registry declares rig.* / discrepancy.*",
         _discrepancy_keys()),
    ]


# ------------------------------------------------------------------- generator
@dataclass(frozen=True)
class Key:
    """One scenario key as the schema knows it.

    Attributes
    ----------
    key : str
        Dotted scenario key.
    info : ParamInfo
        The declared field (types, unit, bounds, doc); ``info.default`` is
        the field default, ``None`` when there is none or it depends on context.
    source : str
        Where it is declared (section class, ``registry <role>`` or ``legacy: ...``).
    used_by : dict
        Registry entry name -> its default, for the parameters of registry entries.
    choices : tuple of str
        Names a selector key accepts (from the registry).
    verbatim : bool
        ``info.doc`` is the whole description (a legacy ``key -> (types, text)`` source).
    """

    key: str
    info: ParamInfo
    source: str
    used_by: dict[str, Any] = dataclasses.field(default_factory=dict)
    choices: tuple[str, ...] = ()
    verbatim: bool = False

    @property
    def description(self) -> str:
        """The one-line description of :data:`SCHEMA` (doc, unit, bounds, choices, users)."""
        if self.verbatim:
            text = self.info.doc
        else:
            text = dataclasses.replace(self.info,
                                       choices=self.choices or self.info.choices).describe()
        if self.used_by:
            text += f" [{', '.join(self.used_by)}]"
        return text


def _from_dataclass(prefix: str, cls: type, source: str) -> list[Key]:
    return [Key(prefix + i.name, i, source) for i in param_info(cls)]


#: lower bounds of hand-declared keys (every number, or every entry of a list): key -> open?
_LEGACY_POSITIVE = {
    "rig.masses_kg": True, "rig.springs_N_m": False, "rig.spring_damping_N_s_m": False,
    "rig.bearing_damping_N_s_m": False, "rig.coulomb_N": False, "rig.backlash_m": False,
    "rig.hysteresis_k_N_m": False, "rig.hysteresis_fy_N": False, "rig.gap_k_N_m": False,
    "rig.stiffness_scale": True, "rig.storey_stiffness_N_m": True, "rig.ei_factor": True,
    "rig.connection_stiffness_Nm_rad": True, "rig.storey_fy_MPa": True, "rig.fy_MPa": True,
    "rig.bearing_friction_N": False, "rig.beam_mass_kg": True, "rig.hinge_damping_s": False,
    "discrepancy.max_effects": False, "discrepancy.noise_gap": True,
    "discrepancy.min_improvement": False, "discrepancy.fit_window_s": True,
    "discrepancy.fit_timestep_ms": True, "discrepancy.final_timestep_ms": True,
    "discrepancy.n_fit": True, "discrepancy.max_evaluations": True,
    "discrepancy.actuator.command_delay_s": False, "discrepancy.actuator.valve_v_max_m_s": True,
}


def _from_dict(decl: dict[str, tuple[tuple[type, ...], str]], source: str) -> list[Key]:
    return [Key(k, ParamInfo(k.rsplit(".", 1)[-1], types, None, "", desc,
                             lo=0.0 if k in _LEGACY_POSITIVE else None,
                             lo_open=_LEGACY_POSITIVE.get(k, False)), source,
                verbatim=True) for k, (types, desc) in decl.items()]


def _from_registry(reg: Registry) -> list[Key]:
    """Parameter keys of every entry (with each entry's default) and the selector key."""
    infos = reg.parameter_keys()  # checks that entries agree on the types of a shared key
    used: dict[str, dict[str, Any]] = {k: {} for k in infos}
    for entry in reg.values():
        for key, info in entry.parameter_keys(reg.prefix).items():
            used[key][entry.name] = info.default
    out = []
    for key, info in infos.items():
        defaults = list(used[key].values())
        agreed = defaults[0] if all(d == defaults[0] for d in defaults) else None
        out.append(Key(key, dataclasses.replace(info, default=agreed), f"registry {reg.role}",
                       used_by=used[key]))
    return out


def _merge(keys: Iterable[Key], into: dict[str, Key]) -> None:
    """Add ``keys``; a key declared twice must have the same types (first one kept)."""
    for k in keys:
        old = into.get(k.key)
        if old is None:
            into[k.key] = k
        elif set(old.info.types) != set(k.info.types):
            raise TypeError(f"scenario key {k.key} declared as {old.info.types} by {old.source} "
                            f"and as {k.info.types} by {k.source}")


_ORDER = ("", "numerical", "physical", "excitation", "compensation", "safety", "tasks", "rig",
          "interlock", "opposition", "actuator", "controller", "discrepancy")


def _rank(key: str) -> int:
    head = key.split(".", 1)[0] if "." in key else ""
    return _ORDER.index(head) if head in _ORDER else len(_ORDER)


def _selector_choices(keys: dict[str, Key]) -> None:
    """Give every selector key the names of the registries it selects (else legacy names)."""
    names: dict[str, list[str]] = {}
    roles: dict[str, str] = {}
    for reg in _registries():  # two registries may share a key (estimators, outer loops)
        chosen = names.setdefault(reg.key, [])
        chosen += [n for n in reg.names() if n not in chosen]
        roles.setdefault(reg.key, reg.role)
    for key, choices in names.items():
        if key in keys:
            keys[key] = dataclasses.replace(keys[key], choices=tuple(choices))
        else:  # a selector no section declares: no default, the registry's role as its doc
            info = ParamInfo(key.rsplit(".", 1)[-1], (str,), None, "", roles[key])
            keys[key] = Key(key, info, f"registry {roles[key]}", choices=tuple(choices))


def _registries() -> list[Registry]:
    """The registries of :data:`_SCHEMA_ROLES` (their modules imported)."""
    for module in _COMPONENT_MODULES:
        importlib.import_module(module)
    return [REGISTRIES[role] for role in _SCHEMA_ROLES]


def _build() -> dict[str, Key]:
    """Every key: registries first, then the scenario sections, then the legacy sources."""
    keys: dict[str, Key] = {}
    for reg in _registries():
        _merge(_from_registry(reg), keys)
    for prefix, cls in _SECTIONS:
        _merge(_from_dataclass(prefix, cls, cls.__name__), keys)
    for until, source in _legacy_sources():
        label = f"legacy: {until}"
        _merge(_from_dataclass(*source, label) if isinstance(source, tuple)
               else _from_dict(source, label), keys)
    _selector_choices(keys)
    # by section, its selector first
    return dict(sorted(keys.items(), key=lambda kv: (_rank(kv[0]), not kv[1].choices)))


#: dotted key -> :class:`Key`
KEYS: dict[str, Key] = _build()

#: dotted key -> (accepted python types, description with units)
SCHEMA: dict[str, tuple[tuple[type, ...], str]] = {
    k: (v.info.types, v.description) for k, v in KEYS.items()}

#: dotted key -> default used when the key is unset (keys with a context-free default)
FIELD_DEFAULTS: dict[str, Any] = {
    k: v.info.default for k, v in KEYS.items() if v.info.default is not None}

#: the defaults written into every scenario (``scenario.toml`` of a run)
DEFAULTS: dict[str, Any] = {k: copy.deepcopy(FIELD_DEFAULTS[k]) for k in WRITTEN}


def unused_setting(key: str, values: dict[str, Any]) -> str | None:
    """Why ``key`` does nothing under the selections in ``values`` (None when it is used).

    A registry parameter key (``numerical.masses_kg``) is used when, in at least
    one registry declaring it, the selected entry (``values[registry.key]``, else
    its default) is among its users; a key no registry declares, or a selector
    whose value is unknown, counts as used.
    """
    users = KEYS[key].used_by if key in KEYS else {}
    if not users:
        return None
    chosen = []
    for reg in _registries():
        if not any(name in reg for name in users):
            continue
        selected = values.get(reg.key, FIELD_DEFAULTS.get(reg.key))
        if selected is None or selected in users:
            return None
        chosen.append(f"{reg.key} = {selected!r}")
    if not chosen:
        return None
    return (f"not used with {' and '.join(chosen)} (used by {', '.join(users)}); "
            "remove it or select one of those")


# ------------------------------------------------------------------ key table
def _type_name(types: tuple[type, ...]) -> str:
    names = {int: "int", float: "number", str: "str", bool: "bool", list: "list"}
    if set(types) >= {int, float}:
        rest = [names.get(t, t.__name__) for t in types if t not in (int, float)]
        return " or ".join(["number", *rest])
    return " or ".join(names.get(t, t.__name__) for t in types)


def _literal(value: Any) -> str:
    """``value`` as a TOML literal (``true``, ``"poly3"``, ``["act1"]``, ``0.2``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    return repr(value)


def _default_text(k: Key) -> str:
    if k.info.default is not None:
        return f"`{_literal(k.info.default)}`"
    shown = {name: d for name, d in k.used_by.items() if d is not None}
    return "; ".join(f"{name}: `{_literal(d)}`" for name, d in shown.items())


def _doc_text(k: Key) -> str:
    info = k.info
    text = info.doc or info.name
    bounds = []
    if info.lo is not None:
        bounds.append(f"{'>' if info.lo_open else '>='} {info.lo:g}")
    if info.hi is not None:
        bounds.append(f"{'<' if info.hi_open else '<='} {info.hi:g}")
    if bounds:
        text += f" ({', '.join(bounds)})"
    choices = k.choices or info.choices
    if choices:
        text += ": " + ", ".join(f"`{c}`" for c in choices)
    if k.used_by:
        text += f" [{', '.join(k.used_by)}]"
    return text.replace("|", "\\|")


def markdown_table() -> str:
    """The key table of ``docs/scenarios.md``: key, type, default, unit, meaning."""
    rows = ["| key | type | default | unit | meaning |", "|---|---|---|---|---|"]
    for k in KEYS.values():
        rows.append(f"| `{k.key}` | {_type_name(k.info.types)} | {_default_text(k)} | "
                    f"{k.info.unit} | {_doc_text(k)} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":  # python -m vlab.scenarios.schema --markdown
    if sys.argv[1:] != ["--markdown"]:
        sys.exit("usage: python -m vlab.scenarios.schema --markdown")
    sys.stdout.write(markdown_table())
