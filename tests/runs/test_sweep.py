"""The sweep runner (vlab.runs.sweep): a local cluster of processes, order, resume, bad input."""

import json
import os
import time

import pytest

from vlab.core.errors import ScenarioError
from vlab.runs.sweep import Job, Sweep, complete_run, map_cases, run_many

SHORT = ("duration_s=0.3",)


def _pid_square(x):
    return os.getpid(), x * x


def test_local_cluster_runs_cases_in_worker_processes_in_order():
    out = map_cases(_pid_square, range(12), workers=2)
    assert [sq for _, sq in out] == [x * x for x in range(12)]
    pids = {pid for pid, _ in out}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2  # worker processes, not this one


def test_resume_reruns_only_missing_runs(tmp_path, capsys):
    jobs = [Job("delay-estimate", (*SHORT, f"compensation.delay_ms={d}"), str(tmp_path / f"d{d}"),
                report=False)
            for d in (1.0, 4.7)]
    first = run_many(jobs, scheduler="synchronous", progress=True)
    assert [r.reused for r in first] == [False, False]
    assert "sweep: 2/2 finished" in capsys.readouterr().err
    stamp = (tmp_path / "d4.7" / "summary.json").stat().st_mtime_ns
    again = run_many(jobs, scheduler="synchronous")
    assert [r.reused for r in again] == [True, True]
    assert (tmp_path / "d4.7" / "summary.json").stat().st_mtime_ns == stamp
    assert [r.summary for r in again] == [r.summary for r in first]
    (tmp_path / "d1.0" / "summary.json").unlink()  # incomplete: run again, the other kept
    third = run_many(jobs, scheduler="synchronous")
    assert [r.reused for r in third] == [False, True]
    # seeded: the rerun gives the same numbers
    a, b = first[0].summary["actuators"]["act1"], third[0].summary["actuators"]["act1"]
    assert a["rms_crit"] == b["rms_crit"] and a["peak_force_N"] == b["peak_force_N"]
    # a folder holding another value of an override is not a complete run of this job
    other = Job("delay-estimate", (*SHORT, "compensation.delay_ms=2.0"), jobs[0].folder)
    assert complete_run(other) is None and complete_run(jobs[0]) is not None
    summary = json.loads((tmp_path / "d4.7" / "summary.json").read_text())
    assert summary["sim_duration_s"] == pytest.approx(0.3)


def test_bad_scheduler_and_workers():
    t0 = time.monotonic()
    with pytest.raises(ScenarioError, match="cannot connect"):
        Sweep("tcp://127.0.0.1:9")
    assert time.monotonic() - t0 < 12.0
    with pytest.raises(ScenarioError, match="tcp://HOST:PORT"):
        Sweep("somewhere")
    with pytest.raises(ScenarioError, match="--workers"):
        Sweep(workers=0)
