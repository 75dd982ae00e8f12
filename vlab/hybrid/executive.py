"""The hybrid executive: two clocks, two tasks, one loop (section 6.2 of the reference).

Every main step ``T`` the *numerical task* completes the integrator step with
the interface force measured at the end of the previous main step, computes
the next target and the compensated main-step command.  Every sub-step
``t`` the *control task* produces the command (Eq. 6.3 interpolation, or the
sub-step target of the feedback schemes, Eq. 6.17), the plant advances and
is measured, and the three signals of section 5.1 -- desired output
``d_des``, actuator command ``d_com``, actual output ``d_act`` -- are
recorded with the interface force.

Task timing (section 6.2.1, Figure 6.1): the main-step task's result is
available a turnaround ``c`` after the main step begins, given by the cost
model ``tasks.cost_model`` (:mod:`vlab.hybrid.taskcost`).  Its command and
``d_des`` are held back until sub-step ``L + 1``, ``L = ceil(c / t) - 1``;
sub-steps ``1..L`` are extrapolated by the sub-step generator
(``tasks.generator``, :mod:`vlab.hybrid.generator`), which takes over with
continuity (Eq. 6.1-6.3) or the decaying correction (section 6.2.5) when the
result arrives.  ``L = 0`` (cost model ``none``) is the single-tasking ideal.
The sub-step feedback schemes (``caam``, ``alpha-method``) compute their
command every sub-step and do not use the generator: their ``L`` is reported
and a task overrun aborts the run.

A test that has to stop (stroke limit, divergence, non-finite response) is a
result: the run ends ``aborted`` with the reason and time, like a real lab.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from vlab.compensation.predictors import make_predictor, poly3_extrapolate
from vlab.compensation.registry import make_estimator
from vlab.core.clocks import Clocks
from vlab.core.errors import ScenarioError, TestAborted
from vlab.hybrid.generator import make_generator
from vlab.hybrid.taskcost import COST_MODELS, DSPCost, MeasuredCost, TaskCost, make_task_cost
from vlab.numerical.integrators.base import RTSIntegrator

__all__ = ["Compensation", "HybridExecutive", "RunResult", "SafetyLimits", "TaskSettings"]

ExternalForce = Callable[[float], np.ndarray]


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
    """

    predictor: str = "poly3"
    estimator: str = "constant"
    delay_s: float = 0.0
    amplitude_factor: float = 1.0
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not math.isfinite(self.delay_s) or self.delay_s < 0:
            raise ScenarioError("compensation.delay_ms", self.delay_s * 1e3, "must be >= 0 ms")
        if not math.isfinite(self.amplitude_factor) or self.amplitude_factor <= 0:
            raise ScenarioError(
                "compensation.amplitude_factor", self.amplitude_factor, "must be > 0"
            )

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

    stroke_m: float = 0.075
    max_displacement_m: float = 5.0
    check_stroke: bool = True

    def __post_init__(self) -> None:
        if not self.stroke_m > 0:
            raise ScenarioError("safety.stroke_mm", self.stroke_m * 1e3, "must be > 0")
        if not self.max_displacement_m > 0:
            raise ScenarioError("safety.max_displacement_m", self.max_displacement_m, "must be > 0")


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
        kind = "none" if self.cost_model == "zero" else self.cost_model
        params: dict = {"scale": self.cost_scale, "sub_step_s": sub_step_s}
        params["main_step_s"] = main_step_s
        if self.substep_extra_s is not None:
            if COST_MODELS.get(kind) is not DSPCost and kind in COST_MODELS:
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


