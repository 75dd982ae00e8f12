"""Sub-step command generation with continuity through late main steps (section 6.2).

The numerical task produces commands only at main steps; the control task
needs one every sub-step.  :class:`SubstepGenerator` interpolates with the
third-order Lagrange polynomial of Eq. (6.1) through the main-step commands
``d^{N-3}``, ``d^{N-2}``, the *last produced sub-step* ``c`` and the new
main-step command ``d^{N}`` (Eq. 6.2-6.3): in normal operation the last
sub-step lies on the polynomial, so nothing changes; when the main-step
result is late the generator extrapolates on the cubic through the four
newest main-step values, and when the result arrives the last extrapolated
point replaces the previous main-step point, preserving continuity
(section 6.2.4).

:class:`DecayingCorrectionGenerator` is the alternative of section 6.2.5:
on arrival it interpolates on the main-step points only (as if the result
had been in time) and adds a linearly declining share of the extrapolation
error measured at the last extrapolated sub-step.  :func:`make_generator`
builds either by its ``tasks.generator`` name.

Both count the sub-steps extrapolated while a result was late
(``late_substeps`` for the newest main point, ``extrapolated_total`` over
the run): the executive reports them per main step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.core.params import param
from vlab.core.protocols import SubstepGenerator as SubstepGeneratorProtocol
from vlab.core.registry import Registry

__all__ = [
    "GENERATORS",
    "DecayParams",
    "DecayingCorrectionGenerator",
    "SubstepGenerator",
    "lagrange3",
    "make_generator",
]


def lagrange3(x: float, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Third-degree Lagrange polynomial through four points, Eq. (6.1).

    Parameters
    ----------
    x : float
        Evaluation abscissa (s).
    xs : ndarray, shape (4,)
        Distinct abscissae (s).
    ys : ndarray, shape (4, n)
        Ordinates (m).
    """
    x0, x1, x2, x3 = (float(v) for v in xs)
    w0 = (x - x1) * (x - x2) * (x - x3) / ((x0 - x1) * (x0 - x2) * (x0 - x3))
    w1 = (x - x0) * (x - x2) * (x - x3) / ((x1 - x0) * (x1 - x2) * (x1 - x3))
    w2 = (x - x0) * (x - x1) * (x - x3) / ((x2 - x0) * (x2 - x1) * (x2 - x3))
    w3 = (x - x0) * (x - x1) * (x - x2) / ((x3 - x0) * (x3 - x1) * (x3 - x2))
    return w0 * ys[0] + w1 * ys[1] + w2 * ys[2] + w3 * ys[3]


class _Cubic:
    """Eq. (6.1) through four fixed points with the denominators precomputed.

    The fast path of :func:`lagrange3` (the plain reference, which a test
    compares it with): evaluated at every sub-step, built once per main step.
    """

    __slots__ = ("x0", "x1", "x2", "x3", "i0", "i1", "i2", "i3", "ys")

    def __init__(self, xs, ys: np.ndarray) -> None:
        x0, x1, x2, x3 = (float(v) for v in xs)
        self.x0, self.x1, self.x2, self.x3 = x0, x1, x2, x3
        self.i0 = 1.0 / ((x0 - x1) * (x0 - x2) * (x0 - x3))
        self.i1 = 1.0 / ((x1 - x0) * (x1 - x2) * (x1 - x3))
        self.i2 = 1.0 / ((x2 - x0) * (x2 - x1) * (x2 - x3))
        self.i3 = 1.0 / ((x3 - x0) * (x3 - x1) * (x3 - x2))
        self.ys = np.asarray(ys, float)

    def __call__(self, x: float) -> np.ndarray:
        a, b, c, d = x - self.x0, x - self.x1, x - self.x2, x - self.x3
        w = (b * c * d * self.i0, a * c * d * self.i1, a * b * d * self.i2, a * b * c * self.i3)
        return np.dot(w, self.ys)


