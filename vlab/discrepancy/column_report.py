"""Outputs of the column discrepancy workflow: ``model.toml`` and ``report.html``.

Rendered in memory (the caller writes them); the report is self-contained
(matplotlib figures as base64 PNG, :func:`vlab.discrepancy.report._png`), with
units on every axis, numbers to 4 significant digits
(:func:`vlab.discrepancy.report.sig`) and a sentence on how the final gap
compares with the noise level the workflow estimated
(:func:`vlab.discrepancy.report.gap_sentence`).  The model file is written by
the shared :func:`vlab.discrepancy.report.scenario_toml`.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from vlab.core.reference import REFERENCE_SHORT
from vlab.discrepancy.column_twin import COMPARED, RIG_KEYS
from vlab.discrepancy.data import Measured
from vlab.discrepancy.report import (
    NO_ROUND,
    STYLE,
    _png,
    footer,
    gap_sentence,
    noise_rows,
    params_text,
    scenario_toml,
    sig,
)
from vlab.discrepancy.twin import SENSOR_EFFECTS

__all__ = ["model_toml", "render_report"]


def model_toml(result, scenario_values: dict) -> str:
    """The updated column twin as a scenario file (loadable with ``--scenario``).

    The scenario's keys are kept; ``rig.<key>`` (:data:`RIG_KEYS`) carries the
    twin with its physical effects, ``discrepancy.sensor.<channel>.*`` the
    sensor effects.
    """
    twin = result.twin
    values = {k: v for k, v in scenario_values.items()
              if not k.startswith("discrepancy.sensor.") and not (
                  k.startswith("rig.") and k[4:] in RIG_KEYS)}
    for k, v in twin.rig_values().items():
        values[f"rig.{k}"] = v
    for e in twin.effects:
        if e.effect in SENSOR_EFFECTS:
            (p, v), = e.parameters.items()
            values[f"discrepancy.sensor.{e.where}.{p}"] = float(v)
    return scenario_toml(values, scenario_values, len(result.effects), twin.effects,
                         "column twin")


def render_report(meas: Measured, result) -> str:
    """Self-contained HTML: force histories and storey loops before/after, evidence per round."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = []
    fig, axes = plt.subplots(2, 1, figsize=(10, 4), sharex=True)
    for ax, c in zip(axes, COMPARED, strict=True):
        ax.plot(meas.t_s, meas.channels[c] - result.sim_before[c], "r", lw=0.5,
                label="residual, nominal twin")
        ax.plot(meas.t_s, meas.channels[c] - result.sim_after[c], "b", lw=0.5,
                label="residual, updated twin")
        ax.set_ylabel(f"{c} residual (N)", fontsize=7)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("time t (s)")
    figs.append(("Load-cell residuals", _png(fig)))
    x1, x2 = meas.channels["act1_disp"], meas.channels["act2_disp"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    for ax, s, drift in ((axes[0], 0, x1), (axes[1], 1, x2 - x1)):
        def shear(ch, s=s):
            return ch["act2_force"] + (ch["act1_force"] if s == 0 else 0.0)
        ax.plot(drift * 1e3, shear(meas.channels) / 1e3, "k", lw=0.6, label="measured")
        ax.plot(drift * 1e3, shear(result.sim_before) / 1e3, "r", lw=0.5, alpha=0.7,
                label="nominal twin")
        ax.plot(drift * 1e3, shear(result.sim_after) / 1e3, "b--", lw=0.5, label="updated twin")
        ax.set_xlabel(f"storey {s + 1} drift (mm)")
        ax.set_ylabel("storey shear (kN)")
    axes[0].legend(fontsize=7)
    figs.append((f"Storey shear vs drift (Figure 7.8 of {REFERENCE_SHORT})", _png(fig)))
    f = result.findings()
    def cg(sim, c):
        return float(np.sqrt(np.mean((meas.channels[c] - sim[c]) ** 2)) / result.noise[c])

    chan_rows = noise_rows(result.noise, {c: cg(result.sim_before, c) for c in COMPARED},
                           {c: cg(result.sim_after, c) for c in COMPARED})
    ev = []
    for i, rnd in enumerate(result.rounds, start=1):
        scr = "".join(f"<tr><td>{d['effect']}</td><td>{d['where']}</td>"
                      f"<td class='num'>{sig(d['reduction'])}</td></tr>" for d in rnd.screened)
        tried = "".join(
            f"<tr><td>{' + '.join(e['effect'] for e in d['effects'])}</td>"
            f"<td>{' + '.join(e['where'] for e in d['effects'])}</td>"
            f"<td>{html.escape('; '.join(params_text(e['parameters']) for e in d['effects']))}"
            f"</td><td class='num'>{sig(d['gap_val'])}</td>"
            f"<td class='num'>{sig(d['criterion_change'])}</td></tr>"
            for d in rnd.tried[:12])
        ch = rnd.chosen
        chosen = ("none (stop)" if ch is None else
                  f"<b>{ch.effect}</b> at <b>{ch.where}</b> "
                  f"({html.escape(params_text(ch.as_dict()['parameters']))}), gap "
                  f"{sig(rnd.gap_before)} &rarr; {sig(rnd.gap_after)}")
        amb = rnd.indistinguishable_from
        if amb:
            chosen += f" (indistinguishable from {html.escape(', '.join(amb))})"
        ev.append(f"<h3>Round {i}</h3><p>Chosen: {chosen}</p><table><tr><th>screened</th>"
                  f"<th>where</th><th>residual explained (linearised)</th></tr>{scr}</table>"
                  "<table><tr><th>fitted</th><th>where</th><th>parameters</th>"
                  f"<th>held-back gap</th><th>&Delta;J</th></tr>{tried}</table>")
    body = "".join(f"<h2>{t}</h2>{img}" for t, img in figs)
    return ("<!doctype html><html><head><meta charset='utf-8'><title>vlab discrepancy "
            f"(column)</title><style>{STYLE}</style></head><body>"
            f"<h1>Model discrepancy, column rig: {html.escape(Path(meas.source).name)}</h1>"
            f"<p>gap {sig(f['gap_before'])} &rarr; {sig(f['gap_after'])} "
            f"({html.escape(f['conclusion'])}); the gap is the RMS over the load cells of "
            f"rms(residual)/noise. {html.escape(gap_sentence(f))}</p>"
            f"{chan_rows}{body}<h2>Evidence per round</h2>"
            f"{''.join(ev) or NO_ROUND}{footer()}</body></html>")
