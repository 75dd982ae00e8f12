"""k-section on run verdicts (vlab.margins.measured), on a stand-in cluster whose runs are
a known function of the key, and the verdict of one run's summary."""

import math
from pathlib import Path

import pytest

from vlab.core.errors import ScenarioError
from vlab.margins.measured import (
    DEFAULT_CRIT_BOUND_PCT,
    check_param,
    measure_edge,
    run_point,
    stability_map,
)
from vlab.runs.sweep import JobResult
from vlab.scenarios.loader import parse_set

KEY = "compensation.delay_ms"


class FakeSweep:
    """Runs are summaries of ``verdict(values)``; counts the runs asked for."""

    def __init__(self, verdict, n_workers=2):
        self.verdict, self.n_workers, self.jobs, self.batches = verdict, n_workers, [], []

    def run(self, jobs):
        self.jobs += jobs
        self.batches.append(len(jobs))
        out = []
        for j in jobs:
            values = dict(parse_set(o) for o in j.overrides)
            aborted, rms = self.verdict(values)
            summary = {"status": "aborted" if aborted else "completed", "stable": not aborted,
                       "abort_reason": "velocity limit at t=1.00 s" if aborted else None,
                       "abort_time_s": 1.0 if aborted else None,
                       "actuators": {"act1": {"rms_crit": rms}}}
            out.append(JobResult(j, summary, False))
        return out


def step(edge, rms=lambda v: 1.0):
    """Aborted below ``edge`` ms (a short delay estimate), rms_crit ``rms(v)`` above."""
    return lambda vals: (vals[KEY] < edge, rms(vals[KEY]))


def test_k_section_brackets_the_edge_to_tol(tmp_path):
    sw = FakeSweep(step(1.37))
    e = measure_edge("delay-estimate", KEY, 0.0, 4.0, sweep=sw, runs_dir=tmp_path, tol=0.05)
    assert e.stable_side == "above" and e.message is None and not e.non_monotone
    ok, bad = e.bracket
    assert ok > 1.37 > bad and ok - bad <= 0.05
    assert abs(e.critical - 1.37) <= 0.025
    # two points per round on two workers: the bracket shrinks by 3 each round
    assert e.rounds == 1 + math.ceil(math.log(4.0 / 0.05) / math.log(3))
    assert len(sw.jobs) == 2 + 2 * (e.rounds - 1)
    assert all(j.folder.endswith(f"{KEY}={parse_set(j.overrides[-1])[1]:.6g}") for j in sw.jobs)
    # monotone verdicts: stable exactly above the edge
    assert all(r.stable == (r.value > 1.37) for r in e.runs)
    assert e.late_abort is None  # the stand-in aborts at 1 s of the 40 s run


def test_late_abort_next_to_the_edge_is_flagged(tmp_path):
    class Late(FakeSweep):
        def run(self, jobs):
            out = super().run(jobs)
            for r in out:
                if r.summary["status"] == "aborted":
                    r.summary["abort_time_s"] = 39.5
            return out

    e = measure_edge("delay-estimate", KEY, 0.0, 4.0, sweep=Late(step(1.37)), runs_dir=tmp_path,
                     tol=0.5)
    assert "t = 39.50 s of 40 s" in e.late_abort


def test_more_workers_fewer_rounds(tmp_path):
    rounds = [measure_edge("delay-estimate", KEY, 0.0, 4.0, sweep=FakeSweep(step(1.37), n),
                           runs_dir=tmp_path, tol=0.05).rounds for n in (1, 2, 4)]
    assert rounds[0] > rounds[1] > rounds[2]
    assert rounds[0] == 1 + math.ceil(math.log2(4.0 / 0.05))  # plain bisection on one worker


def test_abort_and_error_edges_both_reported(tmp_path):
    # aborted below 1 ms; rms_crit falls 30 % -> 0 over 0..3 ms: the 10 % bound at 2 ms
    sw = FakeSweep(step(1.0, lambda v: 30.0 * (1 - v / 3.0)))
    e = measure_edge("delay-estimate", KEY, 0.0, 3.0, sweep=sw, runs_dir=tmp_path, tol=0.03)
    assert e.crit_bound_pct == DEFAULT_CRIT_BOUND_PCT == 10.0
    assert abs(e.critical - 1.0) <= 0.015 and abs(e.critical_error - 2.0) <= 0.015
    assert e.stable_side == e.stable_side_error == "above"
    assert e.critical_error > e.critical  # the error edge lies on the stable side
    assert max(sw.batches) == 2  # two workers shared by the two open edges: one point each
    d = e.to_dict()
    assert [r["value"] for r in d["runs"]] == sorted(r["value"] for r in d["runs"])
    assert {"value", "stable", "reason", "status", "t_abort_s", "rms_crit", "folder"} <= set(
        d["runs"][0])


