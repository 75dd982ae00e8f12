"""The Chapter 7 study: the 20-storey column under El Centro (sections 7.4 and 7.5).

Every case is the ``column-elcentro`` scenario with ``--set`` overrides:
40 % and 60 % of the record at 10 ms with modified Darby + poly3, 20 and
30 ms with poly3 against Laguerre (section 7.4), the TMD on and off at
30 ms / 60 % / Laguerre (section 7.5.2) and Newmark explicit at 20 and
30 ms on both sides of its stability limit (``T_max = 2 / omega_max``,
Eq. 2.5, about 25 ms for the 80 ms shortest period).  :func:`run_study`
runs them on a Dask scheduler (one process per core by default).

What is extracted from each run (:class:`ColumnResult`):

* peaks of floors 1, 2, 11 and 20 and of the TMD, and the cycles of the
  20th storey whose amplitude exceeds 100 mm (section 7.5.2);
* per actuator: the peak rig force (the interface force / 4) and the RMS
  synchronisation error ``rms_crit`` (Eq. 5.10);
* the storey force-displacement loops of Figure 7.8.  The executive
  records the force fed to the numerical side, ``force_N = -4 F_cell``
  (four columns, section 7.2.1), so the column's storey shears are
  ``V2 = F_cell,2 = -force_N[:, 1] / 4`` and ``V1 = F_cell,1 + F_cell,2``
  (beam equilibrium, beam inertia neglected), against the storey drifts
  ``x1`` and ``x2 - x1`` (:func:`storey_loops`);
* storey stiffness by linear regression on the loops (:func:`storey_stiffness`,
  the 702 / 693 N/mm of section 7.4), the energy enclosed by each cycle
  (:func:`loop_energies`, the loop opening of Figure 7.8) and the plastic
  rotation of each storey's hinges sampled during the run (first yield);
* a command-oscillation index (:func:`command_oscillation`): the RMS of
  ``d_com - d_des`` band-passed between 2 Hz (above the first two building
  modes) and the main-step Nyquist frequency ``1 / (2 T)``, relative to
  the RMS of ``d_des`` -- the "command oscillating around the desired
  signal rather than being shifted forward" of section 7.4.  A pure
  forward shift puts the error at the response's own (low) frequencies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vlab.core.errors import ScenarioError

__all__ = [
    "CASES",
    "STUDY",
    "ColumnCase",
    "ColumnResult",
    "command_oscillation",
    "cycles_above",
    "linear_reference",
    "loop_energies",
    "newmark_limit_s",
    "run_case",
    "run_study",
    "storey_loops",
    "storey_stiffness",
]

#: the column cases: key -> (label, overrides)
_P3 = "compensation.predictor=poly3"
_LG = "compensation.predictor=laguerre"


@dataclass(frozen=True)
class ColumnCase:
    """One run: ``column-elcentro`` with ``overrides`` (``KEY=VALUE`` strings)."""

    key: str
    label: str
    overrides: tuple[str, ...] = ()


CASES: dict[str, ColumnCase] = {c.key: c for c in (
    ColumnCase("40-10-poly3", "40 %, Chang 10 ms, poly3", ("excitation.scale=0.4", _P3)),
    ColumnCase("60-10-poly3", "60 %, Chang 10 ms, poly3", ("excitation.scale=0.6", _P3)),
    ColumnCase("40-20-poly3", "40 %, Chang 20 ms, poly3", ("main_step_ms=20", _P3)),
    ColumnCase("40-20-laguerre", "40 %, Chang 20 ms, Laguerre", ("main_step_ms=20", _LG)),
    ColumnCase("40-30-poly3", "40 %, Chang 30 ms, poly3", ("main_step_ms=30", _P3)),
    ColumnCase("40-30-laguerre", "40 %, Chang 30 ms, Laguerre", ("main_step_ms=30", _LG)),
    ColumnCase("60-30-poly3", "60 %, Chang 30 ms, poly3",
               ("excitation.scale=0.6", "main_step_ms=30", _P3)),
    ColumnCase("60-30-laguerre", "60 %, Chang 30 ms, Laguerre (no TMD)",
               ("excitation.scale=0.6", "main_step_ms=30", _LG)),
    ColumnCase("60-30-laguerre-tmd", "60 %, Chang 30 ms, Laguerre, TMD",
               ("excitation.scale=0.6", "main_step_ms=30", _LG, "numerical.tmd=true")),
    ColumnCase("nm-20", "40 %, Newmark explicit 20 ms, Laguerre",
               ("integrator=newmark-explicit", "main_step_ms=20", _LG)),
    ColumnCase("nm-30", "40 %, Newmark explicit 30 ms, Laguerre",
               ("integrator=newmark-explicit", "main_step_ms=30", _LG)),
)}
#: the full study, in table order
STUDY: tuple[str, ...] = tuple(CASES)

_CYCLE_THRESHOLD_M = 0.1     # section 7.5.2: peaks above 100 mm at the 20th storey
_PLASTIC_EVERY = 25          # sub-steps between plastic-state samples (5 ms at 0.2 ms)


@dataclass
class ColumnResult:
    """Everything extracted from one column run (SI units unless the name says).

    Per-actuator / per-storey quantities are pairs ``(act1, act2)`` /
    ``(storey 1, storey 2)``.  Arrays are decimated to every 5th sub-step
    (1 ms) to keep the result small.
    """

    key: str
    label: str
    status: str
    abort_reason: str | None
    abort_time_s: float | None
    sim_duration_s: float
    main_step_ms: float
    wall_s: float
    peak_mm: dict = field(default_factory=dict)          # floor1, floor2, floor11, floor20, tmd
    cycles_above_100mm: int = 0
    halfcycles_above_100mm: int = 0
    peak_force_kN: tuple = ()        # rig (one column) load cells
    peak_shear_kN: tuple = ()        # storey shears of the column
    rms_crit_pct: tuple = ()
    rms_error_mm: tuple = ()         # absolute RMS of d_act - d_des
    delay_final_ms: tuple = ()
    stiffness_N_mm: tuple = ()       # regression on the linear part of each loop
    stiffness_r2: tuple = ()
    loop_energy_max_J: tuple = ()    # the most open cycle of each storey
    loop_energy_total_J: tuple = ()  # all cycles
    zeta_eq_max: tuple = ()          # E / (4 pi E_s) of the most open cycle
    secant_at_peak_N_mm: tuple = ()  # V / x at the largest drift (softening past first yield)
    shear_at_zero_drift_kN: tuple = ()  # largest |V| where the drift crosses zero (loop width)
    plastic_rotation_mrad: tuple = ()
    first_yield_s: tuple = ()        # NaN: never yielded
    oscillation_pct: tuple = ()
    arrays: dict = field(default_factory=dict)  # t_s, drift_m, shear_N, main_t_s, roof_m, tmd_m


def newmark_limit_s(scale: float = 0.4) -> float:
    """Newmark explicit's critical step for the emulated building (s), damping included.

    Bisection on the spectral radius (:func:`vlab.numerical.stability.critical_step`)
    for the numerical building with the column's ``4 K_col`` at the interface;
    the undamped value is ``2 / omega_max`` = 25.7 ms (``T_min`` = 80.8 ms,
    section 7.4: 80 ms and 25 ms).
    """
    from vlab.numerical.buildings import building_20storey
    from vlab.numerical.model import StructuralModel
    from vlab.numerical.stability import critical_step

    b = building_20storey(scale)
    n = b.numerical
    K = n.K0.copy()
    K[:2, :2] += b.physical_stiffness_N_m  # initial tangent + the 4 columns of storeys 1-2
    lin = StructuralModel(n.M, n.C, K, name="building-20storey-linear")
    return critical_step(lin, "newmark-explicit")


def linear_reference(record_scale: float = 0.4, tmd: bool = False,
                     duration_s: float = 40.0, dt_s: float = 1e-3) -> dict:
    """Linear analysis of the emulated building under the PEER record (no hybrid loop).

    ``M x'' + C x' + (K0 + 4 K_col) x = -M r a_g``: the numerical building of
    :func:`vlab.numerical.buildings.building_20storey` (braces at their
    initial stiffness -- one brace of each X is in tension either way) with
    the column's linear 702 / 693 N/mm storeys times four, integrated
    exactly for piecewise-linear input (:func:`scipy.signal.lsim`).  This is
    the "linear analysis of its stated properties" against which the hybrid
    roof peaks are compared (docs/validation-column.md; the reference reports 180 mm at 40 %).

    Returns ``{"peak_mm": {...}, "cycles_above_100mm", "halfcycles_above_100mm"}``.
    """
    from scipy.signal import lsim

    from vlab.hybrid.excitation import load_ground_motion
    from vlab.numerical.buildings import building_20storey

    b = building_20storey(0.4, tmd=tmd)
    n = b.numerical
    K = n.K0.copy()
    K[:2, :2] += b.physical_stiffness_N_m
    nd = K.shape[0]
    Minv = np.linalg.inv(n.M)
    A = np.block([[np.zeros((nd, nd)), np.eye(nd)], [-Minv @ K, -Minv @ n.C]])
    B = np.concatenate([np.zeros(nd), -np.asarray(n.ground_influence, float)])[:, None]
    g = load_ground_motion("elcentro_1940_ns_peer", record_scale)
    t = np.arange(0.0, duration_s, dt_s)
    ag = np.interp(t, g.time_s, g.accel_m_s2, left=0.0, right=0.0)
    _, y, _ = lsim((A, B, np.eye(2 * nd), np.zeros((2 * nd, 1))), ag, t)
    x = y[:, :nd]
    peak = {f"floor{i + 1}": 1e3 * float(np.max(np.abs(x[:, i]))) for i in (0, 1, 10, 19)}
    if tmd:
        peak["tmd"] = 1e3 * float(np.max(np.abs(x[:, -1])))
    cyc, half = cycles_above(x[:, 19])
    return {"peak_mm": peak, "cycles_above_100mm": cyc, "halfcycles_above_100mm": half}


def storey_loops(d_act_m: np.ndarray, force_N: np.ndarray,
                 force_scale: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """Storey drifts (m) and column storey shears (N), each ``(n, 2)``.

    ``force_N`` is the interface force of the run (fed to the numerical
    side, ``-force_scale`` times the load cells, section 7.2.1).  With the
    beam rotations held, beam equilibrium gives ``V2 = F_cell,2`` and
    ``V1 = F_cell,1 + F_cell,2``; drifts ``x1`` and ``x2 - x1``.
    """
    d = np.asarray(d_act_m, float)
    f_cell = -np.asarray(force_N, float) / force_scale
    drift = np.column_stack([d[:, 0], d[:, 1] - d[:, 0]])
    shear = np.column_stack([f_cell[:, 0] + f_cell[:, 1], f_cell[:, 1]])
    return drift, shear


def storey_stiffness(drift_m: np.ndarray, shear_N: np.ndarray,
                     linear_fraction: float = 0.6) -> tuple[float, float]:
    """Secant storey stiffness (N/m) and R^2 by least squares on the loop.

    Only the samples with ``|V| <= linear_fraction * max|V|`` are used (the
    linear regime of Figure 7.8; the reference reads 702 / 693 N/mm there).
    """
    x = np.asarray(drift_m, float)
    v = np.asarray(shear_N, float)
    sel = np.abs(v) <= linear_fraction * np.max(np.abs(v))
    if np.count_nonzero(sel) < 10 or np.ptp(x[sel]) == 0:
        return float("nan"), float("nan")
    res = np.polynomial.polynomial.Polynomial.fit(x[sel], v[sel], 1).convert()
    pred = res(x[sel])
    r2 = 1.0 - np.sum((v[sel] - pred) ** 2) / np.sum((v[sel] - v[sel].mean()) ** 2)
    return float(res.coef[1]), float(r2)


def _cycle_bounds(x: np.ndarray, band: float) -> np.ndarray:
    """Indices of upward zero crossings of ``x`` (hysteresis ``band``)."""
    up = []
    state = 0
    for i in np.flatnonzero((x > band) | (x < -band)):
        s = 1 if x[i] > band else -1
        if s != state:
            if s == 1 and state == -1:
                j = i
                while j > 0 and x[j - 1] > 0:
                    j -= 1
                up.append(j)
            state = s
    return np.asarray(up, dtype=int)


def loop_energies(drift_m: np.ndarray, shear_N: np.ndarray,
                  band_fraction: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Energy enclosed by each force-displacement cycle (J) and its ``zeta_eq``.

    The loop is cut at the upward zero crossings of the drift; each cycle's
    ``E = \\oint V dx`` (trapezoidal) is the energy the specimen dissipated
    in it (hysteresis plus the hinges' viscous damping), ``zeta_eq = E / (4
    pi E_s)`` with ``E_s = V_a x_a / 2`` from the cycle's half ranges -- the
    opening of the Figure 7.8 loops.
    """
    x = np.asarray(drift_m, float)
    v = np.asarray(shear_N, float)
    b = _cycle_bounds(x, band_fraction * float(np.max(np.abs(x))))
    e, z = [], []
    for i0, i1 in zip(b[:-1], b[1:], strict=False):
        xs, vs = x[i0:i1 + 1], v[i0:i1 + 1]
        en = float(np.trapezoid(vs, xs))
        es = 0.5 * 0.5 * np.ptp(xs) * 0.5 * np.ptp(vs)
        e.append(en)
        z.append(en / (4 * math.pi * es) if es > 0 else 0.0)
    return np.asarray(e), np.asarray(z)


