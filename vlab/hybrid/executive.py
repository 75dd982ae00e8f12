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
from dataclasses import dataclass
from typing import Any

import numpy as np

from vlab.compensation.predictors import make_predictor, poly3_extrapolate
from vlab.compensation.registry import OUTER_LOOPS, make_estimator, make_outer_loop
from vlab.core.clocks import Clocks
from vlab.core.errors import ScenarioError, TestAborted
from vlab.core.protocols import Estimator, Integrator, OuterLoop, Plant, Predictor
from vlab.core.types import InterfaceState
from vlab.hybrid.generator import SubstepGenerator, make_generator
from vlab.hybrid.settings import Compensation, RunResult, SafetyLimits, TaskSettings
from vlab.hybrid.taskcost import DSPCost, MeasuredCost

__all__ = ["Compensation", "HybridExecutive", "RunResult", "SafetyLimits", "TaskSettings"]

ExternalForce = Callable[[float], np.ndarray]


class HybridExecutive:
    """Run a hybrid test: integrator + compensation + sub-step generator + plant.

    Parameters
    ----------
    integrator : Integrator
        Numerical substructure integrator (already built for ``clocks``).
    plant : Plant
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
        integrator: Integrator,
        plant: Plant,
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
        self._check_stroke, self._stroke_m = self.safety.check_stroke, self.safety.stroke_m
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
        self._compensators(np.zeros(self.model.n_interface))

    def _compensators(self, d0: np.ndarray) -> tuple[Predictor, Estimator | OuterLoop,
                                                      OuterLoop | None]:
        """Predictor, estimate source and outer loop (``None`` unless ``compensation.estimator``
        names one, MCSmd: it then gives the delay and amplitude factor too), at ``d0`` (m)."""
        T, t, n_if = self.clocks.main_step_s, self.clocks.sub_step_s, self.model.n_interface
        table = self.comp.table()
        pred = make_predictor(self.comp.predictor, T, n_if, d0, params=table, sub_step_s=t)
        if self.comp.estimator in OUTER_LOOPS:  # section 5.2.4
            if n_if == 0:
                raise ScenarioError("compensation.estimator", self.comp.estimator,
                                    "an outer loop needs interface actuators, and this test "
                                    "has none (plant = 'none')")
            outer = make_outer_loop(self.comp.estimator, table, n_if, T, d0=d0)
            return pred, outer, outer
        return pred, make_estimator(self.comp.estimator, table, n_if, T, d0=d0,
                                    record=self.comp.record), None

    def run(self, duration_s: float, progress: Callable[[float], None] | None = None) -> RunResult:
        """Run for ``duration_s`` seconds of experiment time: the two-rate loop of section 6.2.

        Every main step: the main-step task (:meth:`_main_step_task`), then the
        ``p`` sub-step tasks (:meth:`_substep_task`).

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
        T, p = self.clocks.main_step_s, self.clocks.substeps_per_main
        N = self.clocks.main_steps_for(duration_s)
        if N < 1:
            raise ScenarioError(
                "duration_s", duration_s, f"shorter than one main step ({T * 1e3:g} ms)"
            )
        st = self._set_up(N)
        substep = self._substep_task
        wall0 = time.perf_counter()
        next_progress = 1.0
        try:
            if st.timing.overrun is not None:
                raise TestAborted(st.timing.overrun, 0.0)
            for n in range(N):
                self._main_step_task(st, n)
                st.cpu_step = 0.0
                if st.batch:
                    self._substeps_batched(st, n)
                else:
                    for k in range(1, p + 1):
                        substep(st, n, k)
                self._end_main_step(st)
                if progress is not None and (n + 1) * T >= next_progress:
                    progress((n + 1) * T)
                    next_progress += 1.0
            c0 = st.clock()
            self._complete(st, N)
            st.cpu_main += st.clock() - c0
            n_done = N
        except TestAborted as exc:
            st.status, st.reason, st.t_abort = "aborted", exc.reason, exc.time_s
            n_done = max(int(math.floor(exc.time_s / T + 1e-9)), 0)
        except KeyboardInterrupt:  # Ctrl-C: what was simulated is a result, marked so
            st.status, st.reason = "interrupted", "interrupted by a signal (Ctrl-C or SIGTERM)"
            st.t_abort = st.i * self.clocks.sub_step_s
            n_done = st.i // p
        except FloatingPointError as exc:  # pragma: no cover - defensive
            st.status, st.reason = "aborted", f"numerical failure ({exc})"
            st.t_abort = st.i * self.clocks.sub_step_s
            n_done = st.i // p
        return self._result(st, n_done, time.perf_counter() - wall0)

    # ------------------------------------------------------------------ set-up
    def _set_up(self, N: int) -> _RunState:
        """Start plant and integrator at rest, build the compensation, allocate the records."""
        T, t, p = self.clocks.main_step_s, self.clocks.sub_step_s, self.clocks.substeps_per_main
        integ, model = self.integ, self.model
        iface = list(model.interface_dofs)
        n_if, n_sub = len(iface), N * p
        self.plant.reset(np.zeros(n_if))
        y = self.plant.measure()
        integ.start(F0=self.external_force(0.0), f0_if=y.force_N)
        d0 = integ.d[iface]
        pred, est, outer = self._compensators(d0)
        ts = self.tasks
        gen = make_generator(ts.generator, T, t, d0, decay_substeps=ts.decay_substeps)
        gen_des = make_generator(ts.generator, T, t, d0, decay_substeps=ts.decay_substeps)
        measured = isinstance(self.cost, MeasuredCost)
        tm = self.cost.timing(integ.name, model.n_dof)  # constant for "none" and "dsp"
        st = _RunState(
            T=T, t=t, p=p, plant=self.plant,
            iface=iface, fb=integ.substep_feedback, pred=pred, est=est, outer=outer,
            est_main=getattr(est, "rate", None) == "main",
            est_sub=getattr(est, "rate", None) == "sub",
            gen=gen, gen_des=gen_des, measured=measured,
            # CPU time of this thread for the measured model; the cheaper wall clock
            # otherwise (then the times are only reported)
            clock=self.cpu_clock if measured else time.perf_counter,
            timing=tm, latency=tm.latency_substeps, turn_s=tm.turnaround_s,
            delay=np.broadcast_to(np.asarray(est.delay_s, float), (n_if,)).copy(),
            amp=np.broadcast_to(np.asarray(est.amplitude_factor, float), (n_if,)).copy(),
            d_des_now=d0.copy(),
            # sub-step compensation for the feedback schemes (section 6.3.5): poly3 over
            # four sub-step values spaced by one main step, including the latest
            sub_hist=np.repeat(d0[None, :], 3 * p + 1, axis=0),
            rec={k: np.zeros((n_sub, n_if))
                 for k in ("d_des", "d_com", "d_act", "force", "delay", "amp")},
            gains={} if outer is None else {k: np.zeros((n_sub, n_if)) for k in outer.gains()},
            time_s=np.zeros(n_sub), main_d=np.zeros((N + 1, model.n_dof)),
            extrap=np.zeros(N, dtype=int), turn_us=np.zeros(N), main_us=np.zeros(N),
            y_last=y, d_prev_sub=y.disp_m, f_end=y.force_N, f_prev=y.force_N,
            d_des_next=d0, d_com_next=d0, t_next=0.0,
        )
        st.main_d[0] = integ.d
        st.batch = self._batchable(st)
        if st.batch:
            st.cmds, st.des, st.meas = np.zeros((p, n_if)), np.zeros((p, n_if)), np.zeros(
                (p, n_if, 4))
        rec = st.rec
        st.r_des, st.r_com, st.r_act = rec["d_des"], rec["d_com"], rec["d_act"]
        st.r_force, st.r_delay, st.r_amp = rec["force"], rec["delay"], rec["amp"]
        # live view for progress(t), filled in place: sub-step rows [:round(t / t_sub)]
        self.partial = {"time_s": st.time_s, "main_disp_m": st.main_d, **st.rec}
        return st

    # --------------------------------------------------------- main-step task
    def _complete(self, st: _RunState, n: int) -> None:
        """Complete integrator step ``n - 1 -> n`` with the force measured at its end.

        The effective velocity is the backward difference of the last two
        measured sub-step displacements, Eq. (6.7).
        """
        y = st.y_last
        v_eff = (y.disp_m - st.d_prev_sub) / self.clocks.sub_step_s  # Eq. (6.7)
        self.integ.complete(st.f_end, y.disp_m, v_eff)
        st.main_d[n] = self.integ.d

    def _main_step_task(self, st: _RunState, n: int) -> None:
        """The numerical task of main step ``n`` (section 6.2.1).

        Complete the previous step, check the response, compute the target
        ``d_des^{n+1}``, update a main-rate estimator (section 5.2.3) and
        predict the main-step command (chapter 5); then its timing from the
        cost model (latency ``L``, turnaround).
        """
        T = self.clocks.main_step_s
        c0 = st.clock()
        if n > 0:
            self._complete(st, n)
            self._check_main_step(n * T, self.integ.d)
        st.t_next = (n + 1) * T
        d_des_next = self.integ.target(self.external_force(st.t_next))[st.iface]
        if st.est_main:  # performance estimate at the main point (section 5.2.3)
            st.delay, st.amp = st.est.update(n * T, st.d_des_now, st.y_last.disp_m, d_des_next)
        st.d_des_now = st.d_des_next = d_des_next
        if not st.fb:  # the main-step result, handed over at sub-step L + 1
            st.d_com_next = st.pred.command(d_des_next, st.delay, st.amp)
        w = st.clock() - c0
        st.cpu_main += w
        if st.measured:
            tm = self.cost.timing(self.integ.name, self.model.n_dof, w, st.s_prev)
            if tm.overrun is not None:
                raise TestAborted(tm.overrun, n * T)
            st.latency, st.turn_s = tm.latency_substeps, tm.turnaround_s
        st.main_us[n] = 1e6 * w
        st.turn_us[n] = 1e6 * st.turn_s
        st.extrap[n] = st.latency
        st.n = n
        st.f_prev = st.f_end

    # ---------------------------------------------------------- sub-step task
    def _substep_task(self, st: _RunState, n: int, k: int) -> None:
        """The control task of sub-step ``k`` (1..p) of main step ``n`` (section 6.2).

        Command (generator, Eq. 6.1-6.3, or the feedback scheme's sub-step
        target, Eq. 6.17), outer loop, plant command / advance / measure,
        record, sub-rate estimator, interlocks.
        """
        tk = n * st.T + k * st.t
        clock = st.clock
        c1 = clock()
        if st.fb:
            c, d_des_k = self._feedback_command(st, k)
        else:
            if k == st.latency + 1:  # the result arrives (sub-steps 1..L extrapolated)
                st.gen.push(st.t_next, st.d_com_next)
                st.gen_des.push(st.t_next, st.d_des_next)
            c = st.pred.substep(st.gen.next(tk), st.delay, st.amp)
            d_des_k = st.gen_des.next(tk)
        y = st.y_last
        i = st.i
        outer = st.outer
        if outer is not None:  # outer-loop controller on the measured output (section 5.2.4)
            c = outer.modify(tk, c, y.disp_m)
            for name, g in outer.gains().items():
                st.gains[name][i] = g
        st.cpu_step += clock() - c1
        st.d_prev_sub = y.disp_m
        plant = st.plant
        plant.command(c)
        plant.advance()
        st.y_last = y = plant.measure()
        st.f_prev = y.force_N
        st.time_s[i] = tk
        d_act = y.disp_m
        st.r_des[i] = d_des_k
        st.r_com[i] = c
        st.r_act[i] = d_act
        st.r_force[i] = y.force_N
        if st.est_sub:  # sub-step estimators (zero-crossing, pre-recorded)
            st.delay, st.amp = st.est.update(tk, d_des_k, d_act)
        st.r_delay[i] = st.delay
        st.r_amp[i] = st.amp
        st.i = i + 1
        self._check_substep(tk, y, c)

    def _batchable(self, st: _RunState) -> bool:
        """Whether a main step's sub-steps can run as one plant call (:meth:`_substeps_batched`).

        When the plant runs its compiled kernel and nothing measured feeds the
        commands within a main step: no sub-step feedback scheme, sub-rate
        estimator, outer loop or measured task cost.
        """
        plant = self.plant
        return (not (st.fb or st.est_sub or st.measured) and st.outer is None
                and callable(getattr(type(plant), "advance_many", None))
                and getattr(plant, "kernels", None) == "compiled")

    def _substeps_batched(self, st: _RunState, n: int) -> None:
        """The ``p`` sub-step tasks of main step ``n`` with one call of ``plant.advance_many``.

        The same commands, records and checks as ``p`` calls of
        :meth:`_substep_task`: within a main step the generator (Eq. 6.1-6.3)
        and the predictor's sub-step output depend only on the main-step
        result, not on the measurements, so all ``p`` commands are known when
        the main step starts.  A tripped interlock or failed check ends the
        run at the same sub-step, with the same records, as the single path.
        """
        p, i0, clock = st.p, st.i, st.clock
        c1 = clock()
        cmds, des, gen, gen_des, pred = st.cmds, st.des, st.gen, st.gen_des, st.pred
        for k in range(1, p + 1):
            tk = n * st.T + k * st.t
            if k == st.latency + 1:  # the result arrives (sub-steps 1..L extrapolated)
                gen.push(st.t_next, st.d_com_next)
                gen_des.push(st.t_next, st.d_des_next)
            cmds[k - 1] = pred.substep(gen.next(tk), st.delay, st.amp)
            des[k - 1] = gen_des.next(tk)
            st.time_s[i0 + k - 1] = tk
        st.cpu_step += clock() - c1
        done, trip = st.plant.advance_many(cmds, st.meas)
        m, rows = st.meas[:done], slice(i0, i0 + done)
        st.r_des[rows], st.r_com[rows] = des[:done], cmds[:done]
        st.r_act[rows], st.r_force[rows] = m[:, :, 0], m[:, :, 3]
        st.r_delay[rows], st.r_amp[rows] = st.delay, st.amp
        d, f, c = m[:, :, 0], m[:, :, 3], cmds[:done]
        bad = ~np.isfinite(f.sum(axis=1) + c.sum(axis=1) + d.sum(axis=1))
        if self._check_stroke:
            bad |= ~(np.abs(d).max(axis=1, initial=0.0) <= self._stroke_m)
        if bad.any():
            j = int(np.argmax(bad))
            st.i = i0 + j + 1
            y = InterfaceState.trusted(st.time_s[i0 + j], d[j].copy(), m[j, :, 1].copy(),
                                       m[j, :, 2].copy(), f[j].copy())
            self._check_substep(st.time_s[i0 + j], y, c[j])  # raises as the single path
        st.i = i0 + done
        if trip is not None:
            raise trip
        st.d_prev_sub = d[done - 2].copy() if done >= 2 else st.y_last.disp_m
        st.y_last = st.plant.measure()
        st.f_prev = st.y_last.force_N

    def _feedback_command(self, st: _RunState, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Command and ``d_des`` of sub-step ``k`` of the feedback schemes (Eq. 6.17, 6.3.5)."""
        p, T = st.p, st.T
        dk = self.integ.substep_target(k, st.f_prev)[st.iface]
        st.sub_hist = np.roll(st.sub_hist, -1, axis=0)
        st.sub_hist[-1] = dk
        if np.any(st.delay > 0):
            return poly3_extrapolate(st.sub_hist[::p], st.delay / T) / st.amp, dk
        return dk / st.amp, dk

    def _end_main_step(self, st: _RunState) -> None:
        """Book the sub-step CPU time and what the generator extrapolated (= L)."""
        st.cpu_sub += st.cpu_step
        st.s_prev = st.cpu_step / st.p
        if not st.fb:
            st.extrap[st.n] = st.gen.late_substeps
        st.f_end = st.y_last.force_N

    # -------------------------------------------------------------- interlocks
    def _check_substep(self, time_s: float, y: InterfaceState, c: np.ndarray) -> None:
        """Interlocks of every sub-step: actuator stroke, non-finite interface signal.

        One reduction per check; a NaN fails ``<=`` and is caught by the second.
        Raises :class:`TestAborted`.
        """
        d = y.disp_m
        if self._check_stroke and not np.abs(d).max() <= self._stroke_m:
            d_abs = np.abs(d)
            if np.all(np.isfinite(d_abs)):
                raise TestAborted(
                    f"actuator act{int(np.argmax(d_abs)) + 1} stroke limit "
                    f"+/-{self._stroke_m * 1e3:g} mm reached",
                    time_s,
                )
        if not math.isfinite(y.force_N.sum() + c.sum() + d.sum()):
            raise TestAborted("non-finite interface signal", time_s)

    def _check_main_step(self, time_s: float, d_num: np.ndarray) -> None:
        """Divergence check of every main step: a numerical DOF non-finite or too far.

        Raises :class:`TestAborted` beyond ``safety.max_displacement_m``.
        """
        limit = self.safety.max_displacement_m
        if not np.all(np.isfinite(d_num)) or np.max(np.abs(d_num)) > limit:
            j = int(np.nanargmax(np.abs(np.nan_to_num(d_num, nan=np.inf))))
            raise TestAborted(
                f"numerical response diverged: {self.model.dof_names[j]} displacement "
                f"{d_num[j]:.3g} m beyond {limit:g} m",
                time_s,
            )

    # ------------------------------------------------------------------ result
    def _result(self, st: _RunState, n_done: int, wall_s: float) -> RunResult:
        """The :class:`RunResult` of the first ``st.i`` sub-steps and ``n_done`` main steps."""
        i, rec, T = st.i, st.rec, self.clocks.main_step_s
        extrap = st.extrap
        return RunResult(
            time_s=st.time_s[:i],
            d_des=rec["d_des"][:i],
            d_com=rec["d_com"][:i],
            d_act=rec["d_act"][:i],
            force_N=rec["force"][:i],
            main_time_s=np.arange(n_done + 1) * T,
            main_disp_m=st.main_d[: n_done + 1],
            status=st.status,
            abort_reason=st.reason,
            abort_time_s=st.t_abort,
            wall_s=wall_s,
            main_step_cpu_us=1e6 * st.cpu_main / max(n_done, 1),
            sub_step_cpu_us=1e6 * st.cpu_sub / max(i, 1),
            extrapolated_substeps_max=int(extrap[:n_done].max()) if n_done else 0,
            extrapolated_per_main=extrap[:n_done],
            turnaround_us=st.turn_us[:n_done],
            main_cpu_us=st.main_us[:n_done],
            cost_model=self.cost.name,
            generator=None if st.fb else st.gen.strategy,
            delay_estimate_s=rec["delay"][:i],
            amplitude_estimate=rec["amp"][:i],
            gains=self._gains(st.gains, i, len(st.iface)),
        )

    def _gains(self, outer_gains: dict, n: int, n_if: int) -> dict:
        """Controller gains per sub-step: the outer loop's (MCSmd ``K_R``) and the inner-loop P."""
        out = {name: g[:n] for name, g in outer_gains.items()}
        for name, per_actuator in self.plant.controller_gains().items():
            out[name] = np.broadcast_to(per_actuator, (n, n_if)).copy()
        return out


@dataclass(eq=False, slots=True)
class _RunState:
    """What one run carries from task to task (set up by :meth:`HybridExecutive._set_up`)."""

    T: float  # main step (s)
    t: float  # sub-step (s)
    p: int  # sub-steps per main step
    plant: Plant
    iface: list
    fb: bool
    pred: Predictor
    est: Any
    outer: OuterLoop | None
    est_main: bool
    est_sub: bool
    gen: SubstepGenerator
    gen_des: SubstepGenerator
    measured: bool
    clock: Callable[[], float]
    timing: Any
    latency: int
    turn_s: float
    delay: np.ndarray
    amp: np.ndarray
    d_des_now: np.ndarray
    sub_hist: np.ndarray
    rec: dict
    gains: dict
    time_s: np.ndarray
    main_d: np.ndarray
    extrap: np.ndarray
    turn_us: np.ndarray
    main_us: np.ndarray
    y_last: Any
    d_prev_sub: np.ndarray
    f_end: np.ndarray
    f_prev: np.ndarray
    d_des_next: np.ndarray
    d_com_next: np.ndarray
    t_next: float
    n: int = 0
    i: int = 0
    cpu_main: float = 0.0
    cpu_sub: float = 0.0
    cpu_step: float = 0.0
    s_prev: float = 0.0  # mean sub-step CPU time of the previous main step (s)
    batch: bool = False  # sub-steps of a main step in one plant call (_substeps_batched)
    cmds: np.ndarray = None  # type: ignore[assignment]  # (p, n_if) commands of a main step
    des: np.ndarray = None  # type: ignore[assignment]  # (p, n_if) d_des of a main step
    meas: np.ndarray = None  # type: ignore[assignment]  # (p, n_if, 4) measurements
    status: str = "completed"
    reason: str | None = None
    t_abort: float | None = None
    # the rows of ``rec`` the sub-step task writes (bound once: no dict look-up per sub-step)
    r_des: np.ndarray = None  # type: ignore[assignment]
    r_com: np.ndarray = None  # type: ignore[assignment]
    r_act: np.ndarray = None  # type: ignore[assignment]
    r_force: np.ndarray = None  # type: ignore[assignment]
    r_delay: np.ndarray = None  # type: ignore[assignment]
    r_amp: np.ndarray = None  # type: ignore[assignment]