class SubstepGenerator:
    """Eq. (6.3) interpolation/extrapolation of main-step commands at sub-steps (section 6.2.4).

    Up to the newest main point ``t_N`` the command is the cubic through
    ``d^{N-3}``, ``d^{N-2}``, the third point and ``d^N`` (Eq. 6.2): the third
    point is ``d^{N-1}`` when the result was in time and the last extrapolated
    sub-step when it was late (it "replaces the previous main-step point").
    Past ``t_N`` (the next result is late) the command is extrapolated on the
    cubic through the four newest *main-step values only*, so that one main
    step's extrapolation does not feed the next one's (section 6.2.4, second
    point of the list).

    Parameters
    ----------
    main_step_s, sub_step_s : float
        The two clocks T and t (s).
    d0 : ndarray
        Initial command (m), used for the history before t = 0.

    Attributes
    ----------
    extrapolated : int
        Sub-steps produced past the newest main-step point since it arrived.
    late_substeps : int
        Value of ``extrapolated`` at the last :meth:`push`: the sub-steps
        extrapolated while that main step's result was late (the count of
        Tables 6.4 and 6.7).
    extrapolated_total : int
        All sub-steps produced past the then newest main point, over the run.
    """

    strategy = "continuity"

    def __init__(self, main_step_s: float, sub_step_s: float, d0: np.ndarray) -> None:
        self.T = float(main_step_s)
        self.t = float(sub_step_s)
        d0 = np.asarray(d0, float)
        # the four newest main-step points (time, value): N-3, N-2, N-1, N
        self._main_t = [-3 * self.T, -2 * self.T, -self.T, 0.0]
        self._main_d = [d0.copy() for _ in range(4)]
        self._xe_f = tuple(self._main_t)  # extrapolation cubic: main values only
        self._ye = np.array(self._main_d)
        self._xs_f = self._xe_f  # interpolation cubic, Eq. (6.2)
        self._ys = self._ye
        self._refresh()
        self._last_t = 0.0
        self._last_c = d0.copy()
        self.extrapolated = 0
        self.late_substeps = 0
        self.extrapolated_total = 0

    def push(self, time_s: float, d_com: np.ndarray) -> None:
        """A new main-step command ``d_com`` (m) for time ``time_s`` (s) has arrived.

        Raises
        ------
        ValueError
            If a sub-step at or after ``time_s`` was already produced (the
            result arrived after its own main point: a task overrun).
        """
        d_com = np.asarray(d_com, float)
        time_s = float(time_s)
        if self._last_t >= time_s - 1e-12:
            raise ValueError(
                f"main-step result for t = {time_s:.6g} s arrived after sub-step "
                f"{self._last_t:.6g} s: task overrun"
            )
        late = self._last_t > self._main_t[-1] + 1e-12
        self._main_t = [*self._main_t[1:], time_s]
        self._main_d = [*self._main_d[1:], d_com.copy()]
        self._xe_f = tuple(self._main_t)
        self._ye = np.array(self._main_d)
        self._set_interpolation(late)
        self._refresh()
        self.late_substeps = self.extrapolated
        self.extrapolated = 0

    def state_vector(self) -> np.ndarray:
        """The four newest main-step commands and the last sub-step command (m), flattened."""
        return np.concatenate([*self._main_d, self._last_c])

    def set_state_vector(self, x: np.ndarray) -> None:
        """Restart at ``t = 0`` from :meth:`state_vector` values.

        The main points are put at ``-3T, -2T, -T, 0`` and the last sub-step
        at ``0`` (the result of the step ending at 0 was in time): the state
        at the start of a main step, which is what the linearised loop
        (:mod:`vlab.hybrid.linearise`) steps from.
        """
        x = np.asarray(x, float).reshape(5, -1)
        self._main_t = [-3 * self.T, -2 * self.T, -self.T, 0.0]
        self._main_d = [row.copy() for row in x[:4]]
        self._xe_f = self._xs_f = tuple(self._main_t)
        self._ye = self._ys = np.array(self._main_d)
        self._refresh()
        self._last_t, self._last_c = 0.0, x[4].copy()
        self.extrapolated = 0

    def _set_interpolation(self, late: bool) -> None:
        """Eq. (6.2): the last extrapolated sub-step replaces ``d^{N-1}`` when late."""
        if late:
            xs = list(self._xe_f)
            xs[2] = self._last_t
            ys = self._ye.copy()
            ys[2] = self._last_c
            self._xs_f, self._ys = tuple(xs), ys
        else:  # the last sub-step was the previous main point: the same cubic
            self._xs_f, self._ys = self._xe_f, self._ye

    def _refresh(self) -> None:
        """Build the two cubics' fast evaluators (after the points change)."""
        self._cubic_e = _Cubic(self._xe_f, self._ye)
        self._cubic_i = _Cubic(self._xs_f, self._ys)

    def next(self, time_s: float) -> np.ndarray:
        """Command (m) at sub-step time ``time_s`` (s); extrapolates past the newest point."""
        if time_s > self._main_t[-1] + 1e-12:
            c = self._cubic_e(time_s)
            self.extrapolated += 1
            self.extrapolated_total += 1
        else:
            c = self._cubic_i(time_s)
        self._last_t = time_s
        self._last_c = c
        return c


