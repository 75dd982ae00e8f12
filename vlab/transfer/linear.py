"""A linear plant: a linear transfer system in series with a linear physical substructure.

The stability-margin analysis (:mod:`vlab.margins`) closes the hybrid loop
on this plant instead of the servo-hydraulic one.  Both halves are
:class:`~vlab.core.protocols.LinearModel` objects:

* the **transfer system**, discrete at the sub-step: actuator command ``c``
  (m) in, actual interface displacement ``u`` (m) reached at the end of the
  sub-step out -- either a pure delay with an amplitude factor
  (:func:`delay_line`: the "time delay and amplitude error" description of
  the actuator, section 2.3.1 of the reference) or a model identified from
  vlab's own plant (:mod:`vlab.margins.identify`);
* the **physical substructure**, continuous: interface displacement and
  velocity ``[u, u']`` in, the force on the numerical substructure out
  (:func:`physical_model` for the ideal plant's
  :class:`~vlab.transfer.plants.LinearPhysicalSubstructure`,
  :func:`vlab.rigs.linearise.specimen_linear_model` for a MuJoCo rig).

Between sub-steps the interface moves linearly from one actual position to
the next (constant velocity), as in :class:`~vlab.transfer.plants.IdealPlant`,
and the physical states are integrated exactly for that input (first-order
hold, one matrix exponential).  With a zero delay and a unit amplitude the
plant is the ideal plant on the same substructure.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from vlab.core.errors import ParameterError
from vlab.core.protocols import LinearModel
from vlab.core.types import InterfaceState
from vlab.transfer.plants import LinearPhysicalSubstructure

__all__ = ["LinearPlant", "delay_line", "physical_model"]


def delay_line(delay_s: float | np.ndarray, amplitude: float | np.ndarray, sub_step_s: float,
               n: int = 1) -> LinearModel:
    """A pure delay with an amplitude factor at the sub-step, ``u(t) = A c(t - tau)``.

    With ``tau = (m + r) t`` (``m`` whole sub-steps, ``0 <= r < 1``) the
    output at the end of sub-step ``k`` is ``A ((1 - r) c_{k-m} + r
    c_{k-m-1})``: exact for the piecewise-linear command the DSP produces.
    The state holds the past commands ``c_{k-1} .. c_{k-M}`` (``M`` the
    longest delay over the channels plus one).

    Parameters
    ----------
    delay_s : float or ndarray, shape (n,)
        Delay tau (s), >= 0, per channel or one for all.
    amplitude : float or ndarray, shape (n,)
        Amplitude factor A (actual / command), > 0.
    sub_step_s : float
        Sub-step t (s).
    n : int
        Number of channels.

    Raises
    ------
    ParameterError
        ``delay_s`` negative or non-finite, ``amplitude`` not > 0.
    """
    tau = np.broadcast_to(np.asarray(delay_s, float), (n,))
    amp = np.broadcast_to(np.asarray(amplitude, float), (n,))
    if not np.all(np.isfinite(tau)) or np.any(tau < 0):
        raise ParameterError("delay_s", float(np.min(tau)), "must be finite and >= 0 s")
    if not np.all(np.isfinite(amp)) or np.any(amp <= 0):
        raise ParameterError("amplitude", float(np.min(amp)), "must be > 0")
    steps = tau / float(sub_step_s)
    whole = np.floor(steps + 1e-9).astype(int)
    frac = np.clip(steps - whole, 0.0, 1.0)
    M = int(whole.max()) + 1  # past commands kept per channel
    nx = M * n
    A = np.zeros((nx, nx))
    B = np.zeros((nx, n))
    C = np.zeros((n, nx))
    D = np.zeros((n, n))
    for i in range(n):
        B[i, i] = 1.0  # x[0] <- c_k
        for j in range(1, M):
            A[j * n + i, (j - 1) * n + i] = 1.0  # shift
        for lag, w in ((whole[i], 1.0 - frac[i]), (whole[i] + 1, frac[i])):
            if w == 0.0:
                continue
            if lag == 0:
                D[i, i] += amp[i] * w
            else:
                C[i, (lag - 1) * n + i] += amp[i] * w
    return LinearModel(A, B, C, D, dt_s=float(sub_step_s), inputs=("command_m",) * n,
                       outputs=("actual_m",) * n)


def physical_model(phys: LinearPhysicalSubstructure) -> LinearModel:
    """The ideal plant's physical substructure as ``[u, u'] -> f_if``, supports held.

    States ``z = [x, x']`` of the internal DOFs; the equations of
    :class:`~vlab.transfer.plants.LinearPhysicalSubstructure` with ``s = 0``.
    """
    nu, nx = phys.n_u, phys.n_x
    iu, ix = slice(0, nu), slice(nu, nu + nx)
    K, C = phys.K, phys.C
    sc = phys.force_scale
    Dm = -sc * np.hstack([K[iu, iu], C[iu, iu]])
    if nx == 0:
        return LinearModel(np.zeros((0, 0)), np.zeros((0, 2 * nu)), np.zeros((nu, 0)), Dm,
                           inputs=("u_m",) * nu + ("u_dot_m_s",) * nu,
                           outputs=("force_N",) * nu)
    Minv = np.diag(1.0 / phys.m_x)
    A = np.block([[np.zeros((nx, nx)), np.eye(nx)],
                  [-Minv @ K[ix, ix], -Minv @ C[ix, ix]]])
    B = np.vstack([np.zeros((nx, 2 * nu)), -Minv @ np.hstack([K[ix, iu], C[ix, iu]])])
    Cm = -sc * np.hstack([K[iu, ix], C[iu, ix]])
    return LinearModel(A, B, Cm, Dm, inputs=("u_m",) * nu + ("u_dot_m_s",) * nu,
                       outputs=("force_N",) * nu)


class LinearPlant:
    """``transfer`` then ``physical``: the plant protocol on two linear models.

    Parameters
    ----------
    transfer : LinearModel
        Discrete at ``sub_step_s``: command (m) -> actual displacement (m),
        ``n`` channels (:func:`delay_line`, or an identified model).
    physical : LinearModel
        Continuous: ``[u (n), u' (n)]`` -> force on the numerical
        substructure (N, ``n``).
    sub_step_s : float
        Sub-step t (s).
    """

    name = "linear"

    def __init__(self, transfer: LinearModel, physical: LinearModel, sub_step_s: float) -> None:
        n = transfer.D.shape[0]
        if transfer.dt_s is None or not math.isclose(transfer.dt_s, sub_step_s, rel_tol=1e-9):
            raise ParameterError("transfer.dt_s", transfer.dt_s,
                                 f"must be the sub-step {sub_step_s:g} s")
        if physical.B.shape[1] != 2 * n or physical.D.shape != (n, 2 * n):
            raise ParameterError("physical.inputs", physical.B.shape[1],
                                 f"expected [u, u'] for {n} channels")
        self.transfer, self.physical = transfer, physical
        self.t = float(sub_step_s)
        self.n_interface = n
        nz = physical.A.shape[0]
        # z' = A z + B_u u + B_v v with u = u0 + v s, v constant over the sub-step
        aug = np.zeros((nz + 2 * n, nz + 2 * n))
        aug[:nz, :nz] = physical.A
        aug[:nz, nz:] = physical.B
        aug[nz:nz + n, nz + n:] = np.eye(n)
        E = expm(aug * self.t)
        self._Phi, self._Gu, self._Gv = E[:nz, :nz], E[:nz, nz:nz + n], E[:nz, nz + n:]
        self._sizes = (transfer.A.shape[0], nz, n, n, n)
        self.reset(np.zeros(n))

    def reset(self, d0: np.ndarray) -> None:
        """Start at rest with every state zero (the linear loop is about rest; ``d0`` = 0)."""
        n = self.n_interface
        self._xt = np.zeros(self.transfer.A.shape[0])
        self._z = np.zeros(self.physical.A.shape[0])
        self._u, self._v, self._acc = np.zeros(n), np.zeros(n), np.zeros(n)
        self._c = np.zeros(n)
        self.time_s = 0.0

    def command(self, c_com: np.ndarray) -> None:
        """Actuator command (m) for the next sub-step."""
        self._c = np.asarray(c_com, float).reshape(self.n_interface)

    def advance(self) -> None:
        """One sub-step: the transfer system moves the interface, the substructure follows."""
        tr = self.transfer
        u_new = tr.C @ self._xt + tr.D @ self._c
        self._xt = tr.A @ self._xt + tr.B @ self._c
        v_new = (u_new - self._u) / self.t
        if self._z.size:
            self._z = self._Phi @ self._z + self._Gu @ self._u + self._Gv @ v_new
        self._acc = (v_new - self._v) / self.t
        self._u, self._v = u_new, v_new
        self.time_s += self.t

    def measure(self) -> InterfaceState:
        """Actual interface motion and the force on the numerical substructure."""
        ph = self.physical
        f = ph.C @ self._z + ph.D @ np.concatenate([self._u, self._v])
        return InterfaceState.trusted(self.time_s, self._u.copy(), self._v.copy(),
                                      self._acc.copy(), f)

    def controller_gains(self) -> dict[str, np.ndarray]:
        """No inner loop to record."""
        return {}

    def state_vector(self) -> np.ndarray:
        """Transfer state, physical state, ``u``, ``u'``, ``u''`` (SI), flattened."""
        return np.concatenate([self._xt, self._z, self._u, self._v, self._acc])

    def set_state_vector(self, x: np.ndarray) -> None:
        """Inverse of :meth:`state_vector`."""
        parts = np.split(np.asarray(x, float), np.cumsum(self._sizes)[:-1])
        self._xt, self._z, self._u, self._v, self._acc = (p.copy() for p in parts)

    def linear_model(self) -> LinearModel:
        """The transfer system (discrete, at the sub-step) of this plant."""
        return self.transfer
