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
    parser.add_argument("--scenario", required=True,
                        help="scenario naming the nominal twin (required; e.g. discrepancy-rig)")
    parser.add_argument("--measured", required=True, metavar="CSV|EXAMPLE",
                        help="lab CSV (t, act1_disp, ...; SI units, comma-separated), or a "
                             "shipped example: example_none, example_coulomb, example_gap "
                             "(required)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output folder, absent or empty (required)")
    parser.add_argument("--force", action="store_true",
                        help="replace a non-empty --out folder (default: refuse)")
    parser.add_argument("--max-effects", type=int, default=None, metavar="N",
                        help="most effects to add (default: discrepancy.max_effects of the "
                             "scenario)")


def handle(args) -> int:
    """Run the workflow; print the findings; exit 0 (2 on bad input)."""
    from vlab.core.outdir import staged_folder
    from vlab.discrepancy.data import resolve_measured
    from vlab.discrepancy.twins import run_discrepancy
    from vlab.scenarios.loader import load_scenario

    scenario = load_scenario(args.scenario)
    measured = resolve_measured(args.measured)
    with staged_folder(args.out, force=args.force) as tmp:  # checked first; all three files or none
        findings = run_discrepancy(scenario, measured, tmp, args.max_effects,
                                   log=lambda m: print(m, file=sys.stderr))
    from vlab.discrepancy.report import gap_sentence

    print(f"gap {findings['gap_before']:.3f} -> {findings['gap_after']:.3f}")
    if gap_sentence(findings):
        print(gap_sentence(findings))
    if not findings["effects"]:
        print("no missing effect")
    for e in findings["effects"]:
        params = ", ".join(f"{k}={v:.4g}" for k, v in e["parameters"].items())
        print(f"{e['effect']} at {e['where']}: {params} (gap {e['gap_before']:.3f} -> "
              f"{e['gap_after']:.3f})")
    print(f"wrote {args.out}/findings.json, report.html, model.toml")
    return 0
