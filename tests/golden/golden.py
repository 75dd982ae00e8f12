"""Golden outputs of the standard scenarios: what "behaviour unchanged" means.

Each case is a short run of a standard scenario (or a discrepancy example)
whose ``summary.json`` (minus wall-clock and measured-CPU fields),
``timeseries.npz`` (every array, by shape, dtype and SHA-256 of its bytes) and
``findings.json`` must stay bit-identical across refactors.  Regenerate only
for a documented change of behaviour::

    python tests/golden/golden.py --write
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # as tests/conftest.py
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
GOLDEN_FILE = HERE / "golden.json"
EXAMPLES = Path(__file__).resolve().parents[2] / "vlab" / "data" / "discrepancy"

#: scenario -> ``--set`` overrides of its short golden run
RUNS: dict[str, list[str]] = {
    "preliminary": ["duration_s=3.0"],
    "test-a": ["duration_s=3.0"],
    "test-b": ["duration_s=3.0"],
    "test-c": ["duration_s=1.5"],
    "mdof10": ["duration_s=3.0"],
    "mdof50": ["duration_s=3.0"],
    "column-elcentro": ["duration_s=1.5"],
    "actuator-bare": ["duration_s=3.0"],
}
#: the three lab examples of the carriage-rig discrepancy workflow
EXAMPLE_NAMES = ("example_none", "example_coulomb", "example_gap")

#: summary/findings keys that measure the machine or say who ran it (provenance), not the physics
_MACHINE_WORDS = ("wall", "cpu", "realtime", "elapsed", "seconds_taken", "provenance")


def _strip(obj):
    """``obj`` without the keys that time the machine (recursively)."""
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items()
                if not any(w in k.lower() for w in _MACHINE_WORDS)}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def _arrays(path: Path) -> dict[str, list]:
    """``name -> [shape, dtype, sha256]`` of every array of an ``.npz`` (no CPU timings)."""
    out = {}
    with np.load(path) as npz:
        for name in sorted(npz.files):
            if any(w in name.lower() for w in _MACHINE_WORDS):
                continue
            a = np.ascontiguousarray(npz[name])
            out[name] = [list(a.shape), str(a.dtype), hashlib.sha256(a.tobytes()).hexdigest()]
    return out


def run_case(name: str, out: Path) -> dict:
    """The golden record of one standard scenario run (recording off)."""
    from vlab.runs import run_scenario

    folder, _ = run_scenario(name, RUNS[name], out, record=False)
    summary = json.loads((folder / "summary.json").read_text())
    return {"summary": _strip(summary), "timeseries": _arrays(folder / "timeseries.npz")}


def example_case(name: str, out: Path) -> dict:
    """The golden ``findings.json`` of one discrepancy lab example."""
    from vlab.cli import main

    rc = main(["discrepancy", "--scenario", "discrepancy-rig", "--measured",
               str(EXAMPLES / f"{name}.csv"), "--out", str(out)])
    if rc != 0:
        raise RuntimeError(f"vlab discrepancy on {name} exited {rc}")
    return {"findings": _strip(json.loads((out / "findings.json").read_text()))}


def generate(names=None) -> dict:
    """Golden records of every case (or of ``names``)."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in names or [*RUNS, *EXAMPLE_NAMES]:
            fn = run_case if name in RUNS else example_case
            out[name] = fn(name, Path(tmp) / name)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"write {GOLDEN_FILE.name}")
    parser.add_argument("names", nargs="*", help="cases (default all)")
    args = parser.parse_args(argv)
    records = generate(args.names or None)
    if args.write:
        old = json.loads(GOLDEN_FILE.read_text()) if GOLDEN_FILE.is_file() else {}
        old.update(records)
        GOLDEN_FILE.write_text(json.dumps(old, indent=1, sort_keys=True) + "\n")
    else:
        json.dump(records, sys.stdout, indent=1, sort_keys=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