def cycles_above(x_m: np.ndarray, threshold_m: float = _CYCLE_THRESHOLD_M) -> tuple[int, int]:
    """(cycles, half-cycles) of ``x`` whose extreme exceeds ``threshold_m``.

    Half-cycles run between zero crossings; a cycle (upward crossing to
    upward crossing) counts when either half exceeds -- the "peaks above
    100 mm at the 20th storey" of section 7.5.2.
    """
    x = np.asarray(x_m, float)
    sign = np.signbit(x)
    cuts = np.flatnonzero(sign[1:] != sign[:-1]) + 1
    halves = [h for h in np.split(x, cuts) if h.size]
    big = [float(np.max(np.abs(h))) > threshold_m for h in halves]
    n_half = int(sum(big))
    up = _cycle_bounds(x, 1e-3 * float(np.max(np.abs(x))) if x.size else 0.0)
    edges = np.concatenate([[0], up, [x.size]])
    n_cyc = sum(1 for a, c in zip(edges[:-1], edges[1:], strict=False)
                if c > a and float(np.max(np.abs(x[a:c]))) > threshold_m)
    return int(n_cyc), n_half


def command_oscillation(t_s: np.ndarray, d_com: np.ndarray, d_des: np.ndarray,
                        main_step_s: float, f_low_hz: float = 2.0,
                        skip_s: float = 1.0) -> np.ndarray:
    """Command-oscillation index per channel (%), section 7.4.

    ``100 * rms(bandpass(d_com - d_des)) / rms(d_des)``, 4th-order
    Butterworth band ``[f_low_hz, 1 / (2 T)]`` (zero phase), after
    ``skip_s``.  A command purely shifted forward in time leaves the error
    at the response's frequencies (first mode 0.47 Hz, second 1.4 Hz); an
    extrapolation that oscillates around the desired signal puts it in the
    band up to the main-step Nyquist frequency.
    """
    from scipy.signal import butter, sosfiltfilt

    t = np.asarray(t_s, float)
    dt = float(t[1] - t[0])
    f_hi = min(0.5 / main_step_s, 0.45 / dt)
    if not f_hi > f_low_hz:
        raise ScenarioError("main_step_ms", 1e3 * main_step_s,
                            f"main-step Nyquist must exceed {f_low_hz} Hz")
    keep = t > skip_s
    e = (np.asarray(d_com) - np.asarray(d_des))[keep]
    if e.shape[0] < 100:
        return np.full(e.shape[1], np.nan)
    sos = butter(4, [f_low_hz, f_hi], "bandpass", fs=1.0 / dt, output="sos")
    eb = sosfiltfilt(sos, e, axis=0)
    den = np.sqrt(np.mean(np.asarray(d_des)[keep] ** 2, axis=0))
    return 100.0 * np.sqrt(np.mean(eb ** 2, axis=0)) / den