def test_stable_side_below_and_no_edge(tmp_path):
    e = measure_edge("delay-estimate", KEY, 0.0, 4.0, runs_dir=tmp_path, tol=0.1,
                     sweep=FakeSweep(lambda v: (v[KEY] > 2.5, 1.0)))
    assert e.stable_side == "below" and abs(e.critical - 2.5) <= 0.05
    sw = FakeSweep(lambda v: (False, 1.0))
    none = measure_edge("delay-estimate", KEY, 0.0, 4.0, sweep=sw, runs_dir=tmp_path)
    assert none.critical is None and none.stable_side is None and len(sw.jobs) == 2
    assert "no abort edge" in none.message and "stable" in none.message


def test_non_monotone_verdicts_flagged(tmp_path):
    # stable above 3 ms and in a window 1.0-1.5 ms: the first change from the stable end is kept
    sw = FakeSweep(lambda v: (not (v[KEY] > 3.0 or 1.0 < v[KEY] < 1.5), 1.0))
    e = measure_edge("delay-estimate", KEY, 0.0, 4.0, sweep=sw, runs_dir=tmp_path, tol=0.05, k=6)
    assert e.non_monotone and abs(e.critical - 3.0) <= 0.025


def test_run_point_verdicts():
    aborted = {"status": "aborted", "stable": False, "abort_reason": "stroke at t=2.00 s",
               "abort_time_s": 2.0, "actuators": {"a": {"rms_crit": None}}}
    p = run_point(0.5, aborted, "f", 10.0)
    assert (p.stable, p.within_bound, p.t_abort_s, p.rms_crit) == (False, False, 2.0, None)
    assert p.reason == "stroke at t=2.00 s"
    done = {"status": "completed", "stable": True, "abort_reason": None,
            "actuators": {"a": {"rms_crit": 4.0}, "b": {"rms_crit": 12.5}}}
    p = run_point(1.0, done, "f", 10.0)
    assert p.stable and not p.within_bound and p.rms_crit == 12.5
    assert p.reason == "rms_crit 12.5 % > 10 %" and p.t_abort_s is None
    assert run_point(1.0, done, "f", 15.0).within_bound


def test_stability_map_grid_and_row_edges(tmp_path):
    # the abort edge of delay_ms moves with the amplitude factor a: 1.2 + 20 (a - 1) ms
    sw = FakeSweep(lambda v: (v[KEY] < 1.2 + 20.0 * (v["compensation.amplitude_factor"] - 1.0),
                              1.0))
    m = stability_map("delay-estimate", (KEY, (0.0, 4.0), 9),
                      ("compensation.amplitude_factor", (0.9, 1.1), 3), sweep=sw,
                      runs_dir=tmp_path)
    assert len(sw.jobs) == 27 and m.values1[1] == 0.5 and m.values2 == [0.9, 1.0, 1.1]
    assert m.stable[1] == [False, False, False, True, True, True, True, True, True]
    assert m.row_edges == [None, 1.25, 3.25]  # row 0.9: stable everywhere (edge -0.8 ms)
    assert all(len(row) == 9 for row in m.stable + m.within_bound)
    assert "amplitude_factor=1.1,compensation.delay_ms=4" in sw.jobs[-1].folder


def test_check_param_rules():
    assert check_param("delay-estimate", KEY, 0.0, 5.0).whole is False
    assert check_param("delay-estimate", "compensation.lsq_order", 2, 6,
                       ["compensation.predictor=\"lsq\""]).whole is True
    # the main step stays on whole sub-steps; a list key is swept as a ratio
    step = check_param("delay-estimate", "main_step_ms", 4.0, 12.0)
    assert step.override(7.33) == "main_step_ms=7.4"
    sdof = str(Path(__file__).parent / "data" / "sdof-spring.toml")
    ratio = check_param(sdof, "physical.springs_N_mm", 0.5, 2.0)
    assert ratio.ratio and ratio.override(2.0) == "physical.springs_N_mm=[200.0]"
    with pytest.raises(ScenarioError, match="unused"):
        check_param("delay-estimate", "compensation.darby_gain", 0.1, 1.0)
    with pytest.raises(ScenarioError, match="bookkeeping"):
        check_param("delay-estimate", "description", 0.0, 1.0)
