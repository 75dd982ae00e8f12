"""Task timing as on real hardware: cost models of the two tasks (sections 6.2, 6.6, 6.7).

On the reference's dSpace board the control task runs every sub-step ``t``
with priority over the numerical task, which it interrupts; the numerical
task resumes afterwards (Figure 6.1).  A main-step result is therefore
available a *turnaround* ``c`` after the main step begins, ``c`` including
the sub-step tasks that pre-empted it; until then the sub-step generator
extrapolates (section 6.2.1).  Sub-step ``k`` (at ``k t`` after the main
step begins, ``k = 1..p``) can use the result when ``c <= k t``, so the
number of extrapolated sub-steps is::

    latency = ceil(c / t) - 1            (0: in time for the first sub-step)

With ``c`` the tabulated main-step time this reproduces every count of
Tables 6.4 and 6.7 (713 us -> 3, 1247 us -> 6, 1667 us -> 8); section 6.8
calls the tabulated times "turnaround times".

Pre-emption (Figure 6.1): a main-step task of CPU work ``W`` alone, with a
sub-step task of ``s`` at every tick (the tick that starts the main step
included), ends in sub-step period ``j = ceil(W / (t - s)) - 1`` at::

    c = j t + s + (W - j (t - s)) = W + (j + 1) s

Models (all subclasses of :class:`TaskCost`):

* :class:`ZeroCost` -- every task takes no time (single-tasking ideal).
* :class:`MeasuredCost` -- the CPU times measured in this process times a
  scale factor (rehearse a slower or faster machine).
* :class:`DSPCost` -- the reference's DSP, calibrated to Table 6.4
  (whose 10-DOF column is Table 6.3), see :func:`dsp_calibration`.

An *overrun* (section 6.7) is a sub-step task longer than the sub-step
(the control task cannot keep its rate: the reference's CAAM and
alpha-method from 20 DOFs) or a main-step turnaround longer than the main
step (the result is not ready even for its last sub-step, ``latency >= p``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from vlab.core.clocks import steps_per_period
from vlab.core.errors import ParameterError, ScenarioError
from vlab.core.params import param
from vlab.core.registry import Registry

__all__ = [
    "COST_MODELS",
    "CostParams",
    "DSPCostParams",
    "DSPCalibration",
    "DSPCost",
    "DSP_SUBSTEP_TOL_US",
    "DSP_TURNAROUND_TOL_US",
    "MeasuredCost",
    "SUBSTEP_FEEDBACK",
    "SUBSTEP_OVERRUN_NDOF",
    "TABLE_6_3",
    "TABLE_6_4",
    "TABLE_6_4_NDOF",
    "TABLE_6_7",
    "TABLE_MAIN_STEP_S",
    "TABLE_SUB_STEP_S",
    "TaskCost",
    "TaskTiming",
    "ZeroCost",
    "dsp_calibration",
    "latency_from_turnaround",
    "make_task_cost",
    "turnaround_s",
]

#: numbers of DOFs of the columns of Table 6.4 of the reference thesis
TABLE_6_4_NDOF: tuple[int, ...] = (2, 5, 10, 15, 20, 30, 40, 50)
#: Table 6.4 of the reference thesis (us; t = 0.2 ms, T = 5 ms, poly3 compensation):
#: scheme -> (sub-step task, main-step task, extrapolated sub-steps); ``None`` marks the
#: "N/A / task overrun" cells.  Its 10-DOF column is Table 6.3.  Keys are ``integrator`` names.
TABLE_6_4: dict[str, tuple[tuple, tuple, tuple]] = {
    "newmark-explicit": (
        (35, 36, 35, 37, 35, 36, 34, 35),
        (56, 64, 72, 94, 133, 316, 507, 713),
        (0, 0, 0, 0, 0, 1, 2, 3),
    ),
    "chang": (
        (34, 34, 36, 38, 37, 38, 38, 37),
        (57, 65, 83, 139, 283, 498, 867, 1247),
        (0, 0, 0, 0, 1, 2, 4, 6),
    ),
    "osm": (
        (40, 38, 38, 38, 37, 39, 39, 39),
        (61, 74, 99, 173, 328, 646, 1059, 1523),
        (0, 0, 0, 0, 1, 3, 5, 7),
    ),
    "alpha-osm": (
        (39, 41, 40, 39, 37, 39, 37, 36),
        (65, 77, 100, 183, 334, 659, 1066, 1518),
        (0, 0, 0, 0, 1, 3, 5, 7),
    ),
    "caam": (
        (66, 76, 91, 121, None, None, None, None),
        (79, 101, 146, 537, None, None, None, None),
        (0, 0, 0, 2, None, None, None, None),
    ),
    "alpha-method": (
        (69, 77, 96, 124, None, None, None, None),
        (83, 106, 160, 557, None, None, None, None),
        (0, 0, 0, 2, None, None, None, None),
    ),
}
#: Table 6.3 of the reference thesis (10-DOF tests of section 6.6, us): scheme ->
#: (sub-step task, main-step task).  The same numbers as Table 6.4's 10-DOF column,
#: through which they enter the calibration.
TABLE_6_3: dict[str, tuple[int, int]] = {
    "newmark-explicit": (35, 72),
    "chang": (36, 83),
    "osm": (38, 99),
    "alpha-osm": (40, 100),
    "caam": (91, 146),
    "alpha-method": (96, 160),
}
#: Table 6.7 of the reference thesis (50 DOFs, Laguerre predictor on the sub-step,
#: modified Darby): scheme -> (sub-step task us, main-step turnaround us, extrapolated).
#: Not used for calibration: a check of the pre-emption model (docs/task-timing.md).
TABLE_6_7: dict[str, tuple[int, int, int]] = {
    "newmark-explicit": (48, 771, 3),
    "chang": (46, 1333, 6),
    "osm": (49, 1667, 8),
    "alpha-osm": (49, 1687, 8),
}
#: clocks of the reference's DOF study (s), section 6.7
TABLE_SUB_STEP_S = 2e-4
TABLE_MAIN_STEP_S = 5e-3
#: schemes whose sub-step task carries the digital sub-step feedback (section 6.3.5)
SUBSTEP_FEEDBACK = frozenset({"caam", "alpha-method"})
#: section 6.7: "for a 20DOF numerical structure, the sub-step task would require more
#: than 0.2ms" (CAAM, alpha-method); calibrated as 201 us, the table's 1 us resolution
SUBSTEP_OVERRUN_NDOF = 20
#: stated accuracy of :class:`DSPCost` against every cell of Table 6.4 (us): turnarounds
#: to half the table's 1 us resolution; sub-step tasks of the explicit and OSM schemes,
#: modelled by their mean, to the table's scatter
DSP_TURNAROUND_TOL_US = 0.5
DSP_SUBSTEP_TOL_US = 3.0
_EPS = 1e-9


def turnaround_s(work_s: float, sub_cpu_s: float, sub_step_s: float) -> float:
    """Turnaround ``c = W + (j + 1) s`` of the pre-empted main-step task, Figure 6.1.

    Parameters
    ----------
    work_s : float
        CPU time ``W`` of the main-step task alone (s).
    sub_cpu_s : float
        CPU time ``s`` of one sub-step task (s).
    sub_step_s : float
        Sub-step ``t`` (s).

    Returns
    -------
    float
        Time from the start of the main step to the end of the main-step
        task (s); ``inf`` when the sub-step task leaves no time (overrun).
    """
    free = sub_step_s - sub_cpu_s
    if free <= 0.0:
        return math.inf
    if work_s <= 0.0:
        return max(sub_cpu_s, 0.0)
    j = max(math.ceil(work_s / free - _EPS) - 1, 0)  # sub-step period in which it ends
    return work_s + (j + 1) * sub_cpu_s


def latency_from_turnaround(turnaround: float, sub_step_s: float) -> int:
    """Extrapolated sub-steps ``ceil(c / t) - 1`` for a result ready ``c`` s after the step began.

    Raises
    ------
    ValueError
        For an infinite turnaround (sub-step task overrun).
    """
    if not math.isfinite(turnaround):
        raise ValueError("infinite turnaround: task overrun")
    return max(math.ceil(turnaround / sub_step_s - _EPS) - 1, 0)


@dataclass(frozen=True)
class TaskTiming:
    """Timing of one main step as the modelled hardware would run it.

    Attributes
    ----------
    sub_cpu_s : float
        CPU time of one sub-step task (s).
    main_work_s : float
        CPU time of the main-step task alone, without pre-emption (s).
    turnaround_s : float
        Main-step turnaround including pre-emption (s); ``inf`` on a
        sub-step overrun.
    latency_substeps : int
        Sub-steps the generator extrapolates before the result arrives
        (``p``, the whole main step, on an overrun).
    overrun : str or None
        Why the tasks cannot run in real time, or None.
    """

    sub_cpu_s: float
    main_work_s: float
    turnaround_s: float
    latency_substeps: int
    overrun: str | None = None


@dataclass(frozen=True)
class CostParams:
    """Parameters of every cost model (``tasks.*``, section 6.2.1)."""

    cost_scale: float = param(1.0, lo=0.0, lo_open=True,
                              doc="multiplies both task costs (rehearse a slower machine)")


@dataclass(frozen=True)
class DSPCostParams(CostParams):
    """Parameters of the ``dsp`` cost model (Tables 6.3/6.4)."""

    substep_extra_us: float = param(0.0, unit="us", lo=0.0,
                                    doc="extra CPU time of every sub-step task")


def _positive(key: str, value: object, shown_scale: float = 1.0) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(key, value, "must be a number > 0")
    if not math.isfinite(value) or value <= 0:
        raise ScenarioError(key, value * shown_scale, "must be a finite number > 0")
    return float(value)


class TaskCost:
    """Base of the cost models: turnaround, latency and overrun of a main step.

    Parameters
    ----------
    scale : float
        ``tasks.cost_scale``: multiplies both task costs (> 0).
    sub_step_s, main_step_s : float
        The clocks ``t`` and ``T`` (s); ``T`` a whole multiple of ``t``.
    """

    name = "abstract"

    def __init__(
        self,
        scale: float = CostParams.cost_scale,
        *,
        sub_step_s: float = TABLE_SUB_STEP_S,
        main_step_s: float = TABLE_MAIN_STEP_S,
    ) -> None:
        self.scale = _positive("tasks.cost_scale", scale)
        self.sub_step_s = _positive("sub_step_ms", sub_step_s, 1e3)
        self.main_step_s = _positive("main_step_ms", main_step_s, 1e3)
        try:
            p = steps_per_period(main_step_s, sub_step_s, key="main_step_ms",
                                 value=main_step_s * 1e3,
                                 reason="must be a whole multiple of the sub-step")
        except ParameterError as exc:  # a TOML key already: shown as ScenarioError
            raise ScenarioError(exc.key, exc.value, exc.reason) from None
        self.substeps_per_main = p

    def main_work_s(self, scheme: str, n_dof: int, measured_cpu_s: float) -> float:
        """CPU time of the main-step task alone (s), before ``scale``."""
        raise NotImplementedError

    def substep_cpu_s(self, scheme: str, n_dof: int, measured_sub_cpu_s: float) -> float:
        """CPU time of one sub-step task (s), before ``scale``."""
        raise NotImplementedError

    def timing(
        self, scheme: str, n_dof: int, measured_cpu_s: float = 0.0, measured_sub_cpu_s: float = 0.0
    ) -> TaskTiming:
        """Timing of one main step (module notes: turnaround, latency, overrun).

        Parameters
        ----------
        scheme : str
            ``integrator`` name.
        n_dof : int
            Number of DOFs of the numerical substructure.
        measured_cpu_s, measured_sub_cpu_s : float
            CPU times measured in this process (s) for the main-step task and
            one sub-step task (used by :class:`MeasuredCost` only).

        Returns
        -------
        TaskTiming
        """
        t, p = self.sub_step_s, self.substeps_per_main
        s = self.scale * self.substep_cpu_s(scheme, n_dof, measured_sub_cpu_s)
        w = self.scale * self.main_work_s(scheme, n_dof, measured_cpu_s)
        c = turnaround_s(w, s, t)
        where = f"{scheme} with {n_dof} DOFs"
        if not math.isfinite(c):
            why = f"sub-step task overrun: {where} needs {s * 1e6:.0f} us per {t * 1e6:.0f} us"
            return TaskTiming(s, w, c, p, why)
        k = latency_from_turnaround(c, t)
        if k >= p:
            why = (
                f"main-step task overrun: {where} needs {c * 1e6:.0f} us, "
                f"longer than the main step of {self.main_step_s * 1e6:.0f} us"
            )
            return TaskTiming(s, w, c, p, why)
        return TaskTiming(s, w, c, k, None)


class ZeroCost(TaskCost):
    """Tasks take no time: every result is in time for the first sub-step (latency 0)."""

    name = "none"

    def main_work_s(self, scheme: str, n_dof: int, measured_cpu_s: float) -> float:
        """Zero (s)."""
        return 0.0

    def substep_cpu_s(self, scheme: str, n_dof: int, measured_sub_cpu_s: float) -> float:
        """Zero (s)."""
        return 0.0


class MeasuredCost(TaskCost):
    """Measured CPU time of the tasks in this process times ``scale``.

    ``scale = 10`` rehearses a machine ten times slower than this one.  The
    turnaround is that of Figure 6.1 built from ``scale * measured_cpu_s``
    pre-empted by ``scale * measured_sub_cpu_s`` every sub-step.
    """

    name = "measured"

    def main_work_s(self, scheme: str, n_dof: int, measured_cpu_s: float) -> float:
        """``measured_cpu_s`` (s)."""
        return max(float(measured_cpu_s), 0.0)

    def substep_cpu_s(self, scheme: str, n_dof: int, measured_sub_cpu_s: float) -> float:
        """``measured_sub_cpu_s`` (s)."""
        return max(float(measured_sub_cpu_s), 0.0)


@dataclass(frozen=True)
class DSPCalibration:
    """Cost of one scheme on the reference's DSP versus the number of DOFs (us).

    Attributes
    ----------
    scheme : str
        ``integrator`` name.
    ndof : tuple of int
        Calibration abscissae (DOFs).
    sub_us : tuple of float
        Sub-step task CPU time at ``ndof`` (us).
    work_us : tuple of float
        Main-step work without pre-emption ``W = c - (floor(c/t) + 1) s`` at
        ``ndof`` (us), ``c`` the tabulated turnaround.
    calibrated : bool
        False for ``cdm`` (not in the tables; Newmark explicit's costs).
    """

    scheme: str
    ndof: tuple[int, ...]
    sub_us: tuple[float, ...]
    work_us: tuple[float, ...]
    calibrated: bool = True

    def sub_at(self, n: float) -> float:
        """Sub-step task CPU time (us) at ``n`` DOFs (piecewise linear, linear beyond)."""
        return float(_spline(self.ndof, self.sub_us)(n))

    def work_at(self, n: float) -> float:
        """Main-step work (us) at ``n`` DOFs (piecewise linear, linear beyond)."""
        return float(_spline(self.ndof, self.work_us)(n))


@cache
def _spline(x: tuple, y: tuple):
    from scipy.interpolate import make_interp_spline  # not at import (vlab run start-up)

    return make_interp_spline(np.asarray(x, float), np.asarray(y, float), k=1)


def dsp_calibration(scheme: str) -> DSPCalibration:
    """Cost-versus-DOF laws of ``scheme`` on the reference's DSP, from Table 6.4.

    * Sub-step task: the explicit and OSM schemes only interpolate the
      command at the sub-step (Eq. 6.3) and "always require around 40 us
      regardless of the number of degrees of freedom" (section 6.7): their
      mean over the table (within 3 us of every cell).  The sub-step-feedback
      schemes (Eq. 6.17, a matrix-vector product every sub-step): the
      tabulated values, plus 201 us at :data:`SUBSTEP_OVERRUN_NDOF` from the
      text (the table reads "N/A, task overrun").
    * Main-step work ``W = c - (floor(c/t) + 1) s``: the tabulated turnaround
      less the pre-empting sub-step tasks; pre-emption of ``W`` then gives
      back every tabulated turnaround exactly.
    * Between the calibration DOFs the costs are linear in ``n``; beyond them
      they continue the nearest segment.  A smooth law (cubic, coefficients
      >= 0) misses Table 6.3 by up to 23 %: the table has a knee between 20
      and 30 DOFs that no low-order polynomial follows.
    * ``cdm`` (not in the tables): Newmark explicit's costs; an explicit
      scheme of the same structure (one pre-factored solve and the
      restoring-force product per step, Eq. 2.4 vs. Eq. 6.4).

    Parameters
    ----------
    scheme : str
        ``integrator`` name.

    Returns
    -------
    DSPCalibration

    Raises
    ------
    ScenarioError
        ``"integrator"`` for a scheme without a DSP cost model.
    """
    if not isinstance(scheme, str) or (scheme not in TABLE_6_4 and scheme != "cdm"):
        raise ScenarioError(
            "integrator", scheme, f"no DSP cost model; known: cdm, {', '.join(TABLE_6_4)}"
        )
    return _calibrate(scheme)


@cache
def _calibrate(scheme: str) -> DSPCalibration:
    if scheme == "cdm":
        ne = _calibrate("newmark-explicit")
        return DSPCalibration("cdm", ne.ndof, ne.sub_us, ne.work_us, calibrated=False)
    subs, mains, _ = TABLE_6_4[scheme]
    keep = [i for i, v in enumerate(mains) if v is not None]
    n = [TABLE_6_4_NDOF[i] for i in keep]
    c = np.array([mains[i] for i in keep], float)
    t_us = TABLE_SUB_STEP_S * 1e6
    if scheme in SUBSTEP_FEEDBACK:
        s = np.array([subs[i] for i in keep], float)
        sub_n, sub_us = [*n, SUBSTEP_OVERRUN_NDOF], [*s, t_us + 1.0]
    else:
        s = np.full(len(keep), np.mean([subs[i] for i in keep]))
        sub_n, sub_us = n, list(s)
    work = c - (np.floor(c / t_us) + 1.0) * s
    # one abscissa set for both laws: the work is extended at the text's extra point
    if len(sub_n) > len(n):
        work = np.append(work, float(_spline(tuple(n), tuple(work))(sub_n[-1])))
    return DSPCalibration(
        scheme, tuple(sub_n), tuple(map(float, sub_us)), tuple(map(float, work))
    )


class DSPCost(TaskCost):
    """The reference's dSpace DSP (section 3.1.3), calibrated to Tables 6.3/6.4.

    Parameters
    ----------
    scale : float
        Multiplies both task costs (> 0); 0.5 is a board twice as fast.
    substep_extra_s : float
        ``tasks.substep_extra_us`` (s here, >= 0): extra CPU time of every
        sub-step task, e.g. a sub-step predictor (Table 6.7's Laguerre runs
        add 9-13 us over Table 6.4).
    sub_step_s, main_step_s : float
        The clocks ``t`` and ``T`` (s).

    Notes
    -----
    Uses :func:`dsp_calibration`; the measured CPU times given to
    :meth:`timing` are ignored.  ``n_dof`` is the number of DOFs of the
    numerical substructure, as in Table 6.4.
    """

    name = "dsp"

    def __init__(
        self,
        scale: float = CostParams.cost_scale,
        *,
        substep_extra_s: float = DSPCostParams.substep_extra_us * 1e-6,
        sub_step_s: float = TABLE_SUB_STEP_S,
        main_step_s: float = TABLE_MAIN_STEP_S,
    ) -> None:
        super().__init__(scale, sub_step_s=sub_step_s, main_step_s=main_step_s)
        x = substep_extra_s
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise ScenarioError("tasks.substep_extra_us", x, "must be a number >= 0 us")
        if not math.isfinite(x) or x < 0:
            raise ScenarioError("tasks.substep_extra_us", x * 1e6, "must be a number >= 0 us")
        self.substep_extra_s = float(x)

    @staticmethod
    def _n(n_dof: int) -> int:
        if isinstance(n_dof, bool) or not isinstance(n_dof, (int, np.integer)) or n_dof < 1:
            raise ScenarioError("n_dof", n_dof, "must be a whole number >= 1")
        return int(n_dof)

    def main_work_s(self, scheme: str, n_dof: int, measured_cpu_s: float) -> float:
        """Main-step work on the DSP (s), :meth:`DSPCalibration.work_at`."""
        return 1e-6 * dsp_calibration(scheme).work_at(self._n(n_dof))

    def substep_cpu_s(self, scheme: str, n_dof: int, measured_sub_cpu_s: float) -> float:
        """Sub-step task on the DSP (s), :meth:`DSPCalibration.sub_at` plus the extra."""
        return 1e-6 * dsp_calibration(scheme).sub_at(self._n(n_dof)) + self.substep_extra_s


#: ``tasks.cost_model`` name -> entry (the factory is the cost-model class)
COST_MODELS = Registry("cost model", key="tasks.cost_model", prefix="tasks.")
COST_MODELS.register("none", ZeroCost, params=CostParams, aliases=("zero",),
                     doc="tasks take no time: every result in time (latency 0)")
COST_MODELS.register("measured", MeasuredCost, params=CostParams,
                     doc="this process's CPU times x tasks.cost_scale, Figure 6.1")
COST_MODELS.register("dsp", DSPCost, params=DSPCostParams,
                     doc="the reference's DSP, Tables 6.3/6.4")
_PARAM_KEYS = {
    "scale": "tasks.cost_scale",
    "substep_extra_s": "tasks.substep_extra_us",
    "sub_step_s": "sub_step_ms",
    "main_step_s": "main_step_ms",
}


def make_task_cost(kind: str, **params: object) -> TaskCost:
    """Build the task-cost model ``tasks.cost_model = kind``.

    Parameters
    ----------
    kind : str
        ``"none"``, ``"measured"`` or ``"dsp"``.
    **params
        ``scale`` (``tasks.cost_scale``), ``substep_extra_s`` (dsp only,
        ``tasks.substep_extra_us``), ``sub_step_s`` and ``main_step_s``.

    Returns
    -------
    TaskCost

    Raises
    ------
    ScenarioError
        ``"tasks.cost_model"`` for an unknown kind, the key of a bad value
        (``"tasks.cost_scale"``, ...), ``"tasks.<name>"`` for a parameter
        the model does not take.
    """
    if kind not in COST_MODELS:
        raise ScenarioError(
            "tasks.cost_model", kind, f"unknown cost model; choose one of {', '.join(COST_MODELS)}"
        )
    entry = COST_MODELS[kind]
    extra = entry.params is not None and issubclass(entry.params, DSPCostParams)
    for key, value in params.items():
        if key not in _PARAM_KEYS or (key == "substep_extra_s" and not extra):
            name = _PARAM_KEYS.get(key, f"tasks.{key}")
            raise ScenarioError(name, value, f"not a parameter of cost model {entry.name!r}")
    return entry.factory(**params)
