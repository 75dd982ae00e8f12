"""A seeded fuzz of ``vlab run``: random keys and nasty values on several scenarios.

Whatever the input, the command must end with exit code 0 (completed), 2 (bad
input, one line) or 3 (the test aborted, its folder complete), never a
traceback, and no summary it writes may hold a non-finite number.
"""

import json
import math
import random

import pytest

from vlab.cli import main
from vlab.scenarios.schema import SCHEMA

SCENARIOS = ("mdof10", "test-a", "actuator-bare", "actuator-stiffness", "preliminary")
NASTY = ("-1", "0", "1e-300", "1e300", "1e12", "7", "0.5", "-0.5", "abc", "[]", "[0.5]",
         "[[1.0]]", "true", "[1, 2, 3]", str(2**70), "none", "''", "1" + "0" * 400, "nan",
         "inf", "-1e-9", "[-1.0]", "{a = 1}")
MALFORMED = ("novalue", "=3", "a.b.c=", "duration_s==1", "duration_s=[")
CASES = 30  # about 20 s here; -m slow runs SLOW_CASES
SLOW_CASES = 500
SEED = 20261218


def _finite(obj, where="summary") -> list[str]:
    if isinstance(obj, float):
        return [] if math.isfinite(obj) else [where]
    if isinstance(obj, dict):
        return [b for k, v in obj.items() for b in _finite(v, f"{where}.{k}")]
    if isinstance(obj, list):
        return [b for i, v in enumerate(obj) for b in _finite(v, f"{where}[{i}]")]
    return []


def _own(scenario: str) -> dict:
    """The numeric keys the scenario itself sets (the ones a user would tweak)."""
    from vlab.scenarios.loader import load_scenario

    return {k: v for k, v in load_scenario(scenario).values.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k != "duration_s"}


def _cases(n: int = CASES) -> list[list[str]]:
    """Half the items change a key of the scenario by a random factor (mostly plausible
    runs, some unstable), half put a nasty value on any key."""
    rng = random.Random(SEED)
    keys = sorted(SCHEMA)
    own = {s: _own(s) for s in SCENARIOS}
    out = []
    for _ in range(n):
        scenario = rng.choice(SCENARIOS)
        sets = []
        for _ in range(rng.choice((1, 1, 2))):
            r = rng.random()
            if r < 0.05:
                sets.append(rng.choice(MALFORMED))
            elif r < 0.55 and own[scenario]:
                key = rng.choice(sorted(own[scenario]))
                factor = rng.choice((-1.0, 0.0, 0.1, 0.5, 2.0, 10.0, 1e3, 1e6))
                sets.append(f"{key}={own[scenario][key] * factor!r}")
            else:
                sets.append(f"{rng.choice(keys)}={rng.choice(NASTY)}")
        out.append([scenario, *sets])
    return out


def _fuzz(capsys, tmp_path, n: int) -> dict:
    codes = {0: 0, 2: 0, 3: 0}
    for i, (scenario, *sets) in enumerate(_cases(n)):
        out = tmp_path / f"run{i}"
        argv = ["run", scenario, "--set", "duration_s=0.2", "--no-record", "--quiet",
                "--out", str(out)]
        for item in sets:
            argv += ["--set", item]
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse refusing the command line
            rc = exc.code
        err = capsys.readouterr().err.strip().splitlines()
        assert rc in codes, (argv, rc, err)
        codes[rc] += 1
        if rc == 2:
            assert len(err) == 1 and err[0].startswith("vlab: error: "), (argv, err)
        else:
            summary = json.loads((out / "summary.json").read_text())
            assert _finite(summary) == [], (argv, _finite(summary))
            assert (out / "report.html").is_file()
    return codes


def test_no_traceback_only_exit_0_2_3_and_finite_summaries(capsys, tmp_path):
    codes = _fuzz(capsys, tmp_path, CASES)
    assert codes[0] + codes[3] >= 6, codes  # the fuzz reaches runs, not only the checks


@pytest.mark.slow
def test_the_long_fuzz(capsys, tmp_path):
    codes = _fuzz(capsys, tmp_path, SLOW_CASES)
    assert codes[0] + codes[3] >= 100, codes
