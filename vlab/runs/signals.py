"""Command/response signals of actuators, from run folders or files, and their characterisation.

Reads a run folder (its ``timeseries.npz``), a ``timeseries.npz`` file, or a
CSV file of one command/response pair (:func:`load_signals`), and runs
:func:`vlab.analysis.characterise.characterise` (section 4.3, Eq. 4.1) on
each pair (:func:`characterise_signals`); ``vlab characterise`` prints the
result.

Run files (written by ``vlab run``): ``time_s`` and, per actuator column,
``d_des`` (desired), ``d_com`` (actuator command) and ``d_act`` (actual
output), in m; ``actuator_names`` labels the columns.  The command is
``d_com`` (or ``d_des`` to compare desired and actual output instead).

CSV files: lines starting with ``#`` are comments, the first other line is
the header, SI units; the columns read are ``time_s,command_m,response_m``
unless others are named.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from zipfile import BadZipFile

import numpy as np

from vlab.analysis.characterise import characterise
from vlab.core.errors import ScenarioError

__all__ = ["CSV_COLUMNS", "OPTION_KEYS", "Series", "characterise_signals", "load_signals"]

#: Default CSV columns: time (s), command (m), response (m).
CSV_COLUMNS = ("time_s", "command_m", "response_m")

#: characterise() keyword -> command-line option, for error messages.
OPTION_KEYS = {"interpolation": "--interpolation", "centre": "--centre",
               "lowpass_hz": "--lowpass-hz"}


@dataclass(frozen=True)
class Series:
    """One command/response pair to characterise.

    Attributes
    ----------
    name : str
        Actuator name (run) or label (CSV).
    time_s, command_m, response_m : numpy.ndarray
        Sample times (s), command and response displacements (m).
    labels : dict
        Source of each :func:`characterise` argument (``"time_s"``,
        ``"command"``, ``"response"``) as ``file:key`` or ``file:column``,
        so that an error names what the user has to fix.
    """

    name: str
    time_s: np.ndarray
    command_m: np.ndarray
    response_m: np.ndarray
    labels: dict = field(default_factory=dict)


def _numbers(data, f: str, key: str) -> np.ndarray:
    """Array ``key`` of an open ``.npz`` as floats (strings or objects: a one-line error)."""
    try:
        a = data[key]
    except ValueError:  # an object array needs pickle, which is refused
        raise ScenarioError(f"{f}:{key}", "object array",
                            "must hold numbers (m, s), not Python objects") from None
    if a.dtype.kind not in "biuf":
        raise ScenarioError(f"{f}:{key}", str(a.dtype), "must hold numbers (m, s)")
    return np.asarray(a, dtype=float)  # non-finite values: named per column by the caller


def _load_npz(path: Path, command: str, actuator: str | None) -> list[Series]:
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, BadZipFile) as exc:
        raise ScenarioError("path", str(path), f"not a readable .npz file ({exc})") from None
    f = path.name
    with data:
        for key in ("time_s", command, "d_act"):
            if key not in data.files:
                raise ScenarioError(f"{f}:{key}", "missing",
                                    f"array not in the file (has {sorted(data.files)})")
        t, cmd, act = (_numbers(data, f, key) for key in ("time_s", command, "d_act"))
        names = ([str(n) for n in data["actuator_names"]]
                 if "actuator_names" in data.files else None)
    if t.ndim != 1:
        raise ScenarioError(f"{f}:time_s", t.shape, "must be one-dimensional")
    cmd = cmd[:, None] if cmd.ndim == 1 else cmd
    act = act[:, None] if act.ndim == 1 else act
    for key, a in ((command, cmd), ("d_act", act)):
        if a.ndim != 2 or a.shape[0] != t.size:
            raise ScenarioError(f"{f}:{key}", a.shape,
                                f"must have one row per time_s sample ({t.size})")
    if cmd.shape != act.shape:
        raise ScenarioError(f"{f}:{command}", cmd.shape, f"shape differs from d_act {act.shape}")
    names = names or [f"act{j + 1}" for j in range(act.shape[1])]
    if len(names) != act.shape[1]:
        raise ScenarioError(f"{f}:actuator_names", names,
                            f"{act.shape[1]} actuator columns in d_act")
    if actuator is not None and actuator not in names:
        raise ScenarioError("--actuator", actuator, f"choose from {names}")
    return [Series(n, t, cmd[:, j], act[:, j],
                   {"time_s": f"{f}:time_s", "command": f"{f}:{command}[{n}]",
                    "response": f"{f}:d_act[{n}]"})
            for j, n in enumerate(names) if actuator is None or n == actuator]


def _load_csv(path: Path, columns: tuple[str, str, str], label: str | None) -> list[Series]:
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError("path", str(path), f"cannot read ({exc})") from None
    f = path.name
    body = [(i + 1, ln) for i, ln in enumerate(lines)
            if ln.strip() and not ln.lstrip().startswith("#")]
    if len(body) < 2:
        raise ScenarioError("path", str(path), "needs a header line and data rows")
    header = [h.strip() for h in body[0][1].split(",")]
    for col in columns:
        if col not in header:
            raise ScenarioError(f"{f}:{col}", "missing", f"column not in the header {header}")
    rows = []
    for lineno, ln in body[1:]:
        fields = [x.strip() for x in ln.split(",")]
        if len(fields) != len(header):
            raise ScenarioError(f"{f}:line {lineno}", ln,
                                f"{len(fields)} fields, the header has {len(header)}")
        rows.append(fields)
    text = np.array(rows, dtype=str)
    out = []
    for col in columns:
        j = header.index(col)
        try:
            out.append(text[:, j].astype(float))
        except ValueError:
            k = next(k for k, x in enumerate(text[:, j]) if not _is_number(x))
            raise ScenarioError(f"{f}:{col}", str(text[k, j]),
                                f"not a number (line {body[k + 1][0]})") from None
    name = label or path.stem
    return [Series(name, *out, {"time_s": f"{f}:{columns[0]}", "command": f"{f}:{columns[1]}",
                                "response": f"{f}:{columns[2]}"})]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def load_signals(path: str | Path, command: str = "d_com", actuator: str | None = None,
                 columns: tuple[str, str, str] = CSV_COLUMNS) -> list[Series]:
    """Command/response pairs of a run folder, a ``timeseries.npz`` or a CSV file.

    Parameters
    ----------
    path : str or Path
        Run folder, ``timeseries.npz`` or ``.csv`` file.
    command : {"d_com", "d_des"}
        Which run signal is the command (ignored for CSV).
    actuator : str, optional
        Only this actuator (run), or the label of the CSV series.
    columns : (str, str, str)
        CSV columns of time (s), command (m) and response (m).

    Returns
    -------
    list of Series

    Raises
    ------
    ScenarioError
        Missing or unreadable file, missing array or column (named as
        ``file:key``), non-numeric field, or unknown actuator.
    """
    p = Path(path)
    if command not in ("d_com", "d_des"):
        raise ScenarioError("--command", command, "choose 'd_com' or 'd_des'")
    if p.is_dir():
        p = p / "timeseries.npz"
    if not p.is_file():
        raise ScenarioError("path", str(path), "no such run folder, timeseries.npz or CSV file")
    if p.suffix == ".npz":
        return _load_npz(p, command, actuator)
    if p.suffix.lower() == ".csv":
        return _load_csv(p, columns, actuator)
    raise ScenarioError("path", str(path), "expected a run folder, a .npz or a .csv file")


def characterise_signals(series: list[Series], **options) -> dict:
    """``{name: Characterisation}`` of every series (section 4.3, Eq. 4.1).

    Parameters
    ----------
    series : list of Series
    **options
        Keywords of :func:`vlab.analysis.characterise.characterise`
        (``interpolation``, ``centre``, ``lowpass_hz``).

    Raises
    ------
    ScenarioError
        Named after the file array or column (``file:key``) or the
        command-line option (:data:`OPTION_KEYS`) the user has to fix.
    """
    results = {}
    for s in series:
        try:
            results[s.name] = characterise(s.time_s, s.command_m, s.response_m, **options)
        except ScenarioError as exc:
            key = s.labels.get(exc.key) or OPTION_KEYS.get(exc.key, f"{s.name}.{exc.key}")
            raise ScenarioError(key, exc.value, exc.reason) from None
    return results