class DecayingCorrectionGenerator(SubstepGenerator):
    """Alternative strategy of section 6.2.5: decaying correction of the extrapolation error.

    While the main-step result is late the generator extrapolates exactly
    like :class:`SubstepGenerator`.  When ``d^N`` arrives, the cubic ``P``
    through the main-step points only (``d^{N-3} .. d^N``: what would have
    been interpolated had the result been known in time) is used, and the
    error at the last extrapolated sub-step ``t_L`` is measured::

        e = c(t_L) - P(t_L)

    The following sub-steps output ``P(t) + w(t) e`` with the declining
    proportion ``w = 1 - (t - t_L) / (D t)``: ``1 - 1/D`` ("just below
    100 %") at the first interpolated sub-step, 0 after ``D`` sub-steps.  By
    default ``D`` is the number of sub-steps left to ``t_N`` (0 % at the end
    of the main step); ``decay_substeps`` makes it decline faster.  The step
    from the last extrapolated to the first corrected sub-step is ``e / D``
    plus the signal's own change.

    Parameters
    ----------
    main_step_s, sub_step_s : float
        The two clocks T and t (s).
    d0 : ndarray
        Initial command (m).
    decay_substeps : int, optional
        ``tasks.decay_substeps``: sub-steps over which the error is removed
        (>= 1), capped at the sub-steps left to the main point; default all.

    Attributes
    ----------
    correction : ndarray
        Error ``e`` (m) measured at the last late arrival (zeros if in time).
    """

    strategy = "decay"

    def __init__(
        self,
        main_step_s: float,
        sub_step_s: float,
        d0: np.ndarray,
        decay_substeps: int | None = None,
    ) -> None:
        if decay_substeps is not None and (
            isinstance(decay_substeps, bool)
            or not isinstance(decay_substeps, (int, np.integer))
            or decay_substeps < 1
        ):
            raise ScenarioError(
                "tasks.decay_substeps", decay_substeps, "must be a whole number >= 1"
            )
        super().__init__(main_step_s, sub_step_s, d0)
        self.decay_substeps = None if decay_substeps is None else int(decay_substeps)
        self.correction = np.zeros_like(np.asarray(d0, float))
        self._corr_t0 = 0.0
        self._corr_span = 0.0  # s; 0 = no correction active

    def _set_interpolation(self, late: bool) -> None:
        """Main-step points only; measure the error ``e`` at ``t_L`` when late."""
        self._xs_f, self._ys = self._xe_f, self._ye
        if late:
            self.correction = self._last_c - lagrange3(self._last_t, self._xe_f, self._ye)
            left = int(round((self._main_t[-1] - self._last_t) / self.t))
            span = left if self.decay_substeps is None else min(self.decay_substeps, left)
            self._corr_t0 = self._last_t
            self._corr_span = max(span, 1) * self.t
        else:
            self.correction = np.zeros_like(self._ye[0])
            self._corr_span = 0.0

    def set_state_vector(self, x: np.ndarray) -> None:
        """As :meth:`SubstepGenerator.set_state_vector`, with no correction running."""
        super().set_state_vector(x)
        self.correction = np.zeros_like(self._ye[0])
        self._corr_span = 0.0

    def next(self, time_s: float) -> np.ndarray:
        """Command (m) at sub-step ``time_s`` (s): cubic plus the declining error share."""
        c = super().next(time_s)
        if self._corr_span > 0.0:
            w = 1.0 - (time_s - self._corr_t0) / self._corr_span
            if w > 1e-12:
                c = c + w * self.correction
                self._last_c = c
            else:
                self._corr_span = 0.0
        return c


@dataclass(frozen=True)
class DecayParams:
    """Parameters of the ``decay`` generator (section 6.2.5)."""

    decay_substeps: int | None = param(
        None, lo=1, unit="sub-steps",
        doc="sub-steps over which the extrapolation error is removed (default: all left)")


#: ``tasks.generator`` name -> entry (the factory is the generator class)
GENERATORS = Registry("generator", key="tasks.generator", prefix="tasks.",
                      protocol=SubstepGeneratorProtocol)
GENERATORS.register("continuity", SubstepGenerator,
                    doc="Lagrange cubic with continuity through late results, Eq. (6.1)-(6.3)")
GENERATORS.register("decay", DecayingCorrectionGenerator, params=DecayParams,
                    doc="decaying correction of the extrapolation error, section 6.2.5")


def make_generator(
    strategy: str,
    main_step_s: float,
    sub_step_s: float,
    d0: np.ndarray,
    *,
    decay_substeps: int | None = None,
) -> SubstepGenerator:
    """Build the sub-step generator ``tasks.generator = strategy``.

    Parameters
    ----------
    strategy : str
        ``"continuity"`` (section 6.2.4, Eq. 6.1-6.3) or ``"decay"``
        (section 6.2.5).
    main_step_s, sub_step_s : float
        The clocks T and t (s).
    d0 : ndarray
        Initial command (m).
    decay_substeps : int, optional
        ``tasks.decay_substeps`` (``"decay"`` only).

    Raises
    ------
    ScenarioError
        ``"tasks.generator"`` for an unknown strategy,
        ``"tasks.decay_substeps"`` for a bad value or one given with
        ``"continuity"``.
    """
    if strategy not in GENERATORS:
        raise ScenarioError(
            "tasks.generator", strategy, f"unknown strategy; choose one of {', '.join(GENERATORS)}"
        )
    entry = GENERATORS[strategy]
    cls = entry.factory
    if entry.params is DecayParams:
        return cls(main_step_s, sub_step_s, d0, decay_substeps=decay_substeps)
    if decay_substeps is not None:
        raise ScenarioError(
            "tasks.decay_substeps", decay_substeps, "only used with tasks.generator = 'decay'"
        )
    return cls(main_step_s, sub_step_s, d0)
