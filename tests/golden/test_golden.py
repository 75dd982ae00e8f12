"""Behaviour unchanged: the standard scenarios reproduce their golden outputs bit for bit.

``tests/golden/golden.json`` holds, for short runs of ``preliminary``,
``test-a``, ``test-b``, ``test-c``, ``mdof10``, ``mdof50``,
``column-elcentro`` and ``actuator-bare``, the ``summary.json`` (less the
wall-clock and CPU-time fields) and the SHA-256 of every ``timeseries.npz``
array; and the ``findings.json`` of the three discrepancy lab examples
(slow: about a minute each).  A refactor must leave them identical; a fixed
defect that changes them regenerates the file (``python
tests/golden/golden.py --write NAME``) with the reason in the commit.
"""

import json

import pytest
from golden import EXAMPLE_NAMES, GOLDEN_FILE, RUNS, example_case, run_case

GOLDEN = json.loads(GOLDEN_FILE.read_text())


def _diff(want: dict, got: dict, path: str = "") -> list[str]:
    """Human-readable differences of two nested records."""
    out = []
    for key in sorted(set(want) | set(got)):
        where = f"{path}.{key}" if path else key
        a, b = want.get(key, "<missing>"), got.get(key, "<missing>")
        if isinstance(a, dict) and isinstance(b, dict):
            out += _diff(a, b, where)
        elif a != b:
            out.append(f"{where}: golden {a!r} != now {b!r}")
    return out


@pytest.mark.parametrize("name", list(RUNS))
def test_standard_scenario_is_bit_identical(name, tmp_path):
    got = run_case(name, tmp_path / name)
    assert _diff(GOLDEN[name], got) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_discrepancy_example_findings_are_identical(name, tmp_path):
    got = example_case(name, tmp_path / name)
    assert _diff(GOLDEN[name], got) == []
