"""Central difference method in RTS form, Eq. (2.4) of the reference thesis.

Equilibrium is written at step ``n`` with central differences (section 2.2.2)::

    M a_n + C v_n + R(d_n) = f_n + F_n
    a_n = (d_{n+1} - 2 d_n + d_{n-1}) / T^2
    v_n = (d_{n+1} - d_{n-1}) / (2 T)

which, in displacement form, gives the next target explicitly from the two
previous displacements and the force measured at ``n``::

    (M/T^2 + C/(2T)) d_{n+1} = f_n + F_n - R(d_n) + 2M/T^2 d_n - (M/T^2 - C/(2T)) d_{n-1}

Start-up: ``d_{-1} = d_0 - T v_0 + T^2/2 a_0`` (Taylor series), which makes
the first target ``d_1 = d_0 + T v_0 + T^2/2 a_0``.  Stable for
``omega_max T <= 2`` (Eq. 2.5), no numerical damping, period shrinkage.
Imports numpy only.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from vlab.numerical.integrators.base import RTSIntegrator

__all__ = ["CentralDifference"]


class CentralDifference(RTSIntegrator):
    """Central difference method, displacement form of Eq. (2.4) of the reference thesis.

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
    RTS mapping: the target ``d_{n+1}`` needs only ``f_n`` and ``F_n``, so it
    is computed in :meth:`complete` of the previous step (or in
    :meth:`start`) as soon as ``f_n`` is measured; :meth:`target` returns it
    and stores ``F_{n+1}`` for the next solve.  Because the central
    differences at ``n+1`` need ``d_{n+2}``, the attributes ``v`` and ``a``
    after :meth:`complete` are those of Eq. (2.4) at the completed step,
    evaluated with the already known next target.

    The state carried between steps is ``(d_n, d_{n-1}, f_n + F_n)``; this
    is what :meth:`state_vector` returns.
    """

    name: ClassVar[str] = "cdm"

    def _precompute(self) -> None:
        """Constant matrices of Eq. (2.4), computed before the test."""
        model = self.model
        T = self.T
        M, C = model.M, model.C
        #: ``(M/T^2 + C/(2T))^-1`` (m/N)
        self.D = np.linalg.inv(M / T**2 + C / (2.0 * T))
        #: coefficient of ``d_n`` (N/m)
        self.A1 = 2.0 * M / T**2
        #: coefficient of ``d_{n-1}`` (N/m)
        self.A2 = M / T**2 - C / (2.0 * T)
        n = model.n_dof
        self.d_prev = np.zeros(n)
        self._g = np.zeros(n)  # f_n + F_n
        self._F_next = np.zeros(n)
        self._next = np.zeros(n)  # d_{n+1}, known once f_n is measured
        self._target = self._next
        self._pending = False

    def _solve_next(self, commit: bool) -> np.ndarray:
        """``d_{n+1}`` (m) from ``d_n``, ``d_{n-1}`` and ``f_n + F_n``, Eq. (2.4)."""
        R = self.model.restoring_force(self.d, commit=commit)
        return self.D @ (self._g - R + self.A1 @ self.d - self.A2 @ self.d_prev)

    def _update_rates(self) -> None:
        """Central-difference ``v_n``, ``a_n`` of Eq. (2.4) from the known ``d_{n+1}``."""
        T = self.T
        self.v = (self._next - self.d_prev) / (2.0 * T)
        self.a = (self._next - 2.0 * self.d + self.d_prev) / T**2

    def _start(self, F0: np.ndarray, f0: np.ndarray) -> None:
        """Taylor start-up ``d_{-1} = d_0 - T v_0 + T^2/2 a_0`` and the first target."""
        T = self.T
        self.d_prev = self.d - T * self.v + 0.5 * T * T * self.a
        self._g = np.asarray(F0, float) + np.asarray(f0, float)
        self._next = self._solve_next(commit=True)
        self._target = self._next
        self._pending = False

    def target(self, F_next: np.ndarray) -> np.ndarray:
        """Target ``d_{n+1}`` (m, full vector) of Eq. (2.4).

        Parameters
        ----------
        F_next : ndarray, (n,)
            External force ``F_{n+1}`` (N); it enters the solve for
            ``d_{n+2}`` in :meth:`complete`.

        Returns
        -------
        ndarray, (n,)
            Target displacement ``d_{n+1}`` (m).
        """
        self._F_next = np.asarray(F_next, dtype=float).copy()
        self._target = self._next
        self._pending = True
        return self._target.copy()

    def complete(
        self,
        f_if_next: np.ndarray,
        d_eff_if: np.ndarray | None = None,
        v_eff_if: np.ndarray | None = None,
    ) -> None:
        """Accept ``f_{n+1}``, advance to ``n+1`` and solve the next target ``d_{n+2}``.

        Parameters
        ----------
        f_if_next : ndarray, (n_if,)
            Interface force ``f_{n+1}`` (N) measured at the target.
        d_eff_if, v_eff_if : ndarray, optional
            Effective interface displacement/velocity; not used by this scheme.
        """
        if not self._pending:
            raise RuntimeError("complete() called before target()")
        f = self.model.scatter_interface(np.asarray(f_if_next, dtype=float))
        self.d_prev = self.d
        self.d = self._target
        self._g = self._F_next + f
        self._next = self._solve_next(commit=True)
        self._update_rates()
        self.step += 1
        self._pending = False
        self.model.set_velocity(self.v)

    def state_vector(self) -> np.ndarray:
        """History ``[d_n, d_{n-1}, f_n + F_n]`` (m, m, N), flattened."""
        return np.concatenate([self.d, self.d_prev, self._g])

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector`; recomputes the pending target ``d_{n+1}``."""
        n = self.model.n_dof
        x = np.asarray(x, dtype=float)
        self.d = x[:n].copy()
        self.d_prev = x[n : 2 * n].copy()
        self._g = x[2 * n : 3 * n].copy()
        self._next = self._solve_next(commit=True)
        self._update_rates()
        self._pending = False
