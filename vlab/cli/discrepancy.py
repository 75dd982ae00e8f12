"""``vlab discrepancy``: where the twin disagrees with the lab, which effect is missing.

``vlab discrepancy --scenario SCENARIO --measured FILE.csv --out DIR [--max-effects N]``
replays the record through the scenario's twin (``discrepancy.twin``:
:data:`vlab.discrepancy.twins.TWINS`), localises the residual, adds the
missing effects one at a time (docs/discrepancy.md, :mod:`vlab.discrepancy`)
and writes ``DIR/findings.json``, ``DIR/report.html`` and ``DIR/model.toml``.
Bad input exits 2 with one line naming the column or key; nothing is written.
"""

from __future__ import annotations

import sys

__all__ = ["COMMAND", "HELP", "add_arguments", "handle"]

COMMAND = "discrepancy"
HELP = "find the effects missing from the twin, from a lab record (docs/discrepancy.md)"


def add_arguments(parser) -> None:
    """``--scenario``, ``--measured``, ``--out``, ``--max-effects``."""
    parser.add_argument("--scenario", required=True, help="scenario naming the nominal twin")
    parser.add_argument("--measured", required=True, help="lab CSV (t, act1_disp, ...; SI)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--max-effects", type=int, default=None, help="most effects to add")


def handle(args) -> int:
    """Run the workflow; print the findings; exit 0 (2 on bad input)."""
    from vlab.discrepancy.twins import run_discrepancy
    from vlab.scenarios.loader import load_scenario

    findings = run_discrepancy(load_scenario(args.scenario), args.measured, args.out,
                               args.max_effects, log=lambda m: print(m, file=sys.stderr))
    print(f"gap {findings['gap_before']:.3f} -> {findings['gap_after']:.3f}")
    if not findings["effects"]:
        print("no missing effect")
    for e in findings["effects"]:
        params = ", ".join(f"{k}={v:.4g}" for k, v in e["parameters"].items())
        print(f"{e['effect']} at {e['where']}: {params} (gap {e['gap_before']:.3f} -> "
              f"{e['gap_after']:.3f})")
    print(f"wrote {args.out}/findings.json, report.html, model.toml")
    return 0
