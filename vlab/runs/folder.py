"""The run folder: what ``vlab run`` writes and ``vlab report`` / ``compare`` read.

A run folder holds

``timeseries.npz``
    The recorded signals (``time_s``, ``d_des``, ``d_com``, ``d_act``,
    ``force_N``, ``main_time_s``, ``main_disp_m``, ``actuator_names``,
    ``dof_names`` and, when the run produced them, the per-main-step task
    times of section 6.2, the per-sub-step estimates of section 5.2.3 and
    the controller gains ``gain_<name>``).
``scenario.toml``
    The resolved scenario (every key after ``--set``), loadable again.
``recording.rrd``
    The Rerun recording (unless ``--no-record``).
``report.html``
    The HTML report.
``summary.json``
    The summary (:func:`vlab.analysis.summary.build_summary`), written LAST:
    its presence means the folder is complete.

Writing never leaves a half-written folder (:func:`write_run`): the folder
is written whole as a hidden temporary sibling on the same filesystem
(``.NAME.partial-XXXXXXXXXXXX``) and moved into place in one
``os.replace``.  An existing non-empty folder is replaced only with
``force`` (the old one is renamed aside first and removed after, so no
file of an earlier run, such as a stale ``recording.rrd``, stays beside the
new summary).  A folder that cannot be moved (a symbolic link to a folder,
or the working directory) is written into instead: its old run files are
removed first, then each file goes to a temporary name and is moved over
with ``os.replace``, ``summary.json`` last.  So a folder with a
``summary.json`` holds one complete run.  A run killed while it writes
leaves at most the hidden temporary sibling, never a folder named NAME
without its summary; :func:`check_out_folder` finds an unusable location
before the run starts.
"""

from __future__ import annotations

import json
import os
import tomllib
import uuid
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.core.outdir import check_out_folder, movable, staged_folder
from vlab.scenarios.loader import flatten

__all__ = [
    "RUN_FILES", "RunRecord", "check_out_folder", "read_run", "staged_folder", "toml_dump",
    "write_run",
]

#: The files of a run folder, in the order :func:`write_run` writes them.
RUN_FILES = ("timeseries.npz", "scenario.toml", "recording.rrd", "report.html", "summary.json")


def toml_dump(d: dict, prefix: str = "") -> str:
    """TOML text of a nested dict of scalars and lists (the ``scenario.toml`` copy)."""
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {json.dumps(v)}")
    out = "\n".join(lines)
    for k, v in tables:
        out += f"\n\n[{prefix}{k}]\n" + toml_dump(v, f"{prefix}{k}.")
    return out.strip() + "\n"


@dataclass(frozen=True)
class RunRecord:
    """What a run folder holds, read back by :func:`read_run`.

    Attributes
    ----------
    folder : Path
        The run folder.
    summary : dict
        ``summary.json``.
    data : dict of numpy.ndarray
        ``timeseries.npz`` (the arrays asked for, or all of them); SI units,
        the unit in each key.
    scenario : dict
        ``scenario.toml`` as a nested dict (empty when the folder has none).
    """

    folder: Path
    summary: dict = field(repr=False)
    data: dict = field(repr=False)
    scenario: dict = field(default_factory=dict, repr=False)

    @property
    def actuator_names(self) -> list[str]:
        """Interface actuators, the columns of the sub-step series."""
        if "actuator_names" in self.data:
            return [str(n) for n in np.atleast_1d(self.data["actuator_names"])]
        return list(self.summary.get("actuators", {}))

    @property
    def scenario_values(self) -> dict:
        """``scenario`` flattened to the dotted ``--set`` keys (``compensation.delay_ms``)."""
        return flatten(self.scenario)

    @property
    def status(self) -> str:
        """``completed`` or ``aborted``."""
        return self.summary["status"]


def read_run(folder: str | Path, arrays: Iterable[str] | None = None) -> RunRecord:
    """Read a run folder.

    Parameters
    ----------
    folder : str or Path
        The run folder.
    arrays : iterable of str, optional
        Only these ``timeseries.npz`` arrays (default: all).

    Returns
    -------
    RunRecord

    Raises
    ------
    ScenarioError
        ``run_dir`` when the folder has no ``summary.json`` or
        ``timeseries.npz``; ``<folder>/timeseries.npz:<key>`` for an array
        asked for and not in the file.
    """
    folder = Path(folder)
    for name in ("summary.json", "timeseries.npz"):
        if not (folder / name).is_file():
            raise ScenarioError("run_dir", str(folder), f"not a run folder (no {name})")
    summary = json.loads((folder / "summary.json").read_text())
    with np.load(folder / "timeseries.npz") as z:
        keys = z.files if arrays is None else list(arrays)
        missing = [k for k in keys if k not in z.files]
        if missing:
            raise ScenarioError(f"{folder / 'timeseries.npz'}:{missing[0]}", "missing",
                                f"array not in the file (has {sorted(z.files)})")
        data = {k: z[k] for k in keys}
    toml = folder / "scenario.toml"
    scenario = tomllib.loads(toml.read_text()) if toml.is_file() else {}
    return RunRecord(folder, summary, data, scenario)


