"""One main step of the hybrid loop as a linear map: the executive's own code, column by column.

With a linear plant (:class:`~vlab.transfer.linear.LinearPlant`), a linear
numerical model, a frozen estimate (the estimator's delay and amplitude
held at their starting values) and no external load, every part of the
two-rate loop of section 6.2 of the reference is linear in its state: the
integrator (its amplification matrix, :mod:`vlab.numerical.stability`),
the predictor (Eq. 5.1-5.3 for a fixed delay), the sub-step generator
(Eq. 6.1-6.3), the feedback schemes' sub-step targets (Eq. 6.17) and the
plant.  The map ``x[n+1] = A x[n]`` over one main step is built exactly as
:func:`vlab.numerical.stability.integrator_amplification_matrix` builds an
integrator's: each basis vector of the loop state is loaded into the
components and stepped through one main step by the executive's own task
methods (the same calls, in the same order, as a run), and the resulting
state is a column of ``A``.  Nothing of the loop is re-derived, so the map
is the loop that runs.

The loop state, in order: the integrator's state vector, the predictor's
history, the sub-step generator's main points and last command, the
plant's state, the previous sub-step's measured displacement (for the
effective velocity of Eq. 6.7) and, for the sub-step feedback schemes, the
sub-step history of their compensation (section 6.3.5).

Broken open at the force handed to the integrator (``open_loop=True``),
the same construction gives ``x[n+1] = A x[n] + B u[n]``, ``y[n] = C x[n]``
with ``u`` the force the integrator completes the step with and ``y`` the
force measured at the end of the step; the loop closes with ``u = y``.
"""

from __future__ import annotations

import numpy as np

from vlab.core.protocols import LinearModel

__all__ = ["loop_state_sizes", "main_step_map"]

#: Perturbation size of each basis vector (SI): far inside every interlock.
SCALE = 1e-6


def _parts(exe, st) -> list[tuple[str, object]]:
    """The stateful parts of the loop, ``(name, object with state_vector)``, in order."""
    parts = [("integrator", exe.integ), ("predictor", st.pred), ("generator", st.gen),
             ("plant", exe.plant)]
    for name, obj in parts:
        if not callable(getattr(obj, "state_vector", None)):
            raise NotImplementedError(f"the {name} {type(obj).__name__} has no state vector")
    return parts


def _fresh(exe):
    """A run state at ``t = 0`` with the estimate frozen (raises for an outer loop)."""
    st = exe._set_up(2)
    if st.outer is not None:
        raise NotImplementedError(
            f"compensation.estimator = {exe.comp.estimator!r}: the outer loop has no "
            "linear model yet")
    st.est_main = st.est_sub = False
    st.measured = False
    return st


def loop_state_sizes(exe) -> dict[str, int]:
    """Length of each part of the loop state (name -> entries)."""
    st = _fresh(exe)
    sizes = {name: obj.state_vector().size for name, obj in _parts(exe, st)}
    sizes["d_prev_sub"] = exe.model.n_interface
    if st.fb:
        sizes["sub_hist"] = st.sub_hist.size
    return sizes


def _load(exe, st, x: np.ndarray, sizes: dict[str, int]) -> None:
    chunks = np.split(x, np.cumsum(list(sizes.values()))[:-1])
    named = dict(zip(sizes, chunks, strict=True))
    for name, obj in _parts(exe, st):
        obj.set_state_vector(named[name])
    st.d_prev_sub = named["d_prev_sub"].copy()
    if st.fb:
        st.sub_hist = named["sub_hist"].reshape(st.sub_hist.shape).copy()
    st.y_last = exe.plant.measure()
    st.f_end = st.f_prev = st.y_last.force_N.copy()


def _read(exe, st) -> np.ndarray:
    parts = [obj.state_vector() for _, obj in _parts(exe, st)]
    parts.append(np.asarray(st.d_prev_sub, float))
    if st.fb:
        parts.append(st.sub_hist.ravel())
    return np.concatenate(parts)


def _one_step(exe, x: np.ndarray, u: np.ndarray | None,
              sizes: dict[str, int]) -> tuple[np.ndarray, np.ndarray]:
    """One main step from loop state ``x``: (next state, force measured at its end)."""
    st = _fresh(exe)
    _load(exe, st, x, sizes)
    exe._main_step_task(st, 0)
    for k in range(1, st.p + 1):
        exe._substep_task(st, 0, k)
    exe._end_main_step(st)
    y = st.f_end.copy()
    if u is not None:
        st.f_end = u
    exe._complete(st, 1)
    return _read(exe, st), y


class _Probe:
    """Stands in for the integrator: a given target, and the completion inputs recorded."""

    def __init__(self, integ, d_des: np.ndarray) -> None:
        self._integ, self._d_des, self.inputs = integ, d_des, None

    def __getattr__(self, name):
        return getattr(self._integ, name)

    def target(self, F_next: np.ndarray) -> np.ndarray:
        d = np.zeros(self._integ.model.n_dof)
        d[list(self._integ.model.interface_dofs)] = self._d_des
        return d

    def complete(self, f_if, d_eff, v_eff) -> None:
        self.inputs = np.concatenate([f_if, d_eff, v_eff])


