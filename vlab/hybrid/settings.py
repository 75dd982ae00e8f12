"""Settings and result of a hybrid run: compensation, safety, task timing, the run's records.

The value objects the executive (:mod:`vlab.hybrid.executive`) is built from
and returns: :class:`Compensation` (chapter 5), :class:`SafetyLimits`
(interlocks; the +/-75 mm stroke of section 3.1.1), :class:`TaskSettings`
(section 6.2 task timing) and :class:`RunResult` (the three signals of
section 5.1 with the interface force, per sub-step, and the main-step
displacements).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vlab.core.errors import ParameterError, ScenarioError
from vlab.hybrid.taskcost import COST_MODELS, DSPCost, TaskCost, make_task_cost
from vlab.transfer.actuator import STROKE_M

__all__ = ["Compensation", "RunResult", "SafetyLimits", "TaskSettings"]


@dataclass(frozen=True)
class Compensation:
    """Compensation settings (the ``[compensation]`` table, chapter 5).

    Attributes
    ----------
    predictor : str
        ``compensation.predictor``: ``none``, ``poly3`` (Eq. 5.1), ``lsq``,
        ``lpa`` (Eq. 5.3) or ``laguerre`` (Eq. 5.4-5.6).
    estimator : str
        ``compensation.estimator``: ``constant``, ``darby`` (Eq. 5.7),
        ``modified-darby`` (Eq. 5.8/5.9), ``zero-crossing``,
        ``pre-recorded`` (section 5.2.3) or ``mcsmd`` (the adaptive outer
        loop of section 5.2.4, which modifies the command every sub-step).
    delay_s : float
        Initial (or constant) delay estimate delta (s).
    amplitude_factor : float
        Initial (or constant) amplitude factor A; the command is divided by it.
    params : dict
        The whole ``[compensation]`` table (``delay_ms``, algorithm keys and
        limits, see ``docs/compensation.md``), handed to
        :func:`~vlab.compensation.make_predictor` and
        :func:`~vlab.compensation.make_estimator`.
    record : dict, optional
        ``time_s``, ``delay_s``, ``amplitude_factor`` arrays of the
        ``pre-recorded`` estimator (section 5.2.3.4), when the scenario's
        ``compensation.record`` names a run folder rather than an ``.npz``.
    """

    predictor: str = "poly3"
    estimator: str = "constant"
    delay_s: float = 0.0
    amplitude_factor: float = 1.0
    params: dict = field(default_factory=dict)
    record: dict | None = None

    def __post_init__(self) -> None:
        if not math.isfinite(self.delay_s) or self.delay_s < 0:
            raise ParameterError("delay_s", self.delay_s, "must be >= 0")
        if not math.isfinite(self.amplitude_factor) or self.amplitude_factor <= 0:
            raise ParameterError("amplitude_factor", self.amplitude_factor, "must be > 0")

    def table(self) -> dict:
        """The ``[compensation]`` table with ``delay_ms``/``amplitude_factor`` filled in."""
        out = {"delay_ms": self.delay_s * 1e3, "amplitude_factor": self.amplitude_factor}
        out.update(self.params)
        out.pop("predictor", None)
        out.pop("estimator", None)
        return out


@dataclass(frozen=True)
class SafetyLimits:
    """Interlocks and instability detection.

    Attributes
    ----------
    stroke_m : float
        Actuator stroke limit (m); the Oxford actuators have +/-75 mm (section 3.1).
    max_displacement_m : float
        Any numerical DOF beyond this is taken as divergence (m).
    check_stroke : bool
        Whether the plant has actuators whose stroke is checked.
    """

    stroke_m: float = STROKE_M
    max_displacement_m: float = 5.0
    check_stroke: bool = True

    def __post_init__(self) -> None:
        if not self.stroke_m > 0:
            raise ParameterError("stroke_m", self.stroke_m, "must be > 0")
        if not self.max_displacement_m > 0:
            raise ParameterError("max_displacement_m", self.max_displacement_m, "must be > 0")


@dataclass(frozen=True)
class TaskSettings:
    """Task-timing settings (section 6.2; ``tasks.*`` scenario keys).

    Attributes
    ----------
    cost_model : str
        ``tasks.cost_model``: ``none`` (alias ``zero``; every result in time),
        ``measured`` (this process's CPU times x ``cost_scale``) or ``dsp``
        (the reference's DSP, Tables 6.3/6.4).
    cost_scale : float
        ``tasks.cost_scale`` (> 0): multiplies both task costs.
    substep_extra_s : float or None
        ``tasks.substep_extra_us`` in s (``dsp`` only): extra CPU time of
        every sub-step task.
    generator : str
        ``tasks.generator``: ``continuity`` (Eq. 6.1-6.3) or ``decay``
        (section 6.2.5).
    decay_substeps : int or None
        ``tasks.decay_substeps`` (``decay`` only).
    """

    cost_model: str = "none"
    cost_scale: float = 1.0
    substep_extra_s: float | None = None
    generator: str = "continuity"
    decay_substeps: int | None = None

    def cost(self, sub_step_s: float, main_step_s: float) -> TaskCost:
        """The cost model for the clocks ``t``, ``T`` (s); ScenarioError naming a bad key."""
        kind = COST_MODELS[self.cost_model].name if self.cost_model in COST_MODELS else (
            self.cost_model)
        params: dict = {"scale": self.cost_scale, "sub_step_s": sub_step_s}
        params["main_step_s"] = main_step_s
        if self.substep_extra_s is not None:
            if kind in COST_MODELS and COST_MODELS[kind].factory is not DSPCost:
                raise ScenarioError(
                    "tasks.substep_extra_us",
                    self.substep_extra_s * 1e6,
                    f"only used with tasks.cost_model = 'dsp' (not {kind!r})",
                )
            params["substep_extra_s"] = self.substep_extra_s
        return make_task_cost(kind, **params)


@dataclass
class RunResult:
    """Everything a run produced, in SI units.

    Sub-step arrays have shape ``(n_sub, n_if)``; main-step arrays
    ``(n_main + 1, n_dof)`` start at t = 0.
    """

    time_s: np.ndarray
    d_des: np.ndarray
    d_com: np.ndarray
    d_act: np.ndarray
    force_N: np.ndarray
    main_time_s: np.ndarray
    main_disp_m: np.ndarray
    status: str = "completed"
    abort_reason: str | None = None
    abort_time_s: float | None = None
    wall_s: float = 0.0
    main_step_cpu_us: float = 0.0
    sub_step_cpu_us: float = 0.0
    extrapolated_substeps_max: int = 0
    extrapolated_per_main: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    turnaround_us: np.ndarray = field(default_factory=lambda: np.zeros(0))
    main_cpu_us: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cost_model: str = "none"
    generator: str | None = None
    delay_estimate_s: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    amplitude_estimate: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    gains: dict = field(default_factory=dict)  # name -> (n_sub, n_if) controller gains

    @property
    def extrapolated_substeps_mean(self) -> float:
        """Mean extrapolated sub-steps per completed main step."""
        e = self.extrapolated_per_main
        return float(e.mean()) if e.size else 0.0

    @property
    def turnaround_us_max(self) -> float:
        """Longest main-step turnaround of the run (us), 0 without main steps."""
        c = self.turnaround_us
        return float(c.max()) if c.size else 0.0

    @property
    def sim_duration_s(self) -> float:
        """Experiment time actually run (s)."""
        return float(self.time_s[-1]) if self.time_s.size else 0.0

    @property
    def stable(self) -> bool:
        """False when the run was aborted by an interlock or divergence."""
        return self.status == "completed"
