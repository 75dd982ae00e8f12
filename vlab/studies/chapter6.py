"""The Chapter 6 studies: integration schemes on the 10- and 50-DOF chains, DOF scaling.

Three studies, each a list of :class:`~vlab.studies.actuator.Case` run on a
Dask scheduler (one process per core by default) by :func:`run_study`:

* ``"mdof10"`` -- section 6.6: each scheme at ``T = 5 ms`` on the MuJoCo rig
  ``dof10_physical`` (poly3, constant 5 ms delay), plus the same runs with the
  perfect transfer system (``plant = "ideal"``, no delay to compensate) that
  isolate the numerical part of every difference;
* ``"mdof50"`` -- section 6.8: Newmark explicit at 5-25 ms and Chang, OSM,
  alpha-OSM (alpha = -1/3) at 5 and 25 ms on the same rig, modified Darby
  estimator and Laguerre predictor (section 6.8.2);
* ``"dof-scaling"`` -- section 6.7, Table 6.4: CPU time of the sub-step and
  main-step tasks and extrapolated sub-steps for 2 ... 50 DOFs, measured in
  vlab (``tasks.cost_model = "measured"``, no physical substructure, as in the
  reference) beside the DSP cost model (``"dsp"``, run through the executive
  and evaluated directly).

:func:`loop_spectral_radius` is the linear hybrid loop of the mdof50 rig
(scheme, Eq. 6.1-6.3 sub-step command, physical mass): why the 25 ms runs trip.

Every hybrid run is compared with the *reference solution* of section 6.6:
the whole emulated system (numerical masses, physical mass and its two
springs, :attr:`~vlab.numerical.builders.EmulatedMDOF.whole`) integrated by
Newmark explicit at 1 ms, the sweep entering as the motion of the moving
support ``"base"`` (the excitation actuator at the physical end).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from typing import NamedTuple

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.studies.actuator import Case

__all__ = [
    "DOF_COUNTS",
    "MDOF10_SCHEMES",
    "MDOF50_COMPENSATION",
    "STUDIES",
    "Comparison",
    "DOFResult",
    "HybridResult",
    "LoopStability",
    "Reference",
    "compare",
    "loop_spectral_radius",
    "mode_shifts",
    "reference_for",
    "reference_from_base",
    "reference_solution",
    "run_dof_case",
    "run_hybrid_case",
    "run_study",
]

#: the six schemes of section 6.6 and the CDM (same family as Newmark explicit, Table 6.1)
MDOF10_SCHEMES: tuple[str, ...] = (
    "newmark-explicit", "cdm", "chang", "osm", "alpha-osm", "caam", "alpha-method",
)
#: section 6.7: the DOF counts of Table 6.4, then larger models where vlab's own costs
#: (Python overhead of ~100 us per main step up to 50 DOFs) grow with the DOFs
DOF_COUNTS: tuple[int, ...] = (2, 5, 10, 15, 20, 30, 40, 50, 100, 200, 400)
#: section 6.8.2: modified Darby delay update and Laguerre forward prediction on the rig
MDOF50_COMPENSATION: tuple[str, ...] = (
    "plant=mujoco", "rig.config=dof10_physical", 'rig.interface=["act2"]',
    "rig.excitation_actuator=act1", "compensation.predictor=laguerre",
    "compensation.estimator=modified-darby", "compensation.delay_ms=5.0",
)
_IDEAL = ("plant=ideal", "compensation.delay_ms=0.0")
_DOF_BASE = ("plant=none", "excitation.kind=none", "tasks.cost_model=measured")


def _mdof50_cases() -> list[Case]:
    out = [Case(f"newmark-explicit T={T:g} ms", "mdof50",
                (*MDOF50_COMPENSATION, "integrator=newmark-explicit", f"main_step_ms={T}"), T)
           for T in (5.0, 10.0, 15.0, 20.0, 25.0)]
    for s in ("chang", "osm", "alpha-osm"):
        extra = ("alpha=-0.3333333333333333",) if s == "alpha-osm" else ()
        out += [Case(f"{s} T={T:g} ms", "mdof50",
                     (*MDOF50_COMPENSATION, f"integrator={s}", f"main_step_ms={T}", *extra), T)
                for T in (5.0, 25.0)]
    return out


#: study name -> cases
STUDIES: dict[str, list[Case]] = {
    "mdof10": [Case(f"{s} mujoco", "mdof10", (f"integrator={s}",), 5.0) for s in MDOF10_SCHEMES]
    + [Case(f"{s} ideal", "mdof10", (f"integrator={s}", *_IDEAL), 5.0) for s in MDOF10_SCHEMES],
    "mdof50": _mdof50_cases(),
    "dof-scaling": [Case(f"{s} {n} DOF", "mdof10",
                         (*_DOF_BASE, f"integrator={s}", f"numerical.n_dof={n}"), n)
                    for s in MDOF10_SCHEMES if s != "cdm" for n in DOF_COUNTS],
}
#: full and quick (test-suite) experiment durations (s); the sweep spans 0-10 Hz either way
DURATIONS_S = {"mdof10": (40.0, 8.0), "mdof50": (40.0, 8.0), "dof-scaling": (1.0, 0.25)}


def _opt(overrides: tuple[str, ...], key: str) -> str | None:
    for item in reversed(overrides):
        k, _, v = item.partition("=")
        if k.strip() == key:
            return v.strip()
    return None


@dataclass
class HybridResult:
    """One hybrid run of the mdof10/mdof50 studies (SI units unless named).

    ``interface_m`` is the numerical interface DOF (mass ``n``, Figure 6.5) at
    the main steps ``main_time_s``.
    """

    label: str
    scheme: str
    plant: str
    main_step_ms: float
    duration_s: float
    overrides: tuple[str, ...]
    status: str
    abort_reason: str | None
    sim_duration_s: float
    main_time_s: np.ndarray
    interface_m: np.ndarray
    mean_crit: float
    rms_crit: float
    main_step_cpu_us: float
    sub_step_cpu_us: float
    extrapolated_substeps_max: int
    delay_final_ms: float
    wall_s: float
    base_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    base_m: np.ndarray = field(default_factory=lambda: np.zeros(0))  # excitation actuator


@dataclass
class DOFResult:
    """One DOF-scaling run (CPU times in us, measured in this process)."""

    label: str
    scheme: str
    n_dof: int
    status: str
    abort_reason: str | None
    main_cpu_us_median: float
    sub_cpu_us_mean: float
    turnaround_us_median: float
    extrapolated_median: float
    extrapolated_max: int
    dsp_run_status: str
    dsp_run_abort_reason: str | None
    dsp_run_extrapolated: int
    dsp_run_turnaround_us: float
    dsp_model: dict = field(default_factory=dict)  # sub_us, turnaround_us, extrapolated, overrun


class _BaseRecorder:
    """Plant proxy recording the excitation actuator's rod position every ``every`` sub-steps."""

    def __init__(self, plant, channel: str, every: int) -> None:
        self._plant = plant
        ch = next(c for c in plant.channels if c.name == channel)
        self._q = ch.qa
        self._every = every
        self._k = 0
        self.time_s: list[float] = []
        self.base_m: list[float] = []

    def __getattr__(self, name):
        return getattr(self._plant, name)

    def reset(self, d0=None) -> None:
        self._plant.reset(d0)
        self._k = 0
        self.time_s, self.base_m = [0.0], [float(self._plant.data.qpos[self._q])]

    def advance(self) -> None:
        self._plant.advance()
        self._k += 1
        if self._k % self._every == 0:
            self.time_s.append(float(self._plant.data.time))
            self.base_m.append(float(self._plant.data.qpos[self._q]))


