"""Teaching demonstrations (``vlab demo NAME``): each a few runs and one comparison.

Every demo runs its list of ``(label, scenario, overrides)`` with
:func:`vlab.runs.run_scenario` into ``DIR/<label>`` (summary, time series,
``recording.rrd``, ``report.html``), then writes ``DIR/compare.html``
(:func:`vlab.runs.write_compare`).  Extra overrides are applied to every run
after the demo's own (e.g. ``duration_s=6`` for a short demo).

The demo table :data:`DEMOS` names the scenarios of chapters 4 and 5.  Until
such a scenario exists, :data:`FALLBACKS` gives a stand-in on an existing
scenario (with a one-line notice); a demo without a stand-in is an error
naming the missing scenario.  :data:`TITLES` and :data:`WATCH` say what each
demo shows and what to look at.
"""

from __future__ import annotations

from pathlib import Path

from vlab.core.errors import ScenarioError

__all__ = ["DEMOS", "FALLBACKS", "TITLES", "WATCH", "Run", "demo_runs", "run_demo"]

Run = tuple[str, str, list[str]]  # (label, scenario, overrides)

#: demo -> runs, on the scenarios of the thesis tests
DEMOS: dict[str, list[Run]] = {
    # section 2.3 / 5.3.2: test A uncompensated, then third-order polynomial (Eq. 5.5)
    "delay-instability": [
        ("no-compensation", "test-a", ["compensation.predictor=none"]),
        ("poly3", "test-a", ["compensation.predictor=poly3"]),
    ],
    # section 4.2: a good estimate tracks, a short one degrades, a far too short one
    # goes unstable.  The reference saw 4.7 / 3.1 / 3.0 ms; vlab's modelled
    # actuator (about 4.8 ms) tolerates 3.0 ms and goes unstable near 1 ms
    # (docs/scenarios.md), so the demo uses the values that show the sequence here.
    "delay-estimate": [
        ("good-4.7ms", "delay-estimate", ["compensation.delay_ms=4.7"]),
        ("short-2.0ms", "delay-estimate", ["compensation.delay_ms=2.0"]),
        ("too-short-1.0ms", "delay-estimate", ["compensation.delay_ms=1.0"]),
    ],
    # section 5.3.4: test C, two coupled actuators; constant inputs vs modified Darby
    "coupling": [
        ("constant", "test-c", ["compensation.estimator=constant"]),
        ("modified-darby", "test-c", ["compensation.estimator=modified-darby"]),
    ],
}

#: demo -> stand-in runs while a scenario of :data:`DEMOS` does not exist yet
FALLBACKS: dict[str, list[Run]] = {
    "delay-instability": [
        ("no-compensation", "mdof10", ["compensation.predictor=none"]),
        ("poly3", "mdof10", ["compensation.predictor=poly3", "compensation.delay_ms=5.0"]),
    ],
    "delay-estimate": [
        ("good-5ms", "mdof10", ["compensation.delay_ms=5.0"]),
        ("short-2ms", "mdof10", ["compensation.delay_ms=2.0"]),
        ("too-short-0ms", "mdof10", ["compensation.delay_ms=0.0"]),
    ],
}

TITLES = {
    "delay-instability": "delay without compensation injects energy until the interlock trips;"
                         " poly3 removes it",
    "delay-estimate": "the delay estimate of section 4.2: good, too short, far too short",
    "coupling": "test C: two actuators coupled by a stiff spring, constant estimate vs modified"
                " Darby",
}

#: demo -> what to look at (printed after the runs)
WATCH = {
    "delay-instability": (
        "Open compare.html, or each run's recording.rrd (rerun DIR/<run>/recording.rrd).\n"
        "Energy injected by the interface: without compensation the actual output lags the\n"
        "desired one, the interface acts as negative damping and the energy grows each cycle\n"
        "(pi k a^2 sin(w tau), section 2.3) until the force interlock ends the test; with poly3\n"
        "the lag is predicted away and the energy stays near zero. The synchronisation plots\n"
        "(Figure 5.4) show an open ellipse without compensation, the 45-degree line with it."),
    "delay-estimate": (
        "Compare the response of the three runs: with the good estimate the desired and actual\n"
        "outputs overlay; an estimate too short leaves part of the delay uncompensated, so the\n"
        "synchronisation error grows with frequency and the second mode is wrong; far too short,\n"
        "the leftover delay injects energy faster than the damping removes it and the test\n"
        "ends on the actuator limits, as in section 4.2."),
    "coupling": (
        "Look at both actuators' synchronisation errors and forces: through the stiff coupling\n"
        "spring each actuator's error is the other's disturbance, so they fight each other.\n"
        "The modified Darby estimate (section 5.2.3) tracks each actuator's delay and amplitude\n"
        "and reduces the errors against the constant estimate."),
}


def _exists(scenario: str) -> bool:
    from vlab.scenarios.loader import find_scenario

    try:
        find_scenario(scenario)
    except ScenarioError:
        return False
    return True


def demo_runs(name: str) -> tuple[list[Run], str | None]:
    """The runs of demo ``name`` and a notice when a stand-in scenario is used.

    Raises
    ------
    ScenarioError
        ``demo`` for an unknown demo; ``scenario`` naming a missing scenario
        that has no stand-in.
    """
    if name not in DEMOS:
        raise ScenarioError("demo", name, f"unknown demo; available: {', '.join(DEMOS)}")
    runs = DEMOS[name]
    missing = sorted({s for _, s, _ in runs if not _exists(s)})
    if not missing:
        return runs, None
    fallback = FALLBACKS.get(name)
    if fallback is None or not all(_exists(s) for _, s, _ in fallback):
        raise ScenarioError("scenario", missing[0],
                            f"needed by demo '{name}' and not in scenarios/ yet")
    used = ", ".join(sorted({s for _, s, _ in fallback}))
    return fallback, f"demo {name}: scenario {', '.join(missing)} not written yet, using {used}"


def run_demo(name: str, out_dir: str | Path, overrides: list[str] | None = None, *,
             quiet: bool = True, record_rate_hz: float | None = None) -> tuple[Path, list]:
    """Run demo ``name`` into ``out_dir``; returns ``(compare.html, [(label, folder, summary)])``.

    Every scenario is loaded and checked before the first run, so bad input
    writes nothing.
    """
    from vlab.runs import run_scenario, write_compare
    from vlab.scenarios.loader import load_scenario

    runs, _ = demo_runs(name)
    extra = list(overrides or [])
    for _, scenario, ovr in runs:
        load_scenario(scenario, [*ovr, *extra])
    out = Path(out_dir)
    done = []
    for k, (label, scenario, ovr) in enumerate(runs, 1):
        folder, summary = run_scenario(scenario, [*ovr, *extra], out / label, quiet=quiet,
                                       record_rate_hz=record_rate_hz, force=True,
                                       label=f"[{k}/{len(runs)}] {label}")
        done.append((label, folder, summary))
    cmp = write_compare(out / "compare.html", [f for _, f, _ in done])
    return Path(cmp), done
