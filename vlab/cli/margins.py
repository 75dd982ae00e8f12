"""``vlab margins``: the measured stability edge of a scenario key (and its 2-D map).

``vlab margins SCENARIO --param KEY --range LO:HI`` bisects on full runs
(:func:`vlab.margins.measured.measure_edge`); a second ``--param``/``--range``
pair runs the ``--points N1,N2`` grid instead
(:func:`vlab.margins.measured.stability_map`).  ``--out DIR`` receives
``margins.json``, ``report.html``, ``map.csv``/``map.md``/``map.png`` (2-D)
and the runs' own folders ``runs/<key>=<value>/``; it is built in a hidden
sibling and moved into place when complete (``docs/margins.md``).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from vlab.core.errors import ScenarioError

__all__ = ["COMMAND", "HELP", "add_arguments", "handle"]

COMMAND = "margins"
HELP = "measure the stability edge of a scenario key by bisection on full runs (or a 2-D map)"


def add_arguments(p) -> None:
    """Options of ``vlab margins``."""
    p.add_argument("scenario", nargs="?", default=None,
                   help="scenario name (scenarios/<name>.toml) or TOML path")
    p.add_argument("--param", action="append", default=[], metavar="KEY",
                   help="numeric scenario key to sweep (required; twice: a 2-D map)")
    p.add_argument("--range", dest="ranges", action="append", default=[], metavar="LO:HI",
                   help="range of the key, in its own unit (required, one per --param)")
    p.add_argument("--tol", default=None, metavar="X",
                   help="bracket width to stop at (key's unit; default 2 %% of the range)")
    p.add_argument("--crit-bound", default=None, metavar="PCT",
                   help="rms_crit (Eq. 5.10, %%) beyond which a completed run counts as "
                   "unstable for critical_error (default 10)")
    p.add_argument("--points", default="10,10", metavar="N1,N2",
                   help="grid of a 2-D map (default 10,10)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key, VALUE in the key's own unit (repeatable; "
                        "default: none)")
    p.add_argument("--duration", default=None, metavar="S",
                   help="duration_s of every run, s (default: the scenario's)")
    p.add_argument("--out", default=None, help="output folder (default runs/margins-<scenario>-"
                   "<UTC timestamp>)")
    p.add_argument("--force", action="store_true",
                   help="replace a non-empty --out (its complete runs are reused)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="running Dask scheduler (tcp://host:port), or synchronous (in this "
                   "process); default a local cluster of one process per core")
    p.add_argument("--workers", default=None, metavar="N",
                   help="local worker processes (default: one per core)")
    p.add_argument("--sensitivity", action="store_true",
                   help="tornado table: the edge with each assumed input perturbed")
    p.add_argument("--no-analytical", action="store_true",
                   help="skip the predicted edge of the linearised loop (seconds to a minute)")
    p.add_argument("--explain", action="store_true",
                   help="where measured and predicted edges differ by > 20 %%, re-measure with "
                   "each effect the linear model lacks switched off (friction, non-linearity)")
    p.add_argument("--update-baseline", nargs="?", const="tests/baselines/margins.json",
                   default=None, metavar="FILE",
                   help="recompute the margin baselines (default tests/baselines/margins.json) "
                   "and rewrite the file, printing the diff; with --measured also the "
                   "run-based entries")
    p.add_argument("--measured", action="store_true",
                   help="with --update-baseline: also the measured entries (full runs, long)")
    p.add_argument("--quiet", action="store_true", help="no progress counter")


def _number(name: str, text: str | None, *, positive: bool = True) -> float | None:
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        raise ScenarioError(name, text, "expected a number") from None
    if not math.isfinite(v) or (positive and v <= 0):
        raise ScenarioError(name, text, "must be a finite number > 0")
    return v


def _whole(name: str, text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ScenarioError(name, text, "expected a whole number") from None


def _plan(args) -> dict:
    """Every option checked before anything runs or is written (ScenarioError otherwise)."""
    from vlab.margins.measured import DEFAULT_CRIT_BOUND_PCT, check_param, parse_range

    if args.scenario is None:
        raise ScenarioError("scenario", None, "give a scenario (or --update-baseline)")
    if not args.param:
        raise ScenarioError("--param", None, "give the key to sweep (--param KEY --range LO:HI)")
    if len(args.param) != len(args.ranges) or len(args.param) > 2:
        raise ScenarioError("--range", args.ranges, "give one --range per --param (one or two)")
    overrides = list(args.overrides)
    duration = _number("--duration", args.duration)
    if duration is not None:
        overrides.append(f"duration_s={duration!r}")
    ranges = [parse_range(r) for r in args.ranges]
    for key, (lo, hi) in zip(args.param, ranges, strict=True):
        check_param(args.scenario, key, lo, hi, overrides)
    tol = _number("--tol", args.tol)
    if tol is not None and len(ranges) == 1 and not tol < ranges[0][1] - ranges[0][0]:
        raise ScenarioError("--tol", args.tol, "must be < the range width")
    bound = _number("--crit-bound", args.crit_bound)
    points = [_whole("--points", p) for p in str(args.points).split(",")]
    if len(args.param) == 2 and (len(points) != 2 or min(points) < 2):
        raise ScenarioError("--points", args.points, "expected N1,N2, each >= 2")
    workers = None if args.workers is None else _whole("--workers", args.workers)
    if args.sensitivity and len(args.param) != 1:
        raise ScenarioError("--sensitivity", True, "only with one --param (a 1-D edge)")
    return {"overrides": overrides, "ranges": ranges, "tol": tol, "workers": workers,
            "bound": DEFAULT_CRIT_BOUND_PCT if bound is None else bound, "points": points}


def handle(args) -> int:
    """CLI handler of ``vlab margins``."""
    from vlab.margins.measured import measure_edge, stability_map
    from vlab.margins.output import prepare_out, staged, write_outputs
    from vlab.runs.sweep import Sweep

    if args.update_baseline is not None:
        return _update_baseline(args)
    plan = _plan(args)
    out = prepare_out(args.out, args.scenario, force=args.force)
    sweep = Sweep(args.scheduler, plan["workers"], progress=not args.quiet)  # connects: checked
    with sweep, staged(out, force=args.force) as tmp:
        runs_dir = tmp / "runs"
        if len(args.param) == 1:
            (lo, hi), key = plan["ranges"][0], args.param[0]
            edge = measure_edge(args.scenario, key, lo, hi, sweep=sweep, runs_dir=runs_dir,
                                overrides=plan["overrides"], tol=plan["tol"],
                                crit_bound=plan["bound"])
            res = {"scenario": args.scenario, **edge.to_dict()}
            res.update(_predicted(args, key, lo, hi, plan["overrides"]))
            if args.sensitivity:
                res["sensitivity"] = _tornado(plan, args, sweep, tmp)
            if args.explain:
                res["explanation"] = _explain(res, plan, args, sweep, tmp)
        else:
            (k1, k2), (r1, r2), (n1, n2) = args.param, plan["ranges"], plan["points"]
            m = stability_map(args.scenario, (k1, r1, n1), (k2, r2, n2), sweep=sweep,
                              runs_dir=runs_dir, overrides=plan["overrides"],
                              crit_bound=plan["bound"])
            res = _map_result(args.scenario, m, plan["overrides"], not args.no_analytical)
        write_outputs(tmp, res)
    _print(res, out)
    return 0


def _predicted(args, key: str, lo: float, hi: float, overrides: list[str]) -> dict:
    """The analytical edge (``analytical_for``), unless ``--no-analytical``."""
    from vlab.margins.output import analytical_for

    if args.no_analytical:
        return {"analytical": None, "analytical_reason": "not computed (--no-analytical)"}
    return analytical_for(args.scenario, key, lo, hi, overrides)


def _map_result(scenario: str, m, overrides: list[str], predict: bool = True) -> dict:
    from vlab.margins.output import analytical_for

    d = m.to_dict()
    k1, k2 = m.keys
    lo, hi = d["values1"][0], d["values1"][-1]
    from vlab.margins.keys import margin_key

    r2 = d["values2"][0], d["values2"][-1]
    mk2 = margin_key(scenario, k2, min(r2), max(r2), overrides)
    rows = [analytical_for(scenario, k1, lo, hi, [*overrides, mk2.override(v)]) if predict
            else {"analytical": None, "analytical_reason": "not computed (--no-analytical)"}
            for v in m.values2]
    return {"scenario": scenario, "param": [k1, k2],
            "range": [[d["values1"][0], d["values1"][-1]], [d["values2"][0], d["values2"][-1]]],
            "critical": d["row_edges"], "critical_error": d["row_edges_error"],
            "stable_side": None, "crit_bound_pct": d["crit_bound_pct"],
            "definition": d["definition"], "analytical": rows[0]["analytical"],
            "analytical_reason": rows[0].get("analytical_reason"),
            "analytical_rows": [(r["analytical"] or {}).get("critical") for r in rows],
            "map": {k: d[k] for k in ("scenario", "keys", "values1", "values2", "stable",
                                      "within_bound", "row_edges", "row_edges_error",
                                      "crit_bound_pct")},
            "runs": d["runs"]}


def _tornado(plan: dict, args, sweep, tmp: Path) -> list[dict]:
    """The tornado table of :func:`vlab.margins.sensitivity.tornado`, one measured edge per row."""
    from vlab.margins import sensitivity

    edge_fn = _edge_fn(plan, args, sweep, tmp / "sensitivity")
    rows = sensitivity.tornado(edge_fn, list(plan["overrides"]), sensitivity.ASSUMED,
                               scenario=args.scenario)
    sys.stderr.write(sensitivity.format_tornado(rows) + "\n")
    return [r.to_dict() for r in rows]


def _edge_fn(plan: dict, args, sweep, base: Path):
    """``overrides -> measured edge``: one k-section per call, in its own runs folder."""
    from vlab.margins.measured import measure_edge

    (lo, hi), key = plan["ranges"][0], args.param[0]
    count = iter(range(1_000_000))

    def edge_fn(overrides: list[str]) -> float | None:
        return measure_edge(args.scenario, key, lo, hi, sweep=sweep,
                            runs_dir=base / f"case-{next(count):03d}",
                            overrides=[*plan["overrides"], *overrides], tol=plan["tol"],
                            crit_bound=plan["bound"]).critical

    return edge_fn


def _explain(res: dict, plan: dict, args, sweep, tmp: Path) -> list[dict]:
    """Each missing effect switched off: does the measured edge move to the analytical one?"""
    from vlab.margins.explain import explain

    an = (res.get("analytical") or {}).get("critical")
    fn = _edge_fn(plan, args, sweep, tmp / "explain")
    return explain(args.scenario, plan["overrides"], res["critical"], an, fn)


def _update_baseline(args) -> int:
    """``--update-baseline``: recompute and rewrite the baseline file, print the diff."""
    import tempfile

    from vlab.margins.baseline import update_baseline
    from vlab.margins.measured import measure_edge
    from vlab.runs.sweep import Sweep

    path = Path(args.update_baseline)
    if not path.is_file():
        raise ScenarioError("--update-baseline", str(path), "no such baseline file")
    kinds = ["spectral_radius", "analytical"] + (["measured"] if args.measured else [])
    with tempfile.TemporaryDirectory() as tmp, Sweep(args.scheduler, None,
                                                     progress=not args.quiet) as sweep:
        def measured(e: dict) -> float | None:
            lo, hi = e["range"]
            return measure_edge(e["scenario"], e["param"], lo, hi, sweep=sweep,
                                runs_dir=Path(tmp) / e["name"].replace(" ", "_").replace("/", "_"),
                                overrides=e.get("overrides", []), tol=e.get("bisect_tol")).critical

        print(update_baseline(path, kinds, measured=measured))
    return 0


def _print(res: dict, out: Path) -> None:
    if isinstance(res["param"], list):
        edges = ", ".join("-" if e is None else f"{e:.4g}" for e in res["critical"])
        print(f"{res['scenario']}: row edges of {res['param'][0]} = [{edges}] -> {out}")
        return
    an = (res.get("analytical") or {}).get("critical")
    line = (f"{res['scenario']}: {res['param']} edge = "
            f"{'none' if res['critical'] is None else format(res['critical'], '.4g')} "
            f"(stable {res['stable_side'] or '-'}), analytical "
            f"{'n/a' if an is None else format(an, '.4g')}, {len(res['runs'])} runs -> {out}")
    for note in ("message", "late_abort"):
        if res.get(note):
            line += f"\n  {res[note]}"
    if res.get("sensitivity") is not None:
        line += f"\n  sensitivity: {len(res['sensitivity'])} rows in margins.json"
    print(line, file=sys.stdout)
