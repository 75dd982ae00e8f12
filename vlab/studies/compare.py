"""Comparison sets of section 5.3: one scenario, several compensation schemes, one table.

``vlab compare test-b --over compensation.estimator=constant,darby,...`` runs
every combination of the ``--over`` values (the cartesian product when
several keys are given) as a separate run folder, on a Dask scheduler, and
writes the table of the reference's Tables 5.1-5.10: one row per scheme,
``mean_crit`` and ``rms_crit`` (Eq. 5.10) per interface actuator, or
"instability (t = X s, reason)" for a run that aborted, plus the sub-step
and main-step task CPU times of Tables 5.3/5.4.

The criteria follow Eq. (5.10) with the denominator of the *reference
scheme* -- the third-order exact polynomial with constant performance
inputs (``predictor = "poly3"``, ``estimator = "constant"``) -- when the set
contains a completed run of it; otherwise each run's own desired output
(the ``summary.json`` values) and the table says so.

:func:`prerecord_from_run` turns a run folder into the ``.npz`` record the
``pre-recorded`` estimator plays back (section 5.2.3.4).
"""

from __future__ import annotations

import csv
import itertools
import re
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.runs.folder import read_run

__all__ = [
    "REFERENCE_SCHEME",
    "SetRun",
    "parse_over",
    "plan_set",
    "prerecord_from_run",
    "run_set",
    "table_rows",
    "validate_set",
    "write_tables",
]

REFERENCE_SCHEME = ("poly3", "constant")  # section 5.3.2: the criteria's denominator


@dataclass(frozen=True)
class SetRun:
    """One run of a set: its row label, folder name and ``--set`` overrides."""

    label: str
    folder: str
    overrides: tuple[str, ...]


