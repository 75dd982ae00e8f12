"""Interplay of the main step T and the sub-step t in the command (section 5.2.1).

Section 5.2.1 of the reference: "the desired output is produced at coarse
time steps (main-steps) and the actuator command is needed at fine time
steps (sub-steps).  Therefore, the algorithms used to extrapolate the
desired output forward at main-steps are also used, then, as interpolation
schemes to produce the smooth actuator command at sub-steps."

:func:`command_errors` drives a main-step predictor
(:func:`vlab.compensation.make_predictor`) and the sub-step generator of the
executive (:func:`vlab.hybrid.generator.make_generator`, Eq. 6.1-6.3) with a
unit sine, exactly as the executive calls them when every main-step result
arrives in time (or ``latency_substeps`` late), and compares the sub-step
command with the ideal ``sin(w (t + delta))``.  It separates

* the **main-step error**: the predictor's commands at the main points
  (Eq. 5.1: ``(wT)^4 r (r+1) (r+2) (r+3) / 24``, ``r = delta / T``);
* the **interpolation error**: the generator fed the *exact* advanced
  main-step values; a cubic through four points spaced T has the Lagrange
  remainder ``(wT)^4 |x (x-1) (x-2) (x-3)| / 24`` between the middle points;
* the **smoothness** of the command: the piecewise cubic is only C0 at the
  main points.  The polynomial after t^N differs from the one before by a
  cubic vanishing at t^{N-3}, t^{N-2}, t^{N-1} whose value at t^N is the
  one-step extrapolation error ``d'''' T^4``, so the command velocity jumps
  by ``d'''' T^3 / 3``, i.e. ``(wT)^3 / 3`` of the peak velocity ``wA``.  At
  the sub-step rate this is a second-difference spike of
  ``(wT)^2 (T / t) / 3`` times the peak acceleration ``w^2 A``: the finer
  the sub-step for a given T, the sharper the kink the actuator is asked to
  follow, while the error *at* the sub-steps does not depend on t.

:func:`interplay_table` sweeps the parameters and :func:`markdown_table`
writes the table of docs/compensation.md.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from vlab.compensation.predictors import make_predictor
from vlab.core.clocks import steps_per_period
from vlab.core.errors import ScenarioError
from vlab.hybrid.generator import make_generator

__all__ = [
    "InterplayResult",
    "command_errors",
    "interplay_table",
    "markdown_table",
    "slope_jump_theory",
]


@dataclass(frozen=True)
class InterplayResult:
    """Command errors on a unit sine for one (f, T, t, delta, predictor).

    All errors are fractions of the sine amplitude A (rms over whole
    periods after a warm-up); ``slope_jump`` is a fraction of ``wA`` and
    ``accel_spike`` of ``w^2 A``.
    """

    freq_hz: float
    main_step_s: float
    sub_step_s: float
    delay_s: float
    predictor: str
    latency_substeps: int
    main_error: float  #: rms of d_com^N - sin(w (t^N + delta)) at the main points
    substep_error: float  #: rms of the sub-step command error
    interpolation_error: float  #: rms sub-step error with exact main-step commands
    slope_jump: float  #: largest jump of the command velocity at a main point / (w A)
    accel_spike: float  #: largest |second difference / t^2 - ideal acceleration| / (w^2 A)

    @property
    def omega_T(self) -> float:
        """``w T`` (rad)."""
        return 2.0 * np.pi * self.freq_hz * self.main_step_s


def slope_jump_theory(freq_hz: float, main_step_s: float) -> float:
    """Leading velocity jump at a main point, ``(wT)^3 / 3`` of ``wA`` (module docstring)."""
    return (2.0 * np.pi * freq_hz * main_step_s) ** 3 / 3.0


def _drive(pred, gen, w, T, t, p, n_main, delay_s, latency, exact):
    """Sub-step commands (executive calling sequence, section 6.2) and main-step commands."""
    c = np.empty(n_main * p)
    d_main = np.empty(n_main)
    i = 0
    for n in range(n_main):
        t_next = (n + 1) * T
        if exact:
            d_next = np.array([np.sin(w * (t_next + delay_s))])
        else:
            d_next = pred.command(np.array([np.sin(w * t_next)]), delay_s, 1.0)
        d_main[n] = d_next[0]
        for k in range(1, p + 1):
            if k == latency + 1:
                gen.push(t_next, d_next)
            c[i] = gen.next(n * T + k * t)[0]
            i += 1
    return c, d_main


def command_errors(
    freq_hz: float,
    main_step_s: float,
    sub_step_s: float,
    delay_s: float = 0.0,
    predictor: str = "poly3",
    *,
    periods: int = 4,
    latency_substeps: int = 0,
    generator: str = "continuity",
) -> InterplayResult:
    """Errors and smoothness of the sub-step command on a unit sine (section 5.2.1).

    Parameters
    ----------
    freq_hz : float
        Sine frequency f (Hz), > 0.
    main_step_s, sub_step_s : float
        Main step T and sub-step t (s); T must be a whole multiple of t.
    delay_s : float
        Forward prediction delta (s), >= 0.
    predictor : str
        ``compensation.predictor`` name of a main-step predictor
        (``poly3``, ``poly3-fb``, ``lsq``, ``lpa``, ``none``, ...).
    periods : int
        Sine periods evaluated after a warm-up of 16 main steps.
    latency_substeps : int
        Sub-steps each main-step result arrives late (0: in time; the
        generator extrapolates meanwhile, section 6.2.4).
    generator : str
        ``tasks.generator``: ``continuity`` or ``decay``.

    Raises
    ------
    ScenarioError
        For a non-positive frequency or step, a T that is not a multiple of
        t, or a latency of a whole main step or more.
    """
    if not freq_hz > 0:
        raise ScenarioError("freq_hz", freq_hz, "must be > 0 Hz")
    if not (main_step_s > 0 and sub_step_s > 0):
        raise ScenarioError("main_step_s", main_step_s, "steps must be > 0 s")
    p = steps_per_period(main_step_s, sub_step_s, key="main_step_s", value=main_step_s,
                         reason=f"not a whole multiple of the sub-step {sub_step_s:g} s")
    if not 0 <= latency_substeps < p:
        raise ScenarioError("latency_substeps", latency_substeps, f"must be in [0, {p - 1}]")
    if not delay_s >= 0:
        raise ScenarioError("delay_s", delay_s, "must be >= 0 s")
    T, t, w = float(main_step_s), float(sub_step_s), 2.0 * np.pi * freq_hz
    warm = 16
    per_main = max(1, int(round(1.0 / (freq_hz * T))))  # main steps per period (approx.)
    n_main = warm + periods * per_main + 2
    runs = {}
    for exact in (False, True):
        pred = make_predictor(predictor, T, 1, np.zeros(1), sub_step_s=t)
        gen = make_generator(generator, T, t, np.zeros(1))
        runs[exact] = _drive(pred, gen, w, T, t, p, n_main, delay_s, latency_substeps, exact)
    c, d_main = runs[False]
    c_exact, _ = runs[True]
    ts = np.arange(1, n_main * p + 1) * t
    ideal = np.sin(w * (ts + delay_s))
    # whole periods from the end of the warm-up
    n_keep = int(round(periods / (freq_hz * t)))
    i0 = warm * p
    keep = slice(i0, min(i0 + n_keep, ts.size - 1))
    sub_err = float(np.sqrt(np.mean((c[keep] - ideal[keep]) ** 2)))
    int_err = float(np.sqrt(np.mean((c_exact[keep] - ideal[keep]) ** 2)))
    tm = np.arange(1, n_main + 1) * T
    mk = slice(warm, warm + periods * per_main)
    main_err = float(np.sqrt(np.mean((d_main[mk] - np.sin(w * (tm[mk] + delay_s))) ** 2)))
    # second differences at every sub-step of the kept window
    j = np.arange(keep.start, keep.stop)
    d2 = c[j + 1] - 2.0 * c[j] + c[j - 1]
    d2_ideal = ideal[j + 1] - 2.0 * ideal[j] + ideal[j - 1]
    excess = (d2 - d2_ideal) / t
    at_main = ((j + 1) % p) == 0  # c[j] is the sub-step at a main point
    slope_jump = float(np.max(np.abs(excess[at_main]))) / w if p > 1 else float("nan")
    accel = float(np.max(np.abs(excess))) / (t * w * w)
    return InterplayResult(
        freq_hz=float(freq_hz), main_step_s=T, sub_step_s=t, delay_s=float(delay_s),
        predictor=predictor, latency_substeps=int(latency_substeps), main_error=main_err,
        substep_error=sub_err, interpolation_error=int_err, slope_jump=slope_jump,
        accel_spike=accel,
    )


def interplay_table(
    freqs_hz: Iterable[float],
    main_steps_s: Iterable[float],
    sub_steps_s: Iterable[float],
    delays_s: Iterable[float] = (0.005,),
    predictor: str = "poly3",
    **kw,
) -> list[InterplayResult]:
    """:func:`command_errors` over every combination (T slowest, then t, delta, f)."""
    freqs, subs, delays = list(freqs_hz), list(sub_steps_s), list(delays_s)
    return [
        command_errors(f, T, t, d, predictor, **kw)
        for T in main_steps_s
        for t in subs
        for d in delays
        for f in freqs
    ]


def markdown_table(results: Iterable[InterplayResult]) -> str:
    """The results as a markdown table (percent of A, wA, and multiples of w^2 A)."""
    lines = [
        "| f Hz | T ms | t ms | δ ms | ωT | main-step error % | sub-step error % "
        "| interpolation error % | velocity jump % of ωA ((ωT)³/3) | acceleration spike / ω²A |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r.freq_hz:g} | {r.main_step_s * 1e3:g} | {r.sub_step_s * 1e3:g} "
            f"| {r.delay_s * 1e3:g} | {r.omega_T:.3f} | {100 * r.main_error:.3g} "
            f"| {100 * r.substep_error:.3g} | {100 * r.interpolation_error:.3g} "
            f"| {100 * r.slope_jump:.3g} ({100 * slope_jump_theory(r.freq_hz, r.main_step_s):.3g})"
            f" | {r.accel_spike:.3g} |"
        )
    return "\n".join(lines)
