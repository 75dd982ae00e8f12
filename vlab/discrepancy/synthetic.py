"""Synthetic lab records from the MuJoCo rig with hidden effects (test data; docs/discrepancy.md).

Actuator 1 (prescribed) drives :func:`vlab.rigs.configs.discrepancy_rig`
with any hidden-effect keywords; the channels are logged at 1 kHz with
white sensor noise at lab-record levels (a few um on displacements, 2 N,
0.05 m/s^2) and, optionally, hidden sensor effects (delay, gain, offset of
a channel).  Two excitations: a linear sine sweep and band-limited random
motion (broadband).  :data:`MATRIX` is the test matrix of
``docs/discrepancy.md``: every vocabulary entry, second locations and sizes
of the main physical effects, two combinations, a broadband case and two
noise seeds of the nominal rig.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.signal import butter, sosfiltfilt

from vlab.core.clocks import steps_per_period
from vlab.discrepancy.data import INPUT, OUTPUTS, Measured
from vlab.discrepancy.twin import READOUTS
from vlab.rigs.carriage import CarriageRig
from vlab.rigs.configs import discrepancy_rig

__all__ = ["MATRIX", "NOISE", "Case", "actuator_motion", "case_record", "synthetic_record",
           "write_csv"]

#: Sensor-noise RMS per unit (the lab-record noise levels of docs/discrepancy.md).
NOISE = {"m": 5e-6, "N": 2.0, "m/s^2": 0.05}


def actuator_motion(t_s: np.ndarray, *, excitation: str = "sweep", amplitude_m: float = 0.002,
                    f_start_hz: float = 0.5, f_end_hz: float = 9.0, seed: int = 0) -> np.ndarray:
    """Actuator 1 displacement at ``t_s`` (uniform), m.

    ``"sweep"``: ``A w(t) sin(2 pi (f0 t + (f1 - f0) t^2 / 2T))``;
    ``"broadband"``: white noise band-limited to ``f_start_hz..f_end_hz``
    (zero-phase 4th-order Butterworth band pass) scaled to a peak of ``A``.
    Both with a 0.5 s cosine ramp-in ``w``.
    """
    dur = float(t_s[-1] - t_s[0]) + (t_s[1] - t_s[0])
    env = np.where(t_s < 0.5, 0.5 - 0.5 * np.cos(np.pi * np.minimum(t_s, 0.5) / 0.5), 1.0)
    if excitation == "sweep":
        phase = 2 * np.pi * (f_start_hz * t_s + (f_end_hz - f_start_hz) * t_s ** 2 / (2 * dur))
        return amplitude_m * env * np.sin(phase)
    if excitation != "broadband":
        raise ValueError(f"excitation {excitation!r}: choose sweep or broadband")
    fs = 1.0 / (t_s[1] - t_s[0])
    w = np.random.default_rng(1000 + seed).normal(size=t_s.size)
    sos = butter(4, [f_start_hz, f_end_hz], btype="band", fs=fs, output="sos")
    x = sosfiltfilt(sos, w) * env
    return amplitude_m * x / np.max(np.abs(x))


def synthetic_record(duration_s: float = 12.0, *, amplitude_m: float = 0.002,
                     f_start_hz: float = 0.5, f_end_hz: float = 9.0, seed: int = 0,
                     dt_s: float = 1e-3, timestep_s: float = 1e-4, excitation: str = "sweep",
                     sensors: dict | None = None, **hidden) -> Measured:
    """Drive the rig with ``hidden`` effects (``discrepancy_rig`` keywords), add noise.

    Parameters
    ----------
    duration_s, amplitude_m, f_start_hz, f_end_hz, excitation :
        The actuator motion (:func:`actuator_motion`).
    seed : int
        Sensor-noise seed.
    sensors : dict, optional
        Hidden sensor effects ``{channel: {"delay_s": .., "gain": .., "offset": ..}}``
        applied as ``y = g x(t - tau) + o`` before the noise.
    **hidden
        ``discrepancy_rig`` keywords (hidden physical effects).

    Returns
    -------
    Measured
    """
    rig = CarriageRig(discrepancy_rig(timestep_s, **hidden), meshes=False)
    sub = steps_per_period(dt_s, timestep_s, key="timestep_s",
                           reason=f"must divide the logging period {dt_s * 1e3:g} ms")
    n = int(round(duration_s / dt_s))
    t = np.arange(n) * dt_s
    tf = np.arange(n * sub) * timestep_s
    x = actuator_motion(tf, excitation=excitation, amplitude_m=amplitude_m,
                        f_start_hz=f_start_hz, f_end_hz=f_end_hz, seed=seed)
    v = np.gradient(x, timestep_s)
    a = np.gradient(v, timestep_s)
    out = {ch: np.empty(n) for ch in OUTPUTS}
    readers = {ch: rig._readers[READOUTS[ch]] for ch in OUTPUTS}
    for i in range(n):
        for s in range(sub):
            j = i * sub + s
            rig.prescribe("act1", float(x[j]), float(v[j]), float(a[j]))
            if s == 0:
                for ch, f in readers.items():
                    out[ch][i] = f()
            rig.step(1)
    for ch, p in (sensors or {}).items():  # the delay interpolates the 1 kHz log (linear)
        y = out[ch]
        nn = np.arange(n, dtype=float)
        y = np.interp(nn - p.get("delay_s", 0.0) / dt_s, nn, y)
        out[ch] = p.get("gain", 1.0) * y + p.get("offset", 0.0)
    rng = np.random.default_rng(seed)
    chans = {INPUT: x[::sub] + rng.normal(0, NOISE["m"], n)}
    for ch, unit in OUTPUTS.items():
        chans[ch] = out[ch] + rng.normal(0, NOISE[unit], n)
    return Measured(t_s=t, channels=chans, source=f"synthetic{hidden}{sensors or ''}")


class Case(dict):
    """One matrix case: ``hidden`` rig keywords, ``sensors``, ``record`` options and the
    expected ``effects`` ``[(effect, where, parameter, value), ...]`` (empty: none)."""


def _c(hidden=None, effects=(), sensors=None, **record) -> Case:
    return Case(hidden=hidden or {}, sensors=sensors, record=record, effects=list(effects))


_Z3, _Z4 = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)
#: The synthetic test matrix (name -> :class:`Case`).
MATRIX = {
    "none_s3": _c(seed=3),
    "none_s11": _c(seed=11),
    "none_broadband": _c(seed=5, excitation="broadband"),
    "coulomb_c1_20": _c({"coulomb_N": (20.0, 0.0, 0.0)},
                        [("coulomb_friction", "carriage1", "fc_N", 20.0)]),
    "coulomb_c3_40": _c({"coulomb_N": (0.0, 0.0, 40.0)},
                        [("coulomb_friction", "carriage3", "fc_N", 40.0)]),
    "viscous_c2_400": _c({"bearing_damping_N_s_m": (60.0, 460.0, 60.0)},
                         [("viscous_damping", "carriage2", "dc_N_s_m", 400.0)]),
    "viscous_c3_200": _c({"bearing_damping_N_s_m": (60.0, 60.0, 260.0)},
                         [("viscous_damping", "carriage3", "dc_N_s_m", 200.0)]),
    "mass_c3_p15": _c({"masses_kg": (85.0, 85.0, 100.0)},
                      [("mass_change", "carriage3", "dm_kg", 15.0)]),
    "mass_c1_m10": _c({"masses_kg": (75.0, 85.0, 85.0)},
                      [("mass_change", "carriage1", "dm_kg", -10.0)]),
    "stiffness_s1_p8k": _c({"springs_N_m": (65200.0, 52000.0, 44000.0, 65200.0)},
                           [("stiffness_change", "spring1", "dk_N_m", 8000.0)]),
    "stiffness_s3_m10k": _c({"springs_N_m": (65200.0, 44000.0, 44000.0, 55200.0)},
                            [("stiffness_change", "spring3", "dk_N_m", -10000.0)]),
    "hardening_s3_3e9": _c({"hardening_N_m3": (0.0, 0.0, 0.0, 3.0e9)},
                           [("hardening_spring", "spring3", "k3_N_m3", 3.0e9)]),
    "hardening_s0_1e10": _c({"hardening_N_m3": (1.0e10, 0.0, 0.0, 0.0)},
                            [("hardening_spring", "spring0", "k3_N_m3", 1.0e10)]),
    "gap_c2_1p5mm": _c({"gap_m": (-1.0, 0.0015, -1.0), "gap_k_N_m": 2.0e5, "gap_side": -1},
                       [("gap", "carriage2", "gap_m", 0.0015)]),
    "gap_c1_1mm": _c({"gap_m": (0.001, -1.0, -1.0), "gap_k_N_m": 1.0e5, "gap_side": 1},
                     [("gap", "carriage1", "gap_m", 0.001)]),
    "backlash_s1_0p4mm": _c({"backlash_m": (0.0, 0.0004, 0.0, 0.0)},
                            [("backlash", "spring1", "backlash_m", 0.0004)]),
    "hysteresis_s2": _c({"hysteresis_k_N_m": (0.0, 0.0, 20000.0, 0.0),
                         "hysteresis_fy_N": (0.0, 0.0, 8.0, 0.0)},
                        [("hysteresis", "spring2", "fy_N", 8.0)]),
    "sensor_delay_c2": _c(sensors={"c2_disp": {"delay_s": 0.004}},
                          effects=[("sensor_delay", "c2_disp", "delay_s", 0.004)]),
    "sensor_gain_force": _c(sensors={"act1_force": {"gain": 1.08}},
                            effects=[("sensor_gain", "act1_force", "gain", 1.08)]),
    "sensor_offset_c3": _c(sensors={"c3_disp": {"offset": 2e-4}},
                           effects=[("sensor_offset", "c3_disp", "offset", 2e-4)]),
    "combo_coulomb_gap": _c({"coulomb_N": (20.0, 0.0, 0.0), "gap_m": (-1.0, -1.0, 0.0015),
                             "gap_k_N_m": 2.0e5, "gap_side": 1},
                            [("gap", "carriage3", "gap_m", 0.0015),
                             ("coulomb_friction", "carriage1", "fc_N", 20.0)]),
    "combo_hardening_viscous": _c({"hardening_N_m3": (0.0, 0.0, 0.0, 3.0e9),
                                   "bearing_damping_N_s_m": (60.0, 360.0, 60.0)},
                                  [("hardening_spring", "spring3", "k3_N_m3", 3.0e9),
                                   ("viscous_damping", "carriage2", "dc_N_s_m", 300.0)]),
    "broadband_coulomb_c2": _c({"coulomb_N": (0.0, 25.0, 0.0)},
                               [("coulomb_friction", "carriage2", "fc_N", 25.0)],
                               excitation="broadband", seed=7),
}


def case_record(name: str, duration_s: float = 10.0) -> Measured:
    """The record of matrix case ``name`` (noise seed from the case, default 2)."""
    case = MATRIX[name]
    rec = {"seed": 2, **case["record"]}
    return synthetic_record(duration_s, sensors=case["sensors"], **rec, **case["hidden"])


def write_csv(meas: Measured, path: str | Path) -> Path:
    """Write a record in the lab-record CSV format of docs/discrepancy.md."""
    path = Path(path)
    names = [INPUT, *OUTPUTS]
    data = np.column_stack([meas.t_s] + [meas.channels[c] for c in names])
    header = "# synthetic record from the MuJoCo rig; SI units (s, m, N, m/s^2)\nt," + ",".join(
        names)
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.8e")
    return path
