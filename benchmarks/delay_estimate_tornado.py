"""Tornado of the section 4.2 delay-estimate edge over the assumed inputs.

Each assumed input of :data:`vlab.margins.sensitivity.ASSUMED` that applies to
``scenarios/delay-estimate.toml`` is moved down and up (one at a time) and the
edge in ``compensation.delay_ms`` found on full 40 s runs: an expanding
search from the base edge (steps 0.1, 0.2, 0.4, 0.8 ms) then bisection to
``--resolution`` (0.1 ms by default: each row costs 2-6 runs of ~35 s).

Usage::

    PYTHONPATH=$PWD nice python benchmarks/delay_estimate_tornado.py \
        [--base-edge 2.22] [--resolution 0.1] [--keys KEY ...] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from delay_estimate_margin import SCENARIO, run_once  # noqa: E402

from vlab.margins.sensitivity import ASSUMED, format_tornado, tornado  # noqa: E402


def search_edge(overrides: list[str], start: float, resolution: float = 0.1,
                log=print) -> float | None:
    """Smallest completing estimate near ``start`` (ms), to ``resolution``; ``None`` if none."""
    def ok(x: float) -> bool:
        r = run_once(round(x, 4), overrides)
        log(json.dumps({"overrides": overrides[-1:], **r}))
        return r["completed"]

    first = ok(start)
    step, x = resolution, start
    for _ in range(5):
        y = x - step if first else x + step
        if y <= 0:
            return None if not first else 0.0
        if ok(y) != first:
            lo, hi = (y, x) if first else (x, y)
            break
        x, step = y, 2 * step
    else:
        return None
    while hi - lo > resolution + 1e-9:
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base-edge", type=float, default=2.22, help="ms")
    ap.add_argument("--resolution", type=float, default=0.1, help="ms")
    ap.add_argument("--keys", nargs="*", default=None, help="only these keys")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", default=None, help="write the rows here")
    args = ap.parse_args()
    assumed = [p for p in ASSUMED if args.keys is None or p.key in args.keys]
    rows = tornado(lambda o: search_edge(o, args.base_edge, args.resolution), args.sets,
                   assumed, scenario=SCENARIO)
    print(format_tornado(rows, args.base_edge, "ms (compensation.delay_ms)"))
    if args.json:
        Path(args.json).write_text(json.dumps([r.to_dict() for r in rows], indent=1))


if __name__ == "__main__":
    main()
