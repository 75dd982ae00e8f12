"""``vlab bench``: real-time factor, where the time goes, physics share (docs/performance.md).

    vlab bench [SCENARIO ...] [--duration S] [--repeat N] [--json FILE]
    vlab bench --sweep [--runs N] [--scheduler ADDRESS] [--workers N]

Without scenarios, the standard set (:data:`vlab.runs.bench.STANDARD`).
Each scenario runs in a fresh process (one core), recording off: a warm-up,
``--repeat`` timed runs of ``--duration`` simulated seconds, one profiled
run for the split of a sub-step's wall time.  Run it on a quiet machine;
the physics share is the figure that holds on a loaded one.
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
from pathlib import Path

from vlab.core.errors import ScenarioError

__all__ = ["COMMAND", "HELP", "add_arguments", "handle"]

COMMAND = "bench"
HELP = "measure real-time factors, the cost split per sub-step and the physics share"


def add_arguments(p) -> None:
    """Scenarios, run length, repetitions, output, sweep throughput."""
    p.add_argument("scenarios", nargs="*", help="scenario names or paths (default: standard)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override for every scenario, in the key's unit (repeatable; "
                        "default: none)")
    p.add_argument("--duration", default="10", help="simulated seconds per run (default 10)")
    p.add_argument("--repeat", default="3", help="timed runs per scenario (default 3)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON (default: print only)")
    p.add_argument("--sweep", action="store_true",
                   help="throughput of batched runs on the sweep runner instead")
    p.add_argument("--runs", default="8", help="runs of the --sweep batch (default 8)")
    p.add_argument("--scheduler", help="Dask scheduler for --sweep (default: a local cluster)")
    p.add_argument("--workers", help="local workers for --sweep (default: one per core)")


def _positive(key: str, text: str, kind=float):
    try:
        v = kind(text)
    except (TypeError, ValueError):
        what = "a whole number" if kind is int else "a number"
        raise ScenarioError(key, text, f"expected {what} > 0") from None
    if not (math.isfinite(v) and v > 0):
        raise ScenarioError(key, text, "must be > 0")
    return v


def _peer() -> dict | None:
    """vlab's integrator step against OpenSeesPy's on the 20-storey building (None without it)."""
    from vlab.analysis import opensees_peer

    try:
        costs = opensees_peer.step_costs()
    except (ImportError, RuntimeError) as exc:  # no openseespy, or its BLAS is missing
        sys.stderr.write(f"bench: OpenSeesPy comparison skipped ({exc})\n")
        return None
    for name, c in costs.items():
        print(f"numerical step, {c['n_dof']}-DOF building: vlab {name} "
              f"{c['vlab_us_per_step']:.1f} us, OpenSeesPy {c['opensees_integrator']} "
              f"{c['opensees_us_per_step']:.1f} us")
    return costs


def _by_name(rows: list[dict]) -> dict[str, dict]:
    """``{scenario name: row}`` (the ``vlab bench --json`` contract), ``realtime_factor`` the
    median; a name benched twice (other overrides) gets ``#2``, ``#3``."""
    out: dict[str, dict] = {}
    for row in rows:
        name, k = str(row["scenario"]), 2
        while name in out:
            name, k = f"{row['scenario']}#{k}", k + 1
        out[name] = {"realtime_factor": row.get("realtime_factor_median"), **row}
    return out


def handle(args) -> int:
    """Run the benchmark, print the table, write ``--json``."""
    from vlab.runs import bench
    from vlab.scenarios.build import build_experiment
    from vlab.scenarios.loader import load_scenario

    duration = _positive("--duration", args.duration)
    if args.json:
        out = Path(args.json)
        if out.exists() and out.is_dir():
            raise ScenarioError("--json", args.json, "is a directory")
    if args.sweep:
        res = {"sweep": bench.sweep_throughput(
            _positive("--runs", args.runs, int), duration, scheduler=args.scheduler,
            workers=None if args.workers is None else _positive("--workers", args.workers, int))}
        r = res["sweep"]
        print(f"sweep: {r['runs']} runs of {r['scenario']} ({r['duration_s']:g} s) on "
              f"{r['workers']} workers: {r['wall_s']:.1f} s, {r['runs_per_minute']:.1f} runs/min")
    else:
        repeat = _positive("--repeat", args.repeat, int)
        cases = ([(n, tuple(args.set)) for n in args.scenarios] if args.scenarios
                 else [(n, (*o, *args.set)) for n, o in bench.STANDARD])
        for name, overrides in cases:  # bad input before any run: each scenario builds
            build_experiment(load_scenario(name, list(overrides)))
        rows = []
        for name, overrides in cases:
            rows.append(bench.bench_scenario(name, overrides, duration_s=duration,
                                             repeat=repeat))
            sys.stderr.write(f"bench: {name} done\n")
        print(bench.format_table(rows))
        res = {"scenarios": _by_name(rows), "numerical_peer": _peer()}
    res["machine"] = {"python": platform.python_version(), "platform": platform.platform(),
                      "processor": platform.processor() or platform.machine(),
                      "cores": os.cpu_count()}
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
    return 0
