"""Run a scenario and write its run folder (what ``vlab run`` does, by API)."""

from __future__ import annotations

import math
import shlex
import subprocess
import sys
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from vlab.analysis.summary import build_summary
from vlab.core.errors import ScenarioError
from vlab.runs.folder import check_out_folder, write_run
from vlab.scenarios.build import build_experiment
from vlab.scenarios.loader import load_scenario

__all__ = ["default_folder", "provenance", "run_data", "run_scenario"]


def default_folder(name: str, kind: str = "") -> Path:
    """``runs/<kind><name>-<UTC timestamp>``, the default output folder (``-2``, ``-3`` ...
    appended when a run of the same second has it already)."""
    base = Path("runs") / f"{kind}{name}-{datetime.now(UTC).strftime('%Y%m%dT%H%M%SZ')}"
    folder, k = base, 1
    while folder.exists():
        k += 1
        folder = base.with_name(f"{base.name}-{k}")
    return folder


def run_data(result, actuator_names: list[str], dof_names: list[str]) -> dict[str, np.ndarray]:
    """The ``timeseries.npz`` arrays of an executive result.

    The per-main-step task times (section 6.2), the per-sub-step delay and
    amplitude estimates (section 5.2.3) and the controller gains are
    included when the run produced them.
    """
    data = {
        "time_s": result.time_s,
        "d_des": result.d_des,
        "d_com": result.d_com,
        "d_act": result.d_act,
        "force_N": result.force_N,
        "main_time_s": result.main_time_s,
        "main_disp_m": result.main_disp_m,
        "actuator_names": np.array(actuator_names),
        "dof_names": np.array(dof_names),
    }
    if getattr(result, "turnaround_us", np.zeros(0)).size:  # one value per main step (6.2)
        data["extrapolated"] = result.extrapolated_per_main
        data["turnaround_us"] = result.turnaround_us
        data["main_cpu_us"] = result.main_cpu_us
    if getattr(result, "delay_estimate_s", np.zeros(0)).size:  # per sub-step (section 5.2.3)
        data["delay_estimate_s"] = result.delay_estimate_s
        data["amplitude_estimate"] = result.amplitude_estimate
    for name, arr in getattr(result, "gains", {}).items():  # per sub-step controller gains
        data[f"gain_{name}"] = arr
    return data


def _git_commit() -> str | None:
    """The commit of the checkout vlab runs from, or None (an installed wheel, no git)."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
                             capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def provenance(scenario_name: str, overrides: list[str] | None, out: Path) -> dict:
    """Who made a run folder: vlab version, git commit, UTC date and the command that repeats it.

    The command is ``vlab run`` with the same scenario and ``--set`` overrides
    (``--out`` and recording options are not part of the test).
    """
    from vlab import __version__

    cmd = ["vlab", "run", scenario_name]
    for item in overrides or []:
        cmd += ["--set", item]
    return {"vlab_version": __version__, "git_commit": _git_commit(),
            "date_utc": datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
            "command": shlex.join(cmd + ["--out", str(out)])}


def _summary(scenario, exp, result) -> dict:
    return build_summary(
        scenario.name,
        result,
        integrator=exp.integrator_name,
        plant=exp.plant_name,
        predictor=exp.compensation.predictor,
        estimator=exp.compensation.estimator,
        delay_s=exp.compensation.delay_s,
        amplitude_factor=exp.compensation.amplitude_factor,
        main_step_s=exp.clocks.main_step_s,
        sub_step_s=exp.clocks.sub_step_s,
        actuator_names=exp.actuator_names,
        extra=exp.summary_extra(result),
    )


def run_scenario(
    scenario_name: str,
    overrides: list[str] | None = None,
    out_dir: str | Path | None = None,
    *,
    record: bool = True,
    record_rate_hz: float | None = None,
    quiet: bool = True,
    live: Callable[[float, dict], None] | None = None,
    label: str | None = None,
    report: bool = True,
    force: bool = False,
) -> tuple[Path, dict]:
    """Run a scenario and write its run folder; returns ``(folder, summary)``.

    Parameters
    ----------
    scenario_name : str
        Scenario name (``scenarios/<name>.toml``) or TOML path.
    overrides : list of str, optional
        ``KEY=VALUE`` overrides (``--set``).
    out_dir : str or Path, optional
        Run folder (default ``runs/<scenario>-<UTC timestamp>``); written as
        :func:`vlab.runs.folder.write_run` describes (never half-written).
    record : bool
        Write ``recording.rrd``.
    record_rate_hz : float, optional
        Decimate the recording (Hz, > 0).
    quiet : bool
        No progress bar (:class:`vlab.viz.progress.Progress`) when true.
    live : callable, optional
        ``live(t_s, window)``, called about every simulated second during the
        run with the rows since the previous call (``time_s``, ``d_des``,
        ``d_com``, ``d_act``, ``force_N``, ``main_time_s``, ``main_disp_m``,
        ``actuator_names``, ``dof_names``), and once more at the end; e.g.
        :class:`vlab.viz.live.LiveSink`.
    label : str, optional
        Name shown by the progress bar (default the scenario name).
    report : bool
        Write ``report.html`` (:func:`vlab.runs.folder.write_run`).
    force : bool
        Replace a non-empty ``out_dir`` (else it is refused before the run).

    A run interrupted by Ctrl-C (SIGINT) writes what was simulated, with
    ``status`` ``"interrupted"``; the caller (``vlab run``) then exits 130.

    Raises
    ------
    ScenarioError
        For bad input, before anything is written: the scenario, or an
        output folder that cannot be written (:func:`check_out_folder`).
    """
    scenario = load_scenario(scenario_name, overrides)
    exp = build_experiment(scenario)
    if record_rate_hz is not None and not (math.isfinite(record_rate_hz) and record_rate_hz > 0):
        raise ScenarioError("--record-rate", record_rate_hz, "must be a finite rate > 0 Hz")
    out = check_out_folder(default_folder(scenario.name) if out_dir is None else out_dir,
                           force=force)
    from vlab.viz.progress import Progress, run_observer

    bar = None if quiet else Progress(label or scenario.name, exp.duration_s, stream=sys.stderr)
    observe = run_observer(exp, bar, live)
    result = exp.executive.run(exp.duration_s, progress=observe)
    if observe is not None:
        observe.finish(result)
    summary = _summary(scenario, exp, result)
    summary["provenance"] = provenance(scenario_name, overrides, out)
    data = run_data(result, exp.actuator_names, exp.dof_names)
    write_run(out, summary, data, scenario.nested(), actuator_names=exp.actuator_names,
              dof_names=exp.dof_names, record=record, record_rate_hz=record_rate_hz,
              rig=getattr(exp.executive, "plant", None), report=report, force=force)
    return out, summary
