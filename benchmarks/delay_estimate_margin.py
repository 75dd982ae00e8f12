"""The actuator's own delay in the section 4.2 delay-estimate test (Figure 4.1).

The reference thesis (Oxford, multi-axis real-time substructure testing),
section 4.2: with a true actuator delay of about 4.7 ms, a constant poly3
estimate of 3.1 ms completes (inaccurately after the second mode) and 3.0 ms
goes unstable at the second mode.  The edge itself is measured by
``vlab margins delay-estimate --param compensation.delay_ms --range 1.5:4.7
--tol 0.05`` (and its tornado with ``--sensitivity``).  This script measures
what the edge is relative to: the modelled actuator's own delay and
amplitude factor (d_com -> d_act, section 4.3) in time windows of one full
run, away from and at the second mode.

Usage::

    PYTHONPATH=$PWD python benchmarks/delay_estimate_margin.py [--characterise 4.7] \
        [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import json

from vlab.scenarios.build import build_experiment
from vlab.scenarios.loader import load_scenario

SCENARIO = "delay-estimate"
KEY = "compensation.delay_ms"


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--characterise", type=float, default=4.7, metavar="DELAY_MS",
                    help="the constant estimate of the characterised run, ms")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    for row in characterise_run(args.characterise, args.sets):
        print(json.dumps(row))


if __name__ == "__main__":
    main()
