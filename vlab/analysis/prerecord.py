"""The delay and amplitude-factor record of a run, for the ``pre-recorded`` estimator.

Section 5.2.3.4 of the reference runs a test once with constant compensation,
measures the actuators' delay and amplitude factor along it, and replays that
record (filtered) in the next run.  :func:`record_from_run` does the measuring
on a run folder's ``timeseries.npz``; the scenario layer hands the arrays to
the estimator (``compensation.record = "runs/test-a-constant"``), and
:func:`vlab.studies.compare.prerecord_from_run` saves them as an ``.npz``.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np

from vlab.core.errors import ScenarioError

__all__ = ["is_run_folder", "record_from_run"]


def is_run_folder(path: str | Path) -> bool:
    """Whether ``path`` is a run folder (a folder with ``summary.json`` and ``timeseries.npz``)."""
    p = Path(str(path))
    return p.is_dir() and (p / "summary.json").is_file() and (p / "timeseries.npz").is_file()


def _read(folder: Path, key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """``time_s``, ``d_com``, ``d_act`` and the ``[compensation]`` table of a completed run."""
    try:
        status = json.loads((folder / "summary.json").read_text()).get("status")
        with np.load(folder / "timeseries.npz", allow_pickle=False) as z:
            t, com, act = (np.asarray(z[k], dtype=float) for k in ("time_s", "d_com", "d_act"))
        scenario = tomllib.loads((folder / "scenario.toml").read_text())
    except (OSError, KeyError, ValueError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(key, str(folder), f"not a readable run folder ({exc})") from None
    if status != "completed":
        raise ScenarioError(key, str(folder), f"run {status}, need a completed run")
    com = com[:, None] if com.ndim == 1 else com
    act = act[:, None] if act.ndim == 1 else act
    return t, com, act, scenario.get("compensation", {})


def record_from_run(folder: str | Path, *, grid_hz: float = 100.0, lowpass_hz: float = 200.0,
                    settle_peaks: int = 10, median_s: float = 0.5,
                    key: str = "compensation.record") -> dict[str, np.ndarray]:
    """Delay and amplitude-factor record of a completed run (section 5.2.3.4).

    Characterises each interface actuator's actual output against its
    command (section 4.3, :func:`vlab.analysis.characterise.characterise`).
    The point delays (every response sample between paired peaks) and the
    peak amplitude factors of Eq. (4.1) are interpolated onto a uniform
    ``grid_hz`` grid and passed through a running median of ``median_s``
    (the point delays spike where the signal is flat, near the peaks).
    Until the ``settle_peaks``-th paired peak -- the start of a sweep from
    0 Hz, where a few ms are a tiny fraction of the period and the
    measurement is ill-conditioned -- the record holds the producing run's
    constant inputs (``compensation.delay_ms``, ``compensation.amplitude_factor``).
    vlab's choice: the reference obtains a clean record by repeating the test
    with increasing amplitude instead.

    Returns
    -------
    dict
        ``time_s`` (n_t,), ``delay_s`` and ``amplitude_factor`` (n_t, n_actuators).

    Raises
    ------
    ScenarioError
        ``key``: not a readable run folder, or the run did not complete.
    """
    from scipy.ndimage import median_filter

    from vlab.analysis.characterise import characterise

    t, com, act, comp = _read(Path(str(folder)), key)
    grid = np.arange(t[0], t[-1], 1.0 / grid_hz)
    size = max(1, int(round(median_s * grid_hz)) | 1)
    n = com.shape[1]
    delay0_ms = np.resize(np.ravel(comp.get("delay_ms", 0.0)), n)
    amp0 = np.resize(np.ravel(comp.get("amplitude_factor", 1.0)), n)
    delays, amps = [], []
    for j in range(n):
        ch = characterise(t, com[:, j], act[:, j], centre=float(com[0, j]), lowpass_hz=lowpass_hz)
        p, q = ch.points, ch.peaks
        ok = np.isfinite(p.delay_s)
        d = median_filter(np.interp(grid, p.time_s[ok], p.delay_s[ok]), size, mode="nearest")
        ok = np.isfinite(q.amplitude_factor)
        a = median_filter(np.interp(grid, q.response_time_s[ok], q.amplitude_factor[ok]), size,
                          mode="nearest")
        settle = q.response_time_s[min(settle_peaks, q.response_time_s.size - 1)]
        early = grid < settle
        d[early], a[early] = 1e-3 * float(delay0_ms[j]), float(amp0[j])
        delays.append(d)
        amps.append(a)
    return {"time_s": grid, "delay_s": np.column_stack(delays),
            "amplitude_factor": np.column_stack(amps)}
