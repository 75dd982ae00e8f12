"""Scenario files: TOML loading, ``--set`` overrides, validation with clear errors.

A scenario is one TOML file in ``scenarios/`` (``scenarios/<name>.toml``) or
any path.  ``--set KEY=VALUE`` overrides a dotted key; the value is read as
a TOML literal (``--set compensation.delay_ms=4.7``, ``--set
integrator="chang"``), and a bare word that is not valid TOML is taken as a
string (``--set plant=ideal``).  Every key is checked against
:data:`SCHEMA`; an unknown key, a wrong type or an impossible value raises
:class:`~vlab.core.errors.ScenarioError` naming it.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vlab.compensation import _params as _comp_params
from vlab.core.errors import ScenarioError
from vlab.scenarios.mujoco_plant import MUJOCO_SCHEMA

__all__ = [
    "SCHEMA",
    "Scenario",
    "find_scenario",
    "list_scenarios",
    "load_scenario",
    "parse_set",
    "scenario_dir",
]

NUM = (int, float)
LIST = (list,)

#: dotted key -> (accepted python types, description with units)
SCHEMA: dict[str, tuple[tuple[type, ...], str]] = {
    "name": ((str,), "scenario name"),
    "description": ((str,), "one-line description"),
    "integrator": (
        (str,),
        "time integrator (newmark-explicit, cdm, chang, osm, alpha-osm, caam, alpha-method)",
    ),
    "alpha": (NUM, "alpha of alpha-osm / alpha-method, in [-1/3, 0]"),
    "eos_gain": (NUM, "end-of-step correction gain of the sub-step feedback schemes (Eq. 6.18)"),
    "main_step_ms": (NUM, "main (integration) step T, ms"),
    "sub_step_ms": (NUM, "sub-step t (controller rate), ms"),
    "duration_s": (NUM, "experiment duration, s"),
    "plant": ((str,), "mujoco | ideal | none"),
    "numerical.model": ((str,), "emulated-mdof | chain | building-20storey | matrices"),
    "numerical.n_dof": ((int,), "number of numerical DOFs (emulated-mdof)"),
    "numerical.top_mass_kg": (NUM, "mass of the top DOF, kg (emulated-mdof)"),
    "numerical.mass_kg": (NUM, "mass of the other DOFs, kg (emulated-mdof)"),
    "numerical.spring_N_mm": (NUM, "spring rate between numerical masses, N/mm (emulated-mdof)"),
    "numerical.yield_kN": (NUM, "spring yield force F_y, kN (emulated-mdof)"),
    "numerical.hardening_ratio": (NUM, "strain hardening ratio delta (emulated-mdof)"),
    "numerical.nonlinear": ((bool,), "use the bilinear hysteretic springs (emulated-mdof)"),
    "numerical.absolute_damping_N_s_m": (NUM, "absolute damping per mass, N s/m"),
    "numerical.spring_damping_N_s_m": (NUM, "relative damping per spring, N s/m"),
    "numerical.masses_kg": (LIST, "masses, kg (chain, matrices)"),
    "numerical.springs_N_mm": (LIST, "spring rates, N/mm (chain)"),
    "numerical.interface_dofs": (LIST, "0-based interface DOF indices (chain, matrices)"),
    "numerical.left": ((str,), "chain left end: free | fixed | moving (chain)"),
    "numerical.right": ((str,), "chain right end: free | fixed | moving (chain)"),
    "numerical.stiffness_N_m": (LIST, "stiffness matrix, N/m (matrices)"),
    "numerical.damping_N_s_m": (LIST, "damping matrix, N s/m (matrices)"),
    "numerical.scale": (NUM, "building scale, 1.0 or 0.4 (building-20storey)"),
    "numerical.tmd": ((bool,), "add the tuned-mass damper of section 7.5 (building-20storey)"),
    "physical.model": ((str,), "chain (masses between springs from the interface to the support)"),
    "physical.masses_kg": (LIST, "physical masses, kg"),
    "physical.springs_N_mm": (LIST, "physical spring rates from the interface side, N/mm"),
    "physical.spring_damping_N_s_m": (NUM, "relative damping per physical spring, N s/m"),
    "physical.absolute_damping_N_s_m": (NUM, "absolute damping per physical mass, N s/m"),
    "physical.force_scale": (NUM, "interface force multiplier (e.g. 4 columns)"),
    "excitation.kind": ((str,), "none | sine-sweep | ground-motion"),
    "excitation.applied_to": ((str,), "physical (support actuator) | numerical"),
    "excitation.amplitude_mm": (NUM, "sine-sweep displacement amplitude, mm"),
    "excitation.f_start_hz": (NUM, "sine-sweep start frequency, Hz"),
    "excitation.f_end_hz": (NUM, "sine-sweep end frequency, Hz"),
    "excitation.support_f_end_hz": (
        LIST,
        "sweep end frequency per moving support, Hz (applied_to = numerical)",
    ),
    "excitation.record": ((str,), "ground-motion record name or CSV path"),
    "excitation.scale": (NUM, "ground-motion amplitude scale"),
    "compensation.predictor": ((str,), "none | poly3 | poly3-fb | poly3-fb2 (section 2.3.2) "
                                          "| lsq | lpa | laguerre"),
    "compensation.estimator": (
        (str,),
        "constant | darby | modified-darby | zero-crossing | pre-recorded",
    ),
    "compensation.delay_ms": (NUM, "delay estimate for forward prediction, ms"),
    "compensation.amplitude_factor": (NUM, "amplitude factor"),
    "safety.stroke_mm": (NUM, "actuator stroke limit, mm"),
    "safety.max_displacement_m": (NUM, "divergence limit on numerical displacements, m"),
    "tasks.cost_model": ((str,), "task-cost model: none (alias zero) | measured | dsp"),
    "tasks.cost_scale": (NUM, "multiplier of both task costs (> 0; 2 = a machine twice as slow)"),
    "tasks.substep_extra_us": (NUM, "extra CPU time of every sub-step task, us (dsp only)"),
    "tasks.generator": ((str,), "sub-step generator: continuity (Eq. 6.1-6.3) | decay (6.2.5)"),
    "tasks.decay_substeps": ((int,), "sub-steps over which decay removes the error (decay only)"),
    "experiment": ((str,), "hybrid (default) | open-loop (commands straight to the actuators)"),
    **MUJOCO_SCHEMA,
}

# ---- discrepancy workflow (docs/discrepancy.md, scenario discrepancy-rig; vlab/discrepancy) ----
SCHEMA.update({
    **{f"rig.{key}": ((int, float, list), desc) for key, desc in (
        ("masses_kg", "carriage moving masses, kg (one or 3 numbers)"),
        ("springs_N_m", "spring rates k0..k3 from actuator 1, N/m (one or 4 numbers)"),
        ("spring_damping_N_s_m", "relative damping per spring, N s/m (one or 4)"),
        ("bearing_damping_N_s_m", "absolute (bearing) damping per carriage, N s/m (one or 3)"),
        ("coulomb_N", "bearing Coulomb friction per carriage, N (one or 3)"),
        ("hardening_N_m3", "cubic spring hardening k3, N/m^3 (one or 4)"),
        ("backlash_m", "total free play per spring, m (one or 4)"),
        ("hysteresis_k_N_m", "Jenkins element stiffness per spring, N/m (one or 4)"),
        ("hysteresis_fy_N", "Jenkins element slip force per spring, N (one or 4)"),
        ("gap_m", "gapped stop free travel per carriage, m (< 0: none; one or 3)"),
        ("gap_k_N_m", "gapped stop stiffness per carriage, N/m (one or 3)"),
        ("gap_side", "gapped stop side per carriage: +1, -1 or 0 (one or 3)"))},
    "discrepancy.max_effects": ((int,), "most effects the workflow adds"),
    "discrepancy.noise_gap": (NUM, "gap at or below which the residual is noise (~1.3)"),
    "discrepancy.min_improvement": (NUM, "least relative gap reduction to add an effect"),
    "discrepancy.fit_window_s": (NUM, "replay window of the parameter fits, s"),
    "discrepancy.fit_timestep_ms": (NUM, "MuJoCo step of the parameter fits, ms"),
    "discrepancy.final_timestep_ms": (NUM, "MuJoCo step of the full-record replays, ms"),
    "discrepancy.n_fit": ((int,), "screened candidates fitted by replay per round"),
    "discrepancy.max_evaluations": ((int,), "replays per candidate fit"),
    **{f"discrepancy.sensor.{ch}.{p}": (NUM, f"{p} of the {ch} sensor ({unit})")
       for ch in ("act1_force", "c1_disp", "c2_disp", "c3_disp", "c1_acc", "c2_acc", "c3_acc")
       for p, unit in (("delay_s", "s"), ("gain", "-"), ("offset", "SI"))},
})
# ---- end discrepancy block ----

SCHEMA["discrepancy.twin"] = ((str,), "twin kind: carriages (default) | actuator | column")
# ---- actuator discrepancy block (discrepancy.twin = actuator; docs/discrepancy.md) ----
SCHEMA.update({
    **{f"discrepancy.sensor.act1_disp.{p}": (NUM, f"{p} of the act1_disp sensor ({unit})")
       for p, unit in (("delay_s", "s"), ("gain", "-"), ("offset", "m"))},
    "discrepancy.actuator.command_delay_s": (NUM, "extra command-path latency of act1, s"),
    "discrepancy.actuator.command_gain": (NUM, "amplitude factor of the act1 command path (-)"),
    "discrepancy.actuator.valve_v_max_m_s": (NUM, "valve flow limit of act1 as no-load "
                                                  "piston speed, m/s"),
})
# ---- end actuator discrepancy block ----

# ---- column discrepancy block (discrepancy.twin = column; docs/discrepancy.md) ----
# ColumnRigConfig fields of the column twin (vlab.discrepancy.column_twin.RIG_KEYS)
SCHEMA.update({
    "rig.storey_stiffness_N_m": (LIST, "column: linear storey stiffnesses, N/m "
                                       "(two; 702e3, 693e3)"),
    "rig.ei_factor": (LIST, "column: factor on the column EI per storey (two; 1 = nominal)"),
    "rig.connection_stiffness_Nm_rad": (LIST, "column: extra end-connection rotational "
                                        "stiffness per storey, N m/rad (two; 1e30 = none)"),
    "rig.storey_fy_MPa": (LIST, "column: yield stress per storey, MPa (two)"),
    "rig.fy_MPa": (NUM, "column: yield stress of both storeys, MPa (340)"),
    "rig.bearing_friction_N": (NUM, "column: ball-bearing friction under the beam 2, N (2)"),
    "rig.beam_mass_kg": (NUM, "column: floor-beam mass, kg (14)"),
    "rig.hinge_damping_s": (NUM, "column: stiffness-proportional hinge damping time, s"),
    **{f"discrepancy.sensor.act2_force.{p}": (NUM, f"{p} of the act2_force sensor ({unit})")
       for p, unit in (("delay_s", "s"), ("gain", "-"), ("offset", "N"))},
})
# ---- end column discrepancy block ----

# ---- compensation algorithm keys (docs/compensation.md) ----
SCHEMA.update(
    {
        f"compensation.{k}": (
            ((str,), "pre-recorded history file (.npz from a previous run)")
            if k == "record"
            else (((int,), f"{k} (integer)") if k in ("lsq_order", "lsq_points",
                                                       "laguerre_order", "record_poles")
                  else (NUM, f"{k} (see docs/compensation.md)"))
        )
        for keys in (*_comp_params.ALGORITHM_KEYS.values(), _comp_params.LIMIT_KEYS)
        for k in keys
    }
)

#: list-valued keys that hold names, not numbers
STRING_LISTS = frozenset({"rig.interface"})

DEFAULTS: dict[str, Any] = {
    "integrator": "newmark-explicit",
    "main_step_ms": 5.0,
    "sub_step_ms": 0.2,
    "duration_s": 10.0,
    "plant": "mujoco",
    "compensation.predictor": "poly3",
    "compensation.estimator": "constant",
    "compensation.delay_ms": 0.0,
    "compensation.amplitude_factor": 1.0,
    "excitation.kind": "none",
}


def scenario_dir() -> Path:
    """The ``scenarios/`` folder.

    ``$VLAB_SCENARIOS`` if set, else the checkout's ``scenarios/`` next to the
    package, else ``./scenarios``.
    """
    env = os.environ.get("VLAB_SCENARIOS")
    if env:
        return Path(env)
    here = Path(__file__).resolve().parents[2] / "scenarios"
    if here.is_dir():
        return here
    return Path.cwd() / "scenarios"


def list_scenarios() -> list[tuple[str, str]]:
    """``(name, description)`` of every scenario file, sorted by name."""
    out = []
    for path in sorted(scenario_dir().glob("*.toml")):
        try:
            with path.open("rb") as fh:
                desc = str(tomllib.load(fh).get("description", ""))
        except (OSError, tomllib.TOMLDecodeError):
            desc = "(unreadable scenario file)"
        out.append((path.stem, desc))
    return out


def find_scenario(name_or_path: str) -> Path:
    """Resolve a scenario name or a path to a TOML file."""
    p = Path(name_or_path)
    if p.suffix == ".toml" and p.is_file():
        return p
    cand = scenario_dir() / f"{name_or_path}.toml"
    if cand.is_file():
        return cand
    names = [n for n, _ in list_scenarios()]
    raise ScenarioError(
        "scenario", name_or_path, f"unknown scenario; available: {', '.join(names) or 'none'}"
    )


def parse_set(item: str) -> tuple[str, Any]:
    """Parse one ``KEY=VALUE`` override (value as a TOML literal, else a bare string)."""
    if "=" not in item:
        raise ScenarioError("--set", item, "expected KEY=VALUE")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key:
        raise ScenarioError("--set", item, "empty key")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def _flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _check_type(key: str, value: Any) -> None:
    if key not in SCHEMA:
        close = [k for k in SCHEMA if k.split(".")[-1] == key.split(".")[-1]]
        hint = f" (did you mean {close[0]}?)" if close else ""
        raise ScenarioError(key, value, f"unknown scenario key{hint}")
    types, _ = SCHEMA[key]
    if isinstance(value, bool) and bool not in types:
        raise ScenarioError(key, value, f"wrong type: expected {SCHEMA[key][1]}")
    if not isinstance(value, types):
        raise ScenarioError(key, value, f"wrong type: expected {SCHEMA[key][1]}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(key, value, "must be a finite number")
    if isinstance(value, list) and key in STRING_LISTS:
        if not all(isinstance(v, str) for v in value):
            raise ScenarioError(key, value, "must be a list of names")
    elif isinstance(value, list) and not _numeric_list(value):
        raise ScenarioError(key, value, "must be a list (or matrix) of finite numbers")


def _numeric_list(value: list) -> bool:
    """True for a list of finite numbers or a list of such lists."""
    for item in value:
        if isinstance(item, list):
            if not _numeric_list(item):
                return False
        elif (
            isinstance(item, bool) or not isinstance(item, (int, float)) or not math.isfinite(item)
        ):
            return False
    return True


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: flat dotted keys with defaults applied.

    Attributes
    ----------
    name : str
        Scenario name (file stem unless the file sets ``name``).
    values : dict
        Dotted key -> value.
    source : str
        File the scenario came from.
    """

    name: str
    values: dict[str, Any]
    source: str

    def get(self, key: str, default: Any = None) -> Any:
        """Value of a dotted key (``default`` when unset)."""
        return self.values.get(key, DEFAULTS.get(key, default))

    def require(self, key: str) -> Any:
        """Value of a dotted key that must be present."""
        val = self.get(key)
        if val is None:
            raise ScenarioError(key, None, "missing required scenario key")
        return val

    def nested(self) -> dict[str, Any]:
        """The scenario as nested tables (for writing ``scenario.toml`` back)."""
        out: dict[str, Any] = {}
        for k, v in {**DEFAULTS, **self.values}.items():
            parts = k.split(".")
            d = out
            for p in parts[:-1]:
                d = d.setdefault(p, {})
            d[parts[-1]] = copy.deepcopy(v)
        return out


def load_scenario(name_or_path: str, overrides: list[str] | None = None) -> Scenario:
    """Load, override and type-check a scenario.

    Parameters
    ----------
    name_or_path : str
        Name in ``scenarios/`` or a TOML path.
    overrides : list of str
        ``KEY=VALUE`` strings as given to ``--set``.
    """
    path = find_scenario(name_or_path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("scenario", str(path), f"invalid TOML ({exc})") from None
    flat = _flatten(data)
    for item in overrides or []:
        key, value = parse_set(item)
        flat[key] = value
    for key, value in flat.items():
        _check_type(key, value)
    name = str(flat.get("name", path.stem))
    return Scenario(name=name, values=flat, source=str(path))
