"""``vlab run``: build the experiment, run it, write the run folder.

The work is :func:`vlab.runs.run_scenario` (re-exported here for callers of
the old location); this module parses the options, opens the live stream
when asked and prints the one-line result.

Exit codes: 0 the test completed, 2 bad input, 3 the test aborted (an
interlock, the 8900 N limit of the RTHS benchmark, or divergence; the run
folder is complete and says why) unless ``--allow-abort`` (a sweep or a demo
that expects aborts), 130 interrupted (Ctrl-C or SIGTERM during the run: the
folder holds what was simulated, ``status`` ``"interrupted"``; during the
writing: nothing is left but a hidden ``.NAME.partial-*`` folder).
"""

from __future__ import annotations

import sys

from vlab.runs import run_scenario

__all__ = ["ABORTED", "COMMAND", "HELP", "INTERRUPTED", "add_arguments", "handle",
           "run_scenario"]

COMMAND = "run"
HELP = "run a scenario (exit code 0 completed, 2 bad input, 3 the test aborted)"

#: exit code of a test that aborted (a result, not an error: the folder is complete)
ABORTED = 3
#: exit code of a run interrupted by Ctrl-C or SIGTERM (the folder holds what was simulated)
INTERRUPTED = 130


def add_arguments(r) -> None:
    """Options of ``vlab run``."""
    r.add_argument("scenario", help="scenario name (scenarios/<name>.toml) or TOML path")
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key, VALUE in the key's own unit (repeatable; "
                        "default: none)")
    r.add_argument(
        "--out", default=None, metavar="DIR",
        help="output folder, absent or empty (default: a new runs/<scenario>-<UTC timestamp>)"
    )
    r.add_argument("--force", action="store_true",
                   help="replace a non-empty --out folder (default: refuse)")
    r.add_argument("--no-record", action="store_true", help="do not write recording.rrd")
    r.add_argument(
        "--record-rate", type=float, default=None, metavar="HZ",
        help="decimate the recording to about HZ samples per second (default: every sub-step)"
    )
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument("--allow-abort", action="store_true",
                   help="exit 0 when the test aborts (default: exit code 3)")
    r.add_argument("--viewer", action="store_true",
                   help="spawn the Rerun viewer and stream the run live (file without a display)")
    r.add_argument("--connect", default=None, metavar="URL",
                   help="stream live to an open Rerun viewer, e.g. "
                        "rerun+http://127.0.0.1:9876/proxy (default: no live stream)")


def handle(args) -> int:
    """CLI handler of ``vlab run``."""
    sink, summary = None, None
    if getattr(args, "viewer", False) or getattr(args, "connect", None):
        from vlab.viz.live import open_live

        sink, notice = open_live(args.viewer, args.connect, record_rate_hz=args.record_rate)
        if notice:
            if args.no_record:
                notice = notice.replace("writing recording.rrd only", "no recording (--no-record)")
            sys.stderr.write(notice + "\n")
    try:
        out, summary = run_scenario(
            args.scenario,
            args.overrides,
            args.out,
            record=not args.no_record,
            record_rate_hz=args.record_rate,
            quiet=args.quiet,
            live=sink,
            force=args.force,
        )
    finally:
        if sink is not None:
            sink.close(summary)
    status = summary["status"]
    line = f"{summary['scenario']}: {status}, stable={str(summary['stable']).lower()}, "
    line += f"{summary['sim_duration_s']:.2f} s simulated in {summary['wall_s']:.2f} s "
    line += f"(real-time factor {summary['realtime_factor']:.2f}) -> {out}"
    if summary.get("abort_reason"):
        line += f"\n  {status}: {summary['abort_reason']}"
    print(line)
    if status == "interrupted":
        return INTERRUPTED
    return ABORTED if status == "aborted" and not args.allow_abort else 0
