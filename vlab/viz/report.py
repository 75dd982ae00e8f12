"""Self-contained HTML reports: ``report.html`` of a run and comparisons of runs.

Every figure is an embedded PNG (``data:image/png;base64``); the page has
no script, stylesheet or image outside itself, so a run folder can be
copied or mailed as it is.

* :func:`write_report` -- one run as a test sheet a lab can sign off: the
  verdict banner, the headline numbers with units and meanings, the test
  set-up echoed from the scenario and the provenance
  (:mod:`vlab.viz.report_sheet`), then the synchronisation plots of
  Figure 5.4, time histories, spectra, estimate histories, loops and, for
  an aborted run, the last seconds before the abort; the full summary
  last, collapsed.
* :func:`write_overlay` -- several runs overlaid, metric table side by side.

Both take run data in memory; reading run folders is the run-folder
layer's (:func:`vlab.runs.report_run_dir`, :func:`vlab.runs.write_compare`).
Computed numbers are printed to 4 significant digits
(:func:`vlab.viz.report_sheet.fmt_value`).
"""

from __future__ import annotations

import base64
import html
import io
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from vlab.core import ScenarioError
from vlab.core.reference import REFERENCE_SHORT
from vlab.viz import figures as fg
from vlab.viz.report_sheet import (
    SHEET_STYLE,
    flatten,
    fmt_num,
    fmt_value,
    footer_html,
    headline_html,
    provenance_html,
    setup_html,
    verdict_html,
)

plt = fg.plt

__all__ = ["write_report", "write_overlay", "flatten"]

_STYLE = """body{font-family:sans-serif;max-width:1100px;margin:auto;padding:0 1em}
table{border-collapse:collapse;max-width:100%}td,th{padding:2px 8px;
border-bottom:1px solid #ddd;text-align:left}th{background:#f3f3f3}
img{max-width:100%}figure{margin:1em 0}figcaption{color:#555;font-size:90%}""" + SHEET_STYLE


def _png(fig) -> str:
    """The figure as a PNG data URI, cropped to its drawn extent (no label cut off)."""
    buf = io.BytesIO()
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(buf, format="png", dpi=80, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def _fmt(v: Any) -> str:
    return fmt_value(v)


def _page(title: str, body: str) -> str:
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}"
            f"</title><style>{_STYLE}</style></head>\n<body><h1>{html.escape(title)}</h1>\n"
            f"{body}\n</body></html>\n")


def _figures_html(figs: list[tuple[str, Any]]) -> str:
    return "".join(
        f"<figure><img alt=\"{html.escape(c)}\" src=\"{_png(fig)}\">"
        f"<figcaption>{html.escape(c)}</figcaption></figure>\n" for c, fig in figs)


def _drawn(title: str, make, note: str = "") -> str:
    """:func:`_section` of the figures ``make()`` draws; a run whose values cannot be drawn
    (a diverged run: overflow, non-finite or huge numbers) gets a note instead, so the
    report of an aborted run is always written."""
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)  # overflow of a diverged run
            return _section(title, make(), note)
    except (ArithmeticError, ValueError, MemoryError) as exc:
        plt.close("all")
        why = f"{type(exc).__name__}: {str(exc)[:120]}"
        return (f"<h2>{html.escape(title)}</h2>\n<p class=\"note\">Not drawn: the recorded "
                f"values are beyond what can be plotted ({html.escape(why)}). The numbers "
                "above and timeseries.npz hold them.</p>\n")


def _section(title: str, figs, note: str = "") -> str:
    note_html = f"<p class=\"note\">{html.escape(note)}</p>\n" if note else ""
    if not figs:
        return f"<h2>{html.escape(title)}</h2>\n{note_html}" if note else ""
    return f"<h2>{html.escape(title)}</h2>\n{_figures_html(figs)}{note_html}"


def _cite(what: str) -> str:
    """``"Figure 5.4"`` -> ``"Figure 5.4 of Bonnet (2006)"``."""
    return f"{what} of {REFERENCE_SHORT}"


