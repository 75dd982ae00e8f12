"""The test-sheet parts of ``report.html``: verdict, headline numbers, set-up, provenance.

A lab signs a test off on one page: did it complete, how well did the
transfer system follow the numerical model (the error criteria of Eq. 5.10
of the reference, the residual delay), how close did the rig come to its
interlocks, how fast did the simulation run, and what exactly was tested
(the scenario) with which software (the provenance).  Every number comes
from ``summary.json`` or the resolved scenario; nothing is recomputed.

* :func:`fmt_value` -- any value as text, numbers to 4 significant digits
  (:func:`vlab.core.numfmt.fmt_num`, re-exported here).
* :func:`verdict_html` -- the green "completed" or red "aborted" banner.
* :func:`headline_html` -- the headline numbers with units and meanings.
* :func:`setup_html` -- the test set-up echoed from the scenario.
* :func:`provenance_html` -- version, commit, date and the command to repeat.
* :func:`footer_html` -- the citation of the reference thesis.
"""

from __future__ import annotations

import html
import math
import re
from typing import Any

import numpy as np

from vlab.core.numfmt import SIG_DIGITS, fmt_num
from vlab.core.reference import REFERENCE_CITATION, REFERENCE_SHORT

__all__ = [
    "SIG_DIGITS",
    "SHEET_STYLE",
    "fmt_num",
    "fmt_value",
    "flatten",
    "verdict_html",
    "headline_html",
    "setup_html",
    "provenance_html",
    "footer_html",
]

#: Significant digits of every computed number on the sheet

#: CSS of the sheet's parts (added to the report's style sheet)
SHEET_STYLE = """.verdict{padding:.6em 1em;border-radius:4px;font-size:120%;font-weight:bold;
color:#fff;margin:.5em 0 1em}.verdict.ok{background:#1e7b34}.verdict.bad{background:#b00020}
.verdict small{display:block;font-weight:normal;font-size:75%}
td.num{text-align:right;white-space:nowrap;font-variant-numeric:tabular-nums}
.note{color:#555;font-size:90%}footer{margin:2em 0 1em;color:#555;font-size:90%;
border-top:1px solid #ddd;padding-top:.5em}details{margin:1em 0}summary{cursor:pointer}
td,th{vertical-align:top}td,code{overflow-wrap:anywhere}th{min-width:7em}"""

_E = html.escape


