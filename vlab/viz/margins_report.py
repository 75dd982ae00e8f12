"""Figures and the HTML report of a measured stability margin (``vlab margins``).

Takes the ``margins.json`` content (plain data, :mod:`vlab.margins.measured`
writes it) and draws

* :func:`map_figure` -- the 2-D stability map: one cell per run (stable,
  beyond the error bound, aborted), each row's measured edge and, where
  known, the analytical edge;
* :func:`edge_figure` -- a 1-D search: ``rms_crit`` of every run against the
  key, aborted runs marked, the measured and predicted edges as lines;
* :func:`write_margins_report` -- ``report.html``: measured against
  predicted edge, the runs, the figure, the sensitivity table.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.colors import ListedColormap

from vlab.viz.report import _STYLE, _fmt, _png, plt

__all__ = ["DIFFERENCE_PCT", "edge_figure", "map_figure", "tornado_figure",
           "write_margins_report"]

#: relative difference (%) between measured and predicted edges worth explaining
DIFFERENCE_PCT = 20.0

_EFFECTS = ("friction of the actuator seals and rig bearings (the linear model has none)",
            "non-linearity: valve flow against the square root of the pressure drop, "
            "oil-column stiffness changing with stroke, the interlocks themselves",
            "control-structure interaction: the inner PIDL loop and the specimen's modes "
            "couple through the actuator (the linear model takes the transfer system alone)")


def map_figure(m: dict, analytical_edges: list[float | None] | None = None):
    """The stability map of ``m`` (:class:`~vlab.margins.measured.StabilityMap` as a dict)."""
    k1, k2 = m["keys"]
    x, y = np.asarray(m["values1"], float), np.asarray(m["values2"], float)
    code = 2 - np.asarray(m["stable"], int) - np.asarray(m["within_bound"], int)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    cmap = ListedColormap(["#7fbf7f", "#f2c14e", "#d9534f"])
    ax.pcolormesh(_edges(x), _edges(y), code, cmap=cmap, vmin=-0.5, vmax=2.5, shading="flat")
    edges = np.array([np.nan if e is None else e for e in m["row_edges"]], float)
    ax.plot(edges, y, "k-o", ms=3, label="measured edge (abort)")
    if analytical_edges and any(e is not None for e in analytical_edges):
        pred = np.array([np.nan if e is None else e for e in analytical_edges], float)
        ax.plot(pred, y, "b--", label="analytical edge")
    for c, lab in zip(cmap.colors, ("stable", f"rms_crit > {m['crit_bound_pct']:g} %",
                                     "aborted"), strict=True):
        ax.plot([], [], "s", color=c, label=lab)
    ax.set_xlabel(k1)
    ax.set_ylabel(k2)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{m['scenario']}: stability map")
    return fig


def _edges(v: np.ndarray) -> np.ndarray:
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def edge_figure(res: dict):
    """``rms_crit`` of every run against the key, aborts marked, measured/predicted edges."""
    runs = res["runs"]
    x = np.array([r["value"] for r in runs], float)
    y = np.array([np.nan if r["rms_crit"] is None else r["rms_crit"] for r in runs], float)
    bad = np.array([not r["stable"] for r in runs])
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(x[~bad], y[~bad], "o", color="#2a7", label="completed")
    ax.plot(x[bad], np.where(np.isnan(y[bad]), 0.0, y[bad]), "x", color="#c33", ms=8,
            label="aborted")
    ax.axhline(res["crit_bound_pct"], color="#999", ls=":", label="crit bound")
    if res.get("critical") is not None:
        ax.axvline(res["critical"], color="k", label="measured edge (abort)")
    if res.get("critical_error") is not None:
        ax.axvline(res["critical_error"], color="k", ls=":", label="measured edge (rms_crit)")
    pred = (res.get("analytical") or {}).get("critical")
    if pred is not None:
        ax.axvline(pred, color="b", ls="--", label="analytical edge")
    ax.set_xlabel(res["param"])
    ax.set_ylabel("rms_crit (%)")
    ax.legend(fontsize=8)
    return fig


def tornado_figure(rows: list[dict], base_edge: float | None = None, unit: str = ""):
    """The tornado: each assumed input's edge at its low and high value, widest swing on top.

    ``rows`` are tornado rows as dicts (``key``, ``value_lo``, ``value_hi``,
    ``edge_lo``, ``edge_hi``); rows without both edges are left out.
    """
    done = [r for r in rows if r.get("edge_lo") is not None and r.get("edge_hi") is not None]
    done.sort(key=lambda r: abs(r["edge_hi"] - r["edge_lo"]))
    fig, ax = plt.subplots(figsize=(6.4, 0.45 * len(done) + 1.2))
    for i, r in enumerate(done):
        lo, hi = r["edge_lo"], r["edge_hi"]
        ax.barh(i, hi - lo, left=lo, color="#c33" if hi < lo else "#2a7", height=0.6)
        for edge, value, left in ((lo, r["value_lo"], lo <= hi), (hi, r["value_hi"], hi < lo)):
            ax.text(edge, i, f"{value:g}  " if left else f"  {value:g}", va="center",
                    ha="right" if left else "left", fontsize=7)
    ax.set_yticks(range(len(done)), [r["key"] for r in done], fontsize=8)
    if base_edge is not None:
        ax.axvline(base_edge, color="k", lw=1, label="base edge")
        ax.legend(fontsize=8)
    ax.set_xlabel(f"edge {unit}".strip() + "; labels: the input's values")
    ends = [e for r in done for e in (r["edge_lo"], r["edge_hi"])] or [0.0, 1.0]
    pad = 0.15 * (max(ends) - min(ends) or 1.0)
    ax.set_xlim(min(ends) - pad, max(ends) + pad)
    return fig


def _table(header: list[str], rows: list[list[Any]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_fmt(v))}</td>" for v in r) + "</tr>"
                   for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>\n"


def _difference(measured: float | None, predicted: float | None) -> str:
    if measured is None or predicted is None:
        return ""
    rel = 100.0 * abs(measured - predicted) / max(abs(predicted), 1e-12)
    if rel <= DIFFERENCE_PCT:
        return f"<p>Measured and predicted edges agree within {rel:.0f} %.</p>\n"
    items = "".join(f"<li>{html.escape(e)}</li>" for e in _EFFECTS)
    return (f"<p class=\"abort\">Measured and predicted edges differ by {rel:.0f} % "
            f"(&gt; {DIFFERENCE_PCT:g} %). Candidate effects the linear model lacks:</p>"
            f"<ul>{items}</ul>\n")


def _edge_section(res: dict) -> str:
    an = res.get("analytical") or {}
    rows = [["measured (abort)", res.get("critical"), res.get("stable_side"),
             res.get("bracket")],
            [f"measured (rms_crit > {res['crit_bound_pct']:g} %)", res.get("critical_error"),
             res.get("stable_side_error"), res.get("bracket_error")],
            ["analytical (linear loop)", an.get("critical"), an.get("stable_side"),
             an.get("reason") or res.get("analytical_reason")]]
    yielded = res.get("analytical_yielded")
    if yielded:
        rows.append(["analytical, post-yield tangent stiffness", yielded.get("critical"),
                     yielded.get("stable_side"), " ".join(yielded.get("overrides", []))])
    out = _table(["edge", f"{res['param']}", "stable side", "bracket / note"], rows)
    for note in ("message", "late_abort"):
        if res.get(note):
            out += f"<p>{html.escape(res[note])}</p>\n"
    return out + _difference(res.get("critical"), an.get("critical"))


def _runs_table(runs: list[dict]) -> str:
    return _table(["value", "stable", "within bound", "status", "t_abort_s", "rms_crit %",
                   "reason", "folder"],
                  [[r["value"], r["stable"], r["within_bound"], r["status"], r["t_abort_s"],
                    r["rms_crit"], r["reason"], Path(r["folder"]).name] for r in runs])


def _cell(stable: bool, within: bool) -> str:
    return "abort" if not stable else ("ok" if within else "crit")


def _map_section(res: dict) -> str:
    m = res["map"]
    pred = res.get("analytical_rows") or [None] * len(m["values2"])
    fig = _png(map_figure(m, pred))
    rows = [[v2, *[_cell(s, w) for s, w in zip(srow, wrow, strict=True)], e, p]
            for v2, srow, wrow, e, p in zip(m["values2"], m["stable"], m["within_bound"],
                                            m["row_edges"], pred, strict=True)]
    head = [f"{m['keys'][1]} \\ {m['keys'][0]}", *map(_fmt, m["values1"]), "measured edge",
            "analytical edge"]
    diffs = "".join(_difference(e, p) for e, p in zip(m["row_edges"], pred, strict=True)
                    if e is not None and p is not None)
    return (f"<h2>Stability map</h2>\n<img alt=\"map\" src=\"{fig}\">\n"
            "<p>ok: stable; crit: completed beyond the rms_crit bound; abort: aborted.</p>\n"
            + _table(head, rows) + diffs)


def write_margins_report(path: str | Path, res: dict) -> Path:
    """``report.html`` of a ``margins.json`` dict (1-D edge or 2-D ``map``)."""
    parts = [f"<p>{html.escape(res.get('definition', ''))}.</p>\n"]
    if res.get("fidelity_warning"):
        parts.append(f"<p class=\"abort\">Fidelity: {html.escape(res['fidelity_warning'])}.</p>\n")
    if res.get("map") is not None:
        parts.append(_map_section(res))
    else:
        parts += ["<h2>Edge: measured and predicted</h2>\n", _edge_section(res),
                  f"<img alt=\"runs\" src=\"{_png(edge_figure(res))}\">\n"]
    if res.get("sensitivity"):
        cols = list(res["sensitivity"][0])
        parts += ["<h2>Sensitivity (tornado)</h2>\n",
                  f"<img alt=\"tornado\" src=\"{_png(tornado_figure(res['sensitivity']))}\">\n",
                  _table(cols, [[row[c] for c in cols] for row in res["sensitivity"]])]
    if res.get("explanation"):
        rows = [[r["effect"], " ".join(r["overrides"]), r["measured"], r["gap_before"],
                 r["gap_after"], "yes" if r["explains"] else "no"] for r in res["explanation"]]
        parts += ["<h2>Which effect the linear model lacks</h2>\n",
                  "<p>The edge measured again with each effect switched off in the "
                  "simulation; an effect explains the gap when the measured edge then comes "
                  f"within {DIFFERENCE_PCT:g} % of the predicted one.</p>\n",
                  _table(["effect off", "overrides", "measured edge", "gap before",
                          "gap after", "explains"], rows)]
    parts += ["<h2>Runs</h2>\n", _runs_table(res["runs"])]
    title = f"Stability margin: {res['scenario']}"
    page = (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}"
            f"</title><style>{_STYLE}</style></head>\n<body><h1>{html.escape(title)}</h1>\n"
            + "".join(parts) + "\n</body></html>\n")
    path = Path(path)
    path.write_text(page)
    return path