def _constant_note(data, summary: dict[str, Any]) -> str:
    """Why estimate or task panels are missing: they are constant throughout."""
    flat = fg.constant_channels(data)
    if not flat:
        return ""
    labels = {**{k: v[0] for k, v in fg.ESTIMATE_LABELS.items()}, **fg.TASK_LABELS}
    parts = [f"{labels[k]} = {fmt_num(v)}" for k, v in flat.items()]
    note = "Left out, constant throughout the run: " + "; ".join(parts) + "."
    if set(flat) & set(fg.ESTIMATE_LABELS):
        est = (summary.get("compensation") or {}).get("estimator")
        note += (f" The estimator ({est}) did not update the estimates." if est else "")
    cost = (summary.get("tasks") or {}).get("cost_model")
    if set(flat) & {"turnaround_us", "extrapolated"} and cost in ("none", "zero"):
        note += (" Turnaround and extrapolated sub-steps are zero without a measured "
                 f"task-cost model (tasks.cost_model = {cost}): every numerical result "
                 "arrives in time.")
    return note


#: the RTHS benchmark's criteria (Silva et al. 2020), unit and one-line meaning
_J_MEANING = {
    "J1": ("ms", "tracking delay: lag of best correlation, measured against target"),
    "J2": ("%", "normalised RMS tracking error"), "J3": ("%", "normalised peak tracking error"),
    "J4": ("%", "floor 1 against the reference structure, RMS"),
    "J5": ("%", "floor 1 against the reference structure, peak"),
    "J6": ("%", "floor 2, RMS"), "J7": ("%", "floor 3, RMS"),
    "J8": ("%", "floor 2, peak"), "J9": ("%", "floor 3, peak"),
}


def _benchmark_table(b: dict[str, Any]) -> str:
    """The J1-J9 table of an RTHS benchmark run (nominal, mean and worst of the perturbed)."""
    cols = [("nominal", b.get("nominal")), ("mean", b.get("mean")), ("worst", b.get("worst"))]
    head = "".join(f"<th>{c} plant</th>" for c, _ in cols)
    rows = ""
    for j, (unit, meaning) in _J_MEANING.items():
        cells = "".join("<td>-</td>" if not v else
                        f"<td>{v[j]:.{1 if j == 'J1' else 2}f}</td>" for _, v in cols)
        rows += f"<tr><td>{j} ({unit})</td>{cells}<td>{html.escape(meaning)}</td></tr>"
    n, ab = b.get("perturbed_plants", 0), b.get("aborted") or []
    note = (f"{n} perturbed plants drawn from the published uncertainty (seeded)"
            + (f"; {len(ab)} aborted, so no worst case" if ab else "") + ".")
    return ("<h2>RTHS benchmark criteria (Silva, Gomez, Dyke et al., Mechanical Systems and "
            "Signal Processing 142, 2020)</h2>\n"
            f"<table><tr><th>criterion</th>{head}<th>meaning</th></tr>{rows}</table>\n"
            f"<p>Building case {b.get('case')}. {html.escape(note)}</p>\n")


def write_report(
    path: str | Path,
    summary: dict[str, Any],
    data: dict[str, np.ndarray],
    actuator_names: list[str],
    *,
    scenario: dict[str, Any] | None = None,
) -> Path:
    """Write the ``report.html`` of one run.

    Parameters
    ----------
    path : path
        Output file.
    summary : dict
        ``summary.json`` content.
    data : dict
        ``timeseries.npz`` content.
    actuator_names : list of str
        Interface actuators (columns of the sub-step series).
    scenario : dict, optional
        The resolved scenario (``scenario.toml``, nested), echoed as the test set-up.
    """
    path = Path(path)
    names = list(actuator_names)
    body = verdict_html(summary)
    body += headline_html(summary, scenario, names)
    has_data = bool(np.size(data.get("time_s", [])))
    if summary.get("status") in ("aborted", "interrupted") and has_data:
        reason = str(summary.get("abort_reason"))
        body += _drawn("Before the abort", lambda: fg.abort_figures(
            data, names, summary.get("abort_time_s"), reason))
    if summary.get("benchmark"):
        body += _benchmark_table(summary["benchmark"])
    body += setup_html(scenario)
    body += provenance_html(summary)
    if has_data:
        body += _drawn(f"Synchronisation ({_cite('Figure 5.4')})",
                       lambda: fg.sync_figures(data, names))
        body += _drawn("Time histories", lambda: fg.history_figures(data, names))
        body += _drawn(f"Spectra ({_cite('Figures 6.7 and 6.10')})",
                       lambda: fg.spectrum_figures(data, names))
        body += _drawn(f"Estimates and tasks ({_cite('Figure 5.9')}; section 6.2)",
                       lambda: fg.estimate_figures(data, names), _constant_note(data, summary))
        body += _drawn(f"Force-displacement ({_cite('Figure 7.8')})",
                       lambda: fg.loop_figures(data, names))
    rest = {k: v for k, v in summary.items() if k != "benchmark"}
    rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(_fmt(v))}</td></tr>"
                   for k, v in flatten(rest).items())
    body += ("<h2>Full summary</h2>\n<details><summary>Every summary.json entry (SI unless "
             "the key names the unit; 4 significant digits)</summary>"
             f"<table>{rows}</table></details>\n")
    body += footer_html()
    path.write_text(_page(f"vlab run: {summary.get('scenario')}", body))
    return path


