"""CAAM and alpha-method with digital sub-step feedback, Eq. (6.11)-(6.21) of the reference thesis.

The implicit Newmark alpha-method (Hilber et al. 1977, Eq. 6.20; the
constant average acceleration method CAAM, Eq. 6.11, is ``alpha = 0``) is
implemented without iterations by the digital sub-step feedback of Thewalt
& Mahin / Bayer et al. (sections 6.3.5-6.3.6).  Splitting
``R(d) = K0 d + dR(d)``, the implicit equilibrium reads
``D^-1 d_{n+1} = S-terms + (1+alpha) (f_{n+1} - dR_{n+1})`` and, per main
step, Eq. (6.21) (Eq. 6.15-6.19 for ``alpha = 0``)::

    S_{n+1} = D ((1+alpha) F_{n+1} - alpha (f_n - dR_n + F_n) + A d_n + B v_n + G a_n)
    d^k     = P(S_{n+1}, S_n, S_{n-1}, k) + (1+alpha) D (f^{k-1} - dR^{k-1}),   k = 1..p
    d_eos   = d^p - g (1+alpha) D (f^{p-1} - f^p - dR^{p-1} + dR^p)
    a_{n+1} = (d_eos - d_n - T v_n) / (beta T^2) - (1/(2 beta) - 1) a_n
    v_{n+1} = gamma/(beta T) (d_eos - d_n) - (gamma/beta - 1) v_n - (gamma/(2 beta) - 1) T a_n

with ``beta = (1-alpha)^2/4``, ``gamma = 1/2 - alpha`` and the constant matrices::

    A = M/(beta T^2) + (1+alpha) gamma/(beta T) C + alpha K0
    B = M/(beta T) + ((1+alpha) gamma/beta - 1) C
    D = (M/(beta T^2) + (1+alpha) gamma/(beta T) C + (1+alpha) K0)^-1
    G = (1/(2 beta) - 1) M + (1+alpha) (gamma/(2 beta) - 1) T C

``P`` is the second-order polynomial through ``S_{n-1}``, ``S_n``,
``S_{n+1}`` at ``t = -T, 0, T`` evaluated at ``t = k T / p`` (Eq. 6.17).
The force update is delayed by one sub-step: ``f^{k-1}`` is the interface
force measured after applying ``d^{k-1}`` and ``dR^{k-1} = R(d^{k-1}) -
K0 d^{k-1}`` (trial, not committed); for ``k = 1`` both come from the end
of the previous main step (``d^0 = d^p_n``).  ``g`` is the end-of-step
gain (``eos_gain``, 1 in the thesis, "close to but not exactly equal to
unity" to stabilise a closed loop).  As ``p`` grows the sub-step path
converges to the implicit solution; with zero interface force and a linear
model the end-of-step displacement equals it exactly for any ``p``.

Imports numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.core.params import param
from vlab.numerical.integrators.base import RTSIntegrator
from vlab.numerical.integrators.osm import check_alpha
from vlab.numerical.model import StructuralModel

__all__ = ["AlphaMethodParams", "AlphaMethodSubstep", "CAAMParams", "CAAMSubstep",
           "interpolate_S"]

_ALPHA_DOC = "alpha shift of the sub-step equilibrium, Eq. (6.20); in [-1/3, 0]"
_EOS_DOC = "end-of-step correction gain, Eq. (6.18); in (0, 2), near 1"


@dataclass(frozen=True)
class CAAMParams:
    """Parameters of ``caam`` (Eq. 6.11-6.19; alpha fixed at 0)."""

    alpha: float = param(0.0, lo=-1.0 / 3.0, hi=0.0, doc=_ALPHA_DOC)
    eos_gain: float = param(1.0, lo=0.0, hi=2.0, lo_open=True, hi_open=True, doc=_EOS_DOC)


@dataclass(frozen=True)
class AlphaMethodParams:
    """Parameters of ``alpha-method`` (alpha = -0.3 as in section 6.6)."""

    alpha: float = param(-0.3, lo=-1.0 / 3.0, hi=0.0, doc=_ALPHA_DOC)
    eos_gain: float = param(1.0, lo=0.0, hi=2.0, lo_open=True, hi_open=True, doc=_EOS_DOC)


def interpolate_S(
    S_next: np.ndarray, S_n: np.ndarray, S_prev: np.ndarray, tau: float
) -> np.ndarray:
    """Second-order interpolation operator ``P`` of Eq. (6.17) of the reference thesis.

    Parameters
    ----------
    S_next, S_n, S_prev : ndarray
        ``S_{n+1}``, ``S_n``, ``S_{n-1}`` (m), the explicit parts at
        ``t = T, 0, -T``.
    tau : float
        Fraction of the main step, ``k / p`` (0 gives ``S_n``, 1 gives
        ``S_{n+1}``).

    Returns
    -------
    ndarray
        The quadratic through the three points evaluated at ``t = tau T`` (m).
    """
    return S_n + 0.5 * tau * (S_next - S_prev) + 0.5 * tau * tau * (S_next - 2.0 * S_n + S_prev)


class CAAMSubstep(RTSIntegrator):
    """CAAM with digital sub-step feedback, Eq. (6.11)-(6.19) of the reference thesis.

    This class implements the general Eq. (6.21); with ``alpha = 0`` it
    reduces to Eq. (6.15)-(6.19).  Registered as ``"caam"`` (``alpha = 0``
    only); :class:`AlphaMethodSubstep` is the same scheme registered as
    ``"alpha-method"``.

    Parameters
    ----------
    model : StructuralModel
        Numerical substructure; ``model.K0`` is the stiffness of the split
        ``R = K0 d + dR``.
    main_step_s : float
        Main step ``T`` (s).
    substeps : int
        Number of sub-steps ``p`` per main step (>= 1).
    physical_stiffness_N_m, physical_damping_N_s_m : array_like, optional
        Accepted for a uniform interface; the sub-step feedback schemes of
        the thesis feed the measured force back directly and do not use them.
    alpha : float
        Shift parameter in ``[-1/3, 0]``.
    eos_gain : float
        Gain ``g`` of the end-of-step correction Eq. (6.18), in ``(0, 2)``;
        default 1.0.

    Notes
    -----
    RTS mapping (``substep_feedback = True``): :meth:`target` forms
    ``S_{n+1}`` and returns the ``k = 0`` point, i.e. the last applied
    sub-step target ``d^p_n`` where the step starts;
    :meth:`substep_target` returns ``d^k`` for ``k = 1..p`` given the force
    measured after applying ``d^{k-1}``; :meth:`complete` takes ``f^p``
    (measured after ``d^p``), applies Eq. (6.18) and the update of
    Eq. (6.19) / (6.21).  The element state is committed at ``d_eos``.

    Start-up: ``S_0`` solves ``d_0 = S_0 + (1+alpha) D (f_0 - dR_0)`` and
    ``S_{-1} = S_0 - T v_0 + T^2/2 a_0`` (only the sub-step path of the
    first step depends on it).

    The state carried between steps is ``(d_n, v_n, a_n, S_n, S_{n-1},
    d^p_n, H_n)`` with ``H_n = f_n - dR_n + F_n``; :meth:`state_vector`
    returns it.  ``dR^p_n`` is recomputed from the model in
    :meth:`set_state_vector` (zero for a linear model).
    """

    name: ClassVar[str] = "caam"
    substep_feedback: ClassVar[bool] = True
    unconditionally_stable: ClassVar[bool] = True
    default_alpha: ClassVar[float] = CAAMParams.alpha
    fixed_alpha: ClassVar[bool] = True

    def __init__(
        self,
        model: StructuralModel,
        main_step_s: float,
        *,
        substeps: int = 1,
        physical_stiffness_N_m: np.ndarray | None = None,
        physical_damping_N_s_m: np.ndarray | None = None,
        alpha: float | None = None,
        eos_gain: float = CAAMParams.eos_gain,
    ) -> None:
        super().__init__(
            model,
            main_step_s,
            substeps=substeps,
            physical_stiffness_N_m=physical_stiffness_N_m,
            physical_damping_N_s_m=physical_damping_N_s_m,
        )
        a = self.default_alpha if alpha is None else check_alpha(alpha)
        if self.fixed_alpha and a != self.default_alpha:
            raise ScenarioError(
                "integrator.alpha", alpha, f"{self.name} has alpha = 0; use alpha-method instead"
            )
        try:
            gain = float(eos_gain)
        except (TypeError, ValueError):
            raise ScenarioError("integrator.eos_gain", eos_gain, "must be a number") from None
        if not math.isfinite(gain) or not 0.0 < gain < 2.0:
            raise ScenarioError("integrator.eos_gain", eos_gain, "must be in (0, 2), near 1")
        self.alpha = a
        self.eos_gain = gain
        self.beta = 0.25 * (1.0 - a) ** 2
        self.gamma = 0.5 - a
        T, b, g = self.T, self.beta, self.gamma
        M, C = model.M, model.C
        self.K0 = model.K0
        self._linear = model.is_linear
        # constant matrices of Eq. (6.21) (Eq. 6.15 when alpha = 0)
        self.A = M / (b * T * T) + (1.0 + a) * g / (b * T) * C + a * self.K0
        self.B = M / (b * T) + ((1.0 + a) * g / b - 1.0) * C
        self.D = np.linalg.inv(M / (b * T * T) + (1.0 + a) * g / (b * T) * C + (1.0 + a) * self.K0)
        self.G = (0.5 / b - 1.0) * M + (1.0 + a) * (0.5 * g / b - 1.0) * T * C
        #: ``(1 + alpha) D``, the feedback matrix of the sub-step update (m/N)
        self.cD = (1.0 + a) * self.D
        n = model.n_dof
        self.S_n = np.zeros(n)
        self.S_prev = np.zeros(n)
        self.S_next = np.zeros(n)
        self.d_last = np.zeros(n)  # d^p_n, the last applied sub-step target
        self.H = np.zeros(n)  # f_n - dR_n + F_n
        self._F_next = np.zeros(n)
        self._dR_last = np.zeros(n)  # dR^p_n, at d^p_n
        self._f_prev = np.zeros(n)  # f^{k-1}, full size
        self._dR_prev = np.zeros(n)  # dR^{k-1}
        self._target = self.d_last
        self._k = -1  # -1: no step open; 0: target() called; k: last sub-step

    def _delta_R(self, d: np.ndarray) -> np.ndarray:
        """``dR(d) = R(d) - K0 d`` (N), trial evaluation (no commit)."""
        if self._linear:
            return np.zeros(self.model.n_dof)
        return self.model.restoring_force(d) - self.K0 @ d

    def _start(self, F0: np.ndarray, f0: np.ndarray) -> None:
        """Initial ``S_0``, ``S_{-1}``, ``H_0`` and the ``k = 0`` point ``d_0``."""
        T = self.T
        dR0 = self._delta_R(self.d)
        self.H = np.asarray(f0, float) - dR0 + np.asarray(F0, float)
        self.S_n = self.d - self.cD @ (np.asarray(f0, float) - dR0)
        self.S_prev = self.S_n - T * self.v + 0.5 * T * T * self.a
        self.d_last = self.d.copy()
        self._dR_last = dR0
        self._k = -1

    def target(self, F_next: np.ndarray) -> np.ndarray:
        """Form ``S_{n+1}`` (Eq. 6.21 / 6.19) and return the ``k = 0`` point ``d^p_n`` (m).

        Parameters
        ----------
        F_next : ndarray, (n,)
            External force ``F_{n+1}`` (N).

        Returns
        -------
        ndarray, (n,)
            The displacement the step starts from: the last applied
            sub-step target of the previous step (``d_0`` at the first step).
        """
        a = self.alpha
        self._F_next = np.asarray(F_next, dtype=float).copy()
        self.S_next = self.D @ (
            (1.0 + a) * self._F_next
            - a * self.H
            + self.A @ self.d
            + self.B @ self.v
            + self.G @ self.a
        )
        self._dR_prev = self._dR_last
        self._target = self.d_last
        self._k = 0
        return self._target.copy()

    def substep_target(self, k: int, f_if_prev: np.ndarray) -> np.ndarray:
        """Sub-step target ``d^k`` (m, full vector), Eq. (6.17).

        Parameters
        ----------
        k : int
            Sub-step index, called in order ``1..p``.
        f_if_prev : ndarray, (n_if,)
            Interface force ``f^{k-1}`` (N) measured after applying
            ``d^{k-1}`` (for ``k = 1``: the force at the end of the previous
            main step).

        Returns
        -------
        ndarray, (n,)
            ``d^k = P(S_{n+1}, S_n, S_{n-1}, k) + (1+alpha) D (f^{k-1} - dR^{k-1})``.
        """
        if self._k < 0 or k != self._k + 1 or k > self.p:
            expected = f"expected {self._k + 1} of {self.p}"
            raise RuntimeError(f"substep_target({k}) out of order ({expected})")
        if k > 1:
            self._dR_prev = self._delta_R(self._target)
        self._f_prev = self.model.scatter_interface(np.asarray(f_if_prev, dtype=float))
        P = interpolate_S(self.S_next, self.S_n, self.S_prev, k / self.p)
        self._target = P + self.cD @ (self._f_prev - self._dR_prev)
        self._k = k
        return self._target.copy()

    def complete(
        self,
        f_if_next: np.ndarray,
        d_eff_if: np.ndarray | None = None,
        v_eff_if: np.ndarray | None = None,
    ) -> None:
        """End-of-step correction Eq. (6.18) and the update of Eq. (6.19) / (6.21).

        Parameters
        ----------
        f_if_next : ndarray, (n_if,)
            Interface force ``f^p`` (N) measured after applying ``d^p``.
        d_eff_if, v_eff_if : ndarray, optional
            Not used by this scheme.
        """
        if self._k != self.p:
            raise RuntimeError(f"complete() after sub-step {self._k} of {self.p}")
        T, b, g = self.T, self.beta, self.gamma
        d_p = self._target
        f_p = self.model.scatter_interface(np.asarray(f_if_next, dtype=float))
        dR_p = self._delta_R(d_p)
        d_eos = d_p - self.eos_gain * (self.cD @ (self._f_prev - f_p - self._dR_prev + dR_p))
        a1 = (d_eos - self.d - T * self.v) / (b * T * T) - (0.5 / b - 1.0) * self.a
        v1 = (
            g / (b * T) * (d_eos - self.d)
            - (g / b - 1.0) * self.v
            - (0.5 * g / b - 1.0) * T * self.a
        )
        if self._linear:
            dR_eos = np.zeros(self.model.n_dof)
            self.model.restoring_force(d_eos, commit=True)
        else:
            dR_eos = self.model.restoring_force(d_eos, commit=True) - self.K0 @ d_eos
        self.d, self.v, self.a = d_eos, v1, a1
        self.H = f_p - dR_eos + self._F_next
        self.S_prev, self.S_n = self.S_n, self.S_next
        self.d_last = d_p.copy()
        self._dR_last = dR_p
        self.step += 1
        self._k = -1
        self.model.set_velocity(self.v)

    def state_vector(self) -> np.ndarray:
        """History ``[d_n, v_n, a_n, S_n, S_{n-1}, d^p_n, H_n]`` (SI units), flattened."""
        return np.concatenate([self.d, self.v, self.a, self.S_n, self.S_prev, self.d_last, self.H])

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector`; ``dR^p_n`` is re-evaluated at ``d^p_n``."""
        n = self.model.n_dof
        x = np.asarray(x, dtype=float)
        parts = [x[i * n : (i + 1) * n].copy() for i in range(7)]
        self.d, self.v, self.a, self.S_n, self.S_prev, self.d_last, self.H = parts
        self._dR_last = self._delta_R(self.d_last)
        self._target = self.d_last
        self._k = -1


class AlphaMethodSubstep(CAAMSubstep):
    """The alpha-method with digital sub-step feedback, Eq. (6.20)-(6.21) of the reference thesis.

    Same scheme as :class:`CAAMSubstep` with a free ``alpha``; registered
    as ``"alpha-method"`` with default ``alpha = -0.3`` (the value used in
    section 6.6).  See :class:`CAAMSubstep` for the parameters.
    """

    name: ClassVar[str] = "alpha-method"
    default_alpha: ClassVar[float] = AlphaMethodParams.alpha
    fixed_alpha: ClassVar[bool] = False
