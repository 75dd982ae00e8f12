"""Laguerre end-of-line extrapolator on the sub-step signal (section 5.2.2.4).

The extrapolator is a filter on the sub-step desired output: the Laguerre
state ``m`` (Eq. 5.5) is an exponentially weighted projection of the recent
history of the input, and the prediction ``delta`` ahead is the Laguerre
series evaluated at ``-alpha delta`` (Eq. 5.4, polynomials of Eq. 5.6).  For
a constant input ``m = (d, 0, ..., 0)`` and the output equals the input; for
a ramp of slope ``c`` the output is ``d + c delta`` exactly, whatever alpha.

The continuous state space of Eq. (5.5) is discretised with a first-order
hold (:func:`scipy.signal.cont2discrete`, ``method="foh"``), exact for the
piecewise-linear sub-step signal.  The scaling alpha (1/s) sets the memory
``~ (order + 1) / alpha``: a larger alpha predicts more accurately at low
frequency but amplifies high frequencies more (the filter gain peaks at
about ``alpha / (2 pi) / 3`` Hz; with the default order 4, alpha = 200 /s
and delta = 10 ms the error on a 5 Hz sine is 0.4 % of its amplitude and
the peak gain ~15 near 66 Hz) -- the higher-mode sensitivity that made
test C of section 5.3.4 unstable.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LaguerreExtrapolator", "LaguerrePredictor", "laguerre_state_space"]


def laguerre_state_space(order: int, alpha_per_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Continuous matrices of Eq. (5.5).

    Returns
    -------
    A : ndarray, shape (order + 1, order + 1)
        Lower-triangular matrix with every entry ``-alpha``.
    B : ndarray, shape (order + 1, 1)
        ``alpha`` in every row.
    """
    n = order + 1
    A = -alpha_per_s * np.tril(np.ones((n, n)))
    B = alpha_per_s * np.ones((n, 1))
    return A, B


class LaguerreExtrapolator:
    """Per-sub-step Laguerre extrapolation delta ahead, Eq. (5.4)-(5.6).

    Call :meth:`step` once per sub-step with the current sub-step desired
    output; it returns the value predicted ``delta`` ahead.

    Parameters
    ----------
    sub_step_s : float
        Sub-step t (s), the rate at which :meth:`step` is called.
    n : int
        Number of actuators.
    order : int
        Highest polynomial order p (default 4: L_0 ... L_4, section 5.2.2.4).
    alpha_per_s : float
        Scaling factor alpha (1/s), > 0.
    d0 : ndarray, optional
        Initial (steady) input (m); the state starts at rest there.
    """

    def __init__(
        self,
        sub_step_s: float,
        n: int,
        order: int = 4,
        alpha_per_s: float = 200.0,
        d0: np.ndarray | None = None,
    ) -> None:
        self.t = float(sub_step_s)
        self.order, self.alpha = int(order), float(alpha_per_s)
        A, B = laguerre_state_space(self.order, self.alpha)
        k = self.order + 1
        from scipy.signal import cont2discrete  # on use: scipy.signal is slow to import

        Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, np.eye(k), np.zeros((k, 1))), self.t, "foh")
        # FOH realisation: x_{k+1} = Ad x_k + Bd u_k,  m_k = Cd x_k + Dd u_k
        self._Ad, self._Bd, self._Cd, self._Dd = Ad, Bd[:, 0], Cd, Dd[:, 0]
        start = np.zeros(n) if d0 is None else np.broadcast_to(np.asarray(d0, float), (n,))
        m0 = np.zeros((k, n))
        m0[0] = start
        # FOH state consistent with m = m0 under the constant input `start`
        self._x = np.linalg.solve(self._Cd, m0 - np.outer(self._Dd, start))
        self._m = m0
        self._ks = np.arange(k, dtype=float)[:, None]
        self._delay_key: np.ndarray | None = None
        self._L = np.zeros((k, n))

    @property
    def coefficients(self) -> np.ndarray:
        """Current Laguerre coefficients ``m_k`` (shape (order + 1, n), m)."""
        return self._m

    def _weights(self, delay_s, n: int) -> np.ndarray:
        d = np.broadcast_to(np.asarray(delay_s, float), (n,))
        if self._delay_key is None or not np.array_equal(d, self._delay_key):
            from scipy.special import eval_laguerre  # not at import (vlab run start-up)

            self._L = eval_laguerre(self._ks, -self.alpha * d[None, :])
            self._delay_key = d.copy()
        return self._L

    def step(self, d_des: np.ndarray, delay_s) -> np.ndarray:
        """Feed the sub-step input and return ``d(t + delta)`` (m), Eq. (5.4).

        Parameters
        ----------
        d_des : ndarray, shape (n,)
            Sub-step desired output now (m).
        delay_s : float or ndarray, shape (n,)
            Prediction horizon delta (s), >= 0.
        """
        u = np.asarray(d_des, float)
        self._m = self._Cd @ self._x + np.outer(self._Dd, u)
        self._x = self._Ad @ self._x + np.outer(self._Bd, u)
        return np.sum(self._m * self._weights(delay_s, u.size), axis=0)


class LaguerrePredictor:
    """Predictor interface around :class:`LaguerreExtrapolator` (``laguerre``).

    At main steps :meth:`command` passes the desired output through
    unchanged (no prediction, no amplitude correction), so the sub-step
    generator *interpolates* ``d_des`` (with Eq. 6.3, a third-order
    polynomial, as in section 5.2.2.4); at every sub-step :meth:`substep`
    extrapolates the interpolated value ``delta`` ahead and divides it by the
    amplitude factor.

    Parameters
    ----------
    main_step_s, sub_step_s : float
        Main step T and sub-step t (s).
    n : int
        Number of actuators.
    d0 : ndarray, optional
        Initial desired displacement (m).
    order : int
        Laguerre order p (default 4).
    alpha_per_s : float
        Scaling factor alpha (1/s, default 200).
    """

    name = "laguerre"

    def __init__(
        self,
        main_step_s: float,
        sub_step_s: float,
        n: int,
        d0: np.ndarray | None = None,
        order: int = 4,
        alpha_per_s: float = 200.0,
    ) -> None:
        self.T = float(main_step_s)
        self.extrapolator = LaguerreExtrapolator(sub_step_s, n, order, alpha_per_s, d0)

    def command(self, d_des_next: np.ndarray, delay_s, amplitude_factor) -> np.ndarray:
        """Main-step value for the generator: ``d_des^{n+1}`` itself (m)."""
        return np.asarray(d_des_next, float).copy()

    def linear_model(self, delay_s=0.0, amplitude_factor=1.0):
        """Not yet as a filter: it works at the sub-step (its state: :meth:`state_vector`)."""
        raise NotImplementedError("laguerre predictor linear model not yet implemented")

    def state_vector(self) -> np.ndarray:
        """The Laguerre filter state ``x`` (Eq. 5.5), flattened."""
        return self.extrapolator._x.ravel().copy()

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector`."""
        ex = self.extrapolator
        ex._x = np.asarray(x, float).reshape(ex._x.shape).copy()

    def substep(self, d_sub: np.ndarray, delay_s, amplitude_factor) -> np.ndarray:
        """Sub-step command ``d(t + delta) / A`` from the interpolated ``d_des`` (m)."""
        return self.extrapolator.step(d_sub, delay_s) / np.asarray(amplitude_factor, float)
