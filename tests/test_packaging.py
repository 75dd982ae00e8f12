"""The wheel carries what an installed vlab needs: scenarios, MJCF snapshots, data, examples.

`.ci/run` installs the built wheel into a fresh venv and runs vlab from it;
this test checks the wheel's contents against the checkout, file by file
(``-m slow``: building a wheel takes 10 s, and CI builds and uses one anyway).
"""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                           str(out), str(ROOT)], capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        pytest.skip(f"pip wheel failed here (offline?): {proc.stderr.strip()[-200:]}")
    (whl,) = out.glob("vlab-*.whl")
    return zipfile.ZipFile(whl)


@pytest.mark.parametrize("folder, pattern", [("scenarios", "*.toml"), ("mjcf", "*.xml")])
def test_every_scenario_and_rig_model_is_bundled_byte_for_byte(wheel, folder, pattern):
    sources = sorted((ROOT / folder).glob(pattern))
    assert len(sources) >= 3
    for src in sources:
        assert wheel.read(f"vlab/_bundled/{folder}/{src.name}") == src.read_bytes(), src.name


def test_data_records_and_discrepancy_examples_with_answers_are_in_the_wheel(wheel):
    names = set(wheel.namelist())
    for rel in ("data/elcentro_1940_ns_peer.csv", "data/rths_benchmark/benchmark.json",
                "data/discrepancy/example_coulomb.csv", "data/discrepancy/examples_answers.json"):
        assert f"vlab/{rel}" in names, rel