def run_hybrid_case(case: Case, duration_s: float) -> HybridResult:
    """Run one mdof10/mdof50 case for ``duration_s`` and keep what the comparison needs.

    On the MuJoCo plant the excitation actuator's actual rod position is
    recorded at 1 ms: the input of :func:`reference_from_base`.
    """
    from vlab.analysis.metrics import mean_crit, rms_crit
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    sets = [*case.overrides, f"duration_s={duration_s}"]
    exp = build_experiment(load_scenario(case.scenario, sets))
    rec = None
    exc = exp.notes.get("rig", {}).get("excitation_actuator")
    if exp.plant_name == "mujoco" and exc is not None:
        every = max(int(round(1e-3 / exp.clocks.sub_step_s)), 1)
        rec = _BaseRecorder(exp.executive.plant, exc, every)
        exp.executive.plant = rec
    res = exp.executive.run(exp.duration_s)
    iface = exp.executive.model.interface_dofs[0]
    keep = res.time_s >= 1.0
    ok = res.d_des.size and np.count_nonzero(keep) > 10
    nan = float("nan")
    mc = mean_crit(res.d_act[keep, 0], res.d_des[keep, 0]) if ok else nan
    rc = rms_crit(res.d_act[keep, 0], res.d_des[keep, 0]) if ok else nan
    delay = res.delay_estimate_s
    return HybridResult(
        case.label, exp.integrator_name, exp.plant_name, exp.clocks.main_step_s * 1e3,
        duration_s, case.overrides, res.status, res.abort_reason, res.sim_duration_s,
        res.main_time_s.copy(), res.main_disp_m[:, iface].copy(), mc, rc,
        res.main_step_cpu_us, res.sub_step_cpu_us, res.extrapolated_substeps_max,
        float(1e3 * delay[-1, 0]) if delay.size else nan, res.wall_s,
        np.asarray(rec.time_s if rec else []), np.asarray(rec.base_m if rec else []),
    )


