"""Open-loop actuator tests: a prescribed command, no numerical substructure (chapter 4).

The characterisation experiments of section 4.4 drive the actuators with a
known command (sine sweeps, triangle waves) and compare the response; the
DSP still outputs one value per sub-step, held by the controller (section
3.1.3).  :func:`run_open_loop` records the same signals as the hybrid
executive (``d_des = d_com`` here), so every analysis and report works on
both.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from vlab.core.errors import ScenarioError, TestAborted
from vlab.hybrid.executive import RunResult

__all__ = ["OffsetCommand", "OpenLoopTest", "run_open_loop"]


def run_open_loop(
    plant,
    commands: Sequence[Callable[[float], float]],
    duration_s: float,
    sub_step_s: float,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Drive the plant's interface actuators with ``commands`` for ``duration_s``.

    Parameters
    ----------
    plant : object
        A plant (``reset``, ``command``, ``advance``, ``measure``), normally
        :class:`~vlab.transfer.servo.ServoHydraulicPlant`.
    commands : sequence of callable
        ``t (s) -> command (m)``, one per interface actuator, evaluated for
        the end of each sub-step and held during it (as the hybrid executive
        does: the command for ``t_k`` is output over ``(t_k - t, t_k]``), so
        both recorded signals carry the time ``t_k``.
    duration_s, sub_step_s : float
        Test length and DSP sub-step (s).

    Returns
    -------
    RunResult
        Sub-step histories; the force is the DSP's interface force
        reading (``-F_lc``); the main-step arrays are empty.
    """
    if not math.isfinite(duration_s) or duration_s <= 0:
        raise ScenarioError("duration_s", duration_s, "must be > 0 s")
    n = int(round(duration_s / sub_step_s))
    n_if = len(commands)
    plant.reset(np.zeros(n_if))
    rec = {k: np.zeros((n, n_if)) for k in ("d_com", "d_act", "force")}
    time_s = np.zeros(n)
    status, reason, t_abort = "completed", None, None
    c = np.zeros(n_if)
    i = 0
    cpu = 0.0
    wall0 = time.perf_counter()
    next_progress = 1.0
    try:
        for i in range(n):  # noqa: B007 - i is used after the loop
            t1 = (i + 1) * sub_step_s
            c0 = time.perf_counter()
            for j, f in enumerate(commands):
                c[j] = f(t1)  # the DSP sends the command for the end of the sub-step

            cpu += time.perf_counter() - c0
            plant.command(c)
            plant.advance()
            y = plant.measure()
            time_s[i] = t1
            rec["d_com"][i] = c
            rec["d_act"][i] = y.disp_m
            rec["force"][i] = y.force_N
            if progress is not None and time_s[i] >= next_progress:
                progress(time_s[i])
                next_progress += 1.0
        i = n
    except TestAborted as exc:
        status, reason, t_abort = "aborted", exc.reason, exc.time_s
    except KeyboardInterrupt:  # Ctrl-C: what was simulated is a result, marked so
        status, reason = "interrupted", "interrupted by a signal (Ctrl-C or SIGTERM)"
        t_abort = i * sub_step_s
    wall = time.perf_counter() - wall0
    return RunResult(
        time_s=time_s[:i],
        d_des=rec["d_com"][:i],
        d_com=rec["d_com"][:i],
        d_act=rec["d_act"][:i],
        force_N=rec["force"][:i],
        main_time_s=np.zeros(0),
        main_disp_m=np.zeros((0, 0)),
        status=status,
        abort_reason=reason,
        abort_time_s=t_abort,
        wall_s=wall,
        sub_step_cpu_us=1e6 * cpu / max(i, 1),
    )


class OpenLoopTest:
    """An open-loop actuator test with the executive's ``run`` signature.

    Parameters
    ----------
    plant : object
        The plant (normally :class:`~vlab.transfer.servo.ServoHydraulicPlant`).
    commands : sequence of callable
        ``t (s) -> command (m)`` per interface actuator.
    sub_step_s : float
        DSP sub-step (s).
    """

    def __init__(self, plant, commands: Sequence[Callable[[float], float]], sub_step_s: float):
        self.plant = plant
        self.commands = list(commands)
        self.sub_step_s = float(sub_step_s)

    def run(self, duration_s: float, progress: Callable[[float], None] | None = None) -> RunResult:
        """Run the test for ``duration_s`` (s); see :func:`run_open_loop`."""
        return run_open_loop(self.plant, self.commands, duration_s, self.sub_step_s, progress)


class OffsetCommand:
    """A waveform about a mean piston position reached by a smooth ramp.

    ``c(t) = x0 r(t) + w(t - T_r)`` with ``r`` a raised-cosine step from 0 to
    1 over ``ramp_s`` = ``T_r`` (Table 4.1's offset piston positions and the
    preloads of sections 4.4.5-4.4.6).

    Parameters
    ----------
    waveform : callable
        ``t -> (disp, vel)`` (e.g. :class:`~vlab.hybrid.excitation.SineSweep`).
    offset_m : float
        Mean position x0 (m).
    ramp_s : float
        Time to reach it (s); the waveform starts then.
    """

    def __init__(self, waveform: Callable, offset_m: float = 0.0, ramp_s: float = 0.0) -> None:
        self.waveform = waveform
        self.offset_m = float(offset_m)
        self.ramp_s = float(ramp_s)

    def __call__(self, t: float) -> float:
        """Command (m) at time ``t`` (s)."""
        if t < self.ramp_s:
            return self.offset_m * 0.5 * (1.0 - math.cos(math.pi * t / self.ramp_s))
        return self.offset_m + float(self.waveform(t - self.ramp_s)[0][0])
