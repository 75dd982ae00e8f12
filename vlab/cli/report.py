"""``vlab report DIR``: regenerate the ``report.html`` of a run folder."""

from __future__ import annotations

__all__ = ["COMMAND", "HELP", "add_arguments", "handle"]

COMMAND = "report"
HELP = "regenerate report.html of a run folder"


def add_arguments(p) -> None:
    """Options of ``vlab report``."""
    p.add_argument("run_dir", help="run folder (with summary.json and timeseries.npz)")
    p.add_argument("--out", default=None, help="output file (default DIR/report.html)")


def handle(args) -> int:
    """CLI handler of ``vlab report`` (:func:`vlab.runs.report_run_dir`)."""
    from vlab.runs import report_run_dir

    print(report_run_dir(args.run_dir, args.out))
    return 0