def run_dof_case(case: Case, duration_s: float) -> DOFResult:
    """One DOF-scaling case: measured task costs, then the DSP model in the executive and alone."""
    from vlab.hybrid.taskcost import make_task_cost
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    scheme = _opt(case.overrides, "integrator") or ""
    n = int(case.x)
    exp = build_experiment(load_scenario(case.scenario, [*case.overrides,
                                                         f"duration_s={duration_s}"]))
    res = exp.executive.run(exp.duration_s)
    main_us = res.main_cpu_us
    ex = res.extrapolated_per_main
    nan = float("nan")
    dsp_sets = [*case.overrides, "tasks.cost_model=dsp", "duration_s=0.05"]
    dsp_exp = build_experiment(load_scenario(case.scenario, dsp_sets))
    dres = dsp_exp.executive.run(dsp_exp.duration_s)
    tm = make_task_cost("dsp", sub_step_s=exp.clocks.sub_step_s,
                        main_step_s=exp.clocks.main_step_s).timing(scheme, n)
    model = {"sub_us": 1e6 * tm.sub_cpu_s, "overrun": tm.overrun,
             "turnaround_us": 1e6 * tm.turnaround_s if tm.overrun is None else nan,
             "extrapolated": tm.latency_substeps if tm.overrun is None else None}
    return DOFResult(
        case.label, scheme, n, res.status, res.abort_reason,
        float(np.median(main_us)) if main_us.size else nan, res.sub_step_cpu_us,
        float(np.median(res.turnaround_us)) if res.turnaround_us.size else nan,
        float(np.median(ex)) if ex.size else nan, res.extrapolated_substeps_max,
        dres.status, dres.abort_reason, dres.extrapolated_substeps_max,
        dres.turnaround_us_max, model,
    )


@dataclass(frozen=True)
class Reference:
    """Reference solution (section 6.6): interface DOF of the whole system, Newmark explicit."""

    time_s: np.ndarray
    interface_m: np.ndarray
    step_s: float
    modes_hz: np.ndarray  # linear natural frequencies of the whole emulated system


