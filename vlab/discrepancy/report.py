"""Outputs of the discrepancy workflow: ``findings.json``, ``report.html``, ``model.toml``.

Everything is rendered in memory first and written only at the end, so a
failure never leaves half a result folder.  The HTML report is
self-contained (matplotlib figures embedded as base64 PNG, every axis with
its unit); its numbers are printed to 4 significant digits (:func:`sig`),
and it says how the final gap compares with the noise level the workflow
estimated from the record.  ``model.toml`` keeps every value at full
precision (it is loaded again); only its closing comment is rounded.
This module also writes the model files of the other twins
(:func:`scenario_toml` is shared by the rig, actuator and column twins).
"""

from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path

import numpy as np

from vlab.core.numfmt import SIG_DIGITS, fmt_num
from vlab.core.reference import REFERENCE_CITATION
from vlab.discrepancy.data import OUTPUTS, Measured
from vlab.discrepancy.twin import RIG_KEYS, SENSOR_EFFECTS, Twin
from vlab.discrepancy.workflow import Result

__all__ = ["NO_ROUND", "SIG_DIGITS", "STYLE", "channel_unit", "footer", "gap_sentence",
           "model_toml", "noise_rows", "params_text", "render_report", "scenario_toml", "sig",
           "write_outputs", "write_texts"]

def sig(x, digits: int = SIG_DIGITS) -> str:
    """``x`` to ``digits`` significant digits (:func:`vlab.core.numfmt.fmt_num`)."""
    return fmt_num(x, digits)


def params_text(params: dict) -> str:
    """Effect parameters as ``"fc_N = 19.99, gain = 0.7225"`` (4 significant digits).

    Parameters
    ----------
    params : dict
        ``{name: value}`` (names carry their unit, e.g. ``fc_N``, ``delay_s``).

    Returns
    -------
    str
    """
    return ", ".join(f"{k} = {sig(v)}" for k, v in params.items())


def channel_unit(name: str) -> tuple[str, float]:
    """Display unit of a measured channel and the scale from its SI value.

    Parameters
    ----------
    name : str
        Channel (``act1_force``, ``c2_disp``, ``c1_acc``, ``act1_com``).

    Returns
    -------
    (str, float)
        ``("N", 1)``, ``("mm", 1e3)``, ``("m/s²", 1)``; ``("-", 1)`` when unknown.
    """
    unit = OUTPUTS.get(name)
    if unit is None:
        unit = next((u for suf, u in (("_force", "N"), ("_disp", "m"), ("_com", "m"),
                                      ("_acc", "m/s^2")) if name.endswith(suf)), "-")
    return {"m": ("mm", 1e3), "m/s^2": ("m/s²", 1.0)}.get(unit, (unit, 1.0))


def gap_sentence(findings: dict) -> str:
    """How the final gap compares with the noise level the workflow estimated.

    The gap is normalised by the per-channel noise RMS the workflow estimated
    from the record (``findings["noise"]``), so it reads directly as a
    multiple of that noise level.  Empty when the findings hold no noise
    estimate (nothing is said about noise then).

    Parameters
    ----------
    findings : dict
        ``findings.json`` content (``gap_before``, ``gap_after``, ``noise``).

    Returns
    -------
    str
        Plain text (escape it for HTML).
    """
    noise = findings.get("noise")
    g = findings.get("gap_after")
    if not noise or g is None or not np.isfinite(g):
        return ""
    before = findings.get("gap_before")
    was = (f" (before the update: {sig(before)} times)"
           if before is not None and findings.get("effects") else "")
    return (f"The final gap is {sig(g)} times the noise level the workflow estimated from "
            f"the record{was}; the noise RMS of each of the {len(noise)} channels is in the "
            "table, and a gap of 1 means a residual as large as that noise.")


def _toml_value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