def _integrator_part(integ, n_if: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x' = A x + B [f, d_eff, v_eff]`` and ``d_des = C x`` of the integrator alone."""
    iface = list(integ.model.interface_dofs)
    zero_F = np.zeros(integ.model.n_dof)
    integ.start(F0=zero_F, f0_if=np.zeros(n_if))
    N = integ.state_vector().size
    A, B, C = np.empty((N, N)), np.empty((N, 3 * n_if)), np.empty((n_if, N))
    for j in range(N + 3 * n_if):
        x, w = np.zeros(N), np.zeros(3 * n_if)
        (x if j < N else w)[j if j < N else j - N] = SCALE
        integ.set_state_vector(x)
        d_des = integ.target(zero_F)[iface]
        integ.complete(w[:n_if], w[n_if:2 * n_if], w[2 * n_if:])
        if j < N:
            A[:, j], C[:, j] = integ.state_vector() / SCALE, d_des / SCALE
        else:
            B[:, j - N] = integ.state_vector() / SCALE
    return A, B, C


def _rest_part(exe, sizes: dict[str, int]) -> tuple[np.ndarray, ...]:
    """The loop after the integrator: ``x' = A x + B d_des``, ``[f, d, v] = C x + D d_des``."""
    integ, n_if = exe.integ, exe.model.n_interface
    n_i = sizes["integrator"]
    N = sum(sizes.values()) - n_i
    A, B = np.empty((N, N)), np.empty((N, n_if))
    C, D = np.empty((3 * n_if, N)), np.empty((3 * n_if, n_if))
    try:
        for j in range(N + n_if):
            x, d_des = np.zeros(N), np.zeros(n_if)
            (x if j < N else d_des)[j if j < N else j - N] = SCALE
            exe.integ = probe = _Probe(integ, d_des)
            x1, _ = _one_step(exe, np.concatenate([np.zeros(n_i), x]), None, sizes)
            cols = (A, C) if j < N else (B, D)
            k = j if j < N else j - N
            cols[0][:, k], cols[1][:, k] = x1[n_i:] / SCALE, probe.inputs / SCALE
    finally:
        exe.integ = integ
    return A, B, C, D


def _factorised(exe, sizes: dict[str, int], open_loop: bool) -> LinearModel:
    """The map composed from the integrator and the rest of the loop (main-step schemes)."""
    n_if = exe.model.n_interface
    Ai, Bi, Ci = _integrator_part(exe.integ, n_if)
    Ar, Br, Cr, Dr = _rest_part(exe, sizes)
    f, dv = slice(0, n_if), slice(n_if, 3 * n_if)
    Bin = Bi[:, dv] if open_loop else Bi
    Cin, Din = (Cr[dv], Dr[dv]) if open_loop else (Cr, Dr)
    A = np.block([[Ai + Bin @ Din @ Ci, Bin @ Cin], [Br @ Ci, Ar]])
    dt = exe.clocks.main_step_s
    if not open_loop:
        return LinearModel(A, np.zeros((A.shape[0], 0)), np.zeros((0, A.shape[0])),
                           np.zeros((0, 0)), dt_s=dt)
    B = np.vstack([Bi[:, f], np.zeros((Ar.shape[0], n_if))])
    C = np.hstack([Dr[f] @ Ci, Cr[f]])
    return LinearModel(A, B, C, np.zeros((n_if, n_if)), dt_s=dt,
                       inputs=("force_in_N",) * n_if, outputs=("force_meas_N",) * n_if)


def main_step_map(exe, *, open_loop: bool = False,
                  brute_force: bool = False) -> tuple[LinearModel, dict[str, int]]:
    """The loop over one main step as a discrete linear model (dt = T).

    Parameters
    ----------
    exe : HybridExecutive
        Built on a linear plant with ``state_vector``/``set_state_vector``
        and a linear numerical model.  Its external force is replaced by
        zero for the construction and restored.
    open_loop : bool
        Break the loop at the force the integrator completes each step
        with: the model then has that force as input and the force measured
        at the end of the step as output (not for the sub-step feedback
        schemes, which use the force at every sub-step).
    brute_force : bool
        Step every basis vector of the whole loop state through the
        executive.  By default, for the main-step schemes, the integrator
        (no sub-steps) and the rest of the loop (driven by ``d_des``) are
        built apart and composed -- the same map, at a fraction of the
        cost; the sub-step feedback schemes always step the whole loop.

    Returns
    -------
    LinearModel, dict
        ``A`` (closed loop) or ``A, B, C`` (open loop, ``D = 0``), and the
        sizes of the state's parts (:func:`loop_state_sizes`).

    Raises
    ------
    NotImplementedError
        A part with no linear form (an outer loop, a plant without a state
        vector), or ``open_loop`` for a sub-step feedback scheme.
    """
    if open_loop and exe.integ.substep_feedback:
        raise NotImplementedError("open loop of a sub-step feedback scheme: the force enters "
                                  "every sub-step")
    n_if = exe.model.n_interface
    force, exe.external_force = exe.external_force, (lambda t: np.zeros(exe.model.n_dof))
    try:
        sizes = loop_state_sizes(exe)
        if not (brute_force or exe.integ.substep_feedback):
            return _factorised(exe, sizes, open_loop), sizes
        N = sum(sizes.values())
        zero_u = np.zeros(n_if) if open_loop else None
        A, C = np.empty((N, N)), np.empty((n_if, N))
        for j in range(N):
            e = np.zeros(N)
            e[j] = SCALE
            x1, y = _one_step(exe, e, zero_u, sizes)
            A[:, j], C[:, j] = x1 / SCALE, y / SCALE
        if not open_loop:
            return LinearModel(A, np.zeros((N, 0)), np.zeros((0, N)), np.zeros((0, 0)),
                               dt_s=exe.clocks.main_step_s), sizes
        B = np.empty((N, n_if))
        for j in range(n_if):
            u = np.zeros(n_if)
            u[j] = SCALE
            x1, _ = _one_step(exe, np.zeros(N), u, sizes)
            B[:, j] = x1 / SCALE
        return LinearModel(A, B, C, np.zeros((n_if, n_if)), dt_s=exe.clocks.main_step_s,
                           inputs=("force_in_N",) * n_if, outputs=("force_meas_N",) * n_if), sizes
    finally:
        exe.external_force = force