class HybridExecutive:
    """Run a hybrid test: integrator + compensation + sub-step generator + plant.

    Parameters
    ----------
    integrator : RTSIntegrator
        Numerical substructure integrator (already built for ``clocks``).
    plant : object
        Plant with ``reset``, ``command``, ``advance``, ``measure``.
    clocks : Clocks
        Main step and sub-step.
    external_force : callable, optional
        ``t -> F`` (N, full numerical vector): loading of the numerical
        substructure (ground motion, moving supports).  Default zero.
    compensation : Compensation
        Predictor and delay/amplitude settings.
    safety : SafetyLimits
        Interlocks.
    tasks : TaskSettings
        Task-cost model and sub-step generator (section 6.2).

    Attributes
    ----------
    cost : TaskCost
        The task-cost model built from ``tasks``.
    cpu_clock : callable
        ``() -> s``: the CPU clock the ``measured`` model reads
        (``time.thread_time``: other processes do not inflate it); replace it
        with a deterministic clock to rehearse fixed task times.
    """

    def __init__(
        self,
        integrator: RTSIntegrator,
        plant,
        clocks: Clocks,
        external_force: ExternalForce | None = None,
        compensation: Compensation | None = None,
        safety: SafetyLimits | None = None,
        tasks: TaskSettings | None = None,
    ) -> None:
        if abs(integrator.T - clocks.main_step_s) > 1e-12:
            raise ScenarioError(
                "main_step_ms", integrator.T * 1e3, "integrator built for another main step"
            )
        self.integ = integrator
        self.plant = plant
        self.clocks = clocks
        self.model = integrator.model
        n = self.model.n_dof
        self.external_force = external_force or (lambda t: np.zeros(n))
        self.comp = compensation or Compensation()
        self.safety = safety or SafetyLimits()
        self.tasks = tasks or TaskSettings()
        self.cost = self.tasks.cost(clocks.sub_step_s, clocks.main_step_s)
        self.cpu_clock: Callable[[], float] = time.thread_time
        # check tasks.generator / tasks.decay_substeps (and the scheme's DSP data) now
        make_generator(
            self.tasks.generator,
            clocks.main_step_s,
            clocks.sub_step_s,
            np.zeros(self.model.n_interface),
            decay_substeps=self.tasks.decay_substeps,
        )
        if isinstance(self.cost, DSPCost):
            self.cost.timing(integrator.name, n)
        # check the compensation names and parameters now (bad input before any run)
        n_if = self.model.n_interface
        make_predictor(self.comp.predictor, clocks.main_step_s, n_if, np.zeros(n_if),
                       params=self.comp.table(), sub_step_s=clocks.sub_step_s)
        make_estimator(self.comp.estimator, self.comp.table(), n_if, clocks.main_step_s)

    def run(self, duration_s: float, progress: Callable[[float], None] | None = None) -> RunResult:
        """Run for ``duration_s`` seconds of experiment time.

        Parameters
        ----------
        duration_s : float
            Experiment time (s), > 0.
        progress : callable, optional
            Called with the experiment time about every simulated second.
            It may read the partial histories in ``self.partial``.
        """
        if not math.isfinite(duration_s) or duration_s <= 0:
            raise ScenarioError("duration_s", duration_s, "must be > 0 s")
        T, t, p = self.clocks.main_step_s, self.clocks.sub_step_s, self.clocks.substeps_per_main
        N = self.clocks.main_steps_for(duration_s)
        if N < 1:
            raise ScenarioError(
                "duration_s", duration_s, f"shorter than one main step ({T * 1e3:g} ms)"
            )
        model, integ, plant = self.model, self.integ, self.plant
        iface = list(model.interface_dofs)
        n_if = len(iface)
        fb = integ.substep_feedback

        F0 = self.external_force(0.0)
        plant.reset(np.zeros(n_if))
        y = plant.measure()
        integ.start(F0=F0, f0_if=y.force_N)
        d_des0 = integ.d[iface]
        table = self.comp.table()
        pred = make_predictor(self.comp.predictor, T, n_if, d_des0, params=table, sub_step_s=t)
        est = make_estimator(self.comp.estimator, table, n_if, T, d0=d_des0)
        est_main, est_sub = est.rate == "main", est.rate == "sub"
        outer = est.modify if est.rate == "outer" else None  # MCSmd (section 5.2.4)
        gain_kr = np.zeros((N * p, n_if)) if outer is not None else None
        ts = self.tasks
        gen = make_generator(ts.generator, T, t, d_des0, decay_substeps=ts.decay_substeps)
        gen_des = make_generator(ts.generator, T, t, d_des0, decay_substeps=ts.decay_substeps)
        delay = np.broadcast_to(np.asarray(est.delay_s, float), (n_if,)).copy()
        amp = np.broadcast_to(np.asarray(est.amplitude_factor, float), (n_if,)).copy()
        d_des_now = d_des0.copy()  # desired output at the current main point
        # sub-step compensation for the feedback schemes (section 6.3.5): poly3 over
        # four sub-step values spaced by one main step, including the latest
        sub_hist = np.repeat(d_des0[None, :], 3 * p + 1, axis=0)
        # task timing (section 6.2.1): latency L and turnaround of every main step
        cost, scheme, n_dof = self.cost, integ.name, model.n_dof
        measured = isinstance(cost, MeasuredCost)
        # CPU time of this thread for the measured model; the cheaper wall clock
        # otherwise (then the times are only reported)
        clock = self.cpu_clock if measured else time.perf_counter
        tm = cost.timing(scheme, n_dof)  # constant for "none" and "dsp"
        L, turn_s = tm.latency_substeps, tm.turnaround_s

        n_sub = N * p
        rec = {k: np.zeros((n_sub, n_if))
               for k in ("d_des", "d_com", "d_act", "force", "delay", "amp")}
        time_s = np.zeros(n_sub)
        main_d = np.zeros((N + 1, model.n_dof))
        main_d[0] = integ.d
        extrap = np.zeros(N, dtype=int)
        turn_us = np.zeros(N)
        main_us = np.zeros(N)
        cpu_main = 0.0
        cpu_sub = 0.0
        s_prev = 0.0  # mean sub-step CPU time of the previous main step (s)
        status, reason, t_abort = "completed", None, None
        f_end = y.force_N
        d_prev_sub = y.disp_m
        y_last = y
        i = 0
        check_stroke, stroke = self.safety.check_stroke, self.safety.stroke_m
        # live view for progress(t), filled in place: sub-step rows [:round(t / t_sub)]
        self.partial = {"time_s": time_s, "main_disp_m": main_d, **rec}
        wall0 = time.perf_counter()
        next_progress = 1.0
        try:
            if tm.overrun is not None:
                raise TestAborted(tm.overrun, 0.0)
            for n in range(N):
                c0 = clock()
                if n > 0:
                    v_eff = (y_last.disp_m - d_prev_sub) / t  # Eq. (6.7)
                    integ.complete(f_end, y_last.disp_m, v_eff)
                    main_d[n] = integ.d
                    if (
                        not np.all(np.isfinite(integ.d))
                        or np.max(np.abs(integ.d)) > self.safety.max_displacement_m
                    ):
                        k = int(np.nanargmax(np.abs(np.nan_to_num(integ.d, nan=np.inf))))
                        raise TestAborted(
                            f"numerical response diverged: {model.dof_names[k]} displacement "
                            f"{integ.d[k]:.3g} m beyond {self.safety.max_displacement_m:g} m",
                            n * T,
                        )
                t_next = (n + 1) * T
                d_target = integ.target(self.external_force(t_next))
                d_des_next = d_target[iface]
                if est_main:  # performance estimate at the main point (section 5.2.3)
                    delay, amp = est.update(n * T, d_des_now, y_last.disp_m, d_des_next)
                d_des_now = d_des_next
                if not fb:  # the main-step result, handed over at sub-step L + 1
                    d_com_next = pred.command(d_des_next, delay, amp)
                w = clock() - c0
                cpu_main += w
                if measured:
                    tm = cost.timing(scheme, n_dof, w, s_prev)
                    if tm.overrun is not None:
                        raise TestAborted(tm.overrun, n * T)
                    L, turn_s = tm.latency_substeps, tm.turnaround_s
                main_us[n] = 1e6 * w
                turn_us[n] = 1e6 * turn_s
                extrap[n] = L
                f_prev = f_end
                cpu_step = 0.0
                for k in range(1, p + 1):
                    tk = n * T + k * t
                    c1 = clock()
                    if fb:
                        dk = integ.substep_target(k, f_prev)[iface]
                        sub_hist = np.roll(sub_hist, -1, axis=0)
                        sub_hist[-1] = dk
                        d_des_k = dk
                        if np.any(delay > 0):
                            c = poly3_extrapolate(sub_hist[::p], delay / T) / amp
                        else:
                            c = dk / amp
                    else:
                        if k == L + 1:  # the result arrives (sub-steps 1..L extrapolated)
                            gen.push(t_next, d_com_next)
                            gen_des.push(t_next, d_des_next)
                        c = pred.substep(gen.next(tk), delay, amp)
                        d_des_k = gen_des.next(tk)
                    if outer is not None:  # outer-loop controller on the measured output
                        c = outer(tk, c, y_last.disp_m)
                        gain_kr[i] = est.K_R
                    cpu_step += clock() - c1
                    d_prev_sub = y_last.disp_m
                    plant.command(c)
                    plant.advance()
                    y_last = plant.measure()
                    f_prev = y_last.force_N
                    time_s[i] = tk
                    rec["d_des"][i] = d_des_k
                    rec["d_com"][i] = c
                    rec["d_act"][i] = y_last.disp_m
                    rec["force"][i] = y_last.force_N
                    if est_sub:  # sub-step estimators (zero-crossing, pre-recorded)
                        delay, amp = est.update(tk, d_des_k, y_last.disp_m)
                    rec["delay"][i] = delay
                    rec["amp"][i] = amp
                    i += 1
                    # one reduction per check; NaN fails "<=" and is caught below
                    if check_stroke and not np.abs(y_last.disp_m).max() <= stroke:
                        d_abs = np.abs(y_last.disp_m)
                        if np.all(np.isfinite(d_abs)):
                            j = int(np.argmax(d_abs))
                            raise TestAborted(
                                f"actuator act{j + 1} stroke limit "
                                f"+/-{stroke * 1e3:g} mm reached",
                                tk,
                            )
                    if not math.isfinite(y_last.force_N.sum() + c.sum() + y_last.disp_m.sum()):
                        raise TestAborted("non-finite interface signal", tk)
                cpu_sub += cpu_step
                s_prev = cpu_step / p
                if not fb:  # what the generator actually extrapolated (= L)
                    extrap[n] = gen.late_substeps
                f_end = y_last.force_N
                if progress is not None and t_next >= next_progress:
                    progress(t_next)
                    next_progress += 1.0
            c0 = clock()
            v_eff = (y_last.disp_m - d_prev_sub) / t
            integ.complete(f_end, y_last.disp_m, v_eff)
            main_d[N] = integ.d
            cpu_main += clock() - c0
            n_done = N
        except TestAborted as exc:
            status, reason, t_abort = "aborted", exc.reason, exc.time_s
            n_done = max(int(math.floor(exc.time_s / T + 1e-9)), 0)
        except FloatingPointError as exc:  # pragma: no cover - defensive
            status, reason, t_abort = "aborted", f"numerical failure ({exc})", i * t
            n_done = i // p
        wall = time.perf_counter() - wall0
        n_main_done = max(n_done, 1)
        return RunResult(
            time_s=time_s[:i],
            d_des=rec["d_des"][:i],
            d_com=rec["d_com"][:i],
            d_act=rec["d_act"][:i],
            force_N=rec["force"][:i],
            main_time_s=np.arange(n_done + 1) * T,
            main_disp_m=main_d[: n_done + 1],
            status=status,
            abort_reason=reason,
            abort_time_s=t_abort,
            wall_s=wall,
            main_step_cpu_us=1e6 * cpu_main / n_main_done,
            sub_step_cpu_us=1e6 * cpu_sub / max(i, 1),
            extrapolated_substeps_max=int(extrap[:n_done].max()) if n_done else 0,
            extrapolated_per_main=extrap[:n_done],
            turnaround_us=turn_us[:n_done],
            main_cpu_us=main_us[:n_done],
            cost_model=cost.name,
            generator=None if fb else gen.strategy,
            delay_estimate_s=rec["delay"][:i],
            amplitude_estimate=rec["amp"][:i],
            gains=self._gains(gain_kr, i, n_if),
        )

    def _gains(self, gain_kr: np.ndarray | None, n: int, n_if: int) -> dict:
        """Controller gains per sub-step: the MCSmd ``K_R`` and the inner-loop P."""
        out = {}
        if gain_kr is not None:
            out["mcsmd_KR"] = gain_kr[:n]
        for name, per_actuator in self.plant.controller_gains().items():
            out[name] = np.broadcast_to(per_actuator, (n, n_if)).copy()
        return out
