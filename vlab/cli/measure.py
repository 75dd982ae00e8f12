"""``vlab measure``: the virtual property measurements of section 3.2.5 from the command line.

Three measurements on the MuJoCo carriage rig (:mod:`vlab.rigs.measure`, run by
:func:`vlab.studies.measurements.run_measurement`),
each printing the measured (fitted) parameters with their units beside the
values the model was built with, and the error in percent:

* ``vlab measure weigh [--config RIG]`` -- moving masses of a named rig
  configuration (:data:`vlab.rigs.configs.CONFIGS`);
* ``vlab measure spring [--config soft|medium|stiff]`` -- the spring test
  (25 mm sine sweep 0-6 Hz over 50 s unless ``--set`` shortens it);
* ``vlab measure bearing [--config 45kg|85kg|105kg]`` -- the bearing test
  (constant-velocity strokes, linear and Coulomb-plus-viscous fits).

``--set KEY=VALUE`` (repeatable; values are TOML literals) changes a model
property or a test option; ``--json OUT`` writes the results.  Keys:

* weigh: the keywords of the configuration function, e.g.
  ``--config discrepancy_rig --set masses_kg=[80,85,90]``;
* spring: ``stiffness_N_m``, ``damping_N_s_m`` (the spring), ``amplitude_m``,
  ``f_max_hz``, ``duration_s``, ``timestep_s`` (the sweep; ``duration_s=8``
  is a quick check);
* bearing: ``mass_kg``, ``friction_N``, ``damping_N_s_m`` (the carriage),
  ``velocities_m_s`` (list, m/s), ``max_stroke_m``, ``max_stroke_s``,
  ``timestep_s``.

Bad input (unknown key, wrong type, impossible value) exits 2 with one line
naming the key; nothing is written.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from vlab.studies.measurements import MEASUREMENTS, run_measurement

__all__ = ["COMMAND", "HELP", "add_arguments", "handle", "run_measurement", "MEASUREMENTS"]

COMMAND = "measure"
HELP = "virtual property measurements of the carriage rig (reference section 3.2.5)"

_HELPS = {
    "weigh": "weigh the moving assemblies of a rig configuration",
    "spring": "spring test: carriage fixed, sine sweep, stiffness and damping by regression",
    "bearing": "bearing test: constant-velocity strokes, viscous and Coulomb+viscous fits",
}


def add_arguments(parser) -> None:
    """Sub-commands ``weigh``, ``spring``, ``bearing`` with ``--config``, ``--set``, ``--json``."""
    sub = parser.add_subparsers(dest="measurement", required=True)
    for name, (_, default, config_help) in MEASUREMENTS.items():
        p = sub.add_parser(name, help=_HELPS[name], description=_HELPS[name])
        p.add_argument("--config", default=default, help=f"{config_help} (default {default})")
        p.add_argument("--set", dest="overrides", action="append", default=[],
                       metavar="KEY=VALUE", help="model property or test option (TOML literal, "
                                                 "SI unit; repeatable; default: none)")
        p.add_argument("--json", default=None, metavar="OUT",
                       help="write the results as JSON (default: print only)")


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.6g}"


def _lines(res: dict[str, Any]) -> list[str]:
    """The printed report: title, settings, one row per parameter with its unit."""
    lines = [res["title"]]
    if res["settings"]:
        lines.append("settings: " + ", ".join(f"{k}={v}" for k, v in res["settings"].items()))
    lines.append(f"{'parameter':<22} {'unit':<6} {'measured':>12} {'model':>12} {'error %':>8}")
    for key, p in res["parameters"].items():
        err = "-" if p["error_percent"] is None else f"{round(p['error_percent'], 3) + 0.0:.3f}"
        lines.append(f"{key:<22} {p['unit']:<6} {_fmt(p['measured']):>12} "
                     f"{_fmt(p['model']):>12} {err:>8}")
    for s in res.get("strokes", []):
        lines.append(f"  stroke {1e3 * s['velocity_m_s']:7.1f} mm/s: "
                     f"mean load {s['force_N']:8.3f} N")
    return lines


def handle(args) -> int:
    """CLI handler of ``vlab measure``; exit 0, or 2 on bad input (nothing written)."""
    res = run_measurement(args.measurement, args.config, args.overrides)
    print("\n".join(_lines(res)))
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(res, indent=2) + "\n")
        print(f"wrote {out}")
    return 0