@cache
def reference_solution(scenario: str, duration_s: float, step_s: float = 1e-3,
                       overrides: tuple[str, ...] = ()) -> Reference:
    """The whole emulated system of ``scenario`` integrated by Newmark explicit at ``step_s``.

    The numerical masses, the physical mass and the two physical springs are
    one :class:`~vlab.numerical.model.StructuralModel`
    (:func:`vlab.numerical.builders.emulated_mdof`, ``whole``); the
    scenario's sine sweep moves its support ``"base"`` (Eq. 6.4 with
    ``F = k_base u_s + c_base v_s`` on the physical mass).  Section 6.6 uses
    1 ms, far inside the 24 ms (10 DOFs) and 12 ms (50 DOFs) limits.

    Parameters
    ----------
    scenario : str
        An ``emulated-mdof`` scenario with a physical-side sine sweep.
    duration_s : float
        Experiment duration (s); also the sweep's duration, as in the hybrid run.
    step_s : float
        Integration step (s).
    overrides : tuple of str
        ``--set`` overrides of the scenario (numerical and excitation keys).
    """
    from vlab.hybrid.excitation import SineSweep


    sc, em = _emulated(scenario, duration_s, overrides)
    sweep = SineSweep(float(sc.require("excitation.amplitude_mm")) * 1e-3,
                      float(sc.get("excitation.f_start_hz", 0.0)),
                      float(sc.require("excitation.f_end_hz")), duration_s)

    def motion(t: float) -> tuple[float, float]:
        s, v = sweep(t)
        return float(s[0]), float(v[0])

    return _integrate_whole(em, motion, duration_s, step_s)


def _emulated(scenario: str, duration_s: float, overrides: tuple[str, ...]):
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_numerical

    sc = load_scenario(scenario, [*overrides, f"duration_s={duration_s}"])
    _, em = build_numerical(sc)
    if em is None or sc.get("excitation.kind") != "sine-sweep":
        raise ScenarioError("numerical.model", sc.get("numerical.model"),
                            "the reference needs an emulated-mdof model under a sine sweep")
    return sc, em


def _integrate_whole(em, motion, duration_s: float, step_s: float) -> Reference:
    """Newmark explicit (Eq. 6.4) on the whole system, base moving as ``motion(t) -> (m, m/s)``."""
    from vlab.numerical.integrators import make_integrator
    from vlab.numerical.modal import modal_analysis

    whole = em.whole
    integ = make_integrator("newmark-explicit", whole, step_s)

    def force(t: float) -> np.ndarray:
        return whole.support_force("base", *motion(t))

    integ.start(F0=force(0.0))
    n = int(round(duration_s / step_s))
    out = np.zeros(n + 1)
    none = np.zeros(0)
    for k in range(n):
        integ.target(force((k + 1) * step_s))
        integ.complete(none)
        out[k + 1] = integ.d[em.interface_dof]
    modes = modal_analysis(whole).frequencies_Hz
    return Reference(np.arange(n + 1) * step_s, out, step_s, modes)


def reference_from_base(run: HybridResult, scenario: str, step_s: float = 1e-3) -> Reference:
    """Reference solution driven by the excitation actuator's *actual* motion in ``run``.

    The rig's excitation actuator lags its sweep command by about its own
    delay (~5 ms, 18 degrees at 10 Hz) and is not compensated; this
    reference takes the recorded rod position (velocity by central
    differences) as the base motion, so that the comparison measures the
    hybrid loop (scheme, interface actuator, compensation) and not the
    input actuator.
    """
    if run.base_m.size < 3:
        raise ScenarioError("plant", run.plant, "no recorded excitation-actuator motion")
    _, em = _emulated(scenario, run.duration_s, _model_keys(run.overrides))
    tb, xb = run.base_time_s, run.base_m
    vb = np.gradient(xb, tb)

    def motion(t: float) -> tuple[float, float]:
        return float(np.interp(t, tb, xb)), float(np.interp(t, tb, vb))

    return _integrate_whole(em, motion, min(run.duration_s, float(tb[-1])), step_s)


