"""Contract checkers of the physical side: plants and rigs honour their protocols.

:func:`check_plant` takes one :class:`~vlab.core.protocols.Plant` (the
transfer system + physical substructure of section 6.2 of the reference)
and :func:`check_rig` one :class:`~vlab.core.protocols.Rig` (a MuJoCo rig
model, sections 3.2-3.3 and chapter 7), and assert what the protocol
promises: ``reset`` really resets (a second run is bit-identical, noise
generators rewound too), ``measure``/``read`` have no side effects, the
shapes are one entry per interface DOF and finite, time advances by
exactly one step.  A broken promise raises
:class:`~vlab.contracts.ContractError` naming the component and the promise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from vlab.contracts import ContractError
from vlab.core.protocols import ActuatorHandle, BatchedPlant, LinearModel, Plant, Rig

__all__ = ["check_plant", "check_rig"]

_FIELDS = ("disp_m", "vel_m_s", "acc_m_s2", "force_N")
#: relative tolerance of "time advanced by exactly one step" (round-off of summed steps)
_TIME_RTOL = 1e-9


def _fail(who: str, promise: str) -> ContractError:
    return ContractError(f"{who}: {promise}")


def _commands(n_if: int, n: int, amplitude_m: float) -> np.ndarray:
    """A fixed command sequence (m): one smooth half-sine per DOF, scaled per DOF."""
    k = np.arange(1, n + 1)[:, None]
    return amplitude_m * np.sin(np.pi * k / n) * (1.0 + 0.3 * np.arange(n_if))[None, :]


def _state(m) -> np.ndarray:
    """A measurement as one row: time then the four interface fields."""
    return np.concatenate([[m.time_s], *(np.asarray(getattr(m, f), float) for f in _FIELDS)])


def _run(plant, cmds: np.ndarray, extra_measures: int = 0) -> np.ndarray:
    """``reset``, then command/advance/measure per row of ``cmds``; the measurements (rows)."""
    plant.reset(np.zeros(cmds.shape[1]))
    rows = [_state(plant.measure())]
    for c in cmds:
        plant.command(c)
        plant.advance()
        for _ in range(extra_measures):
            plant.measure()
        rows.append(_state(plant.measure()))
    return np.array(rows)


def _plant_shapes(who: str, plant, n_if: int, sub_step_s: float) -> None:
    """One sub-step: fields of ``n_if`` finite entries, time advanced by exactly ``sub_step_s``."""
    m0 = plant.measure()
    plant.command(np.zeros(n_if))
    plant.advance()
    m1 = plant.measure()
    for f in _FIELDS:
        v = np.asarray(getattr(m1, f))
        if v.shape != (n_if,):
            raise _fail(who, f"measure().{f} has shape {v.shape}, expected ({n_if},)")
        if not np.all(np.isfinite(v)):
            raise _fail(who, f"measure().{f} is not finite: {v}")
    dt = m1.time_s - m0.time_s
    if not math.isclose(dt, sub_step_s, rel_tol=_TIME_RTOL, abs_tol=1e-15):
        raise _fail(who, f"advance() moved time by {dt!r} s, not one sub-step {sub_step_s!r} s")


def _plant_side_effects(who: str, plant, n_if: int) -> None:
    """``measure`` twice: equal, time not advanced; ``controller_gains`` per actuator."""
    a, b = _state(plant.measure()), _state(plant.measure())
    if not np.array_equal(a, b):
        raise _fail(who, "two measure() calls differ (measure has side effects)")
    gains = plant.controller_gains()
    if not isinstance(gains, Mapping):
        raise _fail(who, f"controller_gains() returned {type(gains).__name__}, not a mapping")
    for key, g in gains.items():
        if np.shape(g) != (n_if,):
            raise _fail(who, f"controller_gains()[{key!r}] has shape {np.shape(g)}, "
                        f"expected one per interface actuator ({n_if},)")


def _linear_model(who: str, component) -> str:
    """``"ok"`` for a :class:`LinearModel`, ``"not yet"`` for NotImplementedError."""
    try:
        lm = component.linear_model()
    except NotImplementedError:
        return "not yet"
    if not isinstance(lm, LinearModel):
        raise _fail(who, f"linear_model() returned {type(lm).__name__}, not a LinearModel")
    return "ok"


def check_plant(plant, *, n_interface: int | None = None, sub_step_s: float | None = None,
                n_substeps: int = 20, amplitude_m: float = 5e-4) -> dict[str, str]:
    """Assert the :class:`~vlab.core.protocols.Plant` contract on ``plant``.

    Runs a fixed command sequence of ``n_substeps`` sub-steps (a half-sine
    of ``amplitude_m``), ``reset``, runs it again: the measurements must be
    bit-identical (the noise generators rewound too).  A third run calls
    ``measure`` three times per sub-step: it must not differ either
    (``measure`` is side-effect free, the next advance unaffected).

    Parameters
    ----------
    plant : Plant
        A plant as built by its factory (its ``reset`` is called).
    n_interface : int, optional
        Interface DOFs (default: ``plant.n_interface`` or ``len(plant.interface)``).
    sub_step_s : float, optional
        Sub-step (s) (default: ``plant.sub_step_s`` or ``plant.t``).
    n_substeps : int
        Length of the command sequence.
    amplitude_m : float
        Command amplitude (m).

    Returns
    -------
    dict
        ``{"linear_model": "ok" | "not yet"}``.

    Raises
    ------
    ContractError
        A broken promise, named.
    """
    who = type(plant).__name__
    if not isinstance(plant, Plant):
        raise _fail(who, "does not satisfy the Plant protocol")
    if n_interface is None:
        n_interface = getattr(plant, "n_interface", None) or len(plant.interface)
    if sub_step_s is None:
        sub_step_s = getattr(plant, "sub_step_s", None) or plant.t
    cmds = _commands(n_interface, n_substeps, amplitude_m)
    first = _run(plant, cmds)
    second = _run(plant, cmds)
    if not np.array_equal(first, second):
        k = int(np.argmax(np.any(first != second, axis=1)))
        raise _fail(who, f"a second run after reset() differs from the first at sub-step {k} "
                    "(reset does not restore every state, e.g. a noise generator)")
    third = _run(plant, cmds, extra_measures=2)
    if not np.array_equal(first, third):
        raise _fail(who, "calling measure() more often changes the run (measure has side effects)")
    _plant_batched(who, plant, cmds, first)
    _plant_side_effects(who, plant, n_interface)
    _plant_shapes(who, plant, n_interface, sub_step_s)
    return {"linear_model": _linear_model(who, plant)}


def _plant_batched(who: str, plant, cmds: np.ndarray, single: np.ndarray) -> None:
    """``advance_many`` (a :class:`BatchedPlant`): the single calls' measurements, bit for bit."""
    if not callable(getattr(type(plant), "advance_many", None)):
        return
    if not isinstance(plant, BatchedPlant):
        raise _fail(who, "has advance_many but does not satisfy the BatchedPlant protocol")
    plant.reset(np.zeros(cmds.shape[1]))
    out = np.full((len(cmds), cmds.shape[1], 4), np.nan)
    half = len(cmds) // 2
    done = [plant.advance_many(cmds[:half], out[:half]),
            plant.advance_many(cmds[half:], out[half:])]
    if [d[0] for d in done] != [half, len(cmds) - half] or any(d[1] for d in done):
        raise _fail(who, f"advance_many() completed {[d[0] for d in done]} rows of "
                    f"{[half, len(cmds) - half]} without a trip")
    fields = np.concatenate([out[:, :, i] for i in range(4)], axis=1)
    if not np.array_equal(fields, single[1:, 1:]):
        k = int(np.argmax(np.any(fields != single[1:, 1:], axis=1)))
        raise _fail(who, f"advance_many() differs from command/advance/measure at sub-step {k}")


