"""MCSmd: minimal control synthesis with modified demand (section 5.2.4).

The MCS family (Stoten 1993) is an adaptive *outer-loop* controller around
the actuator and its inner loop.  MCSmd (Lim et al. 2005, cited in
section 2.3 and 5.2.4 of the reference) has three parts, all run once per
sub-step on each actuator:

1. **Reference-model compensator on the demand.**  The demand ``r`` (the
   sub-step command the predictor produced) is passed through the inverse of
   the reference model, ``r' = G_m^{-1} r``, so that the reference-model
   output follows ``r`` itself.  First order, ``G_m = 1 / (tau_m s + 1)``:
   ``r' = r + tau_m r_dot``; second order, ``G_m = w_m^2 / (s^2 + 2 zeta w_m s
   + w_m^2)``: ``r' = r + (2 zeta / w_m) r_dot + r_ddot / w_m^2`` (backward
   differences over the sub-step).
2. **Reference model.**  ``x_m' = A_m x_m + B_m r'`` (discretised exactly,
   zero-order hold over the sub-step).
3. **MCS control law** with the measured actuator state ``x`` (displacement;
   plus velocity ``/ w_m`` for the second-order model, from the backward
   difference of the measurement)::

       u   = K x + K_R r'
       y_e = C_e (x_m - x),                 C_e = B_m^T P,  A_m^T P + P A_m = -I
       K   = K_E  + alpha int(y_e x^T) dt  + beta y_e x^T
       K_R = K_RE + alpha int(y_e r')  dt  + beta y_e r'

   integrated with a forward-Euler step (ODE1, the solver the reference
   chose).  The initial gains are the **Erzberger gains** of perfect model
   following for the actuator model ``x' = A x + B u``:
   ``K_E = B^+ (A_m - A)``, ``K_RE = B^+ B_m`` ("the asymptotic values
   reached by the gains when the adaptive tuning is complete").

The actuator model is identified by its low-frequency delay ``tau_a``
(docs/actuator-calibration.md: about 4.8 ms for the vlab actuator): a first
order lag with time constant ``tau_a``, or a second-order system with damping
``zeta`` and natural frequency ``w_a = 2 zeta / tau_a`` (both have a phase
lag of ``w tau_a`` at low frequency).  The reference model is the same family
with ``tau_m``.  With ``tau_m = tau_a`` the Erzberger gains are ``K_E = 0``
and ``K_RE = 1``: the controller starts as the pure inverse-model
compensator and adapts from there.

Signals are handled about the initial position ``d0`` in units of
``unit_m`` (default 7.5 mm: 1 V of a +/-10 V = +/-75 mm full scale), so
``alpha`` is in 1/(unit^2 s) (the reference used alpha = 10 in test A and
found 50 unstable), and the gains are dimensionless (the second state is the
velocity divided by ``w_m``).  The default ``beta = 0`` (integral adaptation
only): with ``beta = alpha / 10`` the mdof10 rig test diverges at alpha = 10.
Each gain is kept within ``gain_limit`` of its Erzberger value; when a bound
is hit (or a non-finite value appears, which is reset to the Erzberger value)
the controller counts the sub-step in
:attr:`MCSmdController.clipped_substeps` and warns once, so a diverging
adaptation shows up in the results rather than as NaN.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.linalg import expm, solve_continuous_lyapunov

from vlab.compensation import _params
from vlab.compensation._outer import tick
from vlab.compensation.settings import LimitParams, initial_values, limits
from vlab.core.errors import ScenarioError
from vlab.core.params import param
from vlab.core.params import param_info as _param_info
from vlab.core.protocols import LinearModel, OuterLoop
from vlab.core.registry import Registry

__all__ = ["DEFAULT_ACTUATOR_MS", "MCSmdController", "MCSmdParams", "OUTER_LOOPS",
           "actuator_model", "erzberger_gains", "make_mcsmd"]

#: ``compensation.estimator`` name -> outer-loop entry; factory ``(table, n, T, d0)``.
#: The TOML key is that of the estimators (``compensation.estimator = "mcsmd"``).
OUTER_LOOPS = Registry("outer loop", key="compensation.estimator", prefix="compensation.",
                       protocol=OuterLoop)

#: actuator delay of the model (ms) when ``delay_ms`` is not > 0 for every actuator
#: (docs/actuator-calibration.md: the vlab actuator's low-frequency delay)
DEFAULT_ACTUATOR_MS = 4.8


@dataclass(frozen=True)
class MCSmdParams(LimitParams):
    """Parameters of ``mcsmd`` (section 5.2.4); ``delay_ms`` is the actuator delay."""

    PER_ACTUATOR: ClassVar[frozenset[str]] = LimitParams.PER_ACTUATOR | frozenset(
        {"mcsmd_actuator_ms", "mcsmd_reference_ms", "mcsmd_lead_ms"})
    WHOLE: ClassVar[frozenset[str]] = frozenset({"mcsmd_order"})

    mcsmd_alpha: float = param(10.0, unit="1/(unit^2 s)", lo=0.0, hi=1e6,
                               doc="adaptive (integral) weight alpha; 0 keeps the Erzberger gains")
    mcsmd_beta_ratio: float = param(0.0, lo=0.0, hi=10.0, doc="proportional weight beta / alpha")
    mcsmd_order: float = param(1, lo=1, hi=2, doc="order of the actuator model (whole 1 or 2)")
    mcsmd_actuator_ms: float | None = param(
        None, unit="ms", lo=0.0, hi=100.0, lo_open=True,
        doc=f"actuator-model delay (default delay_ms if > 0, else {DEFAULT_ACTUATOR_MS:g})")
    mcsmd_reference_ms: float | None = param(
        None, unit="ms", lo=0.0, hi=100.0, lo_open=True,
        doc="reference-model delay (default mcsmd_actuator_ms)")
    mcsmd_zeta: float = param(0.7, lo=0.0, hi=2.0, lo_open=True,
                              doc="damping ratio of the second-order models")
    mcsmd_lead_ms: float = param(0.0, unit="ms", lo=0.0,
                                 doc="forward-prediction delay handed to the predictor")
    mcsmd_gain_limit: float = param(0.5, lo=0.0, hi=10.0, lo_open=True,
                                    doc="largest departure of a gain from its Erzberger value")
    mcsmd_unit_mm: float = param(7.5, unit="mm", lo=0.0, lo_open=True,
                                 doc="signal unit of alpha and the gains (1 V of +/-75 mm)")


def actuator_model(order: int, delay_s, zeta: float = 0.7, scale_w=None):
    """State-space model ``(A, B)`` with low-frequency delay ``delay_s``.

    Parameters
    ----------
    order : int
        1: ``1 / (tau s + 1)`` with ``tau = delay_s``; 2:
        ``w^2 / (s^2 + 2 zeta w s + w^2)`` with ``w = 2 zeta / delay_s``.
    delay_s : float
        Low-frequency phase delay of the model (s), > 0.
    zeta : float
        Damping ratio of the second-order model.
    scale_w : float, optional
        The second state is the velocity divided by ``scale_w`` (rad/s;
        default the model's own ``w``), which keeps every gain dimensionless.

    Returns
    -------
    A : ndarray, shape (order, order)
    B : ndarray, shape (order, 1)
    """
    tau = float(delay_s)
    if order == 1:
        return np.array([[-1.0 / tau]]), np.array([[1.0 / tau]])
    w = 2.0 * zeta / tau
    w0 = w if scale_w is None else float(scale_w)
    A = np.array([[0.0, w0], [-w * w / w0, -2.0 * zeta * w]])
    B = np.array([[0.0], [w * w / w0]])
    return A, B


def erzberger_gains(A, B, A_m, B_m) -> tuple[np.ndarray, float]:
    """Erzberger gains of perfect model following, ``K_E = B^+(A_m - A)``, ``K_RE = B^+ B_m``.

    With ``u = K_E x + K_RE r`` the plant ``x' = A x + B u`` becomes the
    reference model ``x' = A_m x + B_m r`` (Stoten 1993; section 5.2.4).
    """
    Bp = np.linalg.pinv(B)
    return (Bp @ (A_m - A))[0], float((Bp @ B_m)[0, 0])


class MCSmdController:
    """Adaptive outer-loop controller MCSmd (section 5.2.4), one per actuator.

    Parameters
    ----------
    n : int
        Number of actuators.
    actuator_s : float or array_like
        Low-frequency delay of the actuator model (s), per actuator.
    reference_s : float or array_like
        Low-frequency delay of the reference model (s), per actuator.
    order : int
        1 (first-order lag) or 2 (second-order, damping ``zeta``).
    zeta : float
        Damping ratio of the second-order actuator and reference models.
    alpha : float
        Adaptive (integral) weight alpha, 1/(mm^2 s); 0 keeps the Erzberger
        gains.
    beta_ratio : float
        Proportional weight beta / alpha (default 0).
    unit_m : float
        Signal unit (m) in which alpha and the gains are expressed.
    gain_limit : float
        Largest departure of any gain from its Erzberger value.
    lead_s : float or array_like
        Forward-prediction delay handed to the predictor (:attr:`delay_s`), s.
    amplitude_factor : float or array_like
        Amplitude factor handed to the predictor.
    d0 : array_like, optional
        Initial displacement (m): the controller works on deviations from it.

    Notes
    -----
    An :class:`~vlab.core.protocols.OuterLoop` (``rate == "outer"``): the
    executive calls :meth:`modify` every sub-step
    with the command the predictor produced and the last measured actual
    displacement, and sends the returned value to the actuator.
    """

    name = "mcsmd"
    rate = "outer"

    def __init__(
        self,
        n: int,
        *,
        actuator_s,
        reference_s,
        order: int = 1,
        zeta: float = 0.7,
        alpha: float = 10.0,
        beta_ratio: float = 0.0,
        gain_limit: float = 0.5,
        lead_s=0.0,
        amplitude_factor=1.0,
        d0=None,
        unit_m: float = 7.5e-3,
    ) -> None:
        self.n = n = int(n)
        self.unit_m = float(unit_m)
        self._inv_unit = 1.0 / self.unit_m
        self.order = s = int(order)
        self.zeta = float(zeta)
        self.alpha = float(alpha)
        self.beta = float(alpha) * float(beta_ratio)
        self.gain_limit = float(gain_limit)
        self.actuator_s = np.broadcast_to(np.asarray(actuator_s, float), (n,)).copy()
        self.reference_s = np.broadcast_to(np.asarray(reference_s, float), (n,)).copy()
        self._lead = np.broadcast_to(np.asarray(lead_s, float), (n,)).copy()
        self._amp = np.broadcast_to(np.asarray(amplitude_factor, float), (n,)).copy()
        self.d0 = np.zeros(n) if d0 is None else np.broadcast_to(
            np.asarray(d0, float), (n,)).copy()
        self._Am = np.zeros((n, s, s))
        self._Bm = np.zeros((n, s))
        self.K_E = np.zeros((n, s))
        self.K_RE = np.zeros(n)
        self.C_e = np.zeros((n, s))
        self._w_m = np.zeros(n)
        for j in range(n):
            tm = self.reference_s[j]
            A_m, B_m = actuator_model(s, tm, self.zeta)
            w_m = 2.0 * self.zeta / tm if s == 2 else 1.0 / tm
            A, B = actuator_model(s, self.actuator_s[j], self.zeta, scale_w=w_m)
            self.K_E[j], self.K_RE[j] = erzberger_gains(A, B, A_m, B_m)
            P = solve_continuous_lyapunov(A_m.T, -np.eye(s))
            ce = (B_m.T @ P)[0]
            self.C_e[j] = ce / np.linalg.norm(ce)
            self._Am[j], self._Bm[j], self._w_m[j] = A_m, B_m[:, 0], w_m
        self._dt = 0.0
        self.reset()

    # ---- state ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Erzberger gains, reference model and demand history at rest at ``d0``."""
        n, s = self.n, self.order
        self._KI = np.zeros((n, s))  # integral parts of K - K_E
        self._KRI = np.zeros(n)
        self.K = self.K_E.copy()
        self.K_R = self.K_RE.copy()
        self._xm = np.zeros((n, s))
        self._x = np.zeros((n, s))
        self._r1 = np.zeros(n)
        self._r2 = np.zeros(n)
        # 1-D views of the first-order state (updated in place by _step1)
        self._xm1, self._K1, self._KI1, self._KE1 = (
            self._xm[:, 0], self.K[:, 0], self._KI[:, 0], self.K_E[:, 0])
        # Python-float state of the single first-order actuator (the common case)
        self._scalar = n == 1 and s == 1
        self._d0f = float(self.d0[0])
        self._r1f = self._xmf = self._KIf = self._KRIf = 0.0
        self._KEf, self._KREf = float(self.K_E[0, 0]), float(self.K_RE[0])
        self._Kf, self._KRf = self._KEf, self._KREf
        self._t = 0.0
        self.clipped_substeps = 0
        self._warned = False

    def _discretise(self, dt: float) -> None:
        """Zero-order-hold discretisation of the reference model over ``dt`` (s)."""
        n, s = self.n, self.order
        self._Phi = np.zeros((n, s, s))
        self._Gam = np.zeros((n, s))
        for j in range(n):
            M = np.zeros((s + 1, s + 1))
            M[:s, :s] = self._Am[j] * dt
            M[:s, s] = self._Bm[j] * dt
            E = expm(M)
            self._Phi[j], self._Gam[j] = E[:s, :s], E[:s, s]
        self._phi1, self._gam1 = self._Phi[:, 0, 0].copy(), self._Gam[:, 0].copy()
        self._tau_dt = self.reference_s / dt
        self._tau_dt_f = float(self._tau_dt[0])
        self._phi_f, self._gam_f = float(self._phi1[0]), float(self._gam1[0])
        self._a_dt = self.alpha * dt
        self._dt = dt

    @property
    def delay_s(self) -> np.ndarray:
        """Forward-prediction delay for the predictor (``mcsmd_lead_ms``), s."""
        return self._lead.copy()

    @property
    def amplitude_factor(self) -> np.ndarray:
        """Amplitude factor for the predictor (``compensation.amplitude_factor``)."""
        return self._amp.copy()

    @property
    def gain_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Current gains ``(K, K_R)`` (copies): shapes ``(n, order)`` and ``(n,)``."""
        return self.K.copy(), self.K_R.copy()

    def gains(self) -> Mapping[str, np.ndarray]:
        """The gain recorded every sub-step: ``{"mcsmd_KR": K_R}`` (a view, copy to keep)."""
        return {"mcsmd_KR": self.K_R}

    def linear_model(self) -> LinearModel:
        """Not yet: the controller with frozen gains (for the stability margins)."""
        raise NotImplementedError("MCSmd linear model not yet implemented")

    @property
    def diverged(self) -> bool:
        """True once a gain bound was hit or a non-finite value was reset."""
        return self.clipped_substeps > 0

    def update(self, time_s: float, d_des, d_act, d_des_next=None):
        """Estimator interface: the constant lead and amplitude factor."""
        return self.delay_s, self.amplitude_factor

    # ---- the sub-step law ----------------------------------------------------------------
    def modify(self, time_s: float, command, d_act_prev) -> np.ndarray:
        """One MCSmd sub-step: the actuator command from demand and measurement.

        Parameters
        ----------
        time_s : float
            Time of the sub-step (s); successive calls give the sub-step.
        command : array_like, shape (n,)
            Demand for this sub-step (the predictor's output), m.
        d_act_prev : array_like, shape (n,)
            Last measured actual displacement (m), one sub-step old.

        Returns
        -------
        ndarray, shape (n,)
            Modified command (m); always finite.
        """
        dt = tick(self, time_s)
        if self._scalar:
            return self._step_scalar(command, d_act_prev)
        c = np.asarray(command, float)
        r = (c - self.d0) * self._inv_unit  # signal units about d0
        z1 = (np.asarray(d_act_prev, float) - self.d0) * self._inv_unit
        if self.order == 1:
            u = self._step1(r, z1)
        else:
            u = self._step2(r, z1, dt)
        if not math.isfinite(float(u.sum()) + float(self._xm.sum())):  # NaN/inf anywhere
            self._bound()
            self._xm[~np.isfinite(self._xm)] = 0.0
            return np.nan_to_num(c) + 0.0
        return self.d0 + self.unit_m * u

    def _step_scalar(self, command, d_act_prev) -> np.ndarray:
        """:meth:`_step1` for one first-order actuator on Python floats (same arithmetic)."""
        c = float(command[0])
        d0, inv = self._d0f, self._inv_unit
        r = (c - d0) * inv
        x = (float(d_act_prev[0]) - d0) * inv
        rp = r + self._tau_dt_f * (r - self._r1f)
        self._r1f = r
        ye = self._xmf - x
        K, KR = self._Kf, self._KRf
        if self.alpha > 0.0:
            a_dt = self._a_dt
            self._KIf += a_dt * ye * x
            self._KRIf += a_dt * ye * rp
            ki = self._KIf + self.beta * ye * x
            kri = self._KRIf + self.beta * ye * rp
            lim = self.gain_limit
            if not (abs(ki) <= lim and abs(kri) <= lim):  # also catches NaN
                self._KI[0, 0], self._KRI[0] = self._KIf, self._KRIf
                self._bound()
                self._KIf, self._KRIf = float(self._KI[0, 0]), float(self._KRI[0])
                ki = min(max(ki, -lim), lim) if ki == ki else 0.0
                kri = min(max(kri, -lim), lim) if kri == kri else 0.0
            K = self._KEf + ki
            KR = self._KREf + kri
            self._Kf, self._KRf = K, KR
            self.K[0, 0], self.K_R[0] = K, KR
            self._KI[0, 0], self._KRI[0] = self._KIf, self._KRIf
        u = K * x + KR * rp
        xm = self._phi_f * self._xmf + self._gam_f * rp
        if not math.isfinite(u + xm):
            self._bound()
            self._xmf = xm if math.isfinite(xm) else 0.0
            return np.array([c if math.isfinite(c) else 0.0])
        self._xmf = xm
        self._xm[0, 0] = xm
        return np.array([d0 + self.unit_m * u])

    def _step1(self, r, x):
        """First-order law on ``(n,)`` arrays, in place (the per-sub-step fast path)."""
        rp = r + self._tau_dt * (r - self._r1)  # r' = r + tau_m r_dot
        self._r1 = r
        ye = self._xm1 - x  # C_e = 1
        K, KR = self._K1, self.K_R
        if self.alpha > 0.0:
            ki, kri = self._KI1, self._KRI
            ki += self._a_dt * ye * x
            kri += self._a_dt * ye * rp
            if self.beta > 0.0:
                ki = ki + self.beta * ye * x
                kri = kri + self.beta * ye * rp
            lim = self.gain_limit
            if not (np.abs(ki).max() <= lim and np.abs(kri).max() <= lim):
                self._bound()
                ki = np.clip(np.nan_to_num(ki), -lim, lim)
                kri = np.clip(np.nan_to_num(kri), -lim, lim)
            np.add(self._KE1, ki, out=K)
            np.add(self.K_RE, kri, out=KR)
        u = K * x + KR * rp
        xm = self._xm1
        xm *= self._phi1
        xm += self._gam1 * rp
        return u

    def _step2(self, r, z1, dt):
        """Second-order law: state ``[x, v / w_m]`` with v the backward difference of x."""
        x, w = self._x, self._w_m
        rd = (r - self._r1) / dt
        rdd = (r - 2.0 * self._r1 + self._r2) / (dt * dt)
        rp = r + (2.0 * self.zeta / w) * rd + rdd / (w * w)
        self._r2 = self._r1
        self._r1 = r
        x[:, 1] = (z1 - x[:, 0]) / (dt * w)
        x[:, 0] = z1
        ye = np.einsum("ns,ns->n", self.C_e, self._xm - x)
        if self.alpha > 0.0:
            self._KI += self._a_dt * ye[:, None] * x
            self._KRI += self._a_dt * ye * rp
            dK = self._KI + self.beta * ye[:, None] * x
            dKR = self._KRI + self.beta * ye * rp
            lim = self.gain_limit
            if not (np.all(np.abs(dK) <= lim) and np.all(np.abs(dKR) <= lim)):
                self._bound()
                dK = np.clip(np.nan_to_num(dK), -lim, lim)
                dKR = np.clip(np.nan_to_num(dKR), -lim, lim)
            np.add(self.K_E, dK, out=self.K)
            np.add(self.K_RE, dKR, out=self.K_R)
        u = np.einsum("ns,ns->n", self.K, x) + self.K_R * rp
        self._xm[:] = np.einsum("nij,nj->ni", self._Phi, self._xm) + self._Gam * rp[:, None]
        return u

    def _bound(self) -> None:
        """Clip the integral gains to the bound, reset non-finite ones, report once."""
        lim = self.gain_limit
        for g in (self._KI, self._KRI):  # in place: the first-order views stay valid
            np.clip(np.nan_to_num(g, nan=0.0, posinf=lim, neginf=-lim), -lim, lim, out=g)
        self.clipped_substeps += 1
        if not self._warned:
            self._warned = True
            warnings.warn(
                f"MCSmd gains reached the bound +/-{lim:g} about the Erzberger gains at "
                f"t = {self._t:.4g} s; gains clipped (compensation.mcsmd_gain_limit)",
                RuntimeWarning,
                stacklevel=4,
            )


@OUTER_LOOPS.register("mcsmd", params=MCSmdParams,
                      doc="minimal control synthesis with modified demand, section 5.2.4")
def make_mcsmd(table, n: int, main_step_s: float, d0) -> MCSmdController:
    """MCSmd from the ``[compensation]`` table: ``delay_ms`` is the actuator delay of its model."""
    p = _params.read(table, MCSmdParams)
    lim = limits(p)
    delay_s, amp = initial_values(p, n, lim)
    default_ms = delay_s * 1e3 if np.all(delay_s > 0) else DEFAULT_ACTUATOR_MS
    given = {k: getattr(p, k) for k in ("mcsmd_actuator_ms", "mcsmd_reference_ms")}
    act = given["mcsmd_actuator_ms"]
    act_ms = _per_actuator(MCSmdParams, "mcsmd_actuator_ms", default_ms if act is None else act, n)
    ref = given["mcsmd_reference_ms"]
    ref_ms = _per_actuator(MCSmdParams, "mcsmd_reference_ms", act_ms if ref is None else ref, n)
    hi = 100.0
    if np.any(act_ms > hi) or np.any(ref_ms > hi):
        bad = "mcsmd_actuator_ms" if np.any(act_ms > hi) else "mcsmd_reference_ms"
        shown = default_ms if given[bad] is None else given[bad]
        raise ScenarioError(_params.key(bad), shown, f"must be <= {hi:g} ms")
    lead_ms = _per_actuator(MCSmdParams, "mcsmd_lead_ms", p.mcsmd_lead_ms, n)
    return MCSmdController(
        n,
        actuator_s=act_ms * 1e-3,
        reference_s=ref_ms * 1e-3,
        order=p.mcsmd_order,
        zeta=p.mcsmd_zeta,
        alpha=p.mcsmd_alpha,
        beta_ratio=p.mcsmd_beta_ratio,
        gain_limit=p.mcsmd_gain_limit,
        lead_s=lead_ms * 1e-3,
        amplitude_factor=amp,
        d0=d0,
        unit_m=p.mcsmd_unit_mm * 1e-3,
    )


def _per_actuator(cls: type, name: str, value, n: int) -> np.ndarray:
    """``value`` per actuator, checked against the lower bound of field ``name``."""
    info = next(i for i in _param_info(cls) if i.name == name)
    return _params.per_actuator(value, n, name, lo=info.lo, lo_open=info.lo_open)
