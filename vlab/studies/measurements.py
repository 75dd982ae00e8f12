"""The virtual property measurements of section 3.2.5 (``vlab measure``), by API.

Three measurements on the MuJoCo carriage rig (:mod:`vlab.rigs.measure`),
each printing the measured (fitted) parameters with their units beside the
values the model was built with, and the error in percent
(:func:`run_measurement`):

* ``vlab measure weigh [--config RIG]`` -- moving masses of a named rig
  configuration (:data:`vlab.rigs.configs.CONFIGS`);
* ``vlab measure spring [--config soft|medium|stiff]`` -- the spring test
  (25 mm sine sweep 0-6 Hz over 50 s unless ``--set`` shortens it);
* ``vlab measure bearing [--config 45kg|85kg|105kg]`` -- the bearing test
  (constant-velocity strokes, linear and Coulomb-plus-viscous fits).

``KEY=VALUE`` overrides (``--set``; values are TOML literals) change a model
property or a test option.  Keys:

* weigh: the keywords of the configuration function, e.g.
  ``--config discrepancy_rig --set masses_kg=[80,85,90]``;
* spring: ``stiffness_N_m``, ``damping_N_s_m`` (the spring), ``amplitude_m``,
  ``f_max_hz``, ``duration_s``, ``timestep_s`` (the sweep; ``duration_s=8``
  is a quick check);
* bearing: ``mass_kg``, ``friction_N``, ``damping_N_s_m`` (the carriage),
  ``velocities_m_s`` (list, m/s), ``max_stroke_m``, ``max_stroke_s``,
  ``timestep_s``.

Bad input (unknown key, wrong type, impossible value) raises
:class:`~vlab.core.errors.ScenarioError` naming the key.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Any

from vlab.core.errors import ScenarioError

__all__ = ["MEASUREMENTS", "run_measurement"]

_SPRING_OPTIONS = {"amplitude_m": 0.025, "f_max_hz": 6.0, "duration_s": 50.0,
                   "timestep_s": 2e-4}
_BEARING_OPTIONS = {"max_stroke_m": 0.1, "max_stroke_s": 2.0, "timestep_s": 1e-4}


def _overrides(items: list[str]) -> dict[str, Any]:
    from vlab.scenarios.loader import parse_set

    out: dict[str, Any] = {}
    for item in items:
        key, value = parse_set(item)
        out[key] = tuple(value) if isinstance(value, list) else value
    return out


def _positive(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ScenarioError(f"--set {key}", value, "must be a number > 0")
    return float(value)


def _split(sets: dict[str, Any], spec_keys: tuple[str, ...], options: dict[str, float],
           extra: tuple[str, ...] = ()) -> tuple[dict[str, Any], dict[str, Any]]:
    """Separate model properties from test options; reject unknown keys."""
    known = spec_keys + tuple(options) + extra
    for key, value in sets.items():
        if key not in known:
            raise ScenarioError(f"--set {key}", value, f"unknown key; choose from {list(known)}")
    spec = {k: v for k, v in sets.items() if k in spec_keys}
    opts = dict(options)
    opts.update({k: v for k, v in sets.items() if k not in spec_keys})
    for k in options:
        opts[k] = _positive(k, opts[k])
    return spec, opts


def _weigh(config: str, sets: dict[str, Any]) -> dict[str, Any]:
    from vlab.rigs import CarriageRig, CarriageSpec, configs
    from vlab.rigs.measure import weigh
    from vlab.rigs.params import LOAD_CELL_REACTING_MASS_KG

    if config not in configs.CONFIGS:
        raise ScenarioError("--config", config, f"choose one of {sorted(configs.CONFIGS)}")
    fn = configs.CONFIGS[config]
    params = inspect.signature(fn).parameters
    known = [n for n, p in params.items() if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]
    if any(p.kind is p.VAR_KEYWORD for p in params.values()):  # three_carriage(**carriage_kw)
        known += [f.name for f in dataclasses.fields(CarriageSpec) if f.name != "mass_kg"]
    for key, value in sets.items():
        if key not in known:
            raise ScenarioError(f"--set {key}", value,
                                f"unknown key for rig {config}; choose from {known}")
    try:
        cfg = fn(**sets)
    except ScenarioError:
        raise
    except (TypeError, ValueError) as exc:  # e.g. a scalar where the function iterates
        keys = " ".join(f"--set {k}" for k in sets)
        shown = next(iter(sets.values())) if len(sets) == 1 else list(sets.values())
        raise ScenarioError(keys, shown,
                            f"not accepted by rig {config}: {exc}") from None
    rig = CarriageRig(cfg, meshes=False)
    measured = weigh(rig)
    model = {f"carriage{i}": c.mass_kg for i, c in enumerate(cfg.carriages, start=1)}
    for e, end in enumerate(cfg.ends, start=1):
        if end.kind == "actuator":
            model[f"act{e}"] = end.rod_mass_kg + (LOAD_CELL_REACTING_MASS_KG
                                                  if end.load_cell else 0.0)
    rows = [(f"{name}.mass_kg", "kg", m, model.get(name)) for name, m in measured.items()]
    return {"title": f"weighing of the moving assemblies, rig {config}", "settings": sets,
            "rows": rows}


def _spring(config: str, sets: dict[str, Any]) -> dict[str, Any]:
    from vlab.rigs import SpringSpec
    from vlab.rigs.measure import spring_test
    from vlab.rigs.params import DIE_SPRING_RATES_N_M, LOAD_CELL_REACTING_MASS_KG

    if config not in DIE_SPRING_RATES_N_M:
        raise ScenarioError("--config", config, f"choose one of {sorted(DIE_SPRING_RATES_N_M)}")
    spec_kw, opts = _split(sets, ("stiffness_N_m", "damping_N_s_m"), _SPRING_OPTIONS)
    base = SpringSpec.die(config)
    spring = SpringSpec(spec_kw.get("stiffness_N_m", base.stiffness_N_m),
                        spec_kw.get("damping_N_s_m", base.damping_N_s_m))
    res = spring_test(spring, **opts)
    rows = [("reacting_mass_kg", "kg", res.reacting_mass_kg, LOAD_CELL_REACTING_MASS_KG),
            ("stiffness_N_m", "N/m", res.stiffness_N_m, spring.stiffness_N_m),
            ("damping_N_s_m", "N.s/m", res.damping_N_s_m, spring.damping_N_s_m)]
    title = (f"spring test, {config} die spring: {1e3 * opts['amplitude_m']:g} mm sine sweep "
             f"0-{opts['f_max_hz']:g} Hz over {opts['duration_s']:g} s")
    return {"title": title, "settings": {**spec_kw, **opts}, "rows": rows}


_BEARING_CONFIGS = {"45kg": 45.0, "85kg": 85.0, "105kg": 105.0}


def _bearing(config: str, sets: dict[str, Any]) -> dict[str, Any]:
    from vlab.rigs import CarriageSpec
    from vlab.rigs.measure import BEARING_TEST_VELOCITIES_M_S, bearing_test

    if config not in _BEARING_CONFIGS:
        raise ScenarioError("--config", config, f"choose one of {list(_BEARING_CONFIGS)}")
    spec_kw, opts = _split(sets, ("mass_kg", "friction_N", "damping_N_s_m"), _BEARING_OPTIONS,
                           extra=("velocities_m_s",))
    vel = opts.pop("velocities_m_s", BEARING_TEST_VELOCITIES_M_S)
    if not isinstance(vel, tuple) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in vel):
        raise ScenarioError("--set velocities_m_s", vel, "must be a list of numbers, m/s")
    carriage = CarriageSpec(**{"mass_kg": _BEARING_CONFIGS[config], **spec_kw})
    res = bearing_test(carriage, velocities_m_s=vel, **opts)
    rows = [("coulomb_N", "N", res.coulomb_N, carriage.friction_N),
            ("viscous_N_s_m", "N.s/m", res.viscous_N_s_m, carriage.damping_N_s_m),
            ("linear_damping_N_s_m", "N.s/m", res.linear_damping_N_s_m, None)]
    title = (f"bearing test, {carriage.mass_kg:g} kg carriage: {len(vel)} constant-velocity "
             f"strokes {1e3 * min(vel):g}-{1e3 * max(vel):g} mm/s")
    strokes = [{"velocity_m_s": float(v), "force_N": float(f)}
               for v, f in zip(res.velocities_m_s, res.forces_N, strict=True)]
    return {"title": title, "settings": {**spec_kw, **opts, "velocities_m_s": list(vel)},
            "rows": rows, "strokes": strokes}


#: Measurement name -> (function, default --config, help of --config).
MEASUREMENTS = {
    "weigh": (_weigh, "three_carriage", "rig configuration (vlab.rigs.configs.CONFIGS)"),
    "spring": (_spring, "stiff", "die spring: soft, medium or stiff (23, 44, 65.2 N/mm)"),
    "bearing": (_bearing, "45kg", "carriage mass configuration: 45kg, 85kg or 105kg"),
}

def run_measurement(name: str, config: str | None = None,
                    overrides: list[str] | None = None) -> dict[str, Any]:
    """Run one measurement; returns the JSON-ready result.

    Parameters
    ----------
    name : {"weigh", "spring", "bearing"}
    config : str, optional
        See :data:`MEASUREMENTS` for the names and defaults.
    overrides : list of str
        ``KEY=VALUE`` items (TOML literals).

    Returns
    -------
    dict
        ``measurement``, ``config``, ``title``, ``settings`` (SI, unit in
        each key), ``parameters`` (``{name: {"unit", "measured", "model",
        "error_percent"}}``; ``model`` and ``error_percent`` are ``None``
        where the model has no such parameter) and, for the bearing test,
        ``strokes``.
    """
    if name not in MEASUREMENTS:
        raise ScenarioError("measurement", name, f"choose one of {list(MEASUREMENTS)}")
    fn, default, _ = MEASUREMENTS[name]
    out = fn(config or default, _overrides(overrides or []))
    params = {}
    for key, unit, measured, model in out.pop("rows"):
        err = None if not model else 100.0 * (measured - model) / model
        params[key] = {"unit": unit, "measured": float(measured),
                       "model": None if model is None else float(model), "error_percent": err}
    return {"measurement": name, "config": config or default, **out, "parameters": params}
