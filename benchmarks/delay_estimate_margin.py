"""Measured stability edge of the section 4.2 delay-estimate test (Figure 4.1).

The reference thesis (Oxford, multi-axis real-time substructure testing),
section 4.2: with a true actuator delay of about 4.7 ms, a constant poly3
estimate of 3.1 ms completes (inaccurately after the second mode) and 3.0 ms
goes unstable at the second mode.  This script bisects ``compensation.delay_ms``
of ``scenarios/delay-estimate.toml`` on full 40 s runs (in memory, nothing
recorded): the edge is the smallest estimate whose run completes.

Usage::

    PYTHONPATH=$PWD nice python benchmarks/delay_estimate_margin.py \
        [--lo 2.0] [--hi 2.5] [--resolution 0.05] [--set KEY=VALUE ...]

``--lo`` must abort and ``--hi`` complete (both are checked, and widened by
``--widen`` ms, up to three times, when they do not).
"""

from __future__ import annotations

import argparse
import json
import time

from vlab.analysis.metrics import rms_crit
from vlab.scenarios.build import build_experiment
from vlab.scenarios.loader import load_scenario

SCENARIO = "delay-estimate"
KEY = "compensation.delay_ms"


def run_once(delay_ms: float, overrides: list[str] | None = None, *,
             scenario: str = SCENARIO) -> dict:
    """One full run at the estimate ``delay_ms``; status, abort and rms_crit (%)."""
    sets = [*(overrides or []), f"{KEY}={delay_ms!r}"]
    exp = build_experiment(load_scenario(scenario, sets))
    t0 = time.perf_counter()
    res = exp.executive.run(exp.duration_s)
    ok = res.status != "aborted"
    return {
        "delay_ms": float(delay_ms),
        "completed": ok,
        "abort_reason": res.abort_reason,
        "abort_time_s": None if ok else float(res.abort_time_s),
        "rms_crit_pct": float(rms_crit(res.d_act[:, 0], res.d_des[:, 0])) if ok else None,
        "wall_s": time.perf_counter() - t0,
    }


def characterise_run(delay_ms: float = 4.7, overrides: list[str] | None = None, *,
                     windows=((5.0, 20.0), (28.0, 34.0)), scenario: str = SCENARIO) -> list[dict]:
    """The actuator's own delay and amplitude factor (d_com -> d_act, section 4.3) in
    time windows of one full run: the second mode (7.86 Hz) is crossed near 31.4 s."""
    from vlab.analysis.characterise import characterise

    sets = [*(overrides or []), f"{KEY}={delay_ms!r}"]
    exp = build_experiment(load_scenario(scenario, sets))
    res = exp.executive.run(exp.duration_s)
    out = []
    for a, b in windows:
        sel = (res.time_s >= a) & (res.time_s < b)
        ch = characterise(res.time_s[sel], res.d_com[sel, 0], res.d_act[sel, 0],
                          interpolation="factor", centre="mean")
        out.append({"window_s": [a, b], "delay_mean_ms": ch.delay_mean_ms,
                    "delay_std_ms": ch.delay_std_ms, "af_mean": ch.amplitude_factor_mean,
                    "zc_delay_mean_ms": ch.zc_delay_mean_ms,
                    "peak_disp_mm": 1e3 * float(abs(res.d_act[sel, 0]).max())})
    return out


def bisect_edge(overrides: list[str] | None = None, lo: float = 2.0, hi: float = 2.5,
                resolution: float = 0.05, *, widen: float = 0.5, scenario: str = SCENARIO,
                log=print) -> dict:
    """Bisection of the estimate between an aborting ``lo`` and a completing ``hi``.

    Returns ``{"edge_ms", "unstable_ms", "stable_ms", "runs"}``; ``edge_ms`` is the
    smallest completing estimate found (within ``resolution`` of the largest
    aborting one).  ``edge_ms`` is ``None`` when no bracket is found after
    three widenings.
    """
    runs: list[dict] = []

    def probe(x: float) -> bool:
        r = run_once(round(x, 4), overrides, scenario=scenario)
        runs.append(r)
        log(json.dumps(r))
        return r["completed"]

    for _ in range(4):
        if not probe(hi):
            lo, hi = hi, hi + widen
            continue
        break
    else:
        return {"edge_ms": None, "unstable_ms": hi, "stable_ms": None, "runs": runs}
    if not any(r["delay_ms"] == lo and not r["completed"] for r in runs):
        for _ in range(4):
            if probe(lo):
                hi, lo = lo, max(lo - widen, 0.0)
                if lo == 0.0 and hi == 0.0:
                    break
                continue
            break
        else:
            return {"edge_ms": None, "unstable_ms": None, "stable_ms": lo, "runs": runs}
    while hi - lo > resolution + 1e-9:
        mid = 0.5 * (lo + hi)
        if probe(mid):
            hi = mid
        else:
            lo = mid
    return {"edge_ms": hi, "unstable_ms": lo, "stable_ms": hi, "runs": runs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lo", type=float, default=2.0, help="an aborting estimate, ms")
    ap.add_argument("--hi", type=float, default=2.5, help="a completing estimate, ms")
    ap.add_argument("--resolution", type=float, default=0.05, help="ms")
    ap.add_argument("--widen", type=float, default=0.5, help="ms")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--characterise", type=float, default=None, metavar="DELAY_MS",
                    help="only characterise the actuator (d_com -> d_act) in one run")
    args = ap.parse_args()
    if args.characterise is not None:
        for row in characterise_run(args.characterise, args.sets):
            print(json.dumps(row))
        return
    out = bisect_edge(args.sets, args.lo, args.hi, args.resolution, widen=args.widen)
    print(json.dumps({"overrides": args.sets, "edge_ms": out["edge_ms"],
                      "unstable_ms": out["unstable_ms"], "stable_ms": out["stable_ms"]}))


if __name__ == "__main__":
    main()
