"""Where ``vlab run`` writes: checked before the run, never half-written, interrupts kept.

Each case goes through the command's own entry point (``vlab.cli.main``, in
process; the interrupt through ``python -m vlab``, as a user sends it), and
each bad location must fail with one line naming ``--out`` *before* any
simulation (so no run is lost to a bad path).
"""

import json
import signal
import subprocess
import sys

import pytest

SHORT = ["--set", "duration_s=0.3", "--no-record", "--quiet"]


class _Result:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


@pytest.fixture
def _vlab(capsys, monkeypatch):
    """``vlab ARGS...`` through :func:`vlab.cli.main`: exit code, stdout and stderr."""
    from vlab.cli import main

    def run(*args, cwd=None):
        if cwd is not None:
            monkeypatch.chdir(cwd)
        capsys.readouterr()
        try:
            rc = main(list(args))
        except SystemExit as exc:  # argparse
            rc = exc.code
        out = capsys.readouterr()
        return _Result(rc, out.out, out.err)

    return run


def _one_line_about_out(r) -> str:
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vlab: error: --out = "), r.stderr
    return lines[0]


def test_bad_locations_fail_in_one_line_before_the_run(tmp_path, _vlab):
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    cases = {
        str(a_file): "is a file, not a folder",
        str(a_file / "run"): "a file, not a folder",
        str(tmp_path / ("x" * 300)): "too long",
        "": "empty path",
        "/proc/vlab-run": "cannot write in /proc",
    }
    for out, reason in cases.items():
        line = _one_line_about_out(_vlab("run", "mdof10", "--out", out, *SHORT))
        assert reason in line, (out, line)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]  # nothing left behind


def test_a_used_folder_is_refused_then_replaced_whole_with_force(tmp_path, _vlab):
    out = tmp_path / "run"
    first = _vlab("run", "mdof10", "--out", str(out), "--set", "duration_s=0.3", "--quiet")
    assert first.returncode == 0 and (out / "recording.rrd").is_file()
    line = _one_line_about_out(_vlab("run", "mdof10", "--out", str(out), *SHORT))
    assert "not empty (use --force to replace it)" in line
    again = _vlab("run", "mdof10", "--out", str(out), *SHORT, "--set", "duration_s=0.5",
                  "--force")
    assert again.returncode == 0
    assert not (out / "recording.rrd").exists()  # no stale recording beside the new summary
    assert json.loads((out / "summary.json").read_text())["sim_duration_s"] == pytest.approx(0.5)
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no temporary or old copy left


def test_without_out_each_run_gets_its_own_timestamped_folder(tmp_path, _vlab):
    for _ in range(2):
        assert _vlab("run", "mdof10", *SHORT, cwd=tmp_path).returncode == 0
    folders = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(folders) == 2 and all(f.startswith("mdof10-20") for f in folders)


@pytest.mark.parametrize("sig", [signal.SIGINT,
                                 pytest.param(signal.SIGTERM, marks=pytest.mark.slow)])
def test_an_interrupted_run_writes_what_it_simulated_and_exits_130(tmp_path, sig):
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "vlab", "run", "test-a", "--out", str(out), "--no-record"],
        stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for line in proc.stderr:  # the first progress line (4 s of the 40 s test)
        if "t =" in line:
            break
    proc.send_signal(sig)
    proc.stderr.read()
    assert proc.wait(timeout=120) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["stable"] is None
    assert 2.0 <= summary["sim_duration_s"] < 40.0  # part of the 40 s test, not all of it
    assert "Ctrl-C or SIGTERM" in summary["abort_reason"]
    assert (out / "report.html").is_file() and (out / "timeseries.npz").is_file()