def run_case(case: ColumnCase | str, duration_s: float | None = None) -> ColumnResult:
    """Run one case (``duration_s``: shorten the 40 s record) and extract its results."""
    from vlab.analysis.metrics import rms_crit
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    if isinstance(case, str):
        if case not in CASES:
            raise ScenarioError("case", case, f"choose one of {sorted(CASES)}")
        case = CASES[case]
    sets = list(case.overrides)
    if duration_s is not None:
        if not duration_s > 1.5:
            raise ScenarioError("duration_s", duration_s, "must be > 1.5 s")
        sets.append(f"duration_s={duration_s}")
    sc = load_scenario("column-elcentro", sets)
    exp = build_experiment(sc)
    plant = exp.executive.plant
    rig = plant.rig
    plastic: list[tuple[float, float, float]] = []
    advance = plant.advance
    count = [0]

    def advance_and_sample() -> None:  # the rig's plastic state every few sub-steps
        advance()
        count[0] += 1
        if count[0] % _PLASTIC_EVERY == 0:
            plastic.append((rig.time_s, rig.read("storey1.plastic_rotation_rad"),
                            rig.read("storey2.plastic_rotation_rad")))

    plant.advance = advance_and_sample
    res = exp.executive.run(exp.duration_s)
    T = exp.clocks.main_step_s
    out = ColumnResult(case.key, case.label, res.status, res.abort_reason, res.abort_time_s,
                       res.sim_duration_s, 1e3 * T, res.wall_s)
    md = res.main_disp_m
    n_if = res.d_act.shape[1] if res.d_act.ndim == 2 else 0
    if md.shape[0] < 2 or n_if != 2 or res.time_s.size < 100 or not np.all(np.isfinite(md)):
        return out
    tmd = bool(sc.get("numerical.tmd", False))
    roof = md[:, 19]
    out.peak_mm = {f"floor{i + 1}": 1e3 * float(np.max(np.abs(md[:, i]))) for i in (0, 1, 10, 19)}
    if tmd:
        out.peak_mm["tmd"] = 1e3 * float(np.max(np.abs(md[:, -1])))
    out.cycles_above_100mm, out.halfcycles_above_100mm = cycles_above(roof)
    scale = float(sc.get("physical.force_scale", 4.0))
    drift, shear = storey_loops(res.d_act, res.force_N, scale)
    out.peak_force_kN = tuple(float(v) for v in 1e-3 * np.max(np.abs(res.force_N), 0) / scale)
    out.peak_shear_kN = tuple(float(v) for v in 1e-3 * np.max(np.abs(shear), 0))
    keep = res.time_s > 0.5
    out.rms_crit_pct = tuple(rms_crit(res.d_act[keep, j], res.d_des[keep, j]) for j in range(2))
    out.rms_error_mm = tuple(float(v) for v in
                             1e3 * np.sqrt(np.mean((res.d_act - res.d_des)[keep] ** 2, axis=0)))
    if res.delay_estimate_s.size:
        out.delay_final_ms = tuple(float(v) for v in 1e3 * res.delay_estimate_s[-1])
    fits = [storey_stiffness(drift[:, j], shear[:, j]) for j in range(2)]
    out.stiffness_N_mm = tuple(1e-3 * k for k, _ in fits)
    out.stiffness_r2 = tuple(r for _, r in fits)
    loops = [loop_energies(drift[:, j], shear[:, j]) for j in range(2)]
    out.loop_energy_max_J = tuple(float(e.max()) if e.size else 0.0 for e, _ in loops)
    out.loop_energy_total_J = tuple(float(e.sum()) for e, _ in loops)
    out.zeta_eq_max = tuple(float(z[np.argmax(e)]) if e.size else 0.0 for e, z in loops)
    ipk = np.argmax(np.abs(drift), axis=0)
    out.secant_at_peak_N_mm = tuple(1e-3 * float(shear[i, j] / drift[i, j])
                                    for j, i in enumerate(ipk))
    zc = [np.flatnonzero(np.signbit(drift[1:, j]) != np.signbit(drift[:-1, j])) for j in range(2)]
    out.shear_at_zero_drift_kN = tuple(1e-3 * float(np.max(np.abs(shear[c, j]))) if c.size
                                       else 0.0 for j, c in enumerate(zc))
    p = np.asarray(plastic) if plastic else np.zeros((0, 3))
    out.plastic_rotation_mrad = tuple(1e3 * float(p[:, j].max()) if p.size else 0.0
                                      for j in (1, 2))
    out.first_yield_s = tuple(float(p[np.argmax(p[:, j] > 0), 0])
                              if p.size and np.any(p[:, j] > 0) else float("nan")
                              for j in (1, 2))
    out.oscillation_pct = tuple(float(v) for v in
                                command_oscillation(res.time_s, res.d_com, res.d_des, T))
    dec = slice(None, None, 5)
    out.arrays = {"t_s": res.time_s[dec], "drift_m": drift[dec], "shear_N": shear[dec],
                  "main_t_s": res.main_time_s, "roof_m": roof,
                  "tmd_m": md[:, -1] if tmd else np.zeros(0)}
    return out


def run_study(keys: tuple[str, ...] | list[str] = STUDY, *, duration_s: float | None = None,
              scheduler: str = "processes", num_workers: int | None = None
              ) -> dict[str, ColumnResult]:
    """Run the cases ``keys`` on a Dask scheduler; returns ``{key: ColumnResult}``.

    Parameters
    ----------
    keys : sequence of str
        Keys of :data:`CASES` (default: the whole study).
    duration_s : float, optional
        Shorter runs than the 40 s record (tests).
    scheduler : str
        ``"processes"`` (default), ``"threads"`` or ``"synchronous"``, or a running scheduler's
        address (:class:`vlab.runs.sweep.Sweep`).
    num_workers : int, optional
        Worker count (default: the machine's cores).
    """
    from vlab.runs.sweep import map_cases

    for k in keys:
        if k not in CASES:
            raise ScenarioError("case", k, f"choose one of {sorted(CASES)}")
    out = map_cases(run_case, [CASES[k] for k in keys], duration_s, scheduler=scheduler,
                    workers=num_workers)
    return dict(zip(keys, out, strict=True))