def _model_keys(overrides: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(o for o in overrides if o.startswith(("numerical.", "excitation.")))


def _spectrum(x: np.ndarray, dt: float, pad: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude spectrum, zero-padded ``pad`` times (for peak location)."""
    m = pad * x.size
    X = np.fft.rfft((x - x.mean()) * np.hanning(x.size), n=m)
    return np.fft.rfftfreq(m, dt), 2.0 * np.abs(X) / x.size


def _peak(f: np.ndarray, a: np.ndarray, f0: float, half: float) -> float:
    sel = np.flatnonzero(np.abs(f - f0) <= half)
    j = sel[np.argmax(a[sel])]
    if j in (sel[0], sel[-1]):  # at the window edge: no peak inside
        return float("nan")
    y0, y1, y2 = np.log(a[j - 1 : j + 2] + 1e-300)
    den = y0 - 2 * y1 + y2
    return float(f[j] + (0.5 * (y0 - y2) / den if den else 0.0) * (f[1] - f[0]))


def mode_shifts(t: np.ndarray, x: np.ndarray, x_ref: np.ndarray, modes_hz: np.ndarray,
                band_hz: tuple[float, float] = (1.5, 9.5)) -> dict[float, float]:
    """Relative shift ``(f - f_ref) / f_ref`` of each response peak near a linear mode.

    The period elongation (negative shift) or shrinkage (positive) of
    section 6.6 / Table 6.1, read off the interface-response spectra as in
    Figure 6.7: for every mode in ``band_hz`` the peak of the zero-padded
    Hann-windowed spectrum within half the distance to the neighbouring
    modes, located by a parabola through the log amplitudes.
    """
    dt = float(t[1] - t[0])
    f, a = _spectrum(x, dt)
    _, ar = _spectrum(x_ref, dt)
    inside = [m for m in modes_hz if band_hz[0] <= m <= band_hz[1]]
    out = {}
    for m in inside:
        gaps = np.abs(modes_hz - m)
        half = 0.45 * float(np.min(gaps[gaps > 0])) if np.any(gaps > 0) else 0.5
        fr, fh = _peak(f, ar, m, half), _peak(f, a, m, half)
        if math.isfinite(fr) and math.isfinite(fh):
            out[float(m)] = (fh - fr) / fr
    return out


@dataclass
class Comparison:
    """A hybrid run against the reference (percent unless named)."""

    rel_error_pct: float       # 100 RMS(x - x_ref) / RMS(x_ref) at the main steps run
    peak_error_pct: float      # 100 (max|x| - max|x_ref|) / max|x_ref|
    period_change_pct: float   # -100 mean relative mode shift: > 0 elongation, < 0 shrinkage
    shifts: dict               # mode Hz -> relative frequency shift
    band_ratio_5_10: float     # spectral energy 5-10 Hz of the run / of the reference
    peak_mm: float
    freq_hz: np.ndarray
    amp_mm: np.ndarray
    amp_ref_mm: np.ndarray


def compare(run: HybridResult, ref: Reference, band_hz: tuple[float, float] = (1.5, 9.5)
            ) -> Comparison:
    """Relative error, peak error, mode shifts and 5-10 Hz content of ``run`` against ``ref``.

    The reference is sampled at the run's main steps (multiples of its
    1 ms step).  Aborted runs are compared over the part that ran.
    """
    from vlab.analysis.metrics import amplitude_spectrum

    t = run.main_time_s
    x = run.interface_m
    xr = np.interp(t, ref.time_s, ref.interface_m)
    nan = float("nan")
    if t.size < 16 or not np.all(np.isfinite(x)):
        return Comparison(nan, nan, nan, {}, nan, nan, np.zeros(0), np.zeros(0), np.zeros(0))
    rms_r = float(np.sqrt(np.mean(xr**2)))
    rel = 100.0 * float(np.sqrt(np.mean((x - xr) ** 2))) / rms_r
    peak = 100.0 * (np.max(np.abs(x)) - np.max(np.abs(xr))) / np.max(np.abs(xr))
    shifts = mode_shifts(t, x, xr, ref.modes_hz, band_hz)
    change = -100.0 * float(np.mean(list(shifts.values()))) if shifts else nan
    f, a = amplitude_spectrum(t, x)
    _, ar = amplitude_spectrum(t, xr)
    band = (f >= 5.0) & (f <= 10.0)
    ratio = float(np.sum(a[band] ** 2) / np.sum(ar[band] ** 2)) if np.any(band) else nan
    return Comparison(rel, float(peak), change, shifts, ratio, 1e3 * float(np.max(np.abs(x))),
                      f, 1e3 * a, 1e3 * ar)


def run_study(name: str, *, quick: bool = False, scheduler: str = "processes",
              num_workers: int | None = None, cases: list[Case] | None = None,
              duration_s: float | None = None) -> list:
    """Run the cases of study ``name`` on a Dask scheduler.

    Parameters
    ----------
    name : str
        ``"mdof10"``, ``"mdof50"`` or ``"dof-scaling"`` (:data:`STUDIES`).
    quick : bool
        Short runs (:data:`DURATIONS_S`) for the test suite.
    scheduler : str
        ``"processes"`` (default), ``"threads"`` or ``"synchronous"``, or a running scheduler's
        address (:class:`vlab.runs.sweep.Sweep`).
    num_workers : int, optional
        Worker count (default: the machine's cores).
    cases : list of Case, optional
        A subset of the study's cases (default: all).
    duration_s : float, optional
        Experiment duration (s) instead of :data:`DURATIONS_S`.

    Returns
    -------
    list of HybridResult or DOFResult
        In the order of the cases.
    """
    from vlab.runs.sweep import map_cases

    if name not in STUDIES:
        raise ScenarioError("study", name, f"choose one of {sorted(STUDIES)}")
    duration = DURATIONS_S[name][1 if quick else 0] if duration_s is None else duration_s
    fn = run_dof_case if name == "dof-scaling" else run_hybrid_case
    return map_cases(fn, STUDIES[name] if cases is None else cases, duration,
                     scheduler=scheduler, workers=num_workers)


def reference_for(run: HybridResult, scenario: str) -> Reference:
    """The reference solution matching ``run`` (same scenario, numerical keys and duration)."""
    return reference_solution(scenario, run.duration_s, 1e-3, _model_keys(run.overrides))


class LoopStability(NamedTuple):
    """Principal eigenvalue of the linear hybrid loop (:func:`loop_spectral_radius`)."""

    rho: float            # spectral radius per main step (> 1: unstable)
    frequency_hz: float   # |arg(lambda)| / (2 pi T), below the 1/(2T) Nyquist limit
    eigenvalue: complex


def _taylor_map(generator: str, T: float, s0: float) -> np.ndarray:
    """(4, 4) map from the commands at ``-2T, -T, 0, T`` to ``[u, u', u'', u''']`` at ``s0``."""
    if generator == "linear":  # straight line between the last two points
        M = np.zeros((4, 4))
        M[0, 2], M[0, 3], M[1, 2], M[1, 3] = 1.0 - s0 / T, s0 / T, -1.0 / T, 1.0 / T
        return M
    a = np.linalg.inv(np.vander(np.array([-2.0, -1.0, 0.0, 1.0]) * T, 4, increasing=True))
    D = np.array([[math.perm(k, m) * s0 ** (k - m) if k >= m else 0.0 for k in range(4)]
                  for m in range(4)])  # m-th derivative of sum a_k s^k at s0
    return D @ a


def loop_spectral_radius(scheme: str, main_step_s: float, *, scenario: str = "mdof50",
                         overrides: tuple[str, ...] = (), generator: str = "cubic",
                         lag_s: float = 0.0, **params: float) -> LoopStability:
    """Spectral radius of the linear hybrid loop: scheme + sub-step generator + physical mass.

    The numerical substructure of ``scenario`` (linear, initial stiffness
    ``K0``) is integrated by ``scheme`` with the executive's main-step
    order (``target`` for ``n+1``, then ``complete`` with the force measured
    at ``t_{n+1}``).  Between main points the interface moves along the
    sub-step command -- ``"cubic"``: Eq. (6.1)-(6.3), the cubic through the
    four newest main-step commands on its last interval (the executive's
    ``continuity`` generator with every result in time); ``"linear"``: a
    straight line -- delayed by a pure ``lag_s`` (``0 <= lag_s < T``, an
    uncompensated actuator lag).  The physical substructure (the ideal
    plant's :class:`~vlab.transfer.plants.LinearPhysicalSubstructure`: mass,
    springs, dampers, supports held) is integrated exactly over each
    segment (matrix exponential with the polynomial input as states), so
    its inertia sees the whole interpolated trajectory, not only the main
    points.  ``K_phys``, ``C_phys`` given to the scheme are the direct
    interface spring and damper, as :func:`vlab.scenarios.build.build_experiment`.

    State: the scheme's own, the physical ``[x, x']`` and the last four
    commands; the matrix is built column by column (:mod:`vlab.numerical.stability`).

    Parameters
    ----------
    scheme : str
        Registered integrator (``chang``, ``osm``, ``alpha-osm``, ``newmark-explicit``...).
    main_step_s : float
        Main step ``T`` (s).
    scenario : str
        An ``emulated-mdof`` scenario (its numerical and physical keys).
    overrides : tuple of str
        ``--set`` overrides (e.g. ``physical.masses_kg``).
    generator : str
        ``"cubic"`` or ``"linear"``.
    lag_s : float
        Pure delay of the interface motion behind its command (s).
    **params
        Scheme parameters (``alpha``).
    """
    from scipy.linalg import expm

    from vlab.numerical.integrators import make_integrator
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_numerical, build_physical

    T = float(main_step_s)
    if generator not in ("cubic", "linear"):
        raise ScenarioError("generator", generator, "choose cubic or linear")
    if not 0.0 <= lag_s < T:
        raise ScenarioError("lag_s", lag_s, f"must be in [0, T = {T:g} s)")
    sc = load_scenario(scenario, [*overrides, "numerical.nonlinear=false"])
    model, em = build_numerical(sc)
    ph = build_physical(sc, em)
    nu, nx = ph.n_u, ph.n_x
    iu, ix = slice(0, nu), slice(nu, nu + nx)
    # z = [x, x', u, u', u'', u''']: physical states and the polynomial interface input
    A = np.zeros((2 * nx + 4 * nu,) * 2)
    Mi = np.diag(1.0 / ph.m_x)
    A[:nx, nx:2 * nx] = np.eye(nx)
    A[nx:2 * nx, :nx] = -Mi @ ph.K[ix, ix]
    A[nx:2 * nx, nx:2 * nx] = -Mi @ ph.C[ix, ix]
    A[nx:2 * nx, 2 * nx:2 * nx + nu] = -Mi @ ph.K[ix, iu]
    A[nx:2 * nx, 2 * nx + nu:2 * nx + 2 * nu] = -Mi @ ph.C[ix, iu]
    A[2 * nx:2 * nx + 3 * nu, 2 * nx + nu:] = np.eye(3 * nu)  # the input chain, cubic
    sc_f = ph.force_scale  # f_if of LinearPhysicalSubstructure, supports held
    F = -sc_f * np.hstack([ph.K[iu, ix], ph.C[iu, ix], ph.K[iu, iu], ph.C[iu, iu]])
    E1, E2 = expm(A * lag_s), expm(A * (T - lag_s))
    P_old = np.kron(_taylor_map(generator, T, T - lag_s), np.eye(nu))  # previous segment
    P_new = np.kron(_taylor_map(generator, T, 0.0), np.eye(nu))
    integ = make_integrator(scheme, model, T,
                            physical_stiffness_N_m=sc_f * ph.K[:nu, :nu],
                            physical_damping_N_s_m=ph.interface_damping(), **params)
    integ.start()
    iface = list(model.interface_dofs)
    ni = integ.state_vector().size
    N = ni + 2 * nx + 4 * nu
    amp = np.empty((N, N))
    for j in range(N):
        e = np.zeros(N)
        e[j] = 1.0
        integ.set_state_vector(e[:ni])
        z, c = e[ni:ni + 2 * nx], e[ni + 2 * nx:]  # commands n-3 .. n, stacked
        c_new = np.concatenate([c[nu:], integ.target(np.zeros(model.n_dof))[iface]])
        if lag_s > 0:  # the interface finishes the previous segment first
            z = (E1 @ np.concatenate([z, P_old @ c]))[:2 * nx]
        y = E2 @ np.concatenate([z, P_new @ c_new])
        f = F @ y[:2 * nx + 2 * nu]
        integ.complete(f, y[2 * nx:2 * nx + nu], y[2 * nx + nu:2 * nx + 2 * nu])
        amp[:, j] = np.concatenate([integ.state_vector(), y[:2 * nx], c_new])
    ev = np.linalg.eigvals(amp)
    lam = complex(ev[np.argmax(np.abs(ev))])
    return LoopStability(abs(lam), abs(math.atan2(lam.imag, lam.real)) / (2 * math.pi * T), lam)
