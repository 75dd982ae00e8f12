"""Residuals, the gap, and where the disagreement lives.

* **gap** -- the noise-normalised RMS residual over all compared channels,
  ``gap = sqrt( (1/C) sum_c rms(y_c - y^_c)^2 / sigma_c^2 )``, with
  ``sigma_c`` the sensor-noise RMS of channel ``c`` estimated from its own
  spectral floor (:func:`vlab.discrepancy.data.estimate_noise`).  A twin
  that explains everything but the sensor noise has ``gap ~ 1``.
* **localisation** -- the residual in time (windows), in frequency (PSD
  over the noise floor, per band), in state (near zero velocity, at large
  displacement, at load reversals, near a resonance of the twin) and per
  component (missing force per carriage and spring, below).
* **missing forces** -- the equation error of the nominal model on the
  measured states (the regression idea of the section 3.2.5 property
  tests, applied to the whole rig): for carriage ``i``,
  ``f_i = m_i a_i + c_i v_i - T_i + T_{i-1}`` with spring tensions
  ``T_j = k_j e_j + c_j de_j/dt`` and, at the load cell,
  ``f_lc = F_lc + T_0 - 0.23 a_act``.  An effect is a known pattern in
  these four signals; linear least squares (``numpy.linalg.lstsq``) sizes
  it and ranks the candidates before any replay.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import eigh
from scipy.signal import butter, hilbert, sosfiltfilt, welch

from vlab.discrepancy.data import INPUT, Measured, smooth_input
from vlab.discrepancy.twin import Twin, sensor_corrected
from vlab.rigs.params import LOAD_CELL_REACTING_MASS_KG

__all__ = [
    "channel_gaps",
    "frequency_map",
    "gap",
    "maps",
    "missing_forces",
    "natural_frequencies_hz",
    "state_map",
    "time_map",
]


def channel_gaps(meas: Measured, sim: dict, noise: dict, sel=slice(None)) -> dict:
    """``rms(residual_c) / sigma_c`` per channel over the samples ``sel``."""
    return {c: float(np.sqrt(np.mean((meas.channels[c][sel] - sim[c]) ** 2)) / noise[c])
            for c in sim}


def gap(meas: Measured, sim: dict, noise: dict, sel=slice(None)) -> float:
    """The gap: noise-normalised RMS residual over all channels (see module docstring).

    ``sim`` holds the simulated channels on the samples ``sel`` of ``meas``.
    """
    g = channel_gaps(meas, sim, noise, sel)
    return float(np.sqrt(np.mean(np.square(list(g.values())))))


def time_map(meas: Measured, sim: dict, noise: dict, window_s: float = 0.5):
    """Normalised RMS residual per channel and time window.

    Returns ``(t_mid_s, channels, array[n_channels, n_windows])``.
    """
    w = max(1, int(round(window_s / meas.dt_s)))
    nwin = meas.n // w
    chans = list(sim)
    out = np.empty((len(chans), nwin))
    for i, c in enumerate(chans):
        r = (meas.channels[c][:nwin * w] - sim[c][:nwin * w]).reshape(nwin, w) / noise[c]
        out[i] = np.sqrt(np.mean(r ** 2, axis=1))
    t_mid = meas.t_s[0] + (np.arange(nwin) + 0.5) * w * meas.dt_s
    return t_mid, chans, out


def frequency_map(meas: Measured, sim: dict, noise: dict,
                  bands_hz=(0, 2, 4, 6, 8, 10, 15, 25, 50, 150)):
    """Residual power over the white-noise floor per channel and frequency band.

    A ratio ~1 is noise; the band where it rises tells whether the model
    misses something quasi-static, at a resonance or at impacts.
    Returns ``(bands_hz, channels, array[n_channels, n_bands-1])``.
    """
    fs = 1.0 / meas.dt_s
    chans = list(sim)
    out = np.empty((len(chans), len(bands_hz) - 1))
    for i, c in enumerate(chans):
        f, s = welch(meas.channels[c] - sim[c], fs=fs, nperseg=min(4096, meas.n))
        floor = noise[c] ** 2 * 2.0 / fs
        for b in range(len(bands_hz) - 1):
            sel = (f >= bands_hz[b]) & (f < bands_hz[b + 1])
            out[i, b] = float(np.mean(s[sel]) / floor) if sel.any() else np.nan
    return np.asarray(bands_hz, float), chans, out


def natural_frequencies_hz(twin: Twin) -> np.ndarray:
    """Undamped natural frequencies of the twin's linear part (actuator held), Hz."""
    m = np.array(twin.nominal("masses_kg"))
    k0, k1, k2, k3 = twin.nominal("springs_N_m")
    stiff = np.array([[k0 + k1, -k1, 0], [-k1, k1 + k2, -k2], [0, -k2, k2 + k3]])
    return np.sqrt(eigh(stiff, np.diag(m), eigvals_only=True)) / (2 * np.pi)


def _states(meas: Measured) -> dict:
    dt = meas.dt_s
    x, v = {}, {}
    for j in (1, 2, 3):
        xs, vs, _ = smooth_input(meas.channels[f"c{j}_disp"], dt)
        x[j], v[j] = xs, vs
    xa, va, aa = smooth_input(meas.channels[INPUT], dt)
    x[0], v[0] = xa, va
    return {"x": x, "v": v, "a_act": aa}


