"""The RTHS benchmark's evaluation of a run: J1-J9, nominal and over perturbed plants.

Silva, Gomez, Dyke et al., "Benchmark control problem for real-time hybrid
simulation", Mechanical Systems and Signal Processing 142 (2020) 106617.  A run
of a scenario with ``plant = "benchmark"`` is scored with the benchmark's nine
criteria (:func:`vlab.analysis.benchmark_criteria.evaluate`) against the
reference, the whole frame under the same ground acceleration; then the same
scenario is run again on ``benchmark.perturbed_plants`` plants drawn from the
published uncertainty (``numerical.plant_draw = 1..N``, seeded), and the
criteria are tabled as ``nominal``, ``mean`` and ``worst`` (the largest value
of each criterion over the perturbed plants).  A perturbed run that aborts
(the 8900 N actuator limit, an interlock, divergence) has no criteria: it is
listed under ``aborted`` and makes ``worst`` ``null``.

The signals, all at the benchmark's 4096 Hz (vlab's sub-step): ``x_m`` the
measured interface displacement (``d_act``), ``x_t`` the numerical target the
actuator is asked to follow (``d_des``), ``num`` the numerical substructure's
floors (main-step results, linearly interpolated onto the sub-steps), ``ref``
:func:`~vlab.analysis.benchmark_criteria.reference_response`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from vlab.analysis.benchmark_criteria import CRITERIA, evaluate, reference_response
from vlab.core.errors import renamed
from vlab.hybrid.excitation import EXCITATIONS, GroundMotion

__all__ = ["benchmark_summary", "run_criteria"]


def _reference(sc, time_s: np.ndarray) -> np.ndarray:
    """The whole frame's floor displacements at ``time_s`` (from rest at t = 0)."""
    from vlab.numerical.benchmark_problem import benchmark_frame

    frame = benchmark_frame(int(sc.get("numerical.case")), whole=True)
    entry = EXCITATIONS.entry(sc.get("excitation.kind"))
    with renamed(prefix=EXCITATIONS.prefix):
        g = entry.factory(sc.params(entry.params, EXCITATIONS.prefix), float(sc.get("duration_s")))
    dt = float(time_s[1] - time_s[0])
    grid = np.concatenate([[0.0], time_s])
    if g is None:  # no excitation
        ag = np.zeros(grid.size)
    elif isinstance(g, GroundMotion):  # a record: g(t) sampled in one call, zero outside
        ag = np.interp(grid, g.time_s, g.accel_m_s2, left=0.0, right=0.0)
    else:
        ag = np.array([g(t) for t in grid])
    return reference_response(frame.M, frame.K_lin, frame.C, ag, dt)[1:]


def run_criteria(sc, result, reference: np.ndarray | None = None) -> dict[str, float] | None:
    """J1-J9 of one completed run.

    ``reference``: the reference response at the run's sub-steps when already
    computed (it depends on the building case and the excitation, not on the
    plant draw).  ``None`` for an aborted run, or for one whose reference does
    not move (no excitation: the criteria are normalised by the reference's motion).
    """
    if result.status != "completed":
        return None
    t = np.asarray(result.time_s, float)
    ref = _reference(sc, t) if reference is None or len(reference) != t.size else reference
    if not np.all(np.ptp(ref, axis=0) > 0):
        return None
    num = np.column_stack([np.interp(t, result.main_time_s, result.main_disp_m[:, j])
                           for j in range(result.main_disp_m.shape[1])])
    fs = 1.0 / float(t[1] - t[0])
    return evaluate(result.d_act[:, 0], result.d_des[:, 0], ref, num, fs_hz=fs)


def _stats(rows: list[dict[str, float]], aborted: bool) -> tuple[dict, dict | None]:
    if not rows:
        return {}, None
    mean = {k: float(np.mean([r[k] for r in rows])) for k in CRITERIA}
    worst = None if aborted else {k: float(np.max([r[k] for r in rows])) for k in CRITERIA}
    return mean, worst


def benchmark_summary(sc, result, *, build: Callable[[Any], Any],
                      progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """The ``"benchmark"`` entry of ``summary.json`` for a run of ``sc``.

    Parameters
    ----------
    sc : Scenario
        The run's scenario (its ``numerical.plant_draw`` is the nominal run's plant).
    result : RunResult
        The run.
    build : callable
        ``build(scenario) -> Experiment`` (the scenario layer's ``build_experiment``).
    progress : callable, optional
        ``progress(done, total)`` after each perturbed run.
    """
    from vlab.scenarios.loader import Scenario

    n = int(sc.get("benchmark.perturbed_plants"))
    ref = _reference(sc, np.asarray(result.time_s, float)) if result.status == "completed" \
        else None  # the same frame and ground motion for every plant draw
    nominal = run_criteria(sc, result, ref)
    rows, aborted = [], []
    # a completed nominal run with nothing to score (no excitation): the perturbed plants
    # see the same (absent) excitation, so they are not run
    draws = range(1, n + 1) if nominal is not None or result.status != "completed" else ()
    for k in draws:
        sk = Scenario(sc.name, {**sc.values, "numerical.plant_draw": k}, sc.source)
        exp = build(sk)
        res = exp.executive.run(exp.duration_s)
        j = run_criteria(sk, res, ref)
        if res.status != "completed":
            aborted.append({"plant_draw": k, "reason": res.abort_reason,
                            "time_s": float(res.abort_time_s)})
        elif j is not None:  # None: nothing to score (no excitation)
            rows.append({"plant_draw": k, **j})
        if progress is not None:
            progress(k, n)
    mean, worst = _stats(rows, bool(aborted))
    return {"case": int(sc.get("numerical.case")), "nominal": nominal,
            "nominal_status": result.status, "perturbed_plants": n, "mean": mean or None,
            "worst": worst, "perturbed": rows, "aborted": aborted,
            "units": {k: u for k, u in CRITERIA.items()}}