def flatten(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dict -> ``{"a.b.c": value}``.

    Parameters
    ----------
    d : dict
        Nested mapping (``summary.json``, a scenario).
    prefix : str
        Prepended to every key.

    Returns
    -------
    dict
        One entry per leaf, keys joined by dots.
    """
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out


def fmt_value(v: Any, digits: int = SIG_DIGITS) -> str:
    """Any summary or scenario value as text (floats through :func:`fmt_num`).

    Parameters
    ----------
    v : object
        ``None`` (``-``), bool, str, int, float or a list of them.
    digits : int

    Returns
    -------
    str
    """
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, str):
        return v
    if isinstance(v, (float, np.floating)):
        return fmt_num(v, digits)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt_value(x, digits) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {fmt_value(x, digits)}" for k, x in v.items()) + "}"
    return str(v)


def _input(v: Any) -> str:
    """A scenario value as the user wrote it when short (0.244140625 ms), else 4 digits."""
    if isinstance(v, float) and not isinstance(v, bool) and math.isfinite(v):
        r = repr(v)
        r = r[:-2] if r.endswith(".0") else r
        return r if len(r.replace("-", "").replace(".", "").lstrip("0")) <= 10 else fmt_num(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_input(x) for x in v) + "]"
    return fmt_value(v)


# ------------------------------------------------------------------ verdict
def verdict_html(summary: dict[str, Any]) -> str:
    """The banner: "completed" (green) or "aborted at t = X s: reason" (red).

    Parameters
    ----------
    summary : dict
        ``summary.json`` (``status``, ``abort_time_s``, ``abort_reason``,
        ``stable``, ``sim_duration_s``).

    Returns
    -------
    str
        A ``<div class="verdict ...">``.
    """
    status = summary.get("status")
    dur = summary.get("sim_duration_s")
    ran = f"{fmt_num(dur)} s simulated" if isinstance(dur, (int, float)) else ""
    if status in ("aborted", "interrupted"):
        t = summary.get("abort_time_s")
        reason = str(summary.get("abort_reason") or "no reason recorded")
        reason = re.sub(r"\s+at t=\S+ s$", "", reason)  # the banner states the time itself
        head = f"{status} at t = {fmt_num(t)} s: {reason}" if t is not None else \
            f"{status}: {reason}"
        sub = ("The test stopped before its end; the numbers below cover the part that ran."
               if status == "aborted" else "Stopped from outside before its end (not a test "
               "result); the numbers below cover the part that ran.")
        return f"<div class=\"verdict bad\">{_E(head)}<small>{_E(sub)}</small></div>\n"
    stable = summary.get("stable")
    if status == "completed":
        if stable is False:
            head = "completed, but flagged unstable"
            return (f"<div class=\"verdict bad\">{_E(head)}<small>{_E(ran)}</small></div>\n")
        sub = ran + (", response stable" if stable else "")
        return f"<div class=\"verdict ok\">completed<small>{_E(sub)}</small></div>\n"
    return f"<div class=\"verdict bad\">status: {_E(str(status))}</div>\n"


# ------------------------------------------------------------------ headline
def _get(d: dict[str, Any] | None, dotted: str, default: Any = None) -> Any:
    """``d["a"]["b"]`` for ``"a.b"``; ``default`` when any part is missing."""
    cur: Any = d or {}
    for part in dotted.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return default
        cur = cur[part]
    return cur


def _force_limit(summary: dict[str, Any], scenario: dict[str, Any] | None
                 ) -> tuple[float | None, float, str]:
    """``(load-cell force interlock (N) or None, interface force per load-cell force, note)``."""
    plant = summary.get("plant") or _get(scenario, "plant")
    scale = _get(scenario, "physical.force_scale", 1.0)
    scale = float(scale) if isinstance(scale, (int, float)) and scale else 1.0
    if plant != "mujoco":
        return None, scale, f"plant {plant!s} has no load-cell force interlock"
    from vlab.transfer.registry import InterlockParams

    kn = _get(scenario, "interlock.force_kN")
    source = "interlock.force_kN" if kn is not None else "the default interlock"
    kn = float(kn) if kn is not None else InterlockParams().force_kN
    note = f"load-cell force interlock {fmt_num(kn)} kN ({source})"
    if scale != 1.0:
        note += f"; interface force = {fmt_num(scale)} x load-cell force (physical.force_scale)"
    return kn * 1e3, scale, note


def _stroke_limit(scenario: dict[str, Any] | None) -> tuple[float, str]:
    """``(stroke limit of the executive (m), its source)``."""
    mm = _get(scenario, "safety.stroke_mm")
    if mm is not None:
        return float(mm) * 1e-3, "safety.stroke_mm"
    from vlab.transfer.actuator import STROKE_M

    return STROKE_M, "the actuator stroke"


def _row(label: str, cells: list[str], meaning: str) -> str:
    tds = "".join(f"<td class=\"num\">{_E(c)}</td>" for c in cells)
    return f"<tr><th>{_E(label)}</th>{tds}<td>{_E(meaning)}</td></tr>"


def headline_html(summary: dict[str, Any], scenario: dict[str, Any] | None,
                  actuator_names: list[str]) -> str:
    """The headline numbers per interface actuator, with units and one-line meanings.

    Parameters
    ----------
    summary : dict
        ``summary.json``: ``actuators.<name>.*`` (``mean_crit``,
        ``rms_crit``, ``zc_delay_mean_ms``, ``zc_delay_std_ms``,
        ``peak_force_N``, ``peak_disp_m``, ``delay_estimate_final_ms``,
        ``amplitude_factor_final``), ``realtime_factor``, ``wall_s``,
        ``sim_duration_s``, ``tasks.main_step_cpu_us``, ``main_step_s``.
    scenario : dict or None
        The resolved scenario, for the interlock and stroke limits.
    actuator_names : list of str
        Interface actuators (used when the summary names none).

    Returns
    -------
    str
        An ``<h2>`` and a table; empty when the summary has nothing to show.
    """
    acts = summary.get("actuators") or {}
    names = [n for n in acts] or []
    rows = []
    if names:
        a = [acts[n] or {} for n in names]
        early = summary.get("status") in ("aborted", "interrupted")

        def col(key: str, unit: str, scale: float = 1.0) -> list[str]:
            out = []
            for x in a:
                v = x.get(key)
                out.append("-" if v is None else f"{fmt_num(v * scale)} {unit}".strip())
            return out

        none_note = (" Not computed (-) when the run stopped before 1 s." if early and any(
            x.get("rms_crit") is None for x in a) else "")
        rows.append(_row("mean error criterion", col("mean_crit", "%"),
                         f"Eq. 5.10 of {REFERENCE_SHORT}: 100 sum|d_act - d_des| / sum|d_des|, "
                         "the mean synchronisation error relative to the desired output."
                         + none_note))
        rows.append(_row("rms error criterion", col("rms_crit", "%"),
                         f"Eq. 5.10 of {REFERENCE_SHORT}: 100 sqrt(sum (d_act - d_des)^2 / "
                         "sum d_des^2), the RMS synchronisation error relative to the desired "
                         "output." + none_note))
        delay = []
        for x in a:
            m, s = x.get("zc_delay_mean_ms"), x.get("zc_delay_std_ms")
            delay.append("-" if m is None else f"{fmt_num(m)} ms" + (
                f" ± {fmt_num(s)}" if s is not None else ""))
        rows.append(_row("residual delay", delay,
                         "Mean (± standard deviation) lag of the actual output d_act behind "
                         "the desired output d_des at matching zero crossings, after "
                         "compensation; positive: the actuator lags."))
        limit, scale, note = _force_limit(summary, scenario)
        force = []
        for x in a:
            f = x.get("peak_force_N")
            if f is None:
                force.append("-")
            elif limit is None:
                force.append(f"{fmt_num(f * 1e-3)} kN")
            else:
                pct = 100.0 * f / scale / limit
                force.append(f"{fmt_num(f * 1e-3)} kN ({fmt_num(pct)} % of limit)")
        rows.append(_row("peak interface force", force,
                         f"Largest |force| measured at the interface; {note}."))
        stroke, src = _stroke_limit(scenario)
        disp = []
        for x in a:
            d = x.get("peak_disp_m")
            disp.append("-" if d is None else
                        f"{fmt_num(d * 1e3)} mm ({fmt_num(100.0 * d / stroke)} % of limit)")
        rows.append(_row("peak actuator displacement", disp,
                         f"Largest |d_act|; stroke limit ±{fmt_num(stroke * 1e3)} mm ({src})."))
        rows.append(_row("final delay estimate", col("delay_estimate_final_ms", "ms"),
                         "The compensation's delay estimate at the end of the run (the "
                         "set value for a constant estimator)."))
        rows.append(_row("final amplitude factor", col("amplitude_factor_final", ""),
                         "The compensation's amplitude-factor estimate at the end of the run "
                         "(1: no amplitude correction)."))
    n = max(len(names), 1)
    rtf, wall, dur = (summary.get(k) for k in ("realtime_factor", "wall_s", "sim_duration_s"))
    if rtf is not None:
        how = (f" = {fmt_num(dur)} s / {fmt_num(wall)} s" if dur is not None and wall
               else "")
        rows.append(_row("real-time factor", [fmt_num(rtf)] + [""] * (n - 1),
                         "Simulated time / wall time of the run loop" + how
                         + "; above 1 the simulation ran faster than real time."))
    cpu, step = _get(summary, "tasks.main_step_cpu_us"), summary.get("main_step_s")
    if cpu is not None and step:
        rows.append(_row("main-step CPU time", [f"{fmt_num(cpu)} µs"] + [""] * (n - 1),
                         f"Mean CPU time of one numerical step; "
                         f"{fmt_num(100.0 * cpu * 1e-6 / step)} % of the "
                         f"{fmt_num(step * 1e3)} ms main step."))
    if not rows:
        return ""
    head = "".join(f"<th>{_E(x)}</th>" for x in names) or "<th>value</th>"
    return ("<h2>Headline numbers</h2>\n<table class=\"headline\"><tr><th>quantity</th>"
            f"{head}<th>meaning</th></tr>{''.join(rows)}</table>\n"
            f"<p class=\"note\">Computed values to {SIG_DIGITS} significant digits.</p>\n")


# ------------------------------------------------------------------ set-up
#: key suffix -> unit, longest first
_UNITS = (("_N_s_m", "N s/m"), ("_N_mm", "N/mm"), ("_N_m3", "N/m³"), ("_N_m", "N/m"),
          ("_m_s", "m/s"), ("_kg", "kg"), ("_mm", "mm"), ("_ms", "ms"), ("_hz", "Hz"),
          ("_Hz", "Hz"), ("_kN", "kN"), ("_Pa", "Pa"), ("_N", "N"), ("_s", "s"), ("_m", "m"))


def _kv(key: str, v: Any) -> str:
    """``"amplitude_mm", 3.0`` -> ``"amplitude 3 mm"``."""
    for suffix, unit in _UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return f"{key[:-len(suffix)].replace('_', ' ')} {_input(v)} {unit}"
    return f"{key.replace('_', ' ')} {_input(v)}"


def _section_text(sec: Any, skip: tuple[str, ...] = ()) -> list[str]:
    if not isinstance(sec, dict):
        return []
    return [_kv(k, v) for k, v in flatten(sec).items() if k not in skip]


def _setup_rows(sc: dict[str, Any]) -> list[tuple[str, str]]:
    """``(aspect, text)`` rows of the set-up table."""
    rows: list[tuple[str, str]] = []
    used = {"name", "description", "duration_s", "integrator", "main_step_ms", "sub_step_ms",
            "plant", "numerical", "rig", "physical", "compensation", "excitation", "actuator",
            "controller", "interlock", "safety", "tasks", "opposition"}
    test = str(sc.get("name", "")) + (f": {sc['description']}" if sc.get("description") else "")
    if sc.get("duration_s") is not None:
        test += f" ({_kv('duration_s', sc['duration_s'])})"
    if test:
        rows.append(("test", test))
    num = sc.get("numerical") if isinstance(sc.get("numerical"), dict) else {}
    if num:
        rest = _section_text(num, ("model", "interface_dofs"))
        rows.append(("structure (numerical model)",
                     f"{num.get('model', '-')}" + (": " + ", ".join(rest) if rest else "")))
    rig = sc.get("rig") if isinstance(sc.get("rig"), dict) else {}
    split = []
    if rig.get("interface") is not None:
        split.append("interface actuators " + ", ".join(map(str, rig["interface"])))
    if num.get("interface_dofs") is not None:
        split.append("at numerical DOFs " + ", ".join(map(str, num["interface_dofs"])))
    split += _section_text(sc.get("physical"))
    if split:
        rows.append(("split / interface", ", ".join(split)))
    if sc.get("integrator") or sc.get("main_step_ms") is not None:
        step = f", main step {_input(sc['main_step_ms'])} ms" if sc.get("main_step_ms") else ""
        rows.append(("integrator and main step", f"{sc.get('integrator', '-')}{step}"))
    if sc.get("sub_step_ms"):
        sub = f"{_input(sc['sub_step_ms'])} ms"
        if sc.get("main_step_ms"):
            k = float(sc["main_step_ms"]) / float(sc["sub_step_ms"])
            sub += f" ({fmt_num(k)} sub-steps per main step)"
        rows.append(("sub-step", sub))
    comp = _section_text(sc.get("compensation"))
    if comp:
        rows.append(("compensation", ", ".join(comp)))
    plant = []
    if sc.get("plant"):
        plant.append(f"plant {sc['plant']}")
    plant += ["rig " + _kv(k, v) for k, v in rig.items()
              if k not in ("interface", "excitation_actuator")]
    for sec in ("interlock", "safety"):
        plant += [f"{sec} " + t for t in _section_text(sc.get(sec))]
    if plant:
        rows.append(("plant / rig", ", ".join(plant)))
    acts = []
    if rig.get("interface") is not None:
        acts.append("interface " + ", ".join(map(str, rig["interface"])))
    if rig.get("excitation_actuator"):
        acts.append(f"excitation {rig['excitation_actuator']}")
    for sec in ("actuator", "controller"):
        acts += [f"{sec} " + t for t in _section_text(sc.get(sec))]
    if acts:
        if not any(isinstance(sc.get(s), dict) and sc[s] for s in ("actuator", "controller")):
            acts.append("actuator and controller parameters at their defaults")
        rows.append(("actuators", ", ".join(acts)))
    exc = _section_text(sc.get("excitation"))
    if exc:
        rows.append(("excitation", ", ".join(exc)))
    for sec in ("tasks", "opposition"):
        t = _section_text(sc.get(sec))
        if t:
            rows.append((sec, ", ".join(t)))
    other = [_kv(k, v) for k, v in flatten({k: v for k, v in sc.items() if k not in used}).items()]
    if other:
        rows.append(("other", ", ".join(other)))
    return rows


def setup_html(scenario: dict[str, Any] | None) -> str:
    """The test set-up echoed from the resolved scenario (empty without one).

    Parameters
    ----------
    scenario : dict or None
        The resolved nested scenario (``scenario.toml``); ``None`` for run
        folders written before the report received it.

    Returns
    -------
    str
        An ``<h2>``, a compact table of what was tested and a collapsed
        ``<details>`` with every scenario key.
    """
    if not scenario:
        return ""
    rows = "".join(f"<tr><th>{_E(a)}</th><td>{_E(t)}</td></tr>" for a, t in _setup_rows(scenario))
    keys = "".join(f"<tr><td><code>{_E(k)}</code></td><td>{_E(_input(v))}</td></tr>"
                   for k, v in flatten(scenario).items())
    return ("<h2>Test set-up</h2>\n<table class=\"setup\">" + rows + "</table>\n"
            "<details><summary>All scenario keys (scenario.toml)</summary>"
            f"<table>{keys}</table></details>\n")


# ------------------------------------------------------------------ provenance
def provenance_html(summary: dict[str, Any]) -> str:
    """Version, commit, date and the command that repeats the test (empty without them).

    Parameters
    ----------
    summary : dict
        ``summary.json``; ``provenance`` holds ``vlab_version``,
        ``git_commit`` (may be ``None``), ``date_utc`` and ``command``.

    Returns
    -------
    str
    """
    p = summary.get("provenance")
    if not isinstance(p, dict) or not p:
        return ""
    rows = [("vlab version", p.get("vlab_version")),
            ("git commit", p.get("git_commit") or "not recorded (not run from a git checkout)"),
            ("run date", p.get("date_utc"))]
    body = "".join(f"<tr><th>{_E(a)}</th><td>{_E(fmt_value(v))}</td></tr>" for a, v in rows)
    if p.get("command"):
        body += ("<tr><th>repeat with</th><td><code>" + _E(str(p["command"]))
                 + "</code></td></tr>")
    return f"<h2>Provenance</h2>\n<table class=\"provenance\">{body}</table>\n"


def footer_html() -> str:
    """The footer naming the reference thesis in full.

    Returns
    -------
    str
    """
    return ("<footer>Equations, figures and sections refer to "
            f"{_E(REFERENCE_CITATION)}.</footer>\n")
