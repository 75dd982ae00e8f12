"""``python -m vlab`` and ``vlab --version`` (the program's entry points)."""

import subprocess
import sys

from vlab import __version__


def _vlab(*args):
    return subprocess.run([sys.executable, "-m", "vlab", *args], capture_output=True, text=True,
                          timeout=120)


def test_version_prints_the_package_version():
    r = _vlab("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"vlab {__version__}"


def test_python_dash_m_vlab_is_the_vlab_command():
    r = _vlab("list")
    assert r.returncode == 0
    names = {line.split("\t")[0] for line in r.stdout.splitlines()}
    assert {"mdof10", "test-c", "rths-benchmark"} <= names
    bad = _vlab("run", "no-such-scenario")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_an_aborted_test_exits_3_with_its_folder_written_and_0_when_allowed(tmp_path):
    """Test A uncompensated on the rig trips an interlock: a result, exit code 3 (the
    published CLI contract), the folder complete; --allow-abort gives 0."""
    import json

    sets = ["--set", "compensation.predictor=none", "--set", "duration_s=8", "--no-record",
            "--quiet"]
    r = _vlab("run", "test-a", *sets, "--out", str(tmp_path / "a"))
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["status"] == "aborted" and summary["stable"] is False
    assert r.returncode == 3 and (tmp_path / "a" / "report.html").is_file()
    from vlab.cli import main  # the same command in process (a second interpreter costs 10 s)

    assert main(["run", "test-a", *sets, "--allow-abort", "--out", str(tmp_path / "b")]) == 0
    assert "exit codes: 0 completed, 2 bad input" in _vlab("--help").stdout