def _put(folder: Path, name: str, write: Callable[[Path], Any]) -> None:
    """``write(path)`` to a temporary name in ``folder``, then ``os.replace`` it to ``name``.

    The temporary name keeps the suffix (``np.savez_compressed`` appends
    ``.npz`` to a name without it); the writer creates the file, so its
    permissions are those of a plain write (not ``mkstemp``'s 0600).
    """
    stem, dot, suffix = name.partition(".")
    tmp = folder / f".{stem}.partial-{uuid.uuid4().hex[:12]}{dot}{suffix}"
    try:
        write(Path(tmp))
        os.replace(tmp, folder / name)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _write_files(folder: Path, summary: dict, data: dict, scenario_text: str,
                 recording: Callable[[Path], Any] | None,
                 report: Callable[[Path], Any] | None) -> None:
    """Every file of :data:`RUN_FILES` into ``folder``, each atomically, ``summary.json`` last."""
    _put(folder, "timeseries.npz", lambda p: np.savez_compressed(p, **data))
    _put(folder, "scenario.toml", lambda p: p.write_text(scenario_text))
    if recording is not None:
        _put(folder, "recording.rrd", recording)
    if report is not None:
        _put(folder, "report.html", report)
    _put(folder, "summary.json", lambda p: p.write_text(json.dumps(summary, indent=2) + "\n"))


def write_run(
    folder: str | Path,
    summary: dict,
    data: dict[str, np.ndarray],
    scenario: dict,
    *,
    actuator_names: list[str],
    dof_names: list[str],
    record: bool = True,
    record_rate_hz: float | None = None,
    rig: Any = None,
    report: bool = True,
    force: bool = False,
) -> Path:
    """Write a complete run folder (see the module docstring for the files and atomicity).

    Parameters
    ----------
    folder : str or Path
        The run folder: absent or empty, or non-empty with ``force``
        (written whole, then moved into place).
    summary : dict
        ``summary.json`` content.
    data : dict of numpy.ndarray
        ``timeseries.npz`` content.
    scenario : dict
        The resolved scenario, nested (``Scenario.nested()``).
    actuator_names, dof_names : list of str
        Interface actuators and numerical DOFs (recording and report).
    record : bool
        Write ``recording.rrd``.
    record_rate_hz : float, optional
        Decimate the recording to about this rate (Hz).
    rig : optional
        The plant, replayed in 3D by the recording
        (:func:`vlab.viz.recording.write_recording`).
    report : bool
        Write ``report.html`` (``vlab report DIR`` writes it later; sweeps
        of many runs may leave it out: it costs more than a short run).
    force : bool
        Replace a non-empty ``folder`` (else :class:`ScenarioError` ``--out``).

    Returns
    -------
    Path
        The folder.
    """
    from vlab.viz import write_recording, write_report

    folder = Path(folder)
    scenario_text = toml_dump(scenario)
    tomllib.loads(scenario_text)  # the copy must stay loadable: checked before writing

    def recording(path: Path) -> None:
        write_recording(path, data, actuator_names, dof_names, record_rate_hz=record_rate_hz,
                        rig=rig, summary=summary)

    def html(path: Path) -> None:
        write_report(path, summary, data, actuator_names, scenario=scenario)

    files = (summary, data, scenario_text, recording if record else None,
             html if report else None)
    if folder.is_dir() and not movable(folder):  # a symbolic link or the working directory
        if any(folder.iterdir()) and not force:
            raise ScenarioError("--out", str(folder), "not empty (use --force to replace it)")
        for name in ("summary.json", *RUN_FILES):  # incomplete until written again
            (folder / name).unlink(missing_ok=True)
        _write_files(folder, *files)
        return folder
    with staged_folder(folder, force=force) as tmp:
        _write_files(tmp, *files)
    return folder
