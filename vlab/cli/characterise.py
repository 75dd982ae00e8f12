"""``vlab characterise``: delay and amplitude factor of actuator responses (section 4.3).

Reads a run folder (its ``timeseries.npz``), a ``timeseries.npz`` file, or a
CSV file of one command/response pair (:func:`vlab.runs.signals.load_signals`),
runs :func:`vlab.analysis.characterise.characterise` for each actuator
(:func:`vlab.runs.signals.characterise_signals`) and prints
one table row per actuator: mean and standard deviation of the delay (ms)
and of the amplitude factor of Eq. (4.1).  ``--json OUT`` writes the
statistics and the per-peak histories.

Run files (written by ``vlab run``): ``time_s`` and, per actuator column,
``d_des`` (desired), ``d_com`` (actuator command) and ``d_act`` (actual
output), in m; ``actuator_names`` labels the columns.  The command is
``d_com`` (``--command d_des`` compares desired and actual output instead).

CSV files: lines starting with ``#`` are comments, the first other line is
the header, SI units; the columns read are ``time_s,command_m,response_m``
unless ``--columns`` names others.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.core.outdir import check_out_folder
from vlab.runs.signals import CSV_COLUMNS, Series, characterise_signals, load_signals

__all__ = ["COMMAND", "HELP", "CSV_COLUMNS", "Series", "add_arguments", "handle", "load_signals"]

COMMAND = "characterise"
HELP = "delay and amplitude factor of actuator responses (reference section 4.3)"


def _centre(text: str) -> float | str:
    if text in ("start", "mean"):
        return text
    try:
        return float(text)
    except ValueError:
        raise ScenarioError("--centre", text, "a displacement in m, 'start' or 'mean'") from None


def _columns(text: str) -> tuple[str, str, str]:
    cols = tuple(c.strip() for c in text.split(","))
    if len(cols) != 3 or not all(cols):
        raise ScenarioError("--columns", text, "three names: TIME,COMMAND,RESPONSE")
    return cols  # type: ignore[return-value]


def add_arguments(parser) -> None:
    """Options of ``vlab characterise``."""
    parser.add_argument("path", help="run folder, timeseries.npz, or CSV of command/response")
    parser.add_argument("--command", dest="command_signal", default="d_com",
                        choices=("d_com", "d_des"),
                        help="command signal of a run (default d_com, the actuator command)")
    parser.add_argument("--actuator", default=None,
                        help="only this actuator (run) or the CSV series label (default: all)")
    parser.add_argument("--columns", default=",".join(CSV_COLUMNS), metavar="T,C,R",
                        help="CSV columns of time (s), command (m), response (m) "
                             f"(default {','.join(CSV_COLUMNS)})")
    parser.add_argument("--interpolation", default="error", choices=("error", "factor"),
                        help="linear between peaks: amplitude error (section 4.3, default) "
                             "or amplitude factor (Eq. 4.1; exact for a constant factor)")
    parser.add_argument("--centre", default="start", metavar="M|start|mean",
                        help="displacement (m) about which the amplitude factor is measured "
                             "(default start: the command's first value)")
    parser.add_argument("--lowpass-hz", type=float, default=None, metavar="HZ",
                        help="zero-phase low-pass of both signals first, Hz (noisy "
                             "measurements; default: none)")
    parser.add_argument("--json", default=None, metavar="OUT",
                        help="write the results as JSON (default: print only)")


#: (title, width, format) of the printed table.
_COLUMNS = (("actuator", 10, "s"), ("peaks", 6, "d"), ("delay_ms", 9, ".3f"),
            ("std_ms", 8, ".3f"), ("peak_ms", 8, ".3f"), ("amp_fac", 8, ".4f"),
            ("amp_std", 8, ".4f"), ("zc_ms", 8, ".3f"), ("rms_%", 7, ".2f"))


def _row(values) -> str:
    out = []
    for (_, width, fmt), v in zip(_COLUMNS, values, strict=True):
        if fmt == "s":
            out.append(f"{v:<{width}}")
        elif isinstance(v, float) and not np.isfinite(v):
            out.append(f"{'-':>{width}}")
        else:
            out.append(f"{v:>{width}{fmt}}")
    return " ".join(out)


def handle(args) -> int:
    """CLI handler of ``vlab characterise``; exit 0, or 2 on bad input (nothing written)."""
    if args.json:  # a bad output path fails now, not after the analysis
        _check_json_path(Path(args.json))
    series = load_signals(args.path, args.command_signal, args.actuator, _columns(args.columns))
    centre = _centre(args.centre)
    results = characterise_signals(series, interpolation=args.interpolation, centre=centre,
                                   lowpass_hz=args.lowpass_hz)
    print(" ".join(f"{title:<{w}}" if f == "s" else f"{title:>{w}}" for title, w, f in _COLUMNS))
    for name, r in results.items():
        print(_row((name, r.n_peaks, r.delay_mean_ms, r.delay_std_ms, r.peak_delay_mean_ms,
                    r.amplitude_factor_mean, r.amplitude_factor_std, r.zc_delay_mean_ms,
                    r.rms_crit_percent)))
    if args.json:
        doc = {"source": str(args.path), "command": args.command_signal,
               "method": "delay and amplitude factor, reference section 4.3 / Eq. (4.1)",
               "lowpass_hz": args.lowpass_hz,
               "actuators": {n: r.to_dict(histories=True) for n, r in results.items()}}
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.partial")
        tmp.write_text(json.dumps(doc, indent=2) + "\n")
        os.replace(tmp, out)
    return 0


def _check_json_path(out: Path) -> None:
    """``--json OUT`` must name a file that can be written (one line if not)."""
    if str(out).strip() == "" or out.is_dir():
        raise ScenarioError("--json", str(out), "give a file name (OUT.json), not a folder")
    # a folder that would sit beside OUT: the same checks (under a file, too long, writable)
    check_out_folder(out.with_name(f".{out.name}"), key="--json")
