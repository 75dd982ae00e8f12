"""Reports of run folders: ``vlab report DIR`` and ``vlab compare DIR1 DIR2 ...``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.runs.folder import read_run

__all__ = ["load_run", "report_run_dir", "write_compare"]


def load_run(run_dir: str | Path) -> tuple[dict, dict[str, np.ndarray], list[str]]:
    """``(summary, data, actuator_names)`` of a run folder (:func:`read_run` as a tuple).

    Raises
    ------
    ScenarioError
        When the folder has no ``summary.json`` or ``timeseries.npz``.
    """
    rec = read_run(run_dir)
    return rec.summary, rec.data, rec.actuator_names


def report_run_dir(run_dir: str | Path, out: str | Path | None = None) -> Path:
    """Regenerate a run folder's report (default ``run_dir/report.html``)."""
    from vlab.viz.report import write_report

    rec = read_run(run_dir)
    return write_report(Path(out) if out else Path(run_dir) / "report.html", rec.summary,
                        rec.data, rec.actuator_names, scenario=rec.scenario)


def write_compare(out: str | Path, run_dirs: list[str | Path]) -> Path:
    """One report overlaying several run folders (labels: the folder names).

    Raises
    ------
    ScenarioError
        For no folder, or a folder that is not a run folder.
    """
    from vlab.viz.report import write_overlay

    if not run_dirs:
        raise ScenarioError("runs", run_dirs, "give at least one run folder")
    runs = []
    for d in run_dirs:
        rec = read_run(d)
        runs.append((Path(d).name, rec.summary, rec.actuator_names, rec.data))
    return write_overlay(out, runs)
