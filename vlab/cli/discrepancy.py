"""``vlab discrepancy``: where the twin disagrees with the lab, which effect is missing.

``vlab discrepancy --scenario SCENARIO --measured FILE.csv --out DIR [--max-effects N]``
replays the measured actuator 1 displacement through the scenario's twin,
localises the residual, adds the missing effects one at a time (docs/discrepancy.md,
:mod:`vlab.discrepancy`) and writes ``DIR/findings.json``,
``DIR/report.html`` and ``DIR/model.toml``.  Bad input exits 2 with one
line naming the column or key; nothing is written.
"""

from __future__ import annotations

import sys

from vlab.core.errors import ScenarioError
from vlab.discrepancy.workflow import settings_from_scenario

__all__ = ["COMMAND", "HELP", "RIG_WORKFLOWS", "add_arguments", "handle",
           "settings_from_scenario", "twin_from_scenario"]

COMMAND = "discrepancy"
HELP = "find the effects missing from the twin, from a lab record (docs/discrepancy.md)"


def add_arguments(parser) -> None:
    """``--scenario``, ``--measured``, ``--out``, ``--max-effects``."""
    parser.add_argument("--scenario", required=True, help="scenario naming the nominal twin")
    parser.add_argument("--measured", required=True, help="lab CSV (t, act1_disp, ...; SI)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--max-effects", type=int, default=None, help="most effects to add")


def twin_from_scenario(sc):
    """The nominal :class:`~vlab.discrepancy.twin.Twin` of a scenario's ``rig.*`` keys."""
    from vlab.discrepancy.twin import RIG_KEYS, Effect, Twin
    from vlab.rigs.configs import discrepancy_rig

    config = sc.get("rig.config", "discrepancy_rig")
    if config != "discrepancy_rig":
        raise ScenarioError("rig.config", config, "the carriage twin needs discrepancy_rig "
                            "(other rigs: set discrepancy.twin)")
    base = {k: sc.get(f"rig.{k}") for k in RIG_KEYS if sc.get(f"rig.{k}") is not None}
    discrepancy_rig(**base)  # validates, naming rig.<key>
    effects = []
    for key, val in sc.values.items():
        if key.startswith("discrepancy.sensor."):
            _, _, ch, p = key.split(".")
            name = {"delay_s": "sensor_delay", "gain": "sensor_gain", "offset": "sensor_offset"}
            effects.append(Effect(name[p], ch, {p: float(val)}))
    return Twin(base, effects)


#: ``discrepancy.twin`` of a scenario -> module with
#: ``run_cli(sc, measured, out_dir, max_effects, log) -> findings dict`` for the
#: rigs beyond the three-carriage reference (``carriages``, the default;
#: docs/discrepancy.md).
RIG_WORKFLOWS = {
    "actuator": "vlab.discrepancy.actuator",
    "column": "vlab.discrepancy.column",
}


def _run_carriage(sc, args, log) -> dict:
    """The three-carriage reference workflow (``rig.config = discrepancy_rig``)."""
    from vlab.discrepancy.data import load_measured
    from vlab.discrepancy.report import write_outputs
    from vlab.discrepancy.workflow import run_workflow

    twin = twin_from_scenario(sc)
    settings = settings_from_scenario(sc, args.max_effects)
    meas = load_measured(args.measured, nominal_k0_N_m=twin.nominal("springs_N_m")[0])
    result = run_workflow(meas, twin, settings, log=log)
    return write_outputs(args.out, meas, result, sc.values)


def handle(args) -> int:
    """Run the workflow; print the findings; exit 0 (2 on bad input)."""
    import importlib

    from vlab.scenarios.loader import load_scenario

    sc = load_scenario(args.scenario)

    def log(m):
        print(m, file=sys.stderr)

    kind = sc.get("discrepancy.twin", "carriages")
    if kind not in ("carriages", *RIG_WORKFLOWS):
        raise ScenarioError("discrepancy.twin", kind,
                            f"choose one of {['carriages', *RIG_WORKFLOWS]}")
    if kind in RIG_WORKFLOWS:
        if args.max_effects is not None and args.max_effects < 0:
            raise ScenarioError("--max-effects", args.max_effects, "must be >= 0")
        module = importlib.import_module(RIG_WORKFLOWS[kind])
        findings = module.run_cli(sc, args.measured, args.out, args.max_effects, log)
    else:
        findings = _run_carriage(sc, args, log)
    print(f"gap {findings['gap_before']:.3f} -> {findings['gap_after']:.3f}")
    if not findings["effects"]:
        print("no missing effect")
    for e in findings["effects"]:
        params = ", ".join(f"{k}={v:.4g}" for k, v in e["parameters"].items())
        print(f"{e['effect']} at {e['where']}: {params} (gap {e['gap_before']:.3f} -> "
              f"{e['gap_after']:.3f})")
    print(f"wrote {args.out}/findings.json, report.html, model.toml")
    return 0
