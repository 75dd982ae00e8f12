"""What the outer loops (section 5.2.4 of the reference thesis) share.

An outer loop learns the sub-step from the times of successive ``modify``
calls and rebuilds its discrete filters when it changes (:func:`tick`); those
that shape the command themselves (``ats``, ``ff-pi``) hand the predictor no
delay and unit amplitude (:class:`CommandShaper`) and run second-order
filters on each actuator (:func:`biquad_step`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CommandShaper", "biquad_step", "tick"]


def tick(loop, time_s: float) -> float:
    """The sub-step ``dt`` (s) of a ``modify`` call at ``time_s``; ``loop._discretise(dt)``
    when it differs from the last one (not float jitter of ``tk``).

    ``loop`` keeps ``_t`` (the last call's time) and ``_dt`` (0 before the first call).
    """
    dt = time_s - loop._t
    if not dt > 0.0:
        dt = loop._dt if loop._dt > 0.0 else 1e-4
    loop._t = time_s
    if abs(dt - loop._dt) > 1e-9 * dt:
        loop._discretise(dt)
    return dt


def biquad_step(b: np.ndarray, a: np.ndarray, state: np.ndarray, x: np.ndarray) -> np.ndarray:
    """One step of ``(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`` on each actuator.

    Direct form I.  ``b``, ``a``: ``(3,)`` for every actuator or ``(n, 3)`` one row
    each (``a[..., 0] = 1``); ``state``: ``(n, 4)``, the last two inputs and the
    last two outputs, updated in place; ``x``: ``(n,)``.  Returns the outputs.
    """
    y = (b[..., 0] * x + b[..., 1] * state[:, 0] + b[..., 2] * state[:, 1]
         - a[..., 1] * state[:, 2] - a[..., 2] * state[:, 3])
    state[:, 1], state[:, 0] = state[:, 0], x
    state[:, 3], state[:, 2] = state[:, 2], y
    return y


class CommandShaper:
    """Base of the outer loops that compensate by shaping the command (``n`` actuators)."""

    rate = "outer"
    n: int

    @property
    def delay_s(self) -> np.ndarray:
        """Delay handed to the predictor: none (the outer loop compensates)."""
        return np.zeros(self.n)

    @property
    def amplitude_factor(self) -> np.ndarray:
        """Amplitude factor handed to the predictor: one."""
        return np.ones(self.n)

    def update(self, time_s: float, d_des, d_act, d_des_next=None):
        """Estimator interface: the predictor's constant inputs."""
        return self.delay_s, self.amplitude_factor
