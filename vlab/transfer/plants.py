"""Plants: what stands between the actuator command and the measured force.

Every plant speaks one protocol, at the sub-step rate (OpenFresco's
``setTrialResponse``/``getDaqResponse`` pair):

``reset(d0)`` -> ``command(c_com)`` -> ``advance()`` -> ``measure() -> InterfaceState``

This module holds the two plants that need no actuator model:

* :class:`NoPlant` (``plant = "none"``): no physical substructure, the
  interface force is zero (the pure numerical verification runs of
  section 6.5 of the reference);
* :class:`IdealPlant` (``plant = "ideal"``): a perfect transfer system
  (actual output = command) on a *numerical* model of the physical
  substructure, integrated exactly between sub-steps.

The MuJoCo plant (rig + hydraulic actuators + controller) implements the
same protocol in its own module.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from vlab.core.errors import ModelError
from vlab.core.types import InterfaceState

__all__ = ["IdealPlant", "LinearPhysicalSubstructure", "NoPlant", "physical_chain"]

SupportMotion = Callable[[float], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class LinearPhysicalSubstructure:
    """A linear physical substructure over DOFs ordered ``[u, x, s]``.

    ``u`` are the interface DOFs (displacement imposed by the actuators),
    ``x`` the free internal DOFs (masses of the specimen) and ``s`` the
    supports (fixed, or moved by an excitation actuator).

    Equations of motion of the internal DOFs and the force on the
    numerical substructure (N)::

        M_x x'' + C_xx x' + K_xx x = -(K_xu u + C_xu u' + K_xs s + C_xs s')
        f_if = -scale * (K_uu u + C_uu u' + K_ux x + C_ux x' + K_us s + C_us s')

    Attributes
    ----------
    K, C : ndarray
        Stiffness (N/m) and damping (N s/m) over ``[u, x, s]``.
    m_x : ndarray
        Masses of the internal DOFs (kg), one per ``x``.
    n_u, n_s : int
        Number of interface and support DOFs.
    force_scale : float
        Interface force multiplier (e.g. 4 for four identical columns, ch. 7).
    """

    K: np.ndarray
    C: np.ndarray
    m_x: np.ndarray
    n_u: int
    n_s: int
    force_scale: float = 1.0

    @property
    def n_x(self) -> int:
        """Number of internal DOFs."""
        return int(len(self.m_x))

    def interface_stiffness(self) -> np.ndarray:
        """Static stiffness seen at the interface with supports fixed (N/m), ``K_phys``."""
        n_u, n_x = self.n_u, self.n_x
        Kuu = self.K[:n_u, :n_u]
        if n_x == 0:
            return self.force_scale * Kuu
        Kux = self.K[:n_u, n_u : n_u + n_x]
        Kxx = self.K[n_u : n_u + n_x, n_u : n_u + n_x]
        return self.force_scale * (Kuu - Kux @ np.linalg.solve(Kxx, Kux.T))

    def interface_damping(self) -> np.ndarray:
        """Damping directly at the interface (N s/m), ``C_phys`` (internal DOFs held)."""
        return self.force_scale * self.C[: self.n_u, : self.n_u]


def physical_chain(
    masses_kg: Sequence[float],
    springs_N_m: Sequence[float],
    spring_damping_N_s_m: Sequence[float] | float = 0.0,
    absolute_damping_N_s_m: Sequence[float] | float = 0.0,
    force_scale: float = 1.0,
) -> LinearPhysicalSubstructure:
    """Interface -- spring -- mass -- spring -- ... -- mass -- spring -- support.

    The one-mass case is the physical substructure of the 10/50-DOF tests
    (section 6.5, Table 6.2 columns 10-11: 151 kg between 290 and 317 N/mm).

    Parameters
    ----------
    masses_kg : sequence of float
        Internal masses (kg), may be empty (a single spring to the support).
    springs_N_m : sequence of float
        ``len(masses) + 1`` spring rates (N/m), from the interface side.
    spring_damping_N_s_m : float or sequence
        Relative damping per spring (N s/m).
    absolute_damping_N_s_m : float or sequence
        Absolute (bearing) damping per mass (N s/m).
    force_scale : float
        Interface force multiplier.
    """
    m = np.asarray(masses_kg, float).reshape(-1)
    k = np.asarray(springs_N_m, float).reshape(-1)
    nm = m.size
    if k.size != nm + 1:
        raise ModelError(
            "physical.springs_N_mm", k.tolist(), f"needs {nm + 1} springs for {nm} masses"
        )
    for key, arr in (("physical.masses_kg", m), ("physical.springs_N_mm", k)):
        if np.any(~np.isfinite(arr)) or np.any(arr <= 0):
            raise ModelError(key, arr.tolist(), "values must be > 0")
    c = np.broadcast_to(np.asarray(spring_damping_N_s_m, float), k.shape)
    ca = np.broadcast_to(np.asarray(absolute_damping_N_s_m, float), m.shape)
    if np.any(c < 0) or np.any(ca < 0):
        raise ModelError("physical.damping", [c.tolist(), ca.tolist()], "damping must be >= 0")
    if not np.isfinite(force_scale) or force_scale <= 0:
        raise ModelError("physical.force_scale", force_scale, "must be > 0")
    n = nm + 2  # u, x..., s
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    for i in range(nm + 1):
        a, b = i, i + 1
        for mat, val in ((K, k[i]), (C, c[i])):
            mat[a, a] += val
            mat[b, b] += val
            mat[a, b] -= val
            mat[b, a] -= val
    for j in range(nm):
        C[1 + j, 1 + j] += ca[j]
    return LinearPhysicalSubstructure(K=K, C=C, m_x=m, n_u=1, n_s=1, force_scale=float(force_scale))


class NoPlant:
    """``plant = "none"``: no physical substructure, interface force 0, actual = command."""

    name = "none"

    def __init__(self, n_interface: int, sub_step_s: float) -> None:
        self.n_interface = n_interface
        self.t = sub_step_s
        self.time_s = 0.0
        self._c = np.zeros(n_interface)
        self._prev = np.zeros(n_interface)

    def reset(self, d0: np.ndarray) -> None:
        """Start at interface displacement ``d0`` (m), time 0."""
        self._c = np.array(d0, float)
        self._prev = self._c.copy()
        self.time_s = 0.0

    def command(self, c_com: np.ndarray) -> None:
        """Interface command for the end of the next sub-step (m)."""
        self._prev = self._c
        self._c = np.asarray(c_com, float)

    def advance(self) -> None:
        """Advance one sub-step."""
        self.time_s += self.t

    def measure(self) -> InterfaceState:
        """Actual output equals the command; force zero."""
        return InterfaceState(self.time_s, self._c, (self._c - self._prev) / self.t)

    def controller_gains(self) -> dict[str, np.ndarray]:
        """No inner loop: nothing to record."""
        return {}

    def linear_model(self):
        """Not yet: the stability-margin analysis supplies the linear plant models."""
        raise NotImplementedError("no linear model of the none plant yet")


class IdealPlant:
    """``plant = "ideal"``: perfect actuators on a numerical physical substructure.

    The actuator follows the command exactly and linearly within each
    sub-step; the internal DOFs are integrated *exactly* for that
    piecewise-linear input by a first-order-hold discretisation
    (matrix exponential of the augmented system), so the only
    approximation is the sub-step sampling itself.

    Parameters
    ----------
    physical : LinearPhysicalSubstructure
        The physical substructure model.
    sub_step_s : float
        Sub-step t (s).
    support_motion : callable, optional
        ``t -> (disp_m, vel_m_s)`` of the supports (excitation actuator);
        default fixed.
    """

    name = "ideal"

    def __init__(
        self,
        physical: LinearPhysicalSubstructure,
        sub_step_s: float,
        support_motion: SupportMotion | None = None,
    ) -> None:
        self.phys = physical
        self.t = float(sub_step_s)
        self.n_interface = physical.n_u
        self.support_motion = support_motion
        nu, nx, ns = physical.n_u, physical.n_x, physical.n_s
        self._iu = slice(0, nu)
        self._ix = slice(nu, nu + nx)
        self._is = slice(nu + nx, nu + nx + ns)
        K, C = physical.K, physical.C
        # inputs w = [u, u', s, s'], state z = [x, x']
        self._Bf = np.hstack(
            [
                K[self._iu, self._iu],
                C[self._iu, self._iu],
                K[self._iu, self._is],
                C[self._iu, self._is],
            ]
        )
        self._Ff = np.hstack([K[self._iu, self._ix], C[self._iu, self._ix]])
        nw = 2 * (nu + ns)
        if nx:
            Minv = np.diag(1.0 / physical.m_x)
            A = np.block(
                [
                    [np.zeros((nx, nx)), np.eye(nx)],
                    [-Minv @ K[self._ix, self._ix], -Minv @ C[self._ix, self._ix]],
                ]
            )
            Bx = -np.hstack(
                [
                    K[self._ix, self._iu],
                    C[self._ix, self._iu],
                    K[self._ix, self._is],
                    C[self._ix, self._is],
                ]
            )
            B = np.vstack([np.zeros((nx, nw)), Minv @ Bx])
            nz = 2 * nx
            Maug = np.zeros((nz + 2 * nw, nz + 2 * nw))
            Maug[:nz, :nz] = A
            Maug[:nz, nz : nz + nw] = B
            Maug[nz : nz + nw, nz + nw :] = np.eye(nw)
            E = expm(Maug * self.t)
            self._Phi = E[:nz, :nz]
            self._G1 = E[:nz, nz : nz + nw]
            self._G2 = E[:nz, nz + nw :] / self.t
            self._A = A
            self._B = B
        self._nx = nx
        self.reset(np.zeros(nu))

    def _support(self, time_s: float) -> tuple[np.ndarray, np.ndarray]:
        ns = self.phys.n_s
        if self.support_motion is None:
            return np.zeros(ns), np.zeros(ns)
        s, sd = self.support_motion(time_s)
        return np.atleast_1d(np.asarray(s, float)), np.atleast_1d(np.asarray(sd, float))

    def _w(self, u: np.ndarray, ud: np.ndarray, time_s: float) -> np.ndarray:
        s, sd = self._support(time_s)
        return np.concatenate([u, ud, s, sd])

    def reset(self, d0: np.ndarray) -> None:
        """Start at rest: interface at ``d0`` (m), internal DOFs in static equilibrium."""
        self.time_s = 0.0
        self._u = np.array(d0, float).reshape(self.n_interface)
        self._ud = np.zeros(self.n_interface)
        self._c = self._u.copy()
        self._acc = np.zeros(self.n_interface)
        nx = self._nx
        self._z = np.zeros(2 * nx)
        if nx:
            K = self.phys.K
            s, _ = self._support(0.0)
            rhs = -(K[self._ix, self._iu] @ self._u + K[self._ix, self._is] @ s)
            self._z[:nx] = np.linalg.solve(K[self._ix, self._ix], rhs)
        self._w_now = self._w(self._u, self._ud, 0.0)

    def command(self, c_com: np.ndarray) -> None:
        """Interface command (m) to be reached at the end of the next sub-step."""
        self._c = np.asarray(c_com, float).reshape(self.n_interface)

    def advance(self) -> None:
        """Advance one sub-step: the actuator moves linearly to the command."""
        ud_new = (self._c - self._u) / self.t
        t_new = self.time_s + self.t
        w0 = self._w_now.copy()
        w0[self.n_interface : 2 * self.n_interface] = (
            ud_new  # constant rod velocity within the sub-step
        )
        w1 = self._w(self._c, ud_new, t_new)
        if self._nx:
            self._z = self._Phi @ self._z + self._G1 @ w0 + self._G2 @ (w1 - w0)
        self._acc = (ud_new - self._ud) / self.t
        self._u, self._ud = self._c.copy(), ud_new
        self._w_now = w1
        self.time_s = t_new

    def internal_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Displacement (m) and velocity (m/s) of the internal DOFs."""
        nx = self._nx
        return self._z[:nx].copy(), self._z[nx:].copy()

    def measure(self) -> InterfaceState:
        """Actual interface motion and the load-cell force on the numerical substructure."""
        f = -(self._Bf @ self._w_now + (self._Ff @ self._z if self._nx else 0.0))
        return InterfaceState.trusted(self.time_s, self._u.copy(), self._ud.copy(),
                                      np.array(self._acc, float), self.phys.force_scale * f)

    def controller_gains(self) -> dict[str, np.ndarray]:
        """Perfect actuators, no inner loop: nothing to record."""
        return {}

    def linear_model(self):
        """The physical substructure, supports held: ``[u, u'] -> f_if`` (continuous).

        The transfer system is perfect (actual = command), so this is the
        plant's linear model (:func:`vlab.transfer.linear.physical_model`).
        """
        from vlab.transfer.linear import physical_model

        return physical_model(self.phys)