def _split_top(text: str) -> list[str]:
    """Split at commas outside brackets (``a,b,[1,2]`` -> ``a``, ``b``, ``[1,2]``)."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    out.append(cur)
    return [s.strip() for s in out]


def parse_over(items: list[str]) -> list[tuple[str, list[str]]]:
    """``["KEY=V1,V2", ...]`` -> ``[(KEY, [V1, V2]), ...]``.

    Raises
    ------
    ScenarioError
        For a missing ``=``, an empty key or value, a repeated key or value.
    """
    out: list[tuple[str, list[str]]] = []
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ScenarioError("--over", item, "expected KEY=V1,V2,...")
        vals = _split_top(values)
        if any(not v for v in vals):
            raise ScenarioError("--over", item, "empty value in the list")
        if len(set(vals)) != len(vals):
            raise ScenarioError("--over", item, "repeated value")
        if key in (k for k, _ in out):
            raise ScenarioError("--over", key, "key given twice")
        out.append((key, vals))
    if not out:
        raise ScenarioError("--over", "", "give at least one KEY=V1,V2,...")
    return out


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "run"


def plan_set(over: list[tuple[str, list[str]]], common: list[str] | None = None) -> list[SetRun]:
    """Every combination of the ``over`` values, in order (the first key varies slowest)."""
    runs = []
    keys = [k for k, _ in over]
    for combo in itertools.product(*(v for _, v in over)):
        sets = tuple(common or ()) + tuple(f"{k}={v}" for k, v in zip(keys, combo, strict=True))
        if len(keys) == 1:
            label, folder = combo[0], _safe(combo[0])
        else:
            parts = [f"{k.rsplit('.', 1)[-1]}={v}" for k, v in zip(keys, combo, strict=True)]
            label, folder = ", ".join(parts), "__".join(_safe(p) for p in parts)
        runs.append(SetRun(label, folder, sets))
    return runs


def validate_set(scenario: str, runs: list[SetRun]) -> None:
    """Load and build every combination (raises :class:`ScenarioError` before anything runs)."""
    from vlab.scenarios.build import build_experiment
    from vlab.scenarios.loader import load_scenario

    for r in runs:
        build_experiment(load_scenario(scenario, list(r.overrides)))


def run_set(scenario: str, over: list[str], *, common: list[str] | None = None,
            out_dir: str | Path | None = None, record: bool = False,
            workers: int | None = None, scheduler: str = "processes",
            reference: str | Path | None = None) -> Path:
    """Run a comparison set and write ``table.md``, ``table.csv`` and ``compare.html``.

    Parameters
    ----------
    scenario : str
        Scenario name or TOML path.
    over : list of str
        ``KEY=V1,V2,...`` strings; several keys give their cartesian product.
    common : list of str, optional
        ``KEY=VALUE`` overrides applied to every run (``--set``).
    out_dir : path, optional
        Set folder (default ``runs/compare-<scenario>-<UTC>``); each run goes
        to ``out_dir/<label>``.
    record : bool
        Write each run's ``recording.rrd`` (off by default).
    workers : int, optional
        Dask worker processes (default: the machine's cores).
    scheduler : str
        ``"processes"``, ``"threads"``, ``"synchronous"`` or the address of a
        running Dask scheduler (:class:`vlab.runs.sweep.Sweep`); a run whose
        folder already holds it complete is not run again.
    reference : path, optional
        Run folder whose desired output gives the Eq. (5.10) denominators
        (default: the set's own poly3/constant run, if any).

    Returns
    -------
    Path
        The set folder.

    Raises
    ------
    ScenarioError
        For a bad key or value in any combination, before anything runs or is written.
    """
    from vlab.runs.sweep import Job, run_many

    runs = plan_set(parse_over(over), common)
    if workers is not None and workers < 1:
        raise ScenarioError("--workers", workers, "must be >= 1")
    validate_set(scenario, runs)
    if reference is not None and not (Path(reference) / "timeseries.npz").is_file():
        raise ScenarioError("--reference", str(reference), "no run folder (timeseries.npz)")
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    default = Path("runs") / f"compare-{_safe(Path(scenario).stem)}-{stamp}"
    base = Path(out_dir) if out_dir else default
    base.mkdir(parents=True, exist_ok=True)
    jobs = [Job(scenario, tuple(r.overrides), str(base / r.folder), record) for r in runs]
    code = _code_version()  # the tree the runs start from
    run_many(jobs, scheduler=scheduler, workers=workers)
    write_tables(base, runs, scenario=scenario, over=over, common=common, reference=reference,
                 code=code)
    from vlab.runs import write_compare

    write_compare(base / "compare.html", [base / r.folder for r in runs])
    return base


def _load(folder: Path) -> tuple[dict, dict]:
    rec = read_run(folder, arrays=("d_des", "d_act"))
    return rec.summary, rec.data


def table_rows(base: str | Path, runs: list[SetRun], reference: str | Path | None = None
               ) -> tuple[list[dict], str | None, list[str]]:
    """Rows of the comparison table from the run folders of a set.

    ``reference`` (a run folder) gives the Eq. (5.10) denominators instead of
    the set's own poly3/constant run (for sets that do not contain one).

    Returns
    -------
    rows : list of dict
        ``label``, ``status``, ``abort_time_s``, ``abort_reason``,
        ``crit`` (``{actuator: (mean_crit, rms_crit)}``, % -- empty when
        aborted), ``sub_us``, ``main_us``, ``predictor``, ``estimator``.
    reference : str or None
        Label of the reference-scheme row whose desired output gives the
        denominators, or None (own denominators).
    actuators : list of str
    """
    from vlab.analysis.metrics import mean_crit, rms_crit

    base = Path(base)
    loaded = [(r, *_load(base / r.folder)) for r in runs]
    ref_label, ref_data = None, None
    if reference is not None:
        ref_summary, ref_data = _load(Path(reference))
        if ref_summary["status"] != "completed":
            raise ScenarioError("--reference", str(reference), "the reference run must complete")
        ref_label = str(reference)
    for r, s, d in loaded if ref_data is None else ():
        scheme = (s["compensation"]["predictor"], s["compensation"]["estimator"])
        if scheme == REFERENCE_SCHEME and s["status"] == "completed":
            ref_label, ref_data = r.label, d
            break
    actuators = list(loaded[0][1]["actuators"]) if loaded else []
    rows = []
    for r, s, d in loaded:
        crit = {}
        if s["status"] == "completed":
            for j, name in enumerate(s["actuators"]):
                act, des = d["d_act"][:, j], d["d_des"][:, j]
                if ref_data is not None and ref_data["d_des"].shape == d["d_des"].shape:
                    den = ref_data["d_des"][:, j]
                    crit[name] = (mean_crit(act, des, den), rms_crit(act, des, den))
                else:
                    a = s["actuators"][name]
                    crit[name] = (a["mean_crit"], a["rms_crit"])
        tasks = s.get("tasks", {})
        rows.append({"label": r.label, "status": s["status"], "abort_time_s": s.get("abort_time_s"),
                     "abort_reason": s.get("abort_reason"), "crit": crit,
                     "sub_us": tasks.get("sub_step_cpu_us"),
                     "main_us": tasks.get("main_step_cpu_us"),
                     "predictor": s["compensation"]["predictor"],
                     "estimator": s["compensation"]["estimator"],
                     "sim_duration_s": s.get("sim_duration_s")})
    return rows, ref_label, actuators


def _reason(row: dict) -> str:
    reason = str(row["abort_reason"] or row["status"])
    reason = re.sub(r"\s+at t=[0-9.]+ s$", "", reason)
    t = row["abort_time_s"]
    return f"instability (t = {t:.2f} s, {reason})" if t is not None else f"instability ({reason})"


def _code_version() -> str:
    """``git describe --always --dirty`` of the tree (plus a hash of the diff), or "unknown"."""
    import hashlib
    import subprocess

    here = Path(__file__).resolve().parent

    def git(*cmd: str) -> str:
        return subprocess.run(["git", *cmd], capture_output=True, text=True, timeout=10,
                              cwd=here).stdout

    try:
        desc = git("describe", "--always", "--dirty").strip()
        if desc.endswith("-dirty"):
            diff = git("diff", "HEAD", "--", str(here.parent))
            desc += f" (diff {hashlib.sha1(diff.encode()).hexdigest()[:8]})"
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return desc or "unknown"


def _f(x, nd=2) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{x:.{nd}f}"


def write_tables(base: str | Path, runs: list[SetRun], *, scenario: str = "",
                 over: list[str] | None = None, common: list[str] | None = None,
                 reference: str | Path | None = None, code: str | None = None
                 ) -> tuple[Path, Path]:
    """Write ``table.md`` and ``table.csv`` of a set (layout of Tables 5.1-5.10 and 5.3/5.4).

    ``code`` names the code version the runs used (default: the tree now).
    """
    base = Path(base)
    rows, ref, acts = table_rows(base, runs, reference)
    multi = len(acts) > 1
    head = ["scheme"]
    for a in acts:
        head += [f"{a} mean_crit %", f"{a} rms_crit %"] if multi else ["mean_crit %", "rms_crit %"]
    head += ["sub-step CPU µs", "main-step CPU µs"]
    lines = [f"# vlab compare {scenario} " + " ".join(f"--over {o}" for o in over or [])
             + "".join(f" --set {c}" for c in common or []), ""]
    lines.append(f"Denominators (Eq. 5.10): desired output of the reference scheme `{ref}` "
                 "(poly3, constant inputs)." if ref else
                 "Denominators (Eq. 5.10): each run's own desired output (no completed "
                 "poly3/constant run in the set).")
    lines.append(f"Code: vlab `{code or _code_version()}`; CPU: thread time per task in this "
                 "process (runs in parallel, so indicative only).")
    lines += ["", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [row["label"]]
        if row["crit"]:
            for a in acts:
                m, r = row["crit"][a]
                cells += [_f(m), _f(r)]
        else:
            cells += [_reason(row)] + [""] * (2 * len(acts) - 1)
        cells += [_f(row["sub_us"], 0), _f(row["main_us"], 0)]
        lines.append("| " + " | ".join(cells) + " |")
    md = base / "table.md"
    md.write_text("\n".join(lines) + "\n")
    path = base / "table.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scheme", "predictor", "estimator", "status", "result", "abort_time_s"]
                   + [f"{a}_{c}" for a in acts for c in ("mean_crit", "rms_crit")]
                   + ["sub_step_cpu_us", "main_step_cpu_us", "reference"])
        for row in rows:
            crit = [("" if v is None else v) for a in acts for v in row["crit"].get(a, ("", ""))]
            w.writerow([row["label"], row["predictor"], row["estimator"], row["status"],
                        "ok" if row["crit"] else _reason(row),
                        "" if row["abort_time_s"] is None else row["abort_time_s"]] + crit
                       + ["" if row["sub_us"] is None else row["sub_us"],
                          "" if row["main_us"] is None else row["main_us"], ref or ""])
    return md, path


def prerecord_from_run(run_dir: str | Path, out: str | Path, *, grid_hz: float = 100.0,
                       lowpass_hz: float = 200.0, settle_peaks: int = 10,
                       median_s: float = 0.5) -> Path:
    """Delay and amplitude-factor record of a run for the ``pre-recorded`` estimator.

    Writes :func:`vlab.analysis.prerecord.record_from_run` (the delay and
    amplitude-factor record of section 5.2.3.4: ``time_s`` on a uniform
    ``grid_hz`` grid, ``delay_s`` and ``amplitude_factor``, ``(n_t,
    n_actuators)``) as an ``.npz``, which the estimator then filters
    (zero-phase 4-pole 5 Hz).  A run folder can also be given to the
    estimator directly (``compensation.record = "runs/test-a-constant"``).

    Raises
    ------
    ScenarioError
        If the run did not complete or cannot be characterised.
    """
    from vlab.analysis.prerecord import record_from_run

    run_dir = Path(run_dir)
    rec = read_run(run_dir, arrays=("time_s",))  # a run folder, or the error that says why not
    if rec.status != "completed":
        raise ScenarioError("record", str(run_dir), f"run {rec.status}, need a completed run")
    if not (run_dir / "scenario.toml").is_file():
        raise ScenarioError("record", str(run_dir), "no scenario.toml in the run folder")
    record = record_from_run(run_dir, grid_hz=grid_hz, lowpass_hz=lowpass_hz,
                             settle_peaks=settle_peaks, median_s=median_s, key="record")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(out, **record)
    return out
