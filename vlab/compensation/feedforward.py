"""Model-based feedforward plus feedback: the RTHS benchmark's sample-controller structure.

The benchmark control problem (Silva, Gomez, Dyke et al., Mechanical Systems
and Signal Processing 142, 2020) ships a tracking controller made of a
feedforward compensator, the inverse of a low-order model of the nominal
transfer system, and a feedback loop on the tracking error.  ``ff-pi`` is that
structure as a vlab outer loop (the slot of MCSmd, section 5.2.4 of the
reference thesis), run once per sub-step on each actuator:

* **Feedforward**, a proper inverse of a low-order model.  The transfer
  system is modelled as ``G_m(s) = g / (1 + s tau / 2)^2``: two real poles
  with a low-frequency delay ``tau`` (the phase of ``G_m`` is ``-w tau`` for
  small ``w``) and static gain ``g``.  For the benchmark's plant (25 ms at low
  frequency; gain 0.85 at 5 Hz and 0.63 at 10 Hz) ``tau = 25 ms`` puts the
  double pole at 80 rad/s and gives 0.87 and 0.62.  Its inverse is improper,
  so it is rolled off by a double low-pass at ``f_lp``::

      F(s) = (1 + s tau' / 2)^2 / (g (1 + s / w_lp)^2),   tau' = tau + 2 / w_lp

  (the low-pass's own low-frequency lag ``2 / w_lp`` is added to the inverted
  delay, so the feedforward's net lead at low frequency is the model's
  ``tau``), discretised by the bilinear transform at the sub-step
  (:func:`scipy.signal.cont2discrete`), run as a direct-form filter on the
  demand.
* **Feedback**, PI on the tracking error ``e = r_prev - y_prev`` (the demand
  and the measurement of the previous sub-step, so both belong to the same
  instant)::

      u = F(r) + K_p e + K_i sum(e) t

  The integral is clipped to ``+/- ff_integral_limit_mm``.

The outer loop hands the predictor zero delay and unit amplitude: the
feedforward does the compensation (use ``compensation.predictor = "none"``).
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

__all__ = ["FeedforwardPI", "FeedforwardPIParams", "inverse_model_filter", "make_ff_pi"]


@dataclass(frozen=True)
class FeedforwardPIParams(LimitParams):
    """Parameters of ``ff-pi``; ``delay_ms`` and ``amplitude_factor`` describe the model."""

    ff_lowpass_hz: float = param(100.0, unit="Hz", lo=0.0, lo_open=True,
                                 doc="corner of the double low-pass that makes the inverse proper")
    ff_kp: float = param(0.0, lo=0.0, hi=10.0, doc="proportional gain of the feedback (-)")
    ff_ki: float = param(0.0, unit="1/s", lo=0.0, hi=1e4, doc="integral gain of the feedback")
    ff_integral_limit_mm: float = param(5.0, unit="mm", lo=0.0,
                                        doc="clip of the feedback's integral term")


def inverse_model_filter(delay_s: float, gain: float, lowpass_hz: float,
                         dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """``(b, a)`` of ``F(s) = (1 + s tau'/2)^2 / (g (1 + s/w_lp)^2)`` at ``dt_s`` (bilinear).

    ``tau' = tau + 2 / w_lp``: the net low-frequency lead is ``tau = delay_s``
    (``delay_s = 0``: the low-pass cancelled, ``1/g``).
    """
    w = 2.0 * math.pi * lowpass_hz
    h = 0.5 * (delay_s + 2.0 / w) if delay_s > 0 else 1.0 / w
    num = np.array([h * h, 2.0 * h, 1.0]) / gain
    den = np.array([1.0 / (w * w), 2.0 / w, 1.0])
    from scipy.signal import cont2discrete  # here, not at import: scipy.signal costs 1.3 s

    b, a, _ = cont2discrete((num, den), dt_s, method="bilinear")
    b = np.ravel(b)
    return b / a[0], np.asarray(a, float) / a[0]


class FeedforwardPI(CommandShaper):
    """The ``ff-pi`` outer loop (an :class:`~vlab.core.protocols.OuterLoop`).

    Parameters
    ----------
    n : int
        Interface actuators.
    delay_s, gain : ndarray
        Model delay ``tau`` (s) and static gain ``g`` per actuator.
    lowpass_hz : float
        Roll-off corner of the inverse (Hz).
    kp, ki : float
        Feedback gains (-, 1/s).
    integral_limit_m : float
        Clip of the integral term (m).
    d0 : ndarray
        Initial interface displacement (m); the filters start at rest there.
    """

    def __init__(self, n: int, delay_s, gain, lowpass_hz: float, kp: float, ki: float,
                 integral_limit_m: float, d0) -> None:
        self.n = int(n)
        self.model_delay_s = np.broadcast_to(np.asarray(delay_s, float), (n,)).copy()
        self.model_gain = np.broadcast_to(np.asarray(gain, float), (n,)).copy()
        self.lowpass_hz, self.kp, self.ki = float(lowpass_hz), float(kp), float(ki)
        self.integral_limit_m = float(integral_limit_m)
        self.d0 = np.broadcast_to(np.asarray(d0, float), (n,)).copy()
        self._dt = 0.0
        self.reset()

    def reset(self) -> None:
        """Back to rest at ``d0``: filter histories and integral cleared."""
        self._t = 0.0
        self._state = np.zeros((self.n, 4))  # the filter's last two demands and outputs
        self._r_prev = np.zeros(self.n)
        self._integral = np.zeros(self.n)

    def _discretise(self, dt: float) -> None:
        self._dt = dt
        ba = [inverse_model_filter(float(self.model_delay_s[i]), float(self.model_gain[i]),
                                   self.lowpass_hz, dt) for i in range(self.n)]
        self._b = np.array([b for b, _ in ba])  # (n, 3), one filter per actuator
        self._a = np.array([a for _, a in ba])

    def gains(self) -> Mapping[str, np.ndarray]:
        """The feedback's integral term (m) to record."""
        return {"ffpi_integral_m": self._integral.copy()}

    def modify(self, time_s: float, command, d_act_prev) -> np.ndarray:
        """The actuator command: feedforward of the demand plus PI on the last error.

        Parameters
        ----------
        time_s : float
            Time of the sub-step (s); successive calls give the sub-step.
        command : array_like, shape (n,)
            Demand for this sub-step (m).
        d_act_prev : array_like, shape (n,)
            Last measured displacement (m), one sub-step old.
        """
        dt = tick(self, time_s)
        r = np.asarray(command, float) - self.d0
        e = self._r_prev - (np.asarray(d_act_prev, float) - self.d0)
        lim = self.integral_limit_m
        self._integral = np.clip(self._integral + self.ki * e * dt, -lim, lim)
        out = biquad_step(self._b, self._a, self._state, r)
        self._r_prev = r
        cmd = self.d0 + out + self.kp * e + self._integral
        return np.where(np.isfinite(cmd), cmd, np.asarray(command, float))

    def linear_model(self) -> LinearModel:
        """The feedforward filter per actuator at the current sub-step (feedback left out)."""
        if self._dt <= 0.0:
            raise NotImplementedError("ff-pi: the sub-step is known after the first modify()")
        n = self.n
        A = np.zeros((2 * n, 2 * n))
        B = np.zeros((2 * n, n))
        C = np.zeros((n, 2 * n))
        D = np.zeros((n, n))
        for i, (b, a) in enumerate(zip(self._b, self._a, strict=True)):  # controllable canonical
            j = 2 * i
            A[j, j:j + 2] = -a[1:]
            A[j + 1, j] = 1.0
            B[j, i] = 1.0
            C[i, j:j + 2] = b[1:] - b[0] * a[1:]
            D[i, i] = b[0]
        names = tuple(f"act{i + 1}_demand_m" for i in range(n))
        outs = tuple(f"act{i + 1}_com_m" for i in range(n))
        return LinearModel(A, B, C, D, self._dt, names, outs)


@OUTER_LOOPS.register("ff-pi", params=FeedforwardPIParams,
                      doc="model-based feedforward (inverse of a low-order model) plus PI "
                          "feedback, the RTHS benchmark's sample-controller structure")
def make_ff_pi(table, n: int, main_step_s: float, d0) -> FeedforwardPI:
    """``ff-pi`` from the ``[compensation]`` table: ``delay_ms``, ``amplitude_factor`` model it."""
    p = _params.read(table, FeedforwardPIParams)
    delay_s, gain = initial_values(p, n, limits(p))
    return FeedforwardPI(n, delay_s, gain, p.ff_lowpass_hz, p.ff_kp, p.ff_ki,
                         p.ff_integral_limit_mm * 1e-3, d0)
