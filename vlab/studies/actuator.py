"""The Chapter 4 actuator studies: the experiments of section 4.4 as scenario sets.

Each study is a list of :class:`Case` -- a scenario and its ``--set``
overrides -- run open loop on the MuJoCo plant and characterised by the
section 4.3 method (:func:`vlab.analysis.characterise.characterise`) after
the ramp to the mean position.  :func:`run_study` runs the cases on a Dask
scheduler (one process per core by default); :func:`calibration_rows`
turns the results into the seed-versus-vlab table of
``docs/actuator-calibration.md``.

``quick=True`` shortens every sweep (same frequency range, fewer seconds)
for the test suite; the trends survive, the absolute spreads do not.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vlab.core.errors import ScenarioError

__all__ = ["STUDIES", "Case", "CaseResult", "run_case", "run_study", "window_stats"]


@dataclass(frozen=True)
class Case:
    """One run of a study: ``scenario`` with ``overrides`` (``KEY=VALUE`` strings)."""

    label: str
    scenario: str
    overrides: tuple[str, ...] = ()
    x: float = 0.0  # the study's abscissa (gain, stiffness kN/mm, mean load %, ...)


@dataclass
class CaseResult:
    """Characterisation of one case (delays in ms)."""

    label: str
    x: float
    status: str
    delay_mean_ms: float
    delay_std_ms: float
    amplitude_factor_mean: float
    amplitude_factor_std: float
    zc_delay_mean_ms: float
    zc_delay_std_ms: float
    mean_load_N: float
    abort_reason: str | None = None
    peaks: dict = field(default_factory=dict)  # time_s, delay_s, amplitude_factor, frequency_hz


def _bare(amp, offset=0.0):
    return ("rig.config=spring_test", "rig.spring_N_mm=0", f"excitation.amplitude_mm={amp}",
            f"excitation.offset_mm={offset}")


#: study name -> cases (section 4.4 of the reference)
STUDIES: dict[str, list[Case]] = {
    # 4.4.3, Table 4.1 (and the 13 mm sweep of 4.4.2); bare actuator, 0-15 Hz
    "table-4.1": [
        Case("central, 5 mm", "actuator-bare", _bare(5.0)),
        Case("20 mm inwards, 5 mm", "actuator-bare", _bare(5.0, -20.0)),
        Case("40 mm outwards, 5 mm", "actuator-bare", _bare(5.0, 40.0)),
        Case("40 mm outwards, 1 mm", "actuator-bare", _bare(1.0, 40.0)),
        Case("central, 13 mm", "actuator-bare", _bare(13.0)),
    ],
    # 4.4.2, Figure 4.4: proportional gain on the bare actuator, 5 mm 0-15 Hz
    "p-gain": [Case(f"P = {p:g}", "actuator-bare", (f"controller.p_gain={p}",), p)
               for p in (8.0, 11.5, 16.0)],
    # 4.4.4, Figure 4.6: spring specimens, 3 mm 0-3 Hz
    "stiffness": [Case(f"{k:g} kN/mm", "actuator-stiffness", (f"rig.spring_N_mm={1e3 * k}",), k)
                  for k in (0.0, 0.25, 0.5, 1.0, 1.5, 2.0)],
    # 4.4.5, Figure 4.7: mean load on a 1 kN/mm spring, 1 mm 0-10 Hz; percent of 10 kN
    "mean-load": [Case(f"{pct:g} % of 10 kN", "actuator-stiffness",
                       ("rig.spring_N_mm=1000", "excitation.amplitude_mm=1.0",
                        "excitation.f_end_hz=10.0", f"excitation.offset_mm={pct / 10:g}"), pct)
                  for pct in (17.0, 40.0, 60.0, 76.0)],
    # 4.4.6, Table 4.2: soft/stiff springs, linear and stiffening, 20 mm 0-4 Hz
    "nonlinear": [
        Case(label, "actuator-stiffness",
             (f"rig.spring_N_mm={k}", f"rig.spring_hardening_N_m3={k3}",
              "excitation.amplitude_mm=20.0", "excitation.f_end_hz=4.0"), k)
        for label, k, k3 in (("linear soft spring", 68.0, 0.0),
                             ("non-linear soft spring", 68.0, 7.6e7),
                             ("linear stiff spring", 306.0, 0.0),
                             ("non-linear stiff spring", 306.0, 8.7e7))
    ],
    # 4.4.7, Table 4.3: SDOF specimens, 2 mm 0-15 Hz
    "sdof": [
        Case(f"{m:g} kg, {k:g} N/mm", "actuator-sdof",
             ("rig.config=sdof", f"rig.mass_kg={m}", f"rig.spring_N_mm={k}"), m)
        for m in (104.0, 84.0, 47.0) for k in (65.0, 44.0, 24.0)
    ] + [Case("bare actuator", "actuator-sdof", ("rig.config=spring_test", "rig.spring_N_mm=0"))],
    # 4.4.8, Figure 4.9: through the resonance of 47 kg / 65 N/mm (5.9 Hz)
    "resonance": [Case("47 kg, 65 N/mm", "actuator-sdof",
                       ("rig.config=sdof", "rig.mass_kg=47", "rig.spring_N_mm=65"), 5.9)],
    # 4.4.9, Figure 4.10: 6 mm 2 Hz triangle, second actuator held or sweeping 6 mm 0-8 Hz
    "opposition": [
        Case("second actuator stationary", "actuator-opposition", ()),
        Case("second actuator sweeping", "actuator-opposition",
             ("opposition.actuator=act2",), 1.0),
    ],
}


def run_case(case: Case, quick: bool = False) -> CaseResult:
    """Run one case open loop and characterise the first interface actuator."""
    from vlab.analysis.characterise import characterise
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    sets = list(case.overrides)
    if quick:
        sets.append(f"duration_s={_quick_duration(case)}")
    exp = build_experiment(load_scenario(case.scenario, sets))
    res = exp.executive.run(exp.duration_s)
    rig = exp.notes["rig"]
    start = rig["waveform_start_s"] + 0.1
    keep = res.time_s > start
    nan = float("nan")
    if res.status != "completed" or np.count_nonzero(keep) < 100:
        return CaseResult(case.label, case.x, res.status, nan, nan, nan, nan, nan, nan, nan,
                          res.abort_reason)
    t = res.time_s[keep]
    c = res.d_com[keep, 0]
    r = res.d_act[keep, 0]
    ch = characterise(t, c, r, centre=rig["centre_m"], lowpass_hz=200.0)
    p = ch.peaks
    peaks = {"time_s": np.asarray(p.response_time_s), "delay_s": np.asarray(p.delay_s),
             "amplitude_factor": np.asarray(p.amplitude_factor),
             "frequency_hz": np.asarray(p.frequency_hz)}
    return CaseResult(case.label, case.x, res.status, ch.delay_mean_ms, ch.delay_std_ms,
                      ch.amplitude_factor_mean, ch.amplitude_factor_std, ch.zc_delay_mean_ms,
                      ch.zc_delay_std_ms, float(np.mean(-res.force_N[keep, 0])), None, peaks)


def _quick_duration(case: Case) -> float:
    return {"actuator-bare": 6.0, "actuator-stiffness": 5.0, "actuator-sdof": 8.0,
            "actuator-opposition": 5.0}.get(case.scenario, 5.0)


def run_study(name: str, *, quick: bool = False, scheduler: str = "processes",
              num_workers: int | None = None) -> list[CaseResult]:
    """Run every case of study ``name`` on a Dask scheduler.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.
    quick : bool
        Shorter sweeps (test suite).
    scheduler : str
        Dask scheduler: ``"processes"`` (default), ``"threads"`` or
        ``"synchronous"``, or a running scheduler's
        address (:class:`vlab.runs.sweep.Sweep`).
    num_workers : int, optional
        Worker count (default: the machine's cores).
    """
    from vlab.runs.sweep import map_cases

    if name not in STUDIES:
        raise ScenarioError("study", name, f"choose one of {sorted(STUDIES)}")
    return map_cases(run_case, STUDIES[name], quick, scheduler=scheduler, workers=num_workers)


def window_stats(result: CaseResult, frequency_hz: float, half_band_hz: float = 0.5) -> dict:
    """Spread of the local-peak results while the sweep is within ``frequency_hz +/- half_band_hz``.

    Returns ``{"n_peaks", "delay_mean_ms", "delay_std_ms", "amplitude_factor_std"}``
    (NaN with fewer than three peaks): the "before / during / after the
    resonance" comparison of Figure 4.9.
    """
    f = result.peaks.get("frequency_hz", np.zeros(0))
    sel = np.abs(f - frequency_hz) <= half_band_hz
    n = int(np.count_nonzero(sel))
    if n < 3:
        nan = float("nan")
        return {"n_peaks": n, "delay_mean_ms": nan, "delay_std_ms": nan,
                "amplitude_factor_std": nan}
    d = result.peaks["delay_s"][sel]
    a = result.peaks["amplitude_factor"][sel]
    return {"n_peaks": n, "delay_mean_ms": float(1e3 * np.mean(d)),
            "delay_std_ms": float(1e3 * np.std(d)), "amplitude_factor_std": float(np.std(a))}
