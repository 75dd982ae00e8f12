"""``vlab compare``: overlay run folders, or run a comparison set of a scenario.

``vlab compare DIR1 DIR2 ... --out FILE`` overlays existing runs in one HTML
report (:func:`vlab.runs.write_compare`).  ``vlab compare SCENARIO --over
KEY=V1,V2,... [--over ...]`` runs every combination on Dask and writes the
table of the reference's Tables 5.1-5.10 (``table.md``, ``table.csv``) and
the overlay report (:func:`vlab.studies.compare.run_set`).
"""

from __future__ import annotations

from pathlib import Path

from vlab.core.errors import ScenarioError

__all__ = ["COMMAND", "HELP", "add_arguments", "handle"]

COMMAND = "compare"
HELP = "overlay several runs, or run a comparison set of a scenario (--over) and tabulate it"


def add_arguments(p) -> None:
    """Options of ``vlab compare``."""
    p.add_argument("run_dirs", nargs="+", metavar="DIR_OR_SCENARIO",
                   help="run folders, or one scenario name with --over")
    p.add_argument("--out", default=None,
                   help="overlay report (folder mode; default compare.html)")
    p.add_argument("--over", action="append", default=[], metavar="KEY=V1,V2,...",
                   help="values to compare, in the key's unit (repeatable: cartesian product; "
                        "required with a scenario)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override common to every run of the set (repeatable; default: none)")
    p.add_argument("--out-dir", default=None,
                   help="set folder (default runs/compare-<scenario>-<UTC timestamp>)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="Dask worker processes (default: one per core)")
    p.add_argument("--reference", default=None, metavar="DIR",
                   help="run folder giving the Eq. 5.10 denominators (default: the set's "
                   "poly3/constant run)")
    p.add_argument("--record", action="store_true",
                   help="write each run's recording.rrd (off by default for sets)")


def handle(args) -> int:
    """CLI handler of ``vlab compare``."""
    first = args.run_dirs[0]
    if len(args.run_dirs) == 1 and not Path(first).is_dir():
        if not args.over:
            raise ScenarioError("--over", "", f"{first!r} is no run folder: a scenario needs "
                                "--over KEY=V1,V2,...")
        from vlab.studies.compare import run_set

        base = run_set(first, args.over, common=args.overrides, out_dir=args.out_dir,
                       record=args.record, workers=args.workers,
                       reference=args.reference)
        print((base / "table.md").read_text(), end="")
        print(f"-> {base}/table.md, table.csv, compare.html")
        return 0
    if args.over or args.overrides or args.reference:
        raise ScenarioError("--over", args.over or args.overrides or args.reference,
                            "only with a scenario name, not with run folders")
    from vlab.runs import write_compare

    print(write_compare(args.out or "compare.html", args.run_dirs))
    return 0
