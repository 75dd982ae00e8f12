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
