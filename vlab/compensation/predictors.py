"""Forward prediction of the desired interface displacement (section 5.2.2).

A main-step predictor turns the desired outputs ``d_des`` produced by the
integrator at main steps into actuator commands ``d_com`` advanced in time
by the delay estimate and scaled by the amplitude factor (section 5.2.1:
the command is divided by the amplitude factor ``A = actual / command``).

Every predictor has the same two calls:

``command(d_des_next, delay_s, amplitude_factor)``
    once per main step, with ``d_des^{n+1}``; returns the main-step command
    ``d_com^{n+1}`` that the sub-step generator interpolates.
``substep(d_sub, delay_s, amplitude_factor)``
    once per sub-step, with the interpolated value; returns the value sent
    to the actuator.  Identity for the main-step predictors; the Laguerre
    end-of-line extrapolator (:mod:`vlab.compensation.laguerre`) works here.

``delay_s`` and ``amplitude_factor`` are scalars or per-actuator ``(n,)``
arrays and may change at every call (the estimators update them).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as npoly

from vlab.compensation import _params
from vlab.core.errors import ScenarioError
from vlab.core.params import param
from vlab.core.protocols import LinearModel, Predictor
from vlab.core.registry import Registry

__all__ = [
    "PREDICTORS",
    "LaguerreParams",
    "LsqParams",
    "ForwardBackPredictor",
    "LinearAccelerationPredictor",
    "LsqPredictor",
    "NoPredictor",
    "Poly3Predictor",
    "lpa_extrapolate",
    "lsq_weights",
    "forward_back_extrapolate",
    "make_predictor",
    "poly3_extrapolate",
]


def poly3_extrapolate(d_hist: np.ndarray, delay_over_T) -> np.ndarray:
    """Exact third-order polynomial extrapolation, Eq. (5.1) of the reference.

    Parameters
    ----------
    d_hist : ndarray, shape (4, n)
        ``d_des`` at steps n-2, n-1, n, n+1 (oldest first), m.
    delay_over_T : float or ndarray, shape (n,)
        Forward prediction ``delta / T`` in main steps (independent of T),
        one value or one per actuator.

    Returns
    -------
    ndarray, shape (n,)
        ``d_des^{n+1+delta}``.
    """
    dm2, dm1, d0, dp1 = d_hist
    r = np.asarray(delay_over_T, float)
    c1 = -dm2 / 3.0 + 1.5 * dm1 - 3.0 * d0 + 11.0 / 6.0 * dp1
    c2 = -0.5 * dm2 + 2.0 * dm1 - 2.5 * d0 + dp1
    c3 = -dm2 / 6.0 + 0.5 * dm1 - 0.5 * d0 + dp1 / 6.0
    return dp1 + r * c1 + r * r * c2 + r**3 * c3


def forward_back_extrapolate(
    d_hist: np.ndarray, delay_over_T, order: int = 1, max_steps: int = 2
) -> np.ndarray:
    """Forward extrapolation by whole steps, then back interpolation (section 2.3.2).

    Darby et al. (2001), as summarised in section 2.3.2 of the reference: when
    the main step T is not much smaller than the delay, the step-spaced
    points are not extrapolated straight to ``t^{n+1} + delta``.  Instead

    1. forward: the newest main-step points are extrapolated by ``m`` whole
       steps, ``m = ceil(delta / T)`` clipped to ``[1, max_steps]`` ("one or
       two time-steps ahead"), each with the fixed one-step cubic rule
       (Eq. (5.1) at ``delta = T``, Horiuchi et al. 1996:
       ``e^{k+1} = 4 d^k - 6 d^{k-1} + 4 d^{k-2} - d^{k-3}``), recursively;
    2. back: a polynomial of degree ``order`` through the ``order + 1`` newest
       points of that sequence, ending at ``t^{n+1+m}``, is evaluated at the
       target ``t^{n+1} + delta``.

    vlab's reading (the reference gives no formula): the method only differs
    from Eq. (5.1) through the lower order of the back interpolation.  The
    recursive one-step points all lie on the cubic through the last four
    desired outputs, so ``order = 3`` reproduces Eq. (5.1) exactly (a test
    checks this) -- which is why the reference's time-step-independent
    Eq. (5.1) supersedes the method.  ``order = 1`` (linear between the
    bracketing points) is the classical form; ``order = 2`` uses one more,
    earlier point.

    Parameters
    ----------
    d_hist : ndarray, shape (4, n)
        ``d_des`` at steps n-2, n-1, n, n+1 (oldest first), m.
    delay_over_T : float or ndarray, shape (n,)
        ``delta / T`` in main steps, >= 0; one value or one per actuator.
        Beyond ``max_steps`` the last polynomial is extrapolated.
    order : int
        Degree of the back interpolation, 1, 2 or 3.
    max_steps : int
        Most forward steps, 1 or 2.

    Returns
    -------
    ndarray, shape (n,)
        ``d_des^{n+1+delta}`` (m).
    """
    d = np.asarray(d_hist, float)
    r = np.broadcast_to(np.asarray(delay_over_T, float), d.shape[1:])
    m = np.clip(np.ceil(r - 1e-9), 1, max_steps).astype(int)
    pts = list(d)  # abscissae -3 .. 0 (main steps after t^{n+1}), then 1 .. m
    for _ in range(int(m.max(initial=1))):
        pts.append(poly3_extrapolate(np.array(pts[-4:]), 1.0))
    pts = np.array(pts)
    out = np.empty(r.shape)
    powers = np.arange(order + 1)[:, None]
    for mm in np.unique(m):
        sel = m == mm
        xs = np.arange(mm - order, mm + 1)
        coef = np.linalg.solve(npoly.polyvander(xs, order), pts[xs + 3][:, sel])
        out[sel] = np.sum(coef * r[sel] ** powers, axis=0)
    return out


def lsq_weights(order: int, points: int) -> np.ndarray:
    """Least-squares polynomial fit operator of Eq. (5.2).

    The ``points`` abscissae are the main steps ``x = -(points-1), ..., 0`` in
    units of T, the newest point at 0.

    Returns
    -------
    ndarray, shape (order + 1, points)
        ``W`` such that ``W @ d_hist`` are the power-series coefficients
        (in ``x = (t - t^{n+1}) / T``) of the best-fit polynomial.
    """
    x = np.arange(-(points - 1), 1, dtype=float)
    return np.linalg.pinv(npoly.polyvander(x, order))


def lpa_extrapolate(
    d_n: np.ndarray, v_n: np.ndarray, a_n: np.ndarray, a_nm1: np.ndarray, delay_s, T: float
) -> np.ndarray:
    """Extrapolation on a linearly predicted acceleration, Eq. (5.3).

    The acceleration is assumed linear from ``a^{n-1}``, ``a^n`` and the
    displacement integrated over ``delta + T`` from step n.

    Parameters
    ----------
    d_n, v_n, a_n, a_nm1 : ndarray, shape (n,)
        Desired displacement (m), velocity (m/s) and acceleration (m/s^2) at
        step n, and the acceleration at step n-1.
    delay_s : float or ndarray, shape (n,)
        Forward prediction delta (s).
    T : float
        Main step (s).

    Returns
    -------
    ndarray, shape (n,)
        ``d_com^{n+1} = d_des(t^{n+1} + delta)``.
    """
    s = np.asarray(delay_s, float) + T
    a_com = ((s + T) * a_n - s * a_nm1) / T
    return d_n + s * v_n + s * s / 3.0 * a_n + s * s / 6.0 * a_com


class _MainStepPredictor:
    """Common part: a deque of past ``d_des`` filled with the start value."""

    name = ""
    history = 1

    def __init__(self, main_step_s: float, n: int, d0: np.ndarray | None = None) -> None:
        self.T = float(main_step_s)
        self._n = int(n)
        start = np.zeros(n) if d0 is None else np.broadcast_to(np.asarray(d0, float), (n,))
        self._hist: deque[np.ndarray] = deque(
            [start.copy() for _ in range(self.history - 1)], maxlen=self.history
        )

    def _predict(self, hist: np.ndarray, delay_s) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def command(self, d_des_next: np.ndarray, delay_s, amplitude_factor) -> np.ndarray:
        """Main-step command ``d_com^{n+1} = d_des^{n+1+delta} / A`` (m).

        Parameters
        ----------
        d_des_next : ndarray, shape (n,)
            ``d_des^{n+1}`` just produced by the integrator (m).
        delay_s : float or ndarray, shape (n,)
            Delay estimate delta (s), >= 0.
        amplitude_factor : float or ndarray, shape (n,)
            Amplitude factor A (actual / command), > 0.
        """
        self._hist.append(np.asarray(d_des_next, float).copy())
        pred = self._predict(np.array(self._hist), delay_s)
        return pred / np.asarray(amplitude_factor, float)

    def substep(self, d_sub: np.ndarray, delay_s, amplitude_factor) -> np.ndarray:
        """Sub-step output: the interpolated main-step command, unchanged (m)."""
        return np.asarray(d_sub, float)

    def state_vector(self) -> np.ndarray:
        """The ``history - 1`` past desired outputs the next command uses, oldest first (m)."""
        keep = list(self._hist)[len(self._hist) - (self.history - 1):]
        return np.concatenate([np.ravel(h) for h in keep]) if keep else np.zeros(0)

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector`."""
        rows = np.asarray(x, float).reshape(self.history - 1, self._n)
        self._hist.clear()
        self._hist.extend(row.copy() for row in rows)

    def linear_model(self, delay_s=0.0, amplitude_factor=1.0) -> LinearModel:
        """The predictor as a linear filter at the main step, for a frozen estimate.

        ``d_com^{n+1} = C x + D d_des^{n+1}`` with ``x`` the past desired
        outputs (:meth:`state_vector`); built by probing the prediction rule
        (Eq. 5.1-5.3 are linear in the history for a fixed ``delta`` and
        ``A``).  The predictor's state is left as it was.

        Parameters
        ----------
        delay_s : float or ndarray
            Frozen delay estimate delta (s).
        amplitude_factor : float or ndarray
            Frozen amplitude factor A.
        """
        keep = self.state_vector()
        nx = keep.size
        n = np.size(self.command(np.zeros(self._n), delay_s, amplitude_factor))
        A, B = np.zeros((nx, nx)), np.zeros((nx, n))
        C, D = np.zeros((n, nx)), np.zeros((n, n))
        for j in range(nx + n):
            e = np.zeros(nx + n)
            e[j] = 1.0
            self.set_state_vector(e[:nx])
            y = self.command(e[nx:], delay_s, amplitude_factor)
            col = self.state_vector()
            (A if j < nx else B)[:, j if j < nx else j - nx] = col
            (C if j < nx else D)[:, j if j < nx else j - nx] = y
        self.set_state_vector(keep)
        return LinearModel(A, B, C, D, dt_s=self.T, inputs=("d_des_m",), outputs=("d_com_m",))


class NoPredictor(_MainStepPredictor):
    """No forward prediction: ``d_com = d_des / A``."""

    name = "none"

    def _predict(self, hist: np.ndarray, delay_s) -> np.ndarray:
        return hist[-1]


class Poly3Predictor(_MainStepPredictor):
    """Main-step exact third-order polynomial predictor, Eq. (5.1).

    Keeps the last four desired outputs; the history starts filled with the
    initial displacement (a test starting from rest).  For a smooth signal
    the prediction error is the Lagrange remainder
    ``d''''(xi) T^4 r (r+1) (r+2) (r+3) / 24`` with ``r = delta / T``.

    Parameters
    ----------
    main_step_s : float
        Main step T (s).
    n : int
        Number of interface DOFs.
    d0 : ndarray, optional
        Initial desired displacement (m).
    """

    name = "poly3"
    history = 4

    def _predict(self, hist: np.ndarray, delay_s) -> np.ndarray:
        return poly3_extrapolate(hist, np.asarray(delay_s, float) / self.T)


class ForwardBackPredictor(_MainStepPredictor):
    """Forward-then-back interpolation predictor (section 2.3.2, Darby et al. 2001).

    ``poly3-fb`` (``order = 1``) and ``poly3-fb2`` (``order = 2``): see
    :func:`forward_back_extrapolate`.  On a unit sine of angular frequency
    w the error is led by the back interpolation,
    ``(wT)^2 r (1 - r) / 2`` for ``order = 1`` and ``(wT)^3 (1 + r) r (1 - r) / 6``
    for ``order = 2`` (``r = delta / T < 1``), against ``(wT)^4`` for Eq. (5.1):
    it is less accurate than the direct extrapolation, with the same value at
    ``delta = T`` (docs/compensation.md, "Forward-then-back interpolation").

    Parameters
    ----------
    main_step_s : float
        Main step T (s).
    n : int
        Number of interface DOFs.
    d0 : ndarray, optional
        Initial desired displacement (m).
    order : int
        Degree of the back interpolation (1, 2 or 3; 3 is Eq. 5.1).
    max_steps : int
        Most forward steps (1 or 2).
    """

    name = "poly3-fb"
    history = 4

    def __init__(
        self,
        main_step_s: float,
        n: int,
        d0: np.ndarray | None = None,
        order: int = 1,
        max_steps: int = 2,
    ) -> None:
        if order not in (1, 2, 3) or max_steps not in (1, 2):
            raise ScenarioError(
                "compensation.predictor", f"poly3-fb{order}",
                "back-interpolation order 1-3 and 1 or 2 forward steps",
            )
        self.order, self.max_steps = int(order), int(max_steps)
        super().__init__(main_step_s, n, d0)

    def _predict(self, hist: np.ndarray, delay_s) -> np.ndarray:
        r = np.asarray(delay_s, float) / self.T
        return forward_back_extrapolate(hist, r, self.order, self.max_steps)


class LsqPredictor(_MainStepPredictor):
    """Least-squares polynomial extrapolation, Eq. (5.2) (Wallace et al. 2005a).

    A polynomial of order ``order`` is fitted in the least-squares sense
    through the newest ``points`` main-step desired outputs and evaluated
    ``delta`` after the newest one, ``t^{n+1} + delta``.  Section 5.2.2.2
    selects a 4th-order polynomial through 12 points.  The fit smooths noise
    but no point lies on the polynomial, so the command is slightly
    discontinuous from one main step to the next.

    Parameters
    ----------
    main_step_s : float
        Main step T (s).
    n : int
        Number of interface DOFs.
    d0 : ndarray, optional
        Initial desired displacement (m), fills the history.
    order : int
        Polynomial order O (default 4).
    points : int
        Number of main-step points p > O (default 12).
    """

    name = "lsq"

    def __init__(
        self,
        main_step_s: float,
        n: int,
        d0: np.ndarray | None = None,
        order: int = 4,
        points: int = 12,
    ) -> None:
        if points <= order:
            raise ScenarioError(
                _params.key("lsq_points"), points, f"must exceed the order lsq_order = {order}"
            )
        self.order, self.points, self.history = int(order), int(points), int(points)
        self._W = lsq_weights(self.order, self.points)
        super().__init__(main_step_s, n, d0)

    def _predict(self, hist: np.ndarray, delay_s) -> np.ndarray:
        coef = self._W @ hist  # (order + 1, n)
        r = np.asarray(delay_s, float) / self.T
        # Horner evaluation per actuator at x = r (each may have its own delay)
        out = coef[-1].copy()
        for c in coef[-2::-1]:
            out = out * r + c
        return out


class LinearAccelerationPredictor(_MainStepPredictor):
    """Linearly predicted acceleration extrapolation, Eq. (5.3) (Horiuchi & Konno 2001).

    The integrator provides ``d^{n+1}`` but the velocity and acceleration
    only at step n, so Eq. (5.3) is applied from step n over ``delta + T``.
    Here ``v^n``, ``a^n``, ``a^{n-1}`` are recovered from the last four
    displacements with central differences,
    ``v^n = (d^{n+1} - d^{n-1}) / 2T`` and ``a^n = (d^{n+1} - 2 d^n + d^{n-1}) / T^2``,
    which are *exactly* the velocity and acceleration of the explicit
    Newmark (gamma = 1/2, beta = 0) and central difference schemes, so the
    interface stays ``command(d_des_next, ...)``.  For a sine of angular
    frequency w the leading error is ``w^3 T^2 (delta + T) / 6`` times the
    amplitude (the central-difference velocity), one order lower than Eq. (5.1).
    """

    name = "lpa"
    history = 4

    def _predict(self, hist: np.ndarray, delay_s) -> np.ndarray:
        dm2, dm1, d0, dp1 = hist
        T = self.T
        v_n = (dp1 - dm1) / (2.0 * T)
        a_n = (dp1 - 2.0 * d0 + dm1) / (T * T)
        a_nm1 = (d0 - 2.0 * dm1 + dm2) / (T * T)
        return lpa_extrapolate(d0, v_n, a_n, a_nm1, delay_s, T)


@dataclass(frozen=True)
class LsqParams:
    """Parameters of ``lsq``, Eq. (5.2) (section 5.2.2.2: a 4th-order fit through 12 points)."""

    lsq_order: int = param(4, lo=1, hi=8, doc="order O of the least-squares polynomial")
    lsq_points: int = param(12, lo=2, hi=64, doc="main-step points of the fit (> lsq_order)")


@dataclass(frozen=True)
class LaguerreParams:
    """Parameters of ``laguerre``, Eq. (5.4)-(5.6)."""

    laguerre_order: int = param(4, lo=0, hi=12, doc="order of the Laguerre network")
    laguerre_alpha_per_s: float = param(200.0, unit="1/s", lo=0.0, lo_open=True,
                                        doc="pole of the Laguerre functions")


#: ``compensation.predictor`` name -> entry; factory ``(T, n, d0, table, t)``
PREDICTORS = Registry("predictor", key="compensation.predictor", prefix="compensation.",
                      protocol=Predictor)


def _plain(name: str, cls: type, doc: str) -> None:
    PREDICTORS.register(name, lambda main_step_s, n, d0, params, sub_step_s:
                        cls(main_step_s, n, d0), doc=doc)


_plain("none", NoPredictor, "no forward prediction, d_com = d_des / A")
_plain("poly3", Poly3Predictor, "exact third-order polynomial extrapolation, Eq. (5.1)")


@PREDICTORS.register("lsq", params=LsqParams, doc="least-squares polynomial, Eq. (5.2)")
def _lsq_factory(main_step_s, n, d0, params, sub_step_s):
    p = _params.read(params, LsqParams)
    return LsqPredictor(main_step_s, n, d0, order=p.lsq_order, points=p.lsq_points)


_plain("lpa", LinearAccelerationPredictor, "linearly predicted acceleration, Eq. (5.3)")


@PREDICTORS.register("laguerre", params=LaguerreParams,
                     doc="Laguerre-network extrapolation, Eq. (5.4)-(5.6)")
def _laguerre_factory(main_step_s, n, d0, params, sub_step_s):
    from vlab.compensation.laguerre import LaguerrePredictor

    if sub_step_s is None:
        raise ScenarioError("sub_step_ms", None, "the laguerre predictor needs the sub-step")
    p = _params.read(params, LaguerreParams)
    return LaguerrePredictor(main_step_s, sub_step_s, n, d0, order=p.laguerre_order,
                             alpha_per_s=p.laguerre_alpha_per_s)


# section 2.3.2 (Darby et al. 2001): forward by whole steps, back-interpolate
for _name, _order in (("poly3-fb", 1), ("poly3-fb2", 2)):
    PREDICTORS.register(
        _name,
        lambda main_step_s, n, d0, params, sub_step_s, _o=_order:
        ForwardBackPredictor(main_step_s, n, d0, order=_o),
        doc=f"forward by whole steps, back-interpolate with degree {_order}, section 2.3.2",
    )
del _name, _order


def make_predictor(
    name: str,
    main_step_s: float,
    n: int,
    d0: np.ndarray | None = None,
    params: Mapping[str, object] | None = None,
    sub_step_s: float | None = None,
):
    """Build the predictor called ``name`` (``compensation.predictor``).

    Parameters
    ----------
    name : str
        ``none``, ``poly3``, ``lsq``, ``lpa``, ``laguerre``, or the
        forward-then-back interpolations ``poly3-fb`` / ``poly3-fb2``
        (section 2.3.2, :class:`ForwardBackPredictor`).
    main_step_s : float
        Main step T (s).
    n : int
        Number of actuators (interface DOFs).
    d0 : ndarray, optional
        Initial desired displacement (m).
    params : mapping, optional
        The ``[compensation]`` table (``lsq_order``, ``lsq_points``,
        ``laguerre_order``, ``laguerre_alpha_per_s``); keys no algorithm
        knows raise :class:`ScenarioError`.
    sub_step_s : float, optional
        Sub-step t (s); required by ``laguerre``.
    """
    params = {} if params is None else params
    _params.check_table(params)
    if name not in PREDICTORS:
        raise ScenarioError(
            "compensation.predictor", name, f"unknown predictor; choose one of {sorted(PREDICTORS)}"
        )
    return PREDICTORS[name].factory(main_step_s, n, d0, params, sub_step_s)
