"""The stability-margin baselines of the standard scenarios (tests/baselines/margins.json).

The analytical entries are recomputed here; the measured ones (full runs) under
``-m slow``.  The mdof50 loop's spectral radii for Chang are also held to the
values an independent re-derivation from the reference's stated model gave
(section 6.8.2 loop, docs/validation.md): 0.993 / 0.9997 / 1.017 / 1.047.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from vlab.margins.baseline import check_entries, load_baseline

BASELINE = Path(__file__).resolve().parents[1] / "baselines" / "margins.json"
ENTRIES = load_baseline(BASELINE)["entries"]
QUICK = [e for e in ENTRIES if e["kind"] != "measured" and not e.get("slow")]
SLOW = [e for e in ENTRIES if e["kind"] != "measured" and e.get("slow")]


def test_mdof50_chang_spectral_radii_match_the_independent_derivation():
    rho = {e["overrides"][1]: e["value"] for e in ENTRIES
           if e["kind"] == "spectral_radius" and e["scenario"] == "mdof50"}
    published = {"main_step_ms=15": 0.993, "main_step_ms=20": 0.9997,
                 "main_step_ms=25": 1.017, "main_step_ms=30": 1.047}
    for key, value in published.items():
        digits = len(str(value).split(".")[1])
        assert round(rho[key], digits) == value, key


@pytest.mark.parametrize("entry", QUICK, ids=[e["name"] for e in QUICK])
def test_analytical_baseline_holds(entry):
    assert check_entries([entry]) == []


@pytest.mark.slow
@pytest.mark.parametrize("entry", SLOW, ids=[e["name"] for e in SLOW])
def test_slow_analytical_baseline_holds(entry):
    assert check_entries([entry]) == []


MEASURED = [e for e in ENTRIES if e["kind"] == "measured"]


@pytest.mark.slow
@pytest.mark.parametrize("entry", MEASURED, ids=[e["name"] for e in MEASURED])
def test_measured_baseline_holds(entry, tmp_path):
    from vlab.margins.measured import measure_edge
    from vlab.runs.sweep import Sweep

    with Sweep(workers=2) as sweep:
        def measured(e):
            lo, hi = e["range"]
            return measure_edge(e["scenario"], e["param"], lo, hi, sweep=sweep,
                                runs_dir=tmp_path, overrides=e.get("overrides", []),
                                tol=e.get("bisect_tol")).critical

        assert check_entries([entry], measured=measured) == []
