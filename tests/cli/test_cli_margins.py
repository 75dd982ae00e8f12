"""``vlab margins``: the measured edge end to end, and bad input (exit 2, nothing written)."""

import json

import pytest

from vlab.cli import main

#: a short, robust set-up of delay-estimate: 2.5 s sweep 7.5-9 Hz across the second
#: mode (7.86 Hz); individual runs: delay 0.5 ms aborts (velocity interlock at 2.2 s),
#: 1.0 ms completes (rms_crit 19 %)
SHORT = ["--duration", "2.5", "--set", "excitation.f_start_hz=7.5",
         "--set", "excitation.f_end_hz=9.0"]


def test_measured_edge_of_the_delay_estimate(tmp_path, capsys):
    out = tmp_path / "m"
    rc = main(["margins", "delay-estimate", "--param", "compensation.delay_ms",
               "--range", "0:1.2", "--tol", "0.7", "--scheduler", "synchronous", "--quiet",
               "--out", str(out), *SHORT])
    assert rc == 0
    res = json.loads((out / "margins.json").read_text())
    assert res["param"] == "compensation.delay_ms" and res["range"] == [0.0, 1.2]
    assert res["stable_side"] == "above"  # a longer delay estimate compensates more
    runs = {r["value"]: r for r in res["runs"]}
    assert not runs[0.0]["stable"] and "velocity" in runs[0.0]["reason"]
    assert runs[1.2]["stable"] and runs[1.2]["status"] == "completed"
    ok, bad = res["bracket"]
    assert runs[ok]["stable"] and not runs[bad]["stable"] and abs(ok - bad) <= 0.7
    assert min(ok, bad) < res["critical"] < max(ok, bad)
    # the edge from individual runs lies in (0.5, 1.0) ms
    assert abs(res["critical"] - 0.75) <= 0.25 + 0.35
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
