"""Synthetic lab records of the column rig with hidden effects (tests, examples).

The "lab" is the MuJoCo column rig itself (:class:`vlab.rigs.column.ColumnRig`)
with the hidden effects switched on as :class:`~vlab.rigs.column.ColumnRigConfig`
fields: both floor beams follow a continuous displacement history (exact
velocity fed forward, updated at every physics step, not held at the log
rate), the actual beam displacements and both load cells are logged at
1 kHz, hidden sensor effects act on the logged force, then white noise is
added (1 um on the displacements, 3 N on the forces by default).

The excitation is quasi-static (section 7.4 measured the storey stiffnesses
and first yield from slow load-displacement loops, Figure 7.8): storey drifts
``d1 = A(t) sin(2 pi f1 t)``, ``d2 = A(t) sin(2 pi f2 t + 1)`` with an
envelope ``A(t)`` rising linearly from 0 to ``peak_drift_m`` (half-cosine
taper over the first 0.2 s, so the record starts from rest) (20 mm: the first cycles
elastic, the last ones well past first yield, ~11.9 mm drift at 340 MPa),
so the storeys move independently and each is identifiable.  Up to first
yield an EI change and a connection flexibility of a storey are the same
pattern; the 20 mm cycles tell them apart (at 13 mm they are not).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vlab.core.clocks import steps_per_period
from vlab.discrepancy.data import Measured
from vlab.rigs.column import ColumnRig, ColumnRigConfig

__all__ = ["column_record", "write_csv"]


def column_record(hidden: dict | None = None, *, sensor: dict | None = None,
                  duration_s: float = 6.0, peak_drift_m: float = 0.02,
                  f_hz: tuple[float, float] = (1.0, 1.37), dt_s: float = 1e-3,
                  noise_disp_m: float = 1e-6, noise_force_N: float = 3.0,
                  seed: int = 2) -> Measured:
    """A column-rig record with hidden effects.

    Parameters
    ----------
    hidden : dict, optional
        :class:`ColumnRigConfig` fields of the "lab" specimen (e.g.
        ``{"ei_factor": (1.0, 0.9)}``, ``{"storey_fy_Pa": (280e6, 340e6)}``,
        ``{"bearing_friction_N": 30.0}``); nominal when omitted.
    sensor : dict, optional
        ``{channel: {"gain": g, "offset": o, "delay_s": tau}}`` on the logged
        forces (``y = g F(t - tau) + o``), before the noise.
    duration_s, peak_drift_m, f_hz : float
        Record length, largest storey drift and the two drift frequencies.
    dt_s : float
        Log period, s (a whole number of 0.1 ms physics steps).
    noise_disp_m, noise_force_N : float
        White-noise RMS on the displacements and the forces.
    seed : int
        Noise seed.

    Returns
    -------
    Measured
        Channels ``act1_disp``, ``act2_disp``, ``act1_force``, ``act2_force``.
    """
    cfg = ColumnRigConfig(**(hidden or {}))
    rig = ColumnRig(cfg)
    ts = rig.timestep_s
    nsub = steps_per_period(dt_s, ts, key="dt_s", value=dt_s,
                            reason=f"must be a whole number of {ts * 1e3:g} ms physics steps")
    n = int(round(duration_s / dt_s))
    t = (np.arange(n * nsub) + 1) * ts
    # linear envelope, tapered (half cosine over the first 0.2 s) so the beams
    # start from rest with zero velocity, as a lab record does
    taper_s = min(0.2, 0.5 * duration_s)
    on = t < taper_s
    w = np.where(on, 0.5 * (1 - np.cos(np.pi * t / taper_s)), 1.0)
    dw = np.where(on, 0.5 * np.pi / taper_s * np.sin(np.pi * t / taper_s), 0.0)
    env = peak_drift_m * t / duration_s * w
    denv = peak_drift_m / duration_s * (w + t * dw)
    w1, w2 = 2 * np.pi * f_hz[0], 2 * np.pi * f_hz[1]
    d1 = env * np.sin(w1 * t)
    d2 = env * np.sin(w2 * t + 1.0)
    v1 = denv * np.sin(w1 * t) + env * w1 * np.cos(w1 * t)
    v2 = denv * np.sin(w2 * t + 1.0) + env * w2 * np.cos(w2 * t + 1.0)
    x = (d1, d1 + d2)
    v = (v1, v1 + v2)
    log = np.empty((n, 4))
    for i in range(n):
        for k in range(i * nsub, (i + 1) * nsub):
            rig.prescribe("act1", x[0][k], v[0][k])
            rig.prescribe("act2", x[1][k], v[1][k])
            rig.step(1)
        log[i] = (rig.read("act1.disp_m"), rig.read("act2.disp_m"),
                  rig.read("act1.force_N"), rig.read("act2.force_N"))
    t_log = np.arange(n) * dt_s
    ch = {"act1_disp": log[:, 0], "act2_disp": log[:, 1],
          "act1_force": log[:, 2], "act2_force": log[:, 3]}
    for name, eff in (sensor or {}).items():
        y = ch[name]
        idx = np.arange(n, dtype=float)
        y = np.interp(idx - eff.get("delay_s", 0.0) / dt_s, idx, y)
        ch[name] = eff.get("gain", 1.0) * y + eff.get("offset", 0.0)
    rng = np.random.default_rng(seed)
    for name in ch:
        sig = noise_disp_m if name.endswith("_disp") else noise_force_N
        ch[name] = ch[name] + sig * rng.standard_normal(n)
    return Measured(t_s=t_log, channels=ch, source=f"synthetic column {hidden or 'nominal'}")


def write_csv(meas: Measured, path: str | Path, comment: str = "") -> Path:
    """Write a record in the column CSV format (``t, act1_disp, act2_disp, act1_force,
    act2_force``, SI, ``#`` comments)."""
    path = Path(path)
    cols = ["act1_disp", "act2_disp", "act1_force", "act2_force"]
    data = np.column_stack([meas.t_s] + [meas.channels[c] for c in cols])
    header = f"# {comment}\n" if comment else ""
    path.write_text(header + "t," + ",".join(cols) + "\n" + "\n".join(
        ",".join(f"{v:.9g}" for v in row) for row in data) + "\n")
    return path
