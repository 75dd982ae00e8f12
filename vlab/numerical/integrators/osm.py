"""Operator-splitting method and alpha-OSM in RTS form, Eq. (6.6)-(6.10) of the reference thesis.

The alpha-shifted operator-splitting method (Combescure & Pegon 1997,
section 6.3.4) writes the Newmark difference equations around an explicit
predictor ``d~``; written for the step ``n -> n+1`` (the thesis indexes the
same equations at ``n``)::

    d~_{n+1} = d_n + T v_n + (1/2 - beta) T^2 a_n                (predictor = target)
    v~_{n+1} = v_n + (1 - gamma) T a_n                           (predictor velocity)
    d_{n+1}  = d~_{n+1} + beta T^2 a_{n+1}
    v_{n+1}  = v~_{n+1} + gamma T a_{n+1}
    M a_{n+1} + (1+alpha) [C v_{n+1} + R(d_{n+1})] - alpha [C v_n + R(d_n)]
        = (1+alpha) [f^c_{n+1} + F_{n+1}] - alpha [f^c_n + F_n]
    beta = (1 - alpha)^2 / 4,   gamma = 1/2 - alpha,   -1/3 <= alpha <= 0

with the corrected interface force (Eq. 6.6; ``d~e``, ``v~e`` are the
displacement and velocity actually applied to the specimen, Eq. 6.7)::

    f^c_{n+1} = f_{n+1}(d~e, v~e) - K_phys (d_{n+1} - d~e_{n+1}) - C_phys (v_{n+1} - v~e_{n+1})

and the non-linear approximation of Eq. (6.8),
``R(d_{n+1}) = K0 (d_{n+1} - d~_{n+1}) + R(d~_{n+1})``.

Sign convention.  In vlab ``f`` is the force the physical substructure
exerts on the numerical one, so a physical spring gives ``f = -K_phys d``
with ``K_phys`` positive.  The thesis writes the correction as
``+K_phys (d - d~e)``, i.e. its ``K_phys``, ``C_phys`` are the derivatives
``df/dd``, ``df/dv`` (negative of the physical stiffness).  This module
uses positive physical properties, so every ``K_phys``/``C_phys`` of
Eq. (6.9)-(6.10) appears here with the opposite sign.  With the correct
``K_phys``, ``C_phys`` of a linear specimen the right-hand side is exactly
``-K_phys d_{n+1} - C_phys v_{n+1}``, and the hybrid OSM reproduces the
implicit scheme of the combined linear system.

Solving for ``a_{n+1}`` gives Eq. (6.9), here::

    a_{n+1} = D { B v_n + (1+alpha) (A a_n + Q_{n+1}) - alpha (G a_n + Q_n) }
    Q_{n+1} = f_{n+1} + F_{n+1} - R(d~_{n+1}) + K_phys (d~e_{n+1} - d~_{n+1}) + C_phys v~e_{n+1}

with the constant matrices of Eq. (6.10)::

    D = [M + (1+alpha) gamma T (C + C_phys) + (1+alpha) beta T^2 (K0 + K_phys)]^-1
    A = -(1 - gamma) T (C + C_phys),   B = -(C + C_phys),   G = -beta T^2 (K0 + K_phys)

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
from vlab.numerical.model import StructuralModel

__all__ = ["AlphaOSMParams", "AlphaOperatorSplitting", "OSMParams", "OperatorSplitting",
           "check_alpha"]

_ALPHA_DOC = "alpha shift of the HHT-type equilibrium, Eq. (6.6); in [-1/3, 0]"


@dataclass(frozen=True)
class OSMParams:
    """Parameters of ``osm`` (Eq. 6.6-6.10 with alpha = 0; only 0 accepted)."""

    alpha: float = param(0.0, lo=-1.0 / 3.0, hi=0.0, doc=_ALPHA_DOC)


@dataclass(frozen=True)
class AlphaOSMParams:
    """Parameters of ``alpha-osm`` (alpha = -0.1 as in the 10-DOF tests of section 6.6)."""

    alpha: float = param(-0.1, lo=-1.0 / 3.0, hi=0.0, doc=_ALPHA_DOC)


def check_alpha(alpha: object) -> float:
    """Validate an alpha-shift parameter: ``-1/3 <= alpha <= 0`` (section 6.3.4).

    Parameters
    ----------
    alpha : float
        Candidate value (dimensionless).

    Returns
    -------
    float
        ``alpha`` as a float.

    Raises
    ------
    ScenarioError
        Key ``"integrator.alpha"`` when ``alpha`` is not a finite number in
        ``[-1/3, 0]`` (the range of unconditional stability).
    """
    try:
        a = float(alpha)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ScenarioError("integrator.alpha", alpha, "must be a number in [-1/3, 0]") from None
    if not math.isfinite(a) or a < -1.0 / 3.0 - 1e-12 or a > 0.0:
        raise ScenarioError(
            "integrator.alpha", alpha, "must be in [-1/3, 0] (range of unconditional stability)"
        )
    return a


class OperatorSplitting(RTSIntegrator):
    """Operator-splitting method with alpha shift, Eq. (6.6)-(6.10) of the reference thesis.

    Registered as ``"osm"`` (``alpha = 0`` only); the subclass
    :class:`AlphaOperatorSplitting` is the same scheme registered as
    ``"alpha-osm"`` with default ``alpha = -0.1`` (the value of section 6.6).

    Parameters
    ----------
    model : StructuralModel
        Numerical substructure; ``model.K0`` is the predictor stiffness of
        Eq. (6.8).
    main_step_s : float
        Main step ``T`` (s).
    substeps : int
        Sub-steps per main step (not used by this scheme).
    physical_stiffness_N_m, physical_damping_N_s_m : array_like, optional
        Predetermined stiffness ``K_phys`` (N/m) and damping ``C_phys``
        (N s/m) of the physical substructure at the interface, n_if x n_if,
        *positive* (see the module notes on the sign convention).
    alpha : float
        Shift parameter in ``[-1/3, 0]``; ``beta = (1-alpha)^2/4`` and
        ``gamma = 1/2 - alpha``.

    Notes
    -----
    RTS mapping: :meth:`target` returns the predictor ``d~_{n+1}`` (the
    quantity applied to the specimen); :meth:`complete` takes the interface
    force measured at it, forms ``Q_{n+1}`` and solves Eq. (6.9) for
    ``a_{n+1}``, then ``d_{n+1} = d~_{n+1} + beta T^2 a_{n+1}`` and
    ``v_{n+1} = v~_{n+1} + gamma T a_{n+1}``.  When ``d_eff_if`` or
    ``v_eff_if`` is not given, the predictor's interface displacement and
    the predictor velocity ``v~_{n+1}`` are used (no control error).

    The element state follows the predictor: ``R(d~_{n+1})`` is evaluated
    and committed at ``d~_{n+1}`` (Eq. 6.8 uses only ``R(d~)``).

    The state carried between steps is ``(d_n, v_n, a_n, Q_n)``, returned
    by :meth:`state_vector`; ``Q_n`` holds the ``n``-side force terms of the
    alpha-shifted equilibrium.
    """

    name: ClassVar[str] = "osm"
    unconditionally_stable: ClassVar[bool] = True
    default_alpha: ClassVar[float] = OSMParams.alpha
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
                "integrator.alpha", alpha, f"{self.name} has alpha = 0; use alpha-osm to shift it"
            )
        self.alpha = a
        self.beta = 0.25 * (1.0 - a) ** 2
        self.gamma = 0.5 - a
        T, b, g = self.T, self.beta, self.gamma
        self.K0 = model.K0
        C_e = model.C + self.C_phys
        K_e = self.K0 + self.K_phys
        # constant matrices of Eq. (6.10), physical terms with vlab's sign convention
        self.D = np.linalg.inv(model.M + (1.0 + a) * g * T * C_e + (1.0 + a) * b * T * T * K_e)
        self.A = -(1.0 - g) * T * C_e
        self.B = -C_e
        self.G = -b * T * T * K_e
        n = model.n_dof
        self.Q = np.zeros(n)
        self._d_pred = np.zeros(n)
        self._v_pred = np.zeros(n)
        self._F_next = np.zeros(n)
        self._target = self._d_pred
        self._pending = False

    def _start(self, F0: np.ndarray, f0: np.ndarray) -> None:
        """``Q_0`` such that the ``n = 0`` side of Eq. (6.9) is the exact equilibrium at t = 0."""
        R0 = self.model.restoring_force(self.d)
        self.Q = F0 + f0 - self.model.C @ self.v - R0 - self.G @ self.a - self.B @ self.v
        self._pending = False

    def target(self, F_next: np.ndarray) -> np.ndarray:
        """Predictor ``d~_{n+1}`` (m, full vector), first line of Eq. (6.6).

        Parameters
        ----------
        F_next : ndarray, (n,)
            External force ``F_{n+1}`` (N), stored for :meth:`complete`.

        Returns
        -------
        ndarray, (n,)
            Predictor displacement ``d~_{n+1}`` (m) to apply to the specimen.
        """
        T = self.T
        self._F_next = np.asarray(F_next, dtype=float).copy()
        self._d_pred = self.d + T * self.v + (0.5 - self.beta) * T * T * self.a
        self._v_pred = self.v + (1.0 - self.gamma) * T * self.a
        self._target = self._d_pred
        self._pending = True
        return self._target.copy()

    def complete(
        self,
        f_if_next: np.ndarray,
        d_eff_if: np.ndarray | None = None,
        v_eff_if: np.ndarray | None = None,
    ) -> None:
        """Accept the measured force, solve Eq. (6.9) for a_{n+1}, then d_{n+1} and v_{n+1}.

        Parameters
        ----------
        f_if_next : ndarray, (n_if,)
            Interface force ``f_{n+1}(d~e, v~e)`` (N) measured on the specimen.
        d_eff_if : ndarray, (n_if,), optional
            Effective predictor displacement ``d~e_{n+1}`` actually applied
            (m); default: the predictor's interface values.
        v_eff_if : ndarray, (n_if,), optional
            Effective velocity ``v~e_{n+1}`` of Eq. (6.7) (m/s), computed by
            the executive; default: the predictor velocity ``v~_{n+1}``.
        """
        if not self._pending:
            raise RuntimeError("complete() called before target()")
        model = self.model
        T, a = self.T, self.alpha
        d_pred, v_pred = self._d_pred, self._v_pred
        d_pred_if = model.gather_interface(d_pred)
        de_if = d_pred_if if d_eff_if is None else np.asarray(d_eff_if, dtype=float)
        ve_if = model.gather_interface(v_pred) if v_eff_if is None else np.asarray(v_eff_if, float)
        f_if = np.asarray(f_if_next, dtype=float)
        # corrected force terms of Eq. (6.9), side n+1
        phys_if = f_if + self.K_phys_if @ (de_if - d_pred_if) + self.C_phys_if @ ve_if
        R_pred = model.restoring_force(d_pred, commit=True)
        Q1 = self._F_next - R_pred + model.scatter_interface(phys_if)
        a1 = self.D @ (
            self.B @ self.v + (1.0 + a) * (self.A @ self.a + Q1) - a * (self.G @ self.a + self.Q)
        )
        self.d = d_pred + self.beta * T * T * a1
        self.v = v_pred + self.gamma * T * a1
        self.a = a1
        self.Q = Q1
        self.step += 1
        self._pending = False
        model.set_velocity(self.v)

    def state_vector(self) -> np.ndarray:
        """History ``[d_n, v_n, a_n, Q_n]`` (m, m/s, m/s^2, N), flattened."""
        return np.concatenate([self.d, self.v, self.a, self.Q])

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector`."""
        n = self.model.n_dof
        x = np.asarray(x, dtype=float)
        self.d, self.v, self.a, self.Q = (x[i * n : (i + 1) * n].copy() for i in range(4))
        self._pending = False


class AlphaOperatorSplitting(OperatorSplitting):
    """The alpha-OSM, Eq. (6.6)-(6.10) of the reference thesis, with a free ``alpha``.

    Same scheme as :class:`OperatorSplitting`; registered as ``"alpha-osm"``
    with default ``alpha = -0.1`` (the value used in section 6.6; section
    6.8.2 also uses ``alpha = -1/3``).  See :class:`OperatorSplitting` for
    the parameters.
    """

    name: ClassVar[str] = "alpha-osm"
    default_alpha: ClassVar[float] = AlphaOSMParams.alpha
    fixed_alpha: ClassVar[bool] = False
