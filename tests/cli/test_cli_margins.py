"""``vlab margins``: the measured edge end to end, and bad input (exit 2, nothing written)."""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vlab.cli import main

#: a short, robust set-up of delay-estimate: 2.5 s sweep 7.5-9 Hz across the second
#: mode (7.86 Hz); individual runs: delay 1.5 ms aborts (velocity interlock at 2.1 s),
#: 2.0 ms completes
SHORT = ["--duration", "2.5", "--set", "excitation.f_start_hz=7.5",
         "--set", "excitation.f_end_hz=9.0"]


def test_measured_edge_of_the_delay_estimate(tmp_path, capsys):
    out = tmp_path / "m"
    rc = main(["margins", "delay-estimate", "--param", "compensation.delay_ms",
               "--range", "0:2.4", "--tol", "0.7", "--scheduler", "synchronous", "--quiet",
               "--out", str(out), *SHORT])
    assert rc == 0
    res = json.loads((out / "margins.json").read_text())
    assert res["param"] == "compensation.delay_ms" and res["range"] == [0.0, 2.4]
    assert res["stable_side"] == "above"  # a longer delay estimate compensates more
    runs = {r["value"]: r for r in res["runs"]}
    assert not runs[0.0]["stable"] and "velocity" in runs[0.0]["reason"]
    assert runs[2.4]["stable"] and runs[2.4]["status"] == "completed"
    ok, bad = res["bracket"]
    assert runs[ok]["stable"] and not runs[bad]["stable"] and abs(ok - bad) <= 0.7
    assert min(ok, bad) < res["critical"] < max(ok, bad)
    # the edge from individual runs lies in (1.5, 2.0) ms
    assert abs(res["critical"] - 1.75) <= 0.25 + 0.35
    # monotone: every run below the edge aborted, every run above completed
    assert all(r["stable"] == (r["value"] > res["critical"]) for r in res["runs"])
    # no run is within the 10 % rms_crit bound at this short, fast sweep: no error edge
    assert res["critical_error"] is None and all(r["rms_crit"] > 10 for r in res["runs"])
    assert res["analytical"] is None or "critical" in res["analytical"]
    for r in res["runs"]:
        assert (out / r["folder"] / "summary.json").is_file()
    html = (out / "report.html").read_text()
    assert "measured (abort)" in html and "analytical" in html
    assert "edge = " in capsys.readouterr().out
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no partial left