def _overlay(runs, title: str, ylabel: str, series) -> tuple[str, Any] | None:
    """One axis per shared actuator; ``series(data, j) -> (x, y)`` per run."""
    shared = [n for n in runs[0][2] if all(n in r[2] for r in runs)]
    if not shared:
        return None
    fig, axes = plt.subplots(len(shared), 1, figsize=(10, 3.2 * len(shared)), squeeze=False)
    for ax, name in zip(axes[:, 0], shared, strict=True):
        for label, _, names, data in runs:
            x, y = series(data, names.index(name))
            ax.plot(*fg.thin(x, y), label=label, lw=0.8)
        ax.set_ylabel(f"{name} {ylabel}")
        ax.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("experiment time (s)")
    fig.suptitle(title)
    return title, fig


def write_overlay(out: str | Path, runs: list[tuple[str, dict, list[str], dict]]) -> Path:
    """One report overlaying several runs, with their metrics side by side.

    Parameters
    ----------
    out : path
        Output HTML file.
    runs : list of (label, summary, actuator_names, data)
        At least one run: its label, ``summary.json``, interface actuators
        and ``timeseries.npz`` content (read from run folders by
        :func:`vlab.runs.write_compare`).
    """
    if not runs:
        raise ScenarioError("runs", runs, "give at least one run folder")
    flat = [flatten(r[1]) for r in runs]
    keys = list(dict.fromkeys(k for f in flat for k in f))
    head = "".join(f"<th>{html.escape(r[0])}</th>" for r in runs)
    rows = "".join(
        f"<tr><td>{html.escape(k)}</td>" + "".join(
            f"<td>{html.escape(_fmt(f.get(k)))}</td>" for f in flat) + "</tr>" for k in keys)
    body = (f"<h2>Metrics</h2>\n<table><tr><th>key</th>{head}</tr>{rows}</table>\n"
            "<p class=\"note\">summary.json of each run: SI unless the key names the unit, "
            "4 significant digits; mean_crit and rms_crit are the error criteria of "
            f"Eq. 5.10 of {html.escape(REFERENCE_SHORT)} (%).</p>\n")
    figs = [f for f in (
        _overlay(runs, "actual output d_act", "d_act (mm)",
                 lambda d, j: (d["time_s"], np.asarray(d["d_act"], float)[:, j] * 1e3)),
        _overlay(runs, "synchronisation error d_act - d_des", "error (mm)",
                 lambda d, j: (d["time_s"], (np.asarray(d["d_act"], float)[:, j]
                                             - np.asarray(d["d_des"], float)[:, j]) * 1e3)),
        _overlay(runs, "energy injected by the interface", "energy (J)",
                 lambda d, j: (d["time_s"], fg.interface_energy_J(
                     d["force_N"][:, j], d["d_act"][:, j], d["d_des"][:, j]))),
    ) if f is not None]
    fig, ax = plt.subplots(figsize=(10, 3.5))
    for label, _, names, data in runs:
        tm = np.asarray(data.get("main_time_s", np.zeros(0)), float)
        disp = np.asarray(data.get("main_disp_m", np.zeros((0, 0))), float)
        if tm.size > 4 and disp.ndim == 2 and disp.shape[1]:
            c = fg.interface_dofs(data, len(names))[0]
            ax.semilogy(*fg.amplitude_spectrum(tm, disp[:, c] * 1e3), label=label, lw=0.8)
        else:
            ax.semilogy(*fg.amplitude_spectrum(data["time_s"], np.asarray(
                data["d_act"], float)[:, 0] * 1e3), label=label, lw=0.8)
    ax.set_xlim(0, fg.auto_fmax_hz(runs[0][3]))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("amplitude (mm)")
    ax.legend(fontsize=8)
    figs.append(("interface response spectrum", fig))
    body += _section("Overlays", figs) + footer_html()
    out = Path(out)
    out.write_text(_page("vlab compare: " + ", ".join(r[0] for r in runs), body))
    return out