def state_map(meas: Measured, sim: dict, noise: dict, twin: Twin) -> dict:
    """Where, in state, the residual concentrates.

    For each state mask the ratio ``mean(r^2 | mask) / mean(r^2)`` of the
    noise-normalised residual summed over channels (> 1: concentrated
    there): ``near_zero_velocity`` (per carriage, |v| < 10 % of its RMS),
    ``large_displacement`` (per carriage, |x| above its 90th percentile),
    ``load_reversal`` (within 20 ms of a sign change of d(F_lc)/dt) and
    ``near_resonance`` (instantaneous input frequency, from the Hilbert
    phase, within 5 % of a natural frequency of the twin).
    """
    st = _states(meas)
    r2 = sum(((meas.channels[c] - sim[c]) / noise[c]) ** 2 for c in sim)
    mean = float(np.mean(r2)) or 1.0
    out: dict[str, float] = {}

    def ratio(mask):
        return float(np.mean(r2[mask]) / mean) if mask.sum() > 10 else float("nan")

    for j in (1, 2, 3):
        v, x = st["v"][j], st["x"][j]
        out[f"near_zero_velocity.carriage{j}"] = ratio(np.abs(v) < 0.1 * np.std(v))
        out[f"large_displacement.carriage{j}"] = ratio(np.abs(x) > np.quantile(np.abs(x), 0.9))
    dfdt = np.gradient(smooth_input(meas.channels["act1_force"], meas.dt_s)[0])
    rev = np.flatnonzero(np.diff(np.sign(dfdt)) != 0)
    mask = np.zeros(meas.n, bool)
    w = int(round(0.02 / meas.dt_s))
    for i in rev:
        mask[max(0, i - w):i + w] = True
    out["load_reversal"] = ratio(mask)
    xa = st["x"][0] - np.mean(st["x"][0])
    phase = np.unwrap(np.angle(hilbert(xa)))
    f_inst = np.gradient(phase, meas.dt_s) / (2 * np.pi)
    f_inst = np.convolve(f_inst, np.ones(201) / 201, mode="same")
    fn = natural_frequencies_hz(twin)
    near = np.any(np.abs(f_inst[:, None] - fn[None, :]) < 0.05 * fn[None, :], axis=1)
    out["near_resonance"] = ratio(near)
    return out


def missing_forces(meas: Measured, twin: Twin, f_cut_hz: float = 30.0) -> dict:
    """Equation error of the twin's linear part on the measured states.

    Returns a dict with ``F`` (array [4, n]: load cell, carriage1..3, N,
    low-pass filtered at ``f_cut_hz`` by a zero-phase Butterworth),
    ``x``/``v``/``a`` (node displacement, velocity, acceleration; nodes
    0 = actuator, 1..3 = carriages, 4 = ground), ``e``/``edot`` (spring
    extensions 0..3), ``k`` (nominal rates) and ``trim`` (samples zeroed at
    each end).
    """
    meas = sensor_corrected(meas, twin)
    st = _states(meas)
    dt = meas.dt_s
    m = twin.nominal("masses_kg")
    k = twin.nominal("springs_N_m")
    cs = twin.nominal("spring_damping_N_s_m")
    cb = twin.nominal("bearing_damping_N_s_m")
    x = [st["x"][0], st["x"][1], st["x"][2], st["x"][3], np.zeros(meas.n)]
    v = [st["v"][0], st["v"][1], st["v"][2], st["v"][3], np.zeros(meas.n)]
    e = [x[j + 1] - x[j] for j in range(4)]
    ed = [v[j + 1] - v[j] for j in range(4)]
    tension = [k[j] * e[j] + cs[j] * ed[j] for j in range(4)]
    f = np.empty((4, meas.n))
    f[0] = meas.channels["act1_force"] + tension[0] - LOAD_CELL_REACTING_MASS_KG * st["a_act"]
    for i in (1, 2, 3):
        a = meas.channels[f"c{i}_acc"]
        f[i] = m[i - 1] * a + cb[i - 1] * v[i] - tension[i] + tension[i - 1]
    sos = butter(4, f_cut_hz, fs=1.0 / dt, output="sos")
    f = sosfiltfilt(sos, f, axis=1)
    trim = int(round(0.1 / dt))
    f[:, :trim] = 0.0
    f[:, -trim:] = 0.0
    acc = [sosfiltfilt(sos, meas.channels[f"c{i}_acc"]) for i in (1, 2, 3)]
    return {"F": f, "x": x, "v": v, "a": [st["a_act"], *acc], "e": e, "edot": ed, "k": k,
            "trim": trim}


def maps(meas: Measured, sim_before: dict, sim_after: dict, noise: dict, state: dict) -> dict:
    """The localisation maps of a finished workflow (report figures; docs/discrepancy.md).

    Time and frequency maps and per-channel gaps of the nominal and the updated
    twin, and ``state`` (the twin's own state map of the nominal residual).
    """
    return {"time": time_map(meas, sim_before, noise),
            "time_after": time_map(meas, sim_after, noise),
            "frequency": frequency_map(meas, sim_before, noise),
            "frequency_after": frequency_map(meas, sim_after, noise),
            "state": state,
            "channels_before": channel_gaps(meas, sim_before, noise),
            "channels_after": channel_gaps(meas, sim_after, noise)}