# --------------------------------------------------------------------------- rigs
def _snapshot(rig) -> tuple[np.ndarray, ...]:
    d = rig.data
    return d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.ctrl.copy(), np.array([d.time])


def _equal_readouts(a: Mapping[str, float], b: Mapping[str, float]) -> bool:
    return a.keys() == b.keys() and all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k])
                                        for k in a)


def _check_handle(who: str, rig, name: str) -> None:
    """Valid MuJoCo addresses and weight shapes of ``actuator_handle(name)``."""
    m = rig.model
    h = rig.actuator_handle(name)
    if not isinstance(h, ActuatorHandle):
        raise _fail(who, f"actuator_handle({name!r}) returned {type(h).__name__}")
    for field, hi in (("qpos", m.nq), ("dof", m.nv), ("ctrl", m.nu)):
        v = getattr(h, field)
        if not (isinstance(v, (int, np.integer)) and 0 <= v < hi):
            raise _fail(who, f"actuator_handle({name!r}).{field} = {v!r} not in [0, {hi})")
    if m.jnt_qposadr[m.dof_jntid[h.dof]] != h.qpos:
        raise _fail(who, f"actuator_handle({name!r}): qpos and dof are not one joint")
    for field, n in (("wq", m.nq), ("wv", m.nv)):
        w = np.asarray(getattr(h, field))
        if w.shape != (n,) or not np.all(np.isfinite(w)):
            raise _fail(who, f"actuator_handle({name!r}).{field} has shape {w.shape}, "
                        f"expected finite ({n},)")
    if h.load_cell is not None and not math.isfinite(h.load_cell(rig.data)):
        raise _fail(who, f"actuator_handle({name!r}).load_cell(data) is not finite")


