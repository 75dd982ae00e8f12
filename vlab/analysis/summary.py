"""The ``summary.json`` of a run (contract in ``notes/contracts.md``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from vlab.analysis.metrics import mean_crit, rms_crit, zero_crossing_delays

__all__ = ["build_summary"]


def _num(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def build_summary(
    scenario: str,
    result: Any,
    *,
    integrator: str,
    plant: str,
    predictor: str,
    estimator: str,
    delay_s: float,
    amplitude_factor: float,
    main_step_s: float,
    sub_step_s: float,
    actuator_names: list[str],
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Summary dictionary of a :class:`~vlab.hybrid.executive.RunResult`.

    ``mean_crit``/``rms_crit`` follow Eq. (5.10) with the denominator from
    this run's desired output, and are ``None`` when the run aborted before
    1 s.  Values are SI unless the key names the unit.  ``tasks`` holds the
    contract's CPU times and extrapolation maximum plus the task timing of
    section 6.2 (``cost_model``, ``extrapolated_substeps_mean``,
    ``turnaround_us_max``, ``generator``; ``docs/task-timing.md``).
    """
    dur = result.sim_duration_s
    actuators: dict[str, Any] = {}
    early_abort = result.status != "completed" and dur < 1.0
    for j, name in enumerate(actuator_names):
        des = result.d_des[:, j] if result.d_des.size else np.zeros(0)
        act = result.d_act[:, j] if result.d_act.size else np.zeros(0)
        frc = result.force_N[:, j] if result.force_N.size else np.zeros(0)
        zc = zero_crossing_delays(result.time_s, des, act) if des.size > 2 else np.zeros(0)
        est_d = getattr(result, "delay_estimate_s", np.zeros((0, 0)))
        est_a = getattr(result, "amplitude_estimate", np.zeros((0, 0)))
        delay_final = float(est_d[-1, j]) if est_d.size else delay_s
        amp_final = float(est_a[-1, j]) if est_a.size else amplitude_factor
        actuators[name] = {
            "mean_crit": None if early_abort or not des.size else _num(mean_crit(act, des)),
            "rms_crit": None if early_abort or not des.size else _num(rms_crit(act, des)),
            "zc_delay_mean_ms": _num(1e3 * zc.mean()) if zc.size else None,
            "zc_delay_std_ms": _num(1e3 * zc.std()) if zc.size else None,
            "peak_force_N": _num(np.max(np.abs(frc))) if frc.size else 0.0,
            "peak_disp_m": _num(np.max(np.abs(act))) if act.size else 0.0,
            "delay_estimate_final_ms": _num(delay_final * 1e3),
            "amplitude_factor_final": _num(amp_final),
        }
    wall = max(result.wall_s, 1e-9)
    summary = {
        "scenario": scenario,
        "status": result.status,
        "abort_reason": None
        if result.abort_reason is None
        else f"{result.abort_reason} at t={result.abort_time_s:.2f} s",
        "abort_time_s": _num(result.abort_time_s),
        # an interrupted run says nothing about stability
        "stable": None if result.status == "interrupted" else bool(result.stable),
        "sim_duration_s": dur,
        "wall_s": result.wall_s,
        "realtime_factor": dur / wall,
        "integrator": integrator,
        "main_step_s": main_step_s,
        "sub_step_s": sub_step_s,
        "plant": plant,
        "compensation": {"predictor": predictor, "estimator": estimator},
        "actuators": actuators,
        "tasks": {
            "main_step_cpu_us": _num(result.main_step_cpu_us),
            "sub_step_cpu_us": _num(result.sub_step_cpu_us),
            "extrapolated_substeps_max": int(result.extrapolated_substeps_max),
            # section 6.2 task timing: cost model, late results, sub-step generator
            "cost_model": result.cost_model,
            "extrapolated_substeps_mean": _num(result.extrapolated_substeps_mean),
            "turnaround_us_max": _num(result.turnaround_us_max),
            "generator": result.generator,
        },
    }
    if extra:
        summary.update(extra)
    return summary
