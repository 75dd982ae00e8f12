"""The RTS form shared by every time integrator (chapter 6 of the reference).

A hybrid test cannot iterate: the displacement sent to the physical
substructure must be known explicitly before its force is measured.  Every
integrator therefore exposes the same three moves per main step ``n -> n+1``::

    d_target = integ.target(F_next)     # explicit target (or predictor) d_{n+1}, full DOF vector
    # ... the executive drives the interface DOFs of d_target on the plant ...
    # sub-step feedback schemes only, k = 1..p (Eq. 6.17):
    #     d_k = integ.substep_target(k, f_if_measured_at_k_minus_1)
    integ.complete(f_if_next, d_eff_if=..., v_eff_if=...)   # accept measured force, finish step

``F`` is the external force vector (N, full size); ``f_if`` the interface
force (N) that the physical substructure exerts on the numerical one at each
interface DOF; ``d_eff_if``/``v_eff_if`` the effective displacement and
velocity actually applied to the physical substructure (used by the OSM
correction terms, Eq. 6.6-6.7; default: the target's interface values).

Integrators never import MuJoCo: they see numpy arrays and a
:class:`~vlab.numerical.model.StructuralModel` only.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from vlab.core.errors import ParameterError
from vlab.core.protocols import LinearModel
from vlab.numerical.model import StructuralModel

__all__ = ["RTSIntegrator"]


class RTSIntegrator(ABC):
    """Base class of the integrators in RTS form.

    Parameters
    ----------
    model : StructuralModel
        Numerical substructure.
    main_step_s : float
        Main step ``T`` (s).
    substeps : int
        Sub-steps per main step ``p`` (used by sub-step feedback schemes).
    physical_stiffness_N_m, physical_damping_N_s_m : array_like, optional
        Predetermined linear stiffness ``K_phys`` and damping ``C_phys`` of
        the physical substructure seen at the interface (n_if x n_if), used
        by schemes that need them (OSM/alpha-OSM, Eq. 6.6-6.10).

    Attributes
    ----------
    d, v, a : ndarray
        Displacement (m), velocity (m/s), acceleration (m/s^2) at the last
        completed step.
    step : int
        Index ``n`` of the last completed step.
    """

    name: ClassVar[str] = "abstract"
    substep_feedback: ClassVar[bool] = False
    unconditionally_stable: ClassVar[bool] = False

    def __init__(
        self,
        model: StructuralModel,
        main_step_s: float,
        *,
        substeps: int = 1,
        physical_stiffness_N_m: np.ndarray | None = None,
        physical_damping_N_s_m: np.ndarray | None = None,
    ) -> None:
        if (
            not isinstance(main_step_s, (int, float))
            or not math.isfinite(main_step_s)
            or main_step_s <= 0
        ):
            # the scenario layer renames it: {"main_step_s": ("main_step_ms", 1e3)}
            raise ParameterError("main_step_s", main_step_s, "time step must be > 0")
        if int(substeps) < 1:
            raise ParameterError("substeps", substeps, "must be a whole number >= 1")
        self.model = model
        self.T = float(main_step_s)
        self.p = int(substeps)
        n_if = model.n_interface
        self.K_phys_if = (
            np.zeros((n_if, n_if))
            if physical_stiffness_N_m is None
            else np.atleast_2d(np.asarray(physical_stiffness_N_m, float))
        )
        self.C_phys_if = (
            np.zeros((n_if, n_if))
            if physical_damping_N_s_m is None
            else np.atleast_2d(np.asarray(physical_damping_N_s_m, float))
        )
        L = model.interface_matrix()
        self.L = L
        #: K_phys and C_phys expanded to the full DOF space (n x n)
        self.K_phys = L @ self.K_phys_if @ L.T
        self.C_phys = L @ self.C_phys_if @ L.T
        n = model.n_dof
        self.d = np.zeros(n)
        self.v = np.zeros(n)
        self.a = np.zeros(n)
        self.step = 0
        self._precompute()

    def _precompute(self) -> None:  # noqa: B027 - optional hook
        """Hook: constant matrices computed once before the test (after ``__init__``)."""

    @property
    def time_s(self) -> float:
        """Time of the last completed step (s)."""
        return self.step * self.T

    def initial_acceleration(
        self, d0: np.ndarray, v0: np.ndarray, F0: np.ndarray, f0: np.ndarray
    ) -> np.ndarray:
        """Acceleration from equilibrium at t = 0: ``M a0 = F0 + f0 - C v0 - R(d0)``."""
        rhs = F0 + f0 - self.model.C @ v0 - self.model.restoring_force(d0)
        return np.linalg.solve(self.model.M, rhs)

    def start(
        self,
        d0: np.ndarray | None = None,
        v0: np.ndarray | None = None,
        F0: np.ndarray | None = None,
        f0_if: np.ndarray | None = None,
    ) -> None:
        """Set the initial state at t = 0 (defaults: at rest, unloaded)."""
        n = self.model.n_dof
        self.model.reset()
        self.d = np.zeros(n) if d0 is None else np.array(d0, float)
        self.v = np.zeros(n) if v0 is None else np.array(v0, float)
        F0 = np.zeros(n) if F0 is None else np.asarray(F0, float)
        f0 = self.model.scatter_interface(
            np.zeros(self.model.n_interface) if f0_if is None else f0_if
        )
        self.model.restoring_force(self.d, commit=True)
        self.model.set_velocity(self.v)
        self.a = self.initial_acceleration(self.d, self.v, F0, f0)
        self.step = 0
        self._start(F0, f0)

    def _start(self, F0: np.ndarray, f0: np.ndarray) -> None:  # noqa: B027 - optional hook
        """Hook for scheme-specific initialisation after :meth:`start`."""

    @abstractmethod
    def target(self, F_next: np.ndarray) -> np.ndarray:
        """Explicit target displacement (or predictor) for step n+1 (m, full vector)."""

    def substep_target(self, k: int, f_if_prev: np.ndarray) -> np.ndarray:
        """Sub-step target ``d^k`` (Eq. 6.17); explicit schemes return the main target."""
        return self._target.copy()

    @abstractmethod
    def complete(
        self,
        f_if_next: np.ndarray,
        d_eff_if: np.ndarray | None = None,
        v_eff_if: np.ndarray | None = None,
    ) -> None:
        """Accept the measured interface force at n+1 and finish the step."""

    # -- state vector for numerical amplification-matrix analysis -----------
    def state_vector(self) -> np.ndarray:
        """All history the scheme carries between steps, flattened (default d, v, a)."""
        return np.concatenate([self.d, self.v, self.a])

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector`."""
        n = self.model.n_dof
        self.d, self.v, self.a = (np.array(x[i * n : (i + 1) * n], float) for i in range(3))

    def linear_model(self) -> LinearModel:
        """One main step as the discrete map ``x[n+1] = A x[n]`` (the amplification matrix).

        ``A`` is that of :func:`vlab.numerical.stability.integrator_amplification_matrix`
        (no specimen, zero external force) in the coordinates of
        :meth:`state_vector`; ``dt_s`` is the main step.  The integrator is
        restarted (call it before a run, not during one).

        Raises
        ------
        NotImplementedError
            The model is non-linear: no linear model yet.
        """
        from vlab.numerical.stability import integrator_amplification_matrix

        if not self.model.is_linear:
            raise NotImplementedError("linear model of a non-linear structure not yet implemented")
        A = integrator_amplification_matrix(self)
        n = A.shape[0]
        return LinearModel(A=A, B=np.zeros((n, 0)), C=np.eye(n), D=np.zeros((n, 0)),
                           dt_s=self.T, outputs=tuple(f"x{j}" for j in range(n)))
