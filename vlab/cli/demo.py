"""``vlab demo NAME``: teaching demonstrations, each a few runs and one comparison.

The demos, their runs and what to look at are :mod:`vlab.studies.demos`;
this module parses the options, runs the demo into ``--out DIR`` (each run
in ``DIR/<label>``, then ``DIR/compare.html``) and prints what to look at.
``--set KEY=VALUE`` is applied to every run after the demo's own overrides
(e.g. ``--set duration_s=6`` for a short demo).  A demo whose scenario is
missing and has no stand-in exits with code 2 naming the scenario.
"""

from __future__ import annotations

import sys
from datetime import UTC, datetime
from pathlib import Path

from vlab.studies.demos import DEMOS, FALLBACKS, TITLES, WATCH, demo_runs, run_demo

__all__ = ["COMMAND", "HELP", "DEMOS", "FALLBACKS", "TITLES", "WATCH", "add_arguments",
           "handle", "demo_runs", "run_demo"]

COMMAND = "demo"
HELP = "teaching demos: delay instability, delay estimate, actuator coupling (--list)"


def add_arguments(p) -> None:
    """Options of ``vlab demo``."""
    p.add_argument("name", nargs="?", help="demo name (see --list)")
    p.add_argument("--list", action="store_true", help="list the demos")
    p.add_argument("--out", default=None,
                   help="output folder (default runs/demo-<name>-<UTC timestamp>)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override applied to every run, e.g. duration_s=6 (repeatable; "
                        "default: none)")
    p.add_argument("--record-rate", type=float, default=None, metavar="HZ",
                   help="decimate the recordings to about HZ samples per second (default: "
                        "every sub-step)")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def handle(args) -> int:
    """CLI handler of ``vlab demo``."""
    if args.list or not args.name:
        for name, runs in DEMOS.items():
            labels = ", ".join(label for label, _, _ in runs)
            scen = ", ".join(sorted({s for _, s, _ in runs}))
            print(f"{name:18s} {TITLES[name]} [{scen}: {labels}]")
        return 0
    _, notice = demo_runs(args.name)
    if notice:
        sys.stderr.write(notice + "\n")
    out = args.out or Path("runs") / (
        f"demo-{args.name}-{datetime.now(UTC).strftime('%Y%m%dT%H%M%SZ')}")
    cmp, done = run_demo(args.name, out, args.overrides, quiet=args.quiet,
                         record_rate_hz=args.record_rate)
    for label, folder, s in done:
        line = (f"{label}: {s['status']}, {s['sim_duration_s']:.2f} s simulated -> {folder}")
        if s.get("abort_reason"):
            line += f" (aborted: {s['abort_reason']})"
        print(line)
    print(f"comparison: {cmp}")
    print(WATCH[args.name])
    return 0