def _rc(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse's own errors
        return exc.code


@pytest.mark.parametrize("argv, key", [
    (["--param", "compensation.nope", "--range", "0:1"], "--param"),
    (["--param", "integrator", "--range", "0:1"], "--param"),
    (["--param", "compensation.predictor", "--range", "0:1"], "--param"),
    (["--param", "name", "--range", "0:1"], "--param"),
    (["--param", "compensation.lsq_order", "--range", "2:6"], "--param"),
    (["--param", "physical.force_scale", "--range", "0.5:2"], "--param"),
    (["--param", "compensation.delay_ms", "--range", "2:1"], "--range"),
    (["--param", "compensation.delay_ms", "--range", "0:inf"], "--range"),
    (["--param", "compensation.delay_ms", "--range", "a:b"], "--range"),
    (["--param", "compensation.delay_ms", "--range=-1:1"], "compensation.delay_ms"),
    (["--param", "compensation.delay_ms", "--range", "0:4", "--tol", "0"], "--tol"),
    (["--param", "compensation.delay_ms", "--range", "0:4", "--tol", "9"], "--tol"),
    (["--param", "compensation.delay_ms", "--range", "0:4", "--tol", "nan"], "--tol"),
    (["--param", "compensation.delay_ms", "--range", "0:4", "--scheduler",
      "tcp://127.0.0.1:9"], "--scheduler"),
    (["--param", "compensation.delay_ms", "--range", "0:4", "--scheduler", "nowhere"],
     "--scheduler"),
    (["--param", "compensation.delay_ms", "--param", "main_step_ms", "--range", "0:4"],
     "--range"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, key):
    out = tmp_path / "m"
    assert _rc(["margins", "delay-estimate", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and key in err
    assert not out.exists() and not list(tmp_path.iterdir())


def test_non_empty_out_is_refused_without_force(tmp_path, capsys):
    out = tmp_path / "m"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert main(["margins", "delay-estimate", "--param", "compensation.delay_ms",
                 "--range", "0:4", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def _dask_cli(what: str) -> list[str]:
    exe = Path(sys.executable).parent / "dask"
    return [str(exe), what] if exe.exists() else [sys.executable, "-m",
                                                  f"distributed.cli.dask_{what}"]


@pytest.mark.slow
def test_external_cluster_gives_the_local_map(tmp_path):
    """``dask scheduler`` + two ``dask worker`` processes: the same 2-D map as a LocalCluster."""
    from distributed import Client

    info = tmp_path / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([*_dask_cli("scheduler"), "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(info)], **quiet)]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        procs += [subprocess.Popen([*_dask_cli("worker"), "--scheduler-file", str(info),
                                    "--nthreads", "1", "--no-dashboard"], **quiet)
                  for _ in range(2)]
        address = json.loads(info.read_text())["address"]
        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=120)
        grid = ["margins", "delay-estimate", "--param", "compensation.delay_ms", "--range",
                "0:2.4", "--param", "compensation.amplitude_factor", "--range", "0.95:1.05",
                "--points", "3,2", "--quiet", "--no-analytical", *SHORT]
        assert main([*grid, "--scheduler", address, "--out", str(tmp_path / "ext")]) == 0
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    assert main([*grid, "--workers", "2", "--out", str(tmp_path / "local")]) == 0
    ext, local = (json.loads((tmp_path / d / "margins.json").read_text())
                  for d in ("ext", "local"))
    assert ext["map"] == local["map"]
    assert [(r["value"], r["rms_crit"], r["t_abort_s"]) for r in ext["runs"]] == [
        (r["value"], r["rms_crit"], r["t_abort_s"]) for r in local["runs"]]
    # the grid's physics: no compensation-free margin at 0 ms, stable at 2.4 ms
    assert [row[0] for row in ext["map"]["stable"]] == [False, False]
    assert [row[-1] for row in ext["map"]["stable"]] == [True, True]
    for name in ("map.csv", "map.md", "map.png", "report.html"):
        assert (tmp_path / "ext" / name).stat().st_size > 0


def _fake_run(job):
    """A run whose verdict is known: aborted below 1.3 ms of delay estimate."""
    from vlab.scenarios.loader import parse_set

    vals = dict(parse_set(o) for o in job.overrides)
    d = vals["compensation.delay_ms"] + vals.get("compensation.amplitude_factor", 1.0) - 0.9
    bad = d < 1.3 + 0.1
    return {"status": "aborted" if bad else "completed", "stable": not bad,
            "abort_reason": "velocity limit at t=1.00 s" if bad else None,
            "abort_time_s": 1.0 if bad else None,
            "actuators": {"act1": {"rms_crit": 20.0 - 4.0 * d}}}


def test_sensitivity_table_written(tmp_path, monkeypatch, capsys):
    import vlab.runs.sweep as sweep
    from vlab.margins import sensitivity

    monkeypatch.setattr(sweep, "run_job", _fake_run)
    # one assumed input, moved 20 % either way: the stand-in edge follows the amplitude factor
    one = (sensitivity.AssumedParam("compensation.amplitude_factor", 1.0, relative=0.2,
                                    source="stand-in"),)
    monkeypatch.setattr(sensitivity, "ASSUMED", one)
    out = tmp_path / "m"
    assert main(["margins", "delay-estimate", "--param", "compensation.delay_ms", "--range",
                 "0:4", "--tol", "0.05", "--sensitivity", "--no-analytical",
                 "--scheduler", "synchronous", "--quiet", "--duration", "5",
                 "--out", str(out)]) == 0
    res = json.loads((out / "margins.json").read_text())
    assert abs(res["critical"] - 1.3) <= 0.025
    # the stand-in edge moves against the amplitude factor: 1.5 ms at 0.8, 1.1 ms at 1.2
    (row,) = res["sensitivity"]
    assert row["key"] == "compensation.amplitude_factor" and row["source"] == "stand-in"
    assert abs(row["edge_lo"] - 1.5) <= 0.025 and abs(row["edge_hi"] - 1.1) <= 0.025
    assert abs(row["swing"] - 0.4) <= 0.05
    # error edge: rms_crit 20 - 4 d crosses 10 % at d = 2.5 ms (d = delay + 0.1)
    assert abs(res["critical_error"] - 2.4) <= 0.025
    assert "Sensitivity" in (out / "report.html").read_text()
    assert "compensation.amplitude_factor" in capsys.readouterr().err
