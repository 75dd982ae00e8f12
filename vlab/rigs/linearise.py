"""The physical substructure of a MuJoCo rig as a linear model, for the stability margins.

The rig is linearised about its rest state by central finite differences of
MuJoCo's smooth generalised force (``qfrc_smooth``: springs, dampers,
gravity, actuator bias -- everything but constraints) with respect to
``qpos`` and ``qvel``, giving stiffness ``K`` and damping ``C`` matrices,
and its joint-space inertia ``M`` (``mj_fullM``).  The interface pistons'
motion is the input: with the interface DOFs ``i`` imposed and every other
actuator rod held (a drive holding its position), the free DOFs ``f`` obey

    M_ff q_f'' + C_ff q_f' + K_ff q_f = -(K_fi u + C_fi u')

(the inertia coupling ``M_fi u''`` is dropped: the rigs mount the
specimens on separate bodies, so it is zero for the carriage rig).  The
output is the force on the numerical substructure, ``-scale`` times the
load-cell reading the rig's :class:`~vlab.core.protocols.ActuatorHandle`
linearises (``wq @ qpos + wv @ qvel``; the reacting mass of the cell is
dropped, 0.23 kg).

What a linear model cannot hold is left out, and said so: dry friction
(``frictionloss``: bearings and seals), contacts (carriage stops, gaps)
and joint limits are switched off for the differences.  The margins
analysis names these when its prediction and the measured edge disagree.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import mujoco
import numpy as np

from vlab.core.errors import ParameterError
from vlab.core.protocols import LinearModel

__all__ = ["rig_matrices", "specimen_linear_model"]


def _smooth_force(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray,
                  v: np.ndarray) -> np.ndarray:
    data.qpos[:] = q
    data.qvel[:] = v
    mujoco.mj_forward(model, data)
    return data.qfrc_smooth.copy()


def rig_matrices(rig, *, eps: float = 1e-7) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inertia ``M`` (kg), stiffness ``K`` (N/m) and damping ``C`` (N s/m) of a rig at rest.

    Central differences of ``qfrc_smooth`` over ``qpos`` and ``qvel`` (slide
    and hinge joints only, ``nq = nv``), with dry friction, contacts and
    limits disabled on a copy of the model; the rig itself is not touched.

    Raises
    ------
    ParameterError
        ``rig.joints``: the rig has ball or free joints (``nq != nv``).
    """
    model = copy.copy(rig.model)
    if model.nq != model.nv:
        raise ParameterError("rig.joints", model.nq, "linearisation needs slide/hinge joints only")
    model.dof_frictionloss[:] = 0.0
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    data = mujoco.MjData(model)
    q0 = np.array(rig.model.qpos0, float)
    v0 = np.zeros(model.nv)
    n = model.nv
    K, C = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = eps
        K[:, j] = -(_smooth_force(model, data, q0 + dq, v0)
                    - _smooth_force(model, data, q0 - dq, v0)) / (2 * eps)
        C[:, j] = -(_smooth_force(model, data, q0, v0 + dq)
                    - _smooth_force(model, data, q0, v0 - dq)) / (2 * eps)
    _smooth_force(model, data, q0, v0)
    M = np.zeros((n, n))
    mujoco.mj_fullM(model, data, M)
    return M, K, C


def specimen_linear_model(rig, names: Sequence[str], *, force_scale: float = 1.0,
                          held: Sequence[str] = ()) -> LinearModel:
    """The rig's specimen seen from the interface pistons: ``[u, u'] -> f_if`` (continuous).

    Parameters
    ----------
    rig : Rig
        A MuJoCo rig (carriage or column) at rest.
    names : sequence of str
        Interface actuators, in interface order; their rods' motion is the input.
    force_scale : float
        Interface force multiplier of the scenario (``physical.force_scale``).
    held : sequence of str
        Further actuators whose rods are held still (drives); every rig
        actuator not in ``names`` is held as well.

    Returns
    -------
    LinearModel
        States ``[q_f, q_f']`` (m or rad, m/s or rad/s) of the free DOFs;
        inputs ``u`` (m, ``n``) then ``u'`` (m/s, ``n``); outputs the force
        on the numerical substructure (N, ``n``), the plant's sign.
    """
    M, K, C = rig_matrices(rig)
    handles = [rig.actuator_handle(a) for a in names]
    others = [rig.actuator_handle(a) for a in rig.interface_names if a not in names]
    others += [rig.actuator_handle(a) for a in held if a not in names]
    iu = [h.dof for h in handles]
    fixed = set(iu) | {h.dof for h in others}
    fr = [j for j in range(M.shape[0]) if j not in fixed]
    nf, nu = len(fr), len(iu)
    Minv = np.linalg.inv(M[np.ix_(fr, fr)]) if nf else np.zeros((0, 0))
    A = np.block([[np.zeros((nf, nf)), np.eye(nf)],
                  [-Minv @ K[np.ix_(fr, fr)], -Minv @ C[np.ix_(fr, fr)]]])
    B = np.vstack([np.zeros((nf, 2 * nu)),
                   -Minv @ np.hstack([K[np.ix_(fr, iu)], C[np.ix_(fr, iu)]])])
    Wq = np.array([h.wq for h in handles])  # load cell, N per m (rest linearisation)
    Wv = np.array([h.wv for h in handles])
    s = -float(force_scale)  # force on the numerical substructure
    Cm = s * np.hstack([Wq[:, fr], Wv[:, fr]])
    Dm = s * np.hstack([Wq[:, iu], Wv[:, iu]])
    return LinearModel(A, B, Cm, Dm, inputs=("u_m",) * nu + ("u_dot_m_s",) * nu,
                       outputs=("force_N",) * nu)
