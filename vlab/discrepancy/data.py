"""Measured lab data of the discrepancy workflow: CSV loading and validation.

The lab log (docs/discrepancy.md) is a CSV file: comment lines start with ``#``, the
first other line is the header, then one row per sample in SI units (s, m,
N, m/s^2).  Everything is checked before anything is computed or written:
a missing column, a non-numeric or non-finite value, a time column that is
not strictly increasing and uniformly sampled, or values implausible for
the rig (wrong units) raise :class:`~vlab.core.errors.ScenarioError`
naming the column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
from scipy.signal import savgol_filter, welch

from vlab.core.errors import ScenarioError

__all__ = [
    "EXAMPLE_NAMES",
    "INPUT",
    "MIN_RECORD_S",
    "OUTPUTS",
    "Measured",
    "estimate_noise",
    "resolve_measured",
    "load_measured",
    "smooth_input",
]

#: The replayed input: actuator 1 displacement (m).
INPUT = "act1_disp"
#: Compared channels of the discrepancy reference rig (docs/discrepancy.md) and their units.
OUTPUTS: dict[str, str] = {
    "act1_force": "N", "c1_disp": "m", "c2_disp": "m", "c3_disp": "m",
    "c1_acc": "m/s^2", "c2_acc": "m/s^2", "c3_acc": "m/s^2",
}
#: Largest plausible magnitude per unit on the rig: stroke 75 mm (Table 3.1),
#: 10 kN actuators, and accelerations well below 20 g.
_MAX_ABS = {"m": 0.2, "N": 5.0e4, "m/s^2": 200.0}


@dataclass(frozen=True)
class Measured:
    """A validated lab record.

    Attributes
    ----------
    t_s : ndarray
        Sample times, s (uniform, starting anywhere).
    channels : dict of str -> ndarray
        ``act1_disp`` and the compared channels, SI units.
    source : str
        File the data came from.
    """

    t_s: np.ndarray
    channels: dict
    source: str

    @property
    def dt_s(self) -> float:
        """Sampling period, s."""
        return float(self.t_s[1] - self.t_s[0])

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.t_s.size)


#: the shortest lab record the workflow accepts (s): one 0.5 s localisation window, with room
MIN_RECORD_S = 0.6

#: the example lab records shipped with vlab (``vlab/data/discrepancy``, answers in
#: ``examples_answers.json``): ``--measured example_coulomb`` names one
EXAMPLE_NAMES = ("example_none", "example_coulomb", "example_gap")


def resolve_measured(path_or_name: str | Path) -> Path:
    """A lab record's path: an existing file, or the name of a shipped example.

    Raises
    ------
    ScenarioError
        ``--measured``: neither a file nor a shipped example.
    """
    path = Path(path_or_name)
    if path.is_file():
        return path
    name = path.name.removesuffix(".csv")
    if str(path_or_name) in (name, f"{name}.csv") and name in EXAMPLE_NAMES:
        return Path(str(resources.files("vlab.data").joinpath(f"discrepancy/{name}.csv")))
    reason = "not a file" if path.exists() else "file not found"
    raise ScenarioError("--measured", str(path_or_name),
                        f"{reason}; shipped examples: {', '.join(EXAMPLE_NAMES)}")


def _read_table(path: Path) -> tuple[list[str], np.ndarray]:
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError("--measured", str(path), f"cannot read ({exc.__class__.__name__})") \
            from None
    body = [ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")]
    if len(body) < 2:
        raise ScenarioError("--measured", str(path), "no header and data rows")
    if "," not in body[0]:
        for sep, name in ((";", "semicolons"), ("\t", "tabs")):
            if sep in body[0]:
                raise ScenarioError("--measured", str(path), f"columns separated by {name}: vlab "
                                    "reads comma-separated values with a decimal point (SI)")
    header = [h.strip() for h in body[0].split(",")]
    rows = []
    for i, ln in enumerate(body[1:], start=1):
        cells = ln.split(",")
        if len(cells) != len(header):
            raise ScenarioError("--measured", str(path),
                                f"data row {i} has {len(cells)} values, header has {len(header)}")
        rows.append(cells)
    data = np.empty((len(rows), len(header)))
    for j, name in enumerate(header):
        for i, row in enumerate(rows):
            try:
                data[i, j] = float(row[j])
            except ValueError:
                raise ScenarioError(f"column {name}", row[j].strip(),
                                    f"not a number (data row {i + 1})") from None
    return header, data


def load_measured(path: str | Path, *, outputs: dict[str, str] | None = None,
                  nominal_k0_N_m: float | None = None) -> Measured:
    """Load and validate a lab CSV (the format of docs/discrepancy.md).

    Parameters
    ----------
    path : str or Path
        CSV file.
    outputs : dict, optional
        Required compared channels and their units (default :data:`OUTPUTS`).
    nominal_k0_N_m : float, optional
        Rate of the spring at the load cell; when given, the force column is
        checked against ``k0 (x_act - x1)`` (a force logged in kN or a
        displacement in mm is out by 10^3).

    Returns
    -------
    Measured

    Raises
    ------
    ScenarioError
        Naming the column: missing, non-numeric, NaN/inf, time not strictly
        increasing or not uniform, magnitudes implausible for the rig.
    """
    path = Path(path)
    outputs = OUTPUTS if outputs is None else outputs
    header, data = _read_table(path)
    for name in ("t", INPUT, *outputs):
        if name not in header:
            raise ScenarioError(f"column {name}", None,
                                f"missing from {path.name} (header: {','.join(header)})")
    col = {name: data[:, header.index(name)] for name in ("t", INPUT, *outputs)}
    for name, v in col.items():
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise ScenarioError(f"column {name}", float(v[bad[0]]),
                                f"not finite at data row {bad[0] + 1}")
    t = col["t"]
    if t.size < 200:
        raise ScenarioError("column t", t.size, "need at least 200 samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise ScenarioError("column t", float(t[i + 1]),
                            f"time not strictly increasing at data row {i + 2}")
    dt0 = float(np.median(dt))
    if not 1e-5 <= dt0 <= 0.02:
        raise ScenarioError("column t", dt0, "sampling period implausible (expected s, "
                            "between 0.01 ms and 20 ms)")
    if t[-1] - t[0] < MIN_RECORD_S:
        raise ScenarioError("column t", round(float(t[-1] - t[0]), 4),
                            f"record too short: need at least {MIN_RECORD_S:g} s (the residual "
                            "is localised in 0.5 s windows)")
    if np.max(np.abs(dt - dt0)) > 0.01 * dt0:
        i = int(np.argmax(np.abs(dt - dt0)))
        raise ScenarioError("column t", float(t[i + 1]),
                            f"not uniformly sampled at data row {i + 2}")
    units = {INPUT: "m", **outputs}
    for name, unit in units.items():
        peak = float(np.max(np.abs(col[name])))
        if peak > _MAX_ABS[unit]:
            raise ScenarioError(f"column {name}", peak,
                                f"implausible for the rig in {unit} (|value| > {_MAX_ABS[unit]:g})")
    _check_consistency(col, dt0, nominal_k0_N_m, outputs)
    return Measured(t_s=t.copy(), channels={k: v.copy() for k, v in col.items() if k != "t"},
                    source=str(path))


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x - np.mean(x)))))


def _check_consistency(col: dict, dt_s: float, k0: float | None, outputs: dict) -> None:
    """Unit check by physics: accelerations against the second derivative of
    the matching displacement, the load cell against ``k0 (x_act - x1)``."""
    win = max(5, int(round(0.02 / dt_s)) | 1)
    for name in outputs:
        if not name.endswith("_acc"):
            continue
        disp = name.replace("_acc", "_disp")
        if disp not in col:
            continue
        a_from_x = savgol_filter(col[disp], win, 3, deriv=2, delta=dt_s)
        ratio = _rms(col[name]) / max(_rms(a_from_x), 1e-12)
        if not 0.1 < ratio < 10.0:
            raise ScenarioError(f"column {name}", round(ratio, 4),
                                f"RMS is {ratio:.3g} x that of d2({disp})/dt2: wrong units?")
    if k0 is not None and "act1_force" in outputs and "c1_disp" in col:
        f_lin = k0 * (col[INPUT] - col["c1_disp"])
        ratio = _rms(col["act1_force"]) / max(_rms(f_lin), 1e-12)
        if not 0.1 < ratio < 10.0:
            raise ScenarioError("column act1_force", round(ratio, 4),
                                f"RMS is {ratio:.3g} x that of k0 (act1_disp - c1_disp): "
                                "wrong units?")


def smooth_input(x: np.ndarray, dt_s: float, window_s: float = 0.021) -> tuple[np.ndarray, ...]:
    """Displacement, velocity and acceleration of a noisy LVDT record.

    A cubic Savitzky-Golay filter (``scipy.signal.savgol_filter``) of about
    ``window_s``; the replay prescribes these to the twin's actuator.
    """
    win = max(5, int(round(window_s / dt_s)) | 1)
    return (savgol_filter(x, win, 3), savgol_filter(x, win, 3, deriv=1, delta=dt_s),
            savgol_filter(x, win, 3, deriv=2, delta=dt_s))


def estimate_noise(x: np.ndarray, dt_s: float, band_hz: tuple[float, float] = (150.0, 450.0)
                   ) -> float:
    """RMS of the white sensor noise of one channel, from its spectral floor.

    The rig's response is confined below a few tens of Hz; above
    ``band_hz[0]`` a logged channel holds the sensor noise only.  The median
    one-sided Welch PSD ``S`` over the band gives ``sigma^2 = S fs / 2``.
    """
    fs = 1.0 / dt_s
    hi = min(band_hz[1], 0.9 * fs / 2)
    lo = min(band_hz[0], 0.5 * hi)
    f, s = welch(x - np.mean(x), fs=fs, nperseg=min(1024, x.size))
    sel = (f >= lo) & (f <= hi)
    sigma = math.sqrt(float(np.median(s[sel])) * fs / 2.0) if sel.any() else _rms(x)
    return max(sigma, 1e-12)
