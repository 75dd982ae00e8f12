"""Structural models of the numerical substructure.

A :class:`StructuralModel` holds the linear mass ``M``, viscous damping
``C`` and linear stiffness ``K_lin`` matrices of a lumped-mass model plus
any number of non-linear :class:`ElementSet` groups, so the restoring force
is (section 6.3.1 of the reference: linear inertia and damping, possibly
non-linear displacement-driven force)

    R(d) = K_lin d + sum_e B_e^T f_e(B_e d)

with ``f_e`` the scalar forces of the elements and ``B_e`` their
connectivity.  Elements keep a *committed* state (e.g. plastic deformation)
and evaluate *trial* forces against it, so an integrator may probe several
displacements within one step (the sub-step feedback schemes do) and commit
only the accepted one.

The interface to a physical substructure is declared explicitly with
``interface_dofs``; forces measured on the physical side enter the model at
those DOFs.  Imports numpy only.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from vlab.core.errors import ModelError

__all__ = ["ElementSet", "MovingSupport", "StructuralModel", "check_matrix"]


def check_matrix(
    key: str, a: np.ndarray, n: int, *, symmetric: bool = True, definite: str | None = None
) -> np.ndarray:
    """Validate a structural matrix and return it as a float array.

    Parameters
    ----------
    key : str
        Name used in the error message (scenario key).
    a : array_like
        The matrix.
    n : int
        Expected size ``n x n``.
    symmetric : bool
        Require ``a == a.T`` (relative tolerance 1e-9).
    definite : {None, "semi", "positive"}
        Require positive semi-definite or positive definite.

    Raises
    ------
    ModelError
        Naming ``key`` and the offending value.
    """
    arr = np.asarray(a, dtype=float)
    if arr.shape != (n, n):
        raise ModelError(key, arr.shape, f"must be a {n}x{n} matrix")
    if not np.all(np.isfinite(arr)):
        raise ModelError(key, arr.tolist(), "contains NaN or infinite entries")
    scale = max(float(np.max(np.abs(arr))), 1e-300)
    if symmetric and np.max(np.abs(arr - arr.T)) > 1e-9 * scale:
        i, j = np.unravel_index(np.argmax(np.abs(arr - arr.T)), arr.shape)
        raise ModelError(key, arr.tolist(), f"is not symmetric (entry [{i},{j}] != [{j},{i}])")
    if definite is not None and n > 0:
        eig = np.linalg.eigvalsh(0.5 * (arr + arr.T))
        tol = 1e-10 * scale
        if definite == "positive" and eig[0] <= tol:
            raise ModelError(
                key, arr.tolist(), f"is not positive definite (eigenvalue {eig[0]:.3g})"
            )
        if definite == "semi" and eig[0] < -tol:
            raise ModelError(
                key, arr.tolist(), f"is not positive semi-definite (eigenvalue {eig[0]:.3g})"
            )
    return arr


class ElementSet(ABC):
    """A group of scalar force elements, each between two DOFs or a DOF and ground.

    Element ``e`` deforms by ``u_e = d[node_i[e]] - d[node_j[e]]`` (with
    ``d[-1] = 0`` meaning a fixed support) and resists with force
    ``f_e`` (positive in tension, i.e. opposing positive ``u_e``), which
    acts as ``+f_e`` on ``node_i`` and ``-f_e`` on ``node_j`` in ``R``.

    Subclasses implement :meth:`initial_stiffness`, :meth:`trial` and
    :meth:`commit`; they must be vectorised over elements.

    Parameters
    ----------
    node_i, node_j : sequence of int
        DOF indices; ``-1`` in ``node_j`` is a fixed support.
    """

    def __init__(self, node_i: Sequence[int], node_j: Sequence[int]) -> None:
        self.node_i = np.asarray(node_i, dtype=int).reshape(-1)
        self.node_j = np.asarray(node_j, dtype=int).reshape(-1)
        if self.node_i.shape != self.node_j.shape:
            raise ModelError("elements.node_j", list(node_j), "must match node_i in length")

    @property
    def size(self) -> int:
        """Number of elements in the set."""
        return int(self.node_i.size)

    def deformation(self, d: np.ndarray) -> np.ndarray:
        """Element deformations ``u = d_i - d_j`` (m) for DOF displacements ``d``."""
        dj = np.where(self.node_j >= 0, d[np.maximum(self.node_j, 0)], 0.0)
        return d[self.node_i] - dj

    @abstractmethod
    def initial_stiffness(self) -> np.ndarray:
        """Initial (tangent at zero) stiffness of each element, N/m."""

    @abstractmethod
    def trial(self, u: np.ndarray, u_dot: np.ndarray) -> np.ndarray:
        """Element forces (N) at trial deformation ``u`` (m), not committing.

        ``u_dot`` (m/s) is the deformation velocity of the last completed
        step, for elements evaluated on the previous step's velocity
        (Coulomb friction, section 5.3.3).
        """

    @abstractmethod
    def commit(self) -> None:
        """Accept the state of the last :meth:`trial` call."""

    @abstractmethod
    def reset(self) -> None:
        """Return to the virgin state."""


@dataclass(frozen=True)
class MovingSupport:
    """A spring-damper from a DOF to a support with prescribed motion.

    The support motion ``u_s(t)`` enters the model as the external force
    ``F = k u_s + c v_s`` on ``dof`` (the matching ``k`` and ``c`` are part
    of ``K_lin`` and ``C``).

    Attributes
    ----------
    name : str
        Support name, e.g. ``"base"``.
    dof : int
        DOF index the spring-damper attaches to.
    stiffness_N_m, damping_N_s_m : float
        Spring rate and relative damping coefficient.
    """

    name: str
    dof: int
    stiffness_N_m: float
    damping_N_s_m: float = 0.0


class StructuralModel:
    """Lumped-mass model with linear M, C, K_lin and non-linear element sets.

    Parameters
    ----------
    mass_kg : array_like, (n, n) or (n,)
        Mass matrix (or its diagonal), kg; symmetric positive definite.
    damping_N_s_m : array_like, (n, n)
        Linear viscous damping matrix, N s/m; symmetric positive semi-definite.
    stiffness_N_m : array_like, (n, n)
        Linear part of the stiffness, N/m; symmetric positive semi-definite
        (singular when the substructure is held only through its interface).
    elements : sequence of ElementSet
        Non-linear (or stateful) force elements.
    interface_dofs : sequence of int
        DOFs shared with the physical substructure, in interface order.
    dof_names : sequence of str, optional
        Names of the DOFs (default ``"dof1"`` ...).
    ground_influence : array_like, (n,), optional
        Influence vector ``iota`` of a ground acceleration ``a_g``; the
        external force is ``F = -M iota a_g`` (default: ones).
    moving_supports : sequence of MovingSupport
        Supports whose prescribed motion loads the model.
    name : str
        Human-readable model name.
    """

    def __init__(
        self,
        mass_kg: np.ndarray,
        damping_N_s_m: np.ndarray,
        stiffness_N_m: np.ndarray,
        elements: Sequence[ElementSet] = (),
        interface_dofs: Sequence[int] = (),
        dof_names: Sequence[str] | None = None,
        ground_influence: np.ndarray | None = None,
        moving_supports: Sequence[MovingSupport] = (),
        name: str = "model",
    ) -> None:
        m = np.asarray(mass_kg, dtype=float)
        if m.ndim == 1:
            if np.any(~np.isfinite(m)) or np.any(m <= 0):
                bad = m[~(np.isfinite(m) & (m > 0))][0]
                raise ModelError("masses_kg", float(bad), "mass must be > 0 kg")
            m = np.diag(m)
        n = m.shape[0]
        self.M = check_matrix("mass_kg", m, n, definite="positive")
        self.C = check_matrix("damping_N_s_m", damping_N_s_m, n, definite="semi")
        self.K_lin = check_matrix("stiffness_N_m", stiffness_N_m, n, definite="semi")
        self.elements = list(elements)
        for es in self.elements:
            if es.size and (es.node_i.max() >= n or es.node_j.max() >= n or es.node_i.min() < 0):
                raise ModelError("elements", es.node_i.tolist(), f"DOF index outside 0..{n - 1}")
        bad = [i for i in interface_dofs
               if isinstance(i, bool) or not float(i).is_integer()]  # 0.5 is no DOF
        if bad:
            raise ModelError("interface_dofs", list(interface_dofs),
                             "DOF indices are whole numbers")
        iface = [int(i) for i in interface_dofs]
        for i in iface:
            if not 0 <= i < n:
                raise ModelError("interface_dofs", iface, f"DOF index outside 0..{n - 1}")
        if len(set(iface)) != len(iface):
            raise ModelError("interface_dofs", iface, "repeated DOF")
        self.interface_dofs = tuple(iface)
        self.dof_names = (
            tuple(dof_names) if dof_names is not None else tuple(f"dof{i + 1}" for i in range(n))
        )
        if len(self.dof_names) != n:
            raise ModelError("dof_names", list(self.dof_names), f"needs {n} names")
        iota = np.ones(n) if ground_influence is None else np.asarray(ground_influence, float)
        if iota.shape != (n,):
            raise ModelError("ground_influence", iota.tolist(), f"needs {n} values")
        self.ground_influence = iota
        self.moving_supports = tuple(moving_supports)
        self.name = name
        self._u_dot = [np.zeros(es.size) for es in self.elements]

    # -- sizes and matrices -------------------------------------------------
    @property
    def n_dof(self) -> int:
        """Number of DOFs."""
        return int(self.M.shape[0])

    @property
    def n_interface(self) -> int:
        """Number of interface DOFs."""
        return len(self.interface_dofs)

    @property
    def is_linear(self) -> bool:
        """True when the model has no element sets."""
        return not any(es.size for es in self.elements)

    def interface_matrix(self) -> np.ndarray:
        """Selection matrix ``L`` (n x n_if): ``d_if = L.T d``, ``f = L f_if``."""
        L = np.zeros((self.n_dof, self.n_interface))
        for k, i in enumerate(self.interface_dofs):
            L[i, k] = 1.0
        return L

    def scatter_interface(self, f_if: np.ndarray) -> np.ndarray:
        """Full-size force vector (N) from interface forces ``f_if``."""
        f = np.zeros(self.n_dof)
        if self.n_interface:
            f[list(self.interface_dofs)] = f_if
        return f

    def gather_interface(self, d: np.ndarray) -> np.ndarray:
        """Interface values of a full-size vector."""
        return np.asarray(d, float)[list(self.interface_dofs)]

    def _assemble(self, es: ElementSet, k: np.ndarray) -> np.ndarray:
        K = np.zeros((self.n_dof, self.n_dof))
        for i, j, ke in zip(es.node_i, es.node_j, k, strict=True):
            K[i, i] += ke
            if j >= 0:
                K[j, j] += ke
                K[i, j] -= ke
                K[j, i] -= ke
        return K

    @property
    def K0(self) -> np.ndarray:
        """Initial stiffness matrix ``K_lin + sum_e B_e^T k0_e B_e`` (N/m)."""
        K = self.K_lin.copy()
        for es in self.elements:
            K += self._assemble(es, es.initial_stiffness())
        return K

    # -- restoring force ----------------------------------------------------
    def restoring_force(self, d: np.ndarray, *, commit: bool = False) -> np.ndarray:
        """Restoring force ``R(d)`` (N) at displacements ``d`` (m).

        Element states are advanced from their committed state; with
        ``commit=True`` the trial state is accepted (end of a step).
        """
        d = np.asarray(d, dtype=float)
        R = self.K_lin @ d
        for es, udot in zip(self.elements, self._u_dot, strict=True):
            if not es.size:
                continue
            f = es.trial(es.deformation(d), udot)
            np.add.at(R, es.node_i, f)
            mask = es.node_j >= 0
            np.add.at(R, es.node_j[mask], -f[mask])
            if commit:
                es.commit()
        return R

    def set_velocity(self, v: np.ndarray) -> None:
        """Record the completed step's velocity (m/s) for velocity-evaluated elements."""
        v = np.asarray(v, dtype=float)
        self._u_dot = [es.deformation(v) if es.size else np.zeros(0) for es in self.elements]

    def reset(self) -> None:
        """Return every element to its virgin state."""
        for es in self.elements:
            es.reset()
        self._u_dot = [np.zeros(es.size) for es in self.elements]

    def support_force(self, name: str, disp_m: float, vel_m_s: float = 0.0) -> np.ndarray:
        """External force vector (N) from moving support ``name`` at ``disp_m``, ``vel_m_s``."""
        F = np.zeros(self.n_dof)
        for s in self.moving_supports:
            if s.name == name:
                F[s.dof] += s.stiffness_N_m * disp_m + s.damping_N_s_m * vel_m_s
        return F

    def ground_force(self, accel_m_s2: float) -> np.ndarray:
        """Effective earthquake force ``F = -M iota a_g`` (N) for ground acceleration (m/s^2)."""
        return -self.M @ self.ground_influence * float(accel_m_s2)