def scenario_toml(values: dict, scenario_values: dict, n_found: int, effects: list,
                  kind: str) -> str:
    """Render the updated twin's flat ``section.key`` values as a scenario file.

    Shared by the three twins' ``model_toml``: sets the description (the
    scenario's plus ``n_found``, the number of effects found), writes the
    top-level keys, then one ``[section]`` table per dotted prefix (sorted),
    and lists ``effects`` (the twin's) in a closing comment.
    """
    values = dict(values)
    values["description"] = (f"{scenario_values.get('description', '')} + "
                             f"{n_found} effect(s) found by vlab discrepancy").strip()
    tables: dict[str, dict] = {}
    top = {}
    for k, v in values.items():
        if "." in k:
            head, tail = k.rsplit(".", 1)
            tables.setdefault(head, {})[tail] = v
        else:
            top[k] = v
    lines = [f"# updated {kind} written by `vlab discrepancy` (docs/discrepancy.md)"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in top.items()]
    for head in sorted(tables):
        lines.append(f"\n[{head}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in tables[head].items()]
    lines.append("\n# effects: " + "; ".join(
        f"{e.effect} at {e.where} ({params_text(e.as_dict()['parameters'])})" for e in effects))
    return "\n".join(lines) + "\n"


def write_texts(out_dir: str | Path, texts: dict[str, str]) -> None:
    """Write rendered files into ``out_dir``, each through a temporary file and a rename,
    so a failure never leaves a half-written result."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name, text in texts.items():
        tmp = out / f".{name}.tmp"
        tmp.write_text(text)
        tmp.replace(out / name)


def model_toml(twin: Twin, scenario_values: dict, result: Result) -> str:
    """The updated twin as a scenario file (loadable with ``--scenario``).

    The scenario's keys are kept; ``rig.*`` carries the twin with the
    physical effects applied and ``discrepancy.sensor.<channel>.*`` the
    sensor effects.
    """
    kw = twin.rig_kwargs()
    values = {k: v for k, v in scenario_values.items()
              if not k.startswith("discrepancy.sensor.") and not (
                  k.startswith("rig.") and k[4:] in RIG_KEYS)}
    for key in RIG_KEYS:
        if key in kw:
            values[f"rig.{key}"] = [float(x) for x in kw[key]]
    for e in twin.effects:
        if e.effect in SENSOR_EFFECTS:
            name = e.effect.split("_", 1)[1]
            unit = {"delay": "delay_s", "gain": "gain", "offset": "offset"}[name]
            values[f"discrepancy.sensor.{e.where}.{unit}"] = float(e.parameters[unit])
    return scenario_toml(values, scenario_values, len(result.effects), twin.effects, "twin")


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return "<img src='data:image/png;base64," + base64.b64encode(buf.getvalue()).decode() + "'>"


#: the report's style sheet (shared with :mod:`vlab.discrepancy.column_report`)
STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:auto;padding:0 1em}"
         "img{max-width:100%}table{border-collapse:collapse;margin:6px 0;max-width:100%}"
         "td,th{border:1px solid #ccc;padding:2px 6px;font-size:12px;overflow-wrap:anywhere}"
         "td.num{text-align:right}.note{color:#555;font-size:90%}"
         "footer{margin:2em 0 1em;color:#555;font-size:90%;border-top:1px solid #ddd}")


#: the evidence section of a workflow that stopped before its first round
NO_ROUND = ("<p class='note'>No round: the nominal twin's gap was already at or below the "
            "workflow's stopping level (noise_gap), or no effect was allowed (--max-effects 0); "
            "nothing was screened or fitted.</p>")


def footer() -> str:
    """The footer naming the reference thesis (figures and sections are numbered by it).

    Returns
    -------
    str
        A ``<footer>`` element.
    """
    return ("<footer>Equations, figures and sections refer to "
            f"{html.escape(REFERENCE_CITATION)}.</footer>")


def noise_rows(noise: dict, before: dict, after: dict) -> str:
    """The per-channel table: channel, unit, noise RMS, gap before and after.

    Parameters
    ----------
    noise : dict
        Noise RMS per channel, SI (shown in :func:`channel_unit`'s display unit).
    before, after : dict
        Per-channel gap (rms(residual) / noise) of the nominal and the updated twin;
        the rows follow ``before``'s channels.

    Returns
    -------
    str
        A ``<table>``, numbers to 4 significant digits.
    """
    rows = []
    for c in before:
        unit, scale = channel_unit(c)
        rows.append(f"<tr><td>{html.escape(c)}</td><td>{html.escape(unit)}</td>"
                    f"<td class='num'>{sig(noise[c] * scale)}</td>"
                    f"<td class='num'>{sig(before[c])}</td><td class='num'>{sig(after[c])}</td>"
                    "</tr>")
    return ("<table><tr><th>channel</th><th>unit</th><th>noise RMS</th><th>gap before</th>"
            f"<th>gap after</th></tr>{''.join(rows)}</table>")


def render_report(meas: Measured, result: Result) -> str:
    """Self-contained HTML: before/after overlays, residual maps, evidence per effect."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chans = list(result.sim_before)
    figs = []
    fig, axes = plt.subplots(len(chans), 1, figsize=(10, 1.6 * len(chans)), sharex=True,
                             squeeze=False)
    axes = axes[:, 0]
    for ax, c in zip(axes, chans, strict=True):
        unit, k = channel_unit(c)
        ax.plot(meas.t_s, meas.channels[c] * k, "k", lw=0.6, label="measured")
        ax.plot(meas.t_s, result.sim_before[c] * k, "r", lw=0.5, alpha=0.7, label="nominal twin")
        ax.plot(meas.t_s, result.sim_after[c] * k, "b--", lw=0.5, label="updated twin")
        ax.set_ylabel(f"{c} ({unit})", fontsize=7)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("time t (s)")
    figs.append(("Before/after overlays", _png(fig)))
    fig, axes = plt.subplots(1, 2, figsize=(11, 3), sharey=True)
    for ax, key, title in ((axes[0], "time", "nominal"), (axes[1], "time_after", "updated")):
        t_mid, names, m = result.maps[key]
        im = ax.pcolormesh(t_mid, np.arange(len(names)), np.log10(np.maximum(m, 1e-3)),
                           vmin=-0.5, vmax=3, shading="nearest")
        ax.set_yticks(np.arange(len(names)), names, fontsize=7)
        ax.set_title(f"log10 residual / noise, {title} twin", fontsize=8)
        ax.set_xlabel("time t (s)")
    axes[0].set_ylabel("channel")
    fig.colorbar(im, ax=axes, label="log10(RMS residual / noise RMS) (-)")
    figs.append(("Residual map in time", _png(fig)))
    fig, ax = plt.subplots(figsize=(8, 3))
    bands, names, m = result.maps["frequency"]
    _, _, m2 = result.maps["frequency_after"]
    x = np.arange(len(bands) - 1)
    for i, c in enumerate(names):
        ax.semilogy(x, m[i], "-o", ms=3, label=c)
        ax.semilogy(x, m2[i], ":", color=ax.lines[-1].get_color())
    ax.set_xticks(x, [f"{bands[i]:g}-{bands[i + 1]:g}" for i in x], fontsize=7)
    ax.set_xlabel("frequency band (Hz)")
    ax.set_ylabel("residual PSD / noise floor (-)")
    ax.legend(fontsize=6, ncol=4)
    figs.append(("Residual map in frequency (solid nominal, dotted updated)", _png(fig)))
    f = result.findings()
    rows = "".join(f"<tr><td>{html.escape(k)}</td><td class='num'>{sig(v)}</td></tr>"
                   for k, v in result.maps["state"].items() if np.isfinite(v))
    chan_rows = noise_rows(result.noise, result.maps["channels_before"],
                           result.maps["channels_after"])
    ev = []
    for i, rnd in enumerate(result.rounds, start=1):
        scr = "".join(
            f"<tr><td>{d['candidate'].effect}</td><td>{d['candidate'].where}</td>"
            f"<td class='num'>{sig(d['reduction'])}</td></tr>" for d in rnd.screened)
        tried = "".join(
            f"<tr><td>{' + '.join(e['effect'] for e in d['effects'])}</td>"
            f"<td>{' + '.join(e['where'] for e in d['effects'])}</td>"
            f"<td>{html.escape('; '.join(params_text(e['parameters']) for e in d['effects']))}"
            f"</td><td class='num'>"
            f"{sig(d.get('gap_val', d.get('rejected_full_gap', float('nan'))))}</td>"
            f"<td class='num'>{sig(d.get('criterion_change', float('nan')))}</td></tr>"
            for d in rnd.tried[:10])
        chosen = ("none (stop)" if rnd.chosen is None else
                  f"<b>{rnd.chosen.effect}</b> at <b>{rnd.chosen.where}</b> "
                  f"({html.escape(params_text(rnd.chosen.as_dict()['parameters']))}), "
                  f"gap {sig(rnd.gap_before)} &rarr; {sig(rnd.gap_after)}")
        ev.append(f"<h3>Round {i} (fit window {rnd.window_s[0]:.1f}-{rnd.window_s[1]:.1f} s)"
                  f"</h3><p>Chosen: {chosen}</p><table><tr><th>screened effect</th>"
                  f"<th>where</th><th>missing-force energy explained (fraction)</th></tr>{scr}"
                  f"</table><table><tr><th>fitted effect</th><th>where</th><th>parameters</th>"
                  f"<th>held-back gap</th><th>criterion change &Delta;J</th></tr>{tried}</table>")
    body = "".join(f"<h2>{t}</h2>{img}" for t, img in figs)
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>vlab discrepancy</title>"
            f"<style>{STYLE}</style></head><body>"
            f"<h1>Model discrepancy: {html.escape(Path(meas.source).name)}</h1>"
            f"<p>gap {sig(f['gap_before'])} &rarr; {sig(f['gap_after'])} "
            f"({html.escape(f['conclusion'])}). The gap is the RMS over channels of "
            f"rms(residual)/noise. {html.escape(gap_sentence(f))}</p>"
            f"{chan_rows}"
            "<h2>Residual by state (mean residual&sup2; in the state / overall)</h2>"
            f"<table>{rows}</table>{body}<h2>Evidence per round</h2>{''.join(ev) or NO_ROUND}"
            f"{footer()}</body></html>")


def write_outputs(out_dir: str | Path, meas: Measured, result: Result,
                  scenario_values: dict) -> dict:
    """Render everything, then write ``findings.json``, ``report.html``, ``model.toml``."""
    findings = result.findings()
    texts = {"findings.json": json.dumps(findings, indent=1, default=float) + "\n",
             "model.toml": model_toml(result.twin, scenario_values, result),
             "report.html": render_report(meas, result)}
    write_texts(out_dir, texts)
    return findings
