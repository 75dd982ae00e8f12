"""Adaptive time series compensator, ATS (Chae, Kazemibidokhti & Ricles 2013).

Chae, Kazemibidokhti and Ricles, "Adaptive time series compensator for delay
compensation of servo-hydraulic actuator systems for real-time hybrid
simulation", Earthquake Engineering and Structural Dynamics 42 (2013).  The
command is a linear combination of the target displacement and its first two
derivatives, with coefficients identified online::

    u_k = a0 x_k + a1 x'_k + a2 x''_k

For a transfer system that is a delay ``tau`` with gain ``g``, ``u(t) = x_m(t
+ tau) / g ~ (x_m + tau x_m' + tau^2/2 x_m'') / g``, so the coefficients start
at ``a = [1, tau, tau^2/2] / g`` (``compensation.delay_ms``,
``compensation.amplitude_factor``).  They are then fitted by least squares to
the same relation on the *measured* response, command against measured
displacement, velocity and acceleration, over an exponentially weighted
window (forgetting factor ``lambda = exp(-t / ats_window_s)``)::

    minimise  sum_j lambda^(k-j) (u_j - [x_m, x_m', x_m'']_j . a)^2

Both sides are passed through the same two-pole low-pass at ``ats_filter_hz``
before the backward differences, which keeps the relation (a linear filter
commutes with it) and keeps the sensor noise out of the derivatives.  The
normal equations are accumulated every sub-step and solved every
``ats_update_every`` sub-steps once ``ats_start_s`` has passed; each
coefficient is clipped to its bounds (``a0`` in ``[0.5, 2]``; ``a1`` in ``[0,
ats_a1_max_s]``; ``a2`` in ``[0, ats_a2_max_s2]``).  vlab's outer-loop slot
(section 5.2.4 of the reference thesis): the target is the sub-step demand,
its derivatives backward differences; use ``compensation.predictor = "none"``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from vlab.compensation import _params
from vlab.compensation._outer import CommandShaper, biquad_step, tick
from vlab.compensation.mcsmd import OUTER_LOOPS
from vlab.compensation.settings import LimitParams, initial_values, limits
from vlab.core.params import param
from vlab.core.protocols import LinearModel

__all__ = ["ATSController", "ATSParams", "make_ats"]


@dataclass(frozen=True)
class ATSParams(LimitParams):
    """Parameters of ``ats``; ``delay_ms`` and ``amplitude_factor`` set the initial coefficients."""

    ats_window_s: float = param(2.0, unit="s", lo=0.0, lo_open=True,
                                doc="time constant of the least-squares window")
    ats_filter_hz: float = param(20.0, unit="Hz", lo=0.0, lo_open=True,
                                 doc="corner of the low-pass on command and measurement")
    ats_update_every: float = param(32, lo=1, doc="sub-steps between coefficient updates (whole)")
    ats_start_s: float = param(1.0, unit="s", lo=0.0, doc="time before the first update")
    ats_a1_max_s: float = param(0.1, unit="s", lo=0.0, lo_open=True, doc="upper bound of a1")
    ats_a2_max_s2: float = param(0.005, unit="s^2", lo=0.0, lo_open=True,
                                 doc="upper bound of a2")


class ATSController(CommandShaper):
    """The ``ats`` outer loop (an :class:`~vlab.core.protocols.OuterLoop`), one actuator each.

    Parameters
    ----------
    n : int
        Interface actuators.
    delay_s, gain : ndarray
        Initial delay (s) and gain per actuator: ``a = [1, tau, tau^2/2] / g``.
    window_s, filter_hz, update_every, start_s, a1_max_s, a2_max_s2
        See :class:`ATSParams`.
    d0 : ndarray
        Initial interface displacement (m).
    """

    def __init__(self, n: int, delay_s, gain, *, window_s: float, filter_hz: float,
                 update_every: int, start_s: float, a1_max_s: float, a2_max_s2: float,
                 d0) -> None:
        self.n = int(n)
        tau = np.broadcast_to(np.asarray(delay_s, float), (n,))
        g = np.broadcast_to(np.asarray(gain, float), (n,))
        self.a_initial = np.column_stack([1.0 / g, tau / g, 0.5 * tau * tau / g])
        self.window_s, self.filter_hz = float(window_s), float(filter_hz)
        self.update_every, self.start_s = int(update_every), float(start_s)
        self.lo = np.array([0.5, 0.0, 0.0])
        self.hi = np.array([2.0, float(a1_max_s), float(a2_max_s2)])
        self.d0 = np.broadcast_to(np.asarray(d0, float), (n,)).copy()
        self._dt = 0.0
        self.reset()

    def reset(self) -> None:
        """Back to the initial coefficients, histories cleared."""
        n = self.n
        self.a = np.clip(self.a_initial, self.lo, self.hi)
        self._t, self._k = 0.0, 0
        self._r = np.zeros((n, 3))       # demand now, one and two sub-steps back
        self._u_prev = np.zeros(n)       # the last command (about d0)
        self._fu = np.zeros((n, 4))      # filter states of command and measurement
        self._fx = np.zeros((n, 4))
        self._xf = np.zeros((n, 3))      # filtered measurement, three latest
        self._R = np.zeros((n, 3, 3))
        self._p = np.zeros((n, 3))

    def _discretise(self, dt: float) -> None:
        self._dt = dt
        from scipy.signal import butter  # here, not at import: scipy.signal costs 1.3 s

        b, a = butter(2, self.filter_hz, fs=1.0 / dt)
        self._b, self._a = b, a
        self._lam = math.exp(-dt / self.window_s)

    def gains(self) -> Mapping[str, np.ndarray]:
        """The coefficients to record: ``a0`` (-), ``a1`` (s), ``a2`` (s^2)."""
        return {f"ats_a{i}": self.a[:, i].copy() for i in range(3)}

    def _learn(self, x_meas: np.ndarray) -> None:
        """Accumulate the window's normal equations; solve every ``update_every`` sub-steps."""
        dt = self._dt
        uf = biquad_step(self._b, self._a, self._fu, self._u_prev)
        xf = biquad_step(self._b, self._a, self._fx, x_meas)
        self._xf = np.column_stack([xf, self._xf[:, :2]])
        if self._k < 3:
            return
        h = self._xf
        phi = np.column_stack([h[:, 0], (h[:, 0] - h[:, 1]) / dt,
                               (h[:, 0] - 2.0 * h[:, 1] + h[:, 2]) / (dt * dt)])
        lam = self._lam
        self._R = lam * self._R + phi[:, :, None] * phi[:, None, :]
        self._p = lam * self._p + phi * uf[:, None]
        if self._t < self.start_s or self._k % self.update_every:
            return
        for i in range(self.n):
            R = self._R[i]
            scale = np.sqrt(np.diag(R))
            if not np.all(scale > 0):
                continue
            Rn = R / np.outer(scale, scale)
            if np.linalg.cond(Rn) > 1e10:
                continue
            a = np.linalg.solve(Rn, self._p[i] / scale) / scale
            if np.all(np.isfinite(a)):
                self.a[i] = np.clip(a, self.lo, self.hi)

    def modify(self, time_s: float, command, d_act_prev) -> np.ndarray:
        """The command ``a0 r + a1 r' + a2 r''`` of the demand ``r`` (about ``d0``).

        ``d_act_prev``, the measurement one sub-step old, belongs with the
        previous command: both enter the fit before this command is formed.
        """
        dt = tick(self, time_s)
        self._k += 1
        self._learn(np.asarray(d_act_prev, float) - self.d0)
        r = np.asarray(command, float) - self.d0
        self._r = np.column_stack([r, self._r[:, :2]])
        h = self._r if self._k >= 3 else np.repeat(r[:, None], 3, axis=1)
        rd = (h[:, 0] - h[:, 1]) / dt
        rdd = (h[:, 0] - 2.0 * h[:, 1] + h[:, 2]) / (dt * dt)
        u = self.a[:, 0] * r + self.a[:, 1] * rd + self.a[:, 2] * rdd
        u = np.where(np.isfinite(u), u, r)
        self._u_prev = u
        return self.d0 + u

    def linear_model(self) -> LinearModel:
        """The compensator with its coefficients frozen (demand -> command, at the sub-step)."""
        if self._dt <= 0.0:
            raise NotImplementedError("ats: the sub-step is known after the first modify()")
        n, dt = self.n, self._dt
        A = np.zeros((2 * n, 2 * n))
        B = np.zeros((2 * n, n))
        C = np.zeros((n, 2 * n))
        D = np.zeros((n, n))
        for i in range(n):  # states: r_{k-1}, r_{k-2}
            j = 2 * i
            a0, a1, a2 = self.a[i]
            A[j + 1, j] = 1.0
            B[j, i] = 1.0
            C[i, j] = -a1 / dt - 2.0 * a2 / dt ** 2
            C[i, j + 1] = a2 / dt ** 2
            D[i, i] = a0 + a1 / dt + a2 / dt ** 2
        names = tuple(f"act{i + 1}_demand_m" for i in range(n))
        outs = tuple(f"act{i + 1}_com_m" for i in range(n))
        return LinearModel(A, B, C, D, dt, names, outs)


@OUTER_LOOPS.register("ats", params=ATSParams,
                      doc="adaptive time series compensator (Chae, Kazemibidokhti & Ricles 2013)")
def make_ats(table, n: int, main_step_s: float, d0) -> ATSController:
    """``ats`` from the ``[compensation]`` table."""
    p = _params.read(table, ATSParams)
    delay_s, gain = initial_values(p, n, limits(p))
    every = p.ats_update_every
    if float(every) != int(every):
        from vlab.core.errors import ScenarioError

        raise ScenarioError(_params.key("ats_update_every"), every, "must be a whole number")
    return ATSController(n, delay_s, gain, window_s=p.ats_window_s, filter_hz=p.ats_filter_hz,
                         update_every=int(every), start_s=p.ats_start_s,
                         a1_max_s=p.ats_a1_max_s, a2_max_s2=p.ats_a2_max_s2, d0=d0)