def _check_side_effects(who: str, rig, names: Sequence[str]) -> dict[str, float]:
    """``measure``, ``read`` and ``actuator_handle`` leave the state alone; the readouts."""
    before = _snapshot(rig)
    r1 = rig.measure()
    r2 = rig.measure()
    if not _equal_readouts(r1, r2):
        raise _fail(who, "two measure() calls differ")
    for k, v in r1.items():
        if not (rig.read(k) == v or (v != v and rig.read(k) != rig.read(k))):
            raise _fail(who, f"read({k!r}) differs from measure()[{k!r}]")
    for n in names:
        _check_handle(who, rig, n)
    if not all(np.array_equal(a, b) for a, b in zip(before, _snapshot(rig), strict=True)):
        raise _fail(who, "measure(), read() or actuator_handle() changed the state")
    return r1


def check_rig(rig, *, n_steps: int = 20, disp_m: float = 1e-3, vel_m_s: float = 0.02,
              acc_m_s2: float = 1.0, tolerance_m: float = 1e-6) -> None:
    """Assert the :class:`~vlab.core.protocols.Rig` contract on a freshly built ``rig``.

    Readouts and handles without side effects; ``prescribe(a, x0, v0, a0)``
    then ``step(n)`` moves interface point ``a`` (readout ``a.disp_m``) to
    ``x0 + v0 T + a0 T^2 / 2`` (``T = n dt``) within ``tolerance_m``, time
    advanced by ``T``; ``reset`` restores the initial readouts bit-identically.

    Raises
    ------
    ContractError
        A broken promise, named.
    """
    who = f"{type(rig).__name__}({getattr(getattr(rig, 'config', None), 'name', '')})"
    if not isinstance(rig, Rig):
        raise _fail(who, "does not satisfy the Rig protocol")
    names = tuple(rig.interface_names)
    initial = _check_side_effects(who, rig, names)  # of the fresh rig
    t0, dt = rig.time_s, rig.timestep_s
    for a in names:
        rig.prescribe(a, disp_m, vel_m_s, acc_m_s2)
    rig.step(n_steps)
    T = rig.time_s - t0
    if not math.isclose(T, n_steps * dt, rel_tol=_TIME_RTOL):
        raise _fail(who, f"step({n_steps}) advanced time by {T!r} s, not {n_steps * dt!r} s")
    want = disp_m + vel_m_s * T + 0.5 * acc_m_s2 * T * T
    for a in names:
        got = rig.read(f"{a}.disp_m")
        if not abs(got - want) <= tolerance_m:
            raise _fail(who, f"prescribe then step: {a}.disp_m = {got!r} m, "
                        f"prescribed {want!r} m (tolerance {tolerance_m:g} m)")
    _check_side_effects(who, rig, names)
    rig.reset()
    if not _equal_readouts(rig.measure(), initial) or rig.time_s != t0:
        raise _fail(who, "reset() does not restore the initial readouts bit-identically")
