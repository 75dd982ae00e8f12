"""Newmark explicit scheme in RTS form, Eq. (6.4) of the reference thesis.

With ``beta = 0`` and ``gamma = 1/2`` the Newmark displacement difference
equation is explicit (section 6.3.2)::

    d_{n+1} = d_n + T v_n + T^2/2 a_n                       (target)
    v_{n+1} = v_n + T/2 (a_n + a_{n+1})
    M a_{n+1} + C v_{n+1} + R(d_{n+1}) = f_{n+1} + F_{n+1}

The target ``d_{n+1}`` is sent to the physical substructure, the interface
force ``f_{n+1}`` is measured, and the last two equations give
``(M + T/2 C) a_{n+1} = F_{n+1} + f_{n+1} - R(d_{n+1}) - C (v_n + T/2 a_n)``.
The matrix ``(M + T/2 C)^-1`` is formed once before the test.

The scheme has no numerical damping, a small period shrinkage and is
stable for ``omega_max T <= 2`` (Eq. 2.5).  Imports numpy only.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from vlab.numerical.integrators.base import RTSIntegrator

__all__ = ["NewmarkExplicit"]


class NewmarkExplicit(RTSIntegrator):
    """Newmark explicit scheme (``beta = 0``, ``gamma = 1/2``), Eq. (6.4) of the reference thesis.

    Parameters
    ----------
    model : StructuralModel
        Numerical substructure.
    main_step_s : float
        Main step ``T`` (s).
    substeps : int
        Sub-steps per main step (not used by this scheme).
    physical_stiffness_N_m, physical_damping_N_s_m : array_like, optional
        Accepted for a uniform interface; not used by this scheme.

    Notes
    -----
    RTS mapping: :meth:`target` returns ``d_{n+1}`` (first line of
    Eq. 6.4); :meth:`complete` takes the measured ``f_{n+1}`` and solves the
    last two lines for ``a_{n+1}`` and ``v_{n+1}``.  The restoring force
    ``R(d_{n+1})`` is evaluated (and committed) at the target itself.
    """

    name: ClassVar[str] = "newmark-explicit"

    def _precompute(self) -> None:
        """Constant matrices of Eq. (6.4), computed before the test."""
        model = self.model
        T = self.T
        #: ``(M + T/2 C)^-1`` of the velocity/equilibrium solve (1/kg)
        self.M_eff_inv = np.linalg.inv(model.M + 0.5 * T * model.C)
        self._target = self.d.copy()
        self._F_next = np.zeros(model.n_dof)
        self._pending = False

    def _predictor(self) -> np.ndarray:
        """Explicit displacement ``d_{n+1}`` (m), first line of Eq. (6.4)."""
        T = self.T
        return self.d + T * self.v + 0.5 * T * T * self.a

    def target(self, F_next: np.ndarray) -> np.ndarray:
        """Explicit target ``d_{n+1}`` (m, full vector), first line of Eq. (6.4).

        Parameters
        ----------
        F_next : ndarray, (n,)
            External force ``F_{n+1}`` (N), stored for :meth:`complete`.

        Returns
        -------
        ndarray, (n,)
            Target displacement ``d_{n+1}`` (m).
        """
        self._F_next = np.asarray(F_next, dtype=float).copy()
        self._target = self._predictor()
        self._pending = True
        return self._target.copy()

    def complete(
        self,
        f_if_next: np.ndarray,
        d_eff_if: np.ndarray | None = None,
        v_eff_if: np.ndarray | None = None,
    ) -> None:
        """Accept ``f_{n+1}`` and solve the last two lines of Eq. (6.4).

        Parameters
        ----------
        f_if_next : ndarray, (n_if,)
            Interface force ``f_{n+1}`` (N) measured at the target.
        d_eff_if, v_eff_if : ndarray, optional
            Effective interface displacement/velocity; not used by this scheme.
        """
        if not self._pending:
            raise RuntimeError("complete() called before target()")
        d1 = self._target
        f = self.model.scatter_interface(np.asarray(f_if_next, dtype=float))
        R = self.model.restoring_force(d1, commit=True)
        T = self.T
        rhs = self._F_next + f - R - self.model.C @ (self.v + 0.5 * T * self.a)
        a1 = self.M_eff_inv @ rhs
        self.v = self.v + 0.5 * T * (self.a + a1)
        self.a = a1
        self.d = d1.copy()
        self.step += 1
        self._pending = False
        self.model.set_velocity(self.v)
