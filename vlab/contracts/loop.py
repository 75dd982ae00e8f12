"""Contract checkers of the hybrid loop's components (section 6.2 of the reference).

One checker per registry of the loop: integrators (chapter 6), predictors
and estimators (chapter 5), outer loops (section 5.2.4), sub-step generators
(section 6.2.4-6.2.5) and task-cost models (section 6.2.1).  Each builds the
entry (by name from its registry, or from a factory with the registry's
factory signature, so a fake can be checked too) on a small model or signal
and asserts what its protocol (:mod:`vlab.core.protocols`) promises:

* ``isinstance(obj, Protocol)``;
* every interface vector has ``n_if`` entries and is finite;
* determinism: two builds fed the same inputs give bit-identical outputs
  (integrators also: a repeated run from ``start()`` is identical, and
  ``state_vector`` / ``set_state_vector`` round-trip);
* the ``linear_model()`` slot exists; :class:`NotImplementedError` means
  "not yet" and is reported, not failed.  An integrator's linear model is
  checked against one step.

Each checker returns a small report (``{"linear_model": "yes" | "not yet"}``)
and raises :class:`~vlab.contracts.ContractError` naming the entry and the
broken promise.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from vlab.contracts import ContractError
from vlab.core.protocols import Estimator, Integrator, OuterLoop, Predictor, SubstepGenerator

__all__ = [
    "check_cost_model",
    "check_estimator",
    "check_generator",
    "check_integrator",
    "check_outer_loop",
    "check_predictor",
]

#: clocks of the checks: main step T and sub-step t (s), p = 5
MAIN_S, SUB_S = 5e-3, 1e-3
N_IF = 2


def _factory(registry_name: str, name_or_factory: str | Callable[..., Any]):
    """``(label, factory)``: the registry entry's factory, or the given callable."""
    if not isinstance(name_or_factory, str):
        return getattr(name_or_factory, "__name__", "fake"), name_or_factory
    from vlab.core.registry import REGISTRIES

    _load()
    return name_or_factory, REGISTRIES[registry_name].entry(name_or_factory).factory


def _load() -> None:
    """Import the modules that fill the loop's registries."""
    import vlab.compensation.registry  # noqa: F401
    import vlab.hybrid.generator  # noqa: F401
    import vlab.hybrid.taskcost  # noqa: F401
    import vlab.numerical.integrators  # noqa: F401


def _fail(label: str, promise: str) -> None:
    raise ContractError(f"{label}: {promise}")


def _vector(label: str, what: str, x: Any, n: int) -> np.ndarray:
    """``x`` as a finite 1-D float array of length ``n``, else ContractError."""
    arr = np.asarray(x)
    if arr.shape != (n,):
        _fail(label, f"{what} has shape {arr.shape}, expected ({n},)")
    if not np.all(np.isfinite(arr)):
        _fail(label, f"{what} is not finite: {arr}")
    return arr


def _same(label: str, what: str, a: list, b: list) -> None:
    if len(a) != len(b) or any(not np.array_equal(x, y) for x, y in zip(a, b, strict=False)):
        _fail(label, f"{what}: not bit-identical for the same inputs")


def _linear_slot(label: str, obj: Any) -> str:
    """``"yes"``, or ``"not yet"`` when ``linear_model()`` raises NotImplementedError."""
    if not callable(getattr(obj, "linear_model", None)):
        _fail(label, "has no linear_model() slot")
    try:
        obj.linear_model()
    except NotImplementedError:
        return "not yet"
    return "yes"


# ---------------------------------------------------------------- integrators
def _chain_model():
    """Linear 2-DOF chain (kg, N/m), interface at DOF 1, light Rayleigh damping."""
    from vlab.numerical.model import StructuralModel

    M = np.diag([2.0, 1.0])
    K = np.array([[3000.0, -1000.0], [-1000.0, 1000.0]])
    return StructuralModel(mass_kg=[2.0, 1.0], damping_N_s_m=0.5 * M + 1e-4 * K,
                           stiffness_N_m=K, interface_dofs=[1], name="contract-chain")


K_SPEC = 500.0  # N/m, spring specimen closing the interface of the chain


def _integrator_run(label: str, integ: Any, steps: int = 40) -> list[np.ndarray]:
    """``steps`` main steps on a spring specimen under a pulse; the displacement history."""
    model = integ.model
    n, iface = model.n_dof, list(model.interface_dofs)
    integ.start(F0=np.zeros(n), f0_if=np.zeros(len(iface)))
    out = []
    f_if, d_if = np.zeros(len(iface)), np.zeros(len(iface))
    for s in range(steps):
        F = np.array([0.0, 50.0 if s < 5 else 0.0])
        d_t = np.asarray(integ.target(F))
        if d_t.shape != (n,):
            _fail(label, f"target() has shape {d_t.shape}, expected ({n},)")
        d_prev, d_if = d_if, d_t[iface]
        f_if = -K_SPEC * d_if
        if integ.substep_feedback:
            for k in range(1, integ.p + 1):
                d_k = np.asarray(integ.substep_target(k, f_if))
                _vector(label, f"substep_target({k})", d_k, n)
                d_prev, d_if = d_if, d_k[iface]
                f_if = -K_SPEC * d_if
        integ.complete(f_if, d_if, (d_if - d_prev) / SUB_S)
        out.append(_vector(label, "d after complete()", integ.d, n).copy())
    return out


def check_integrator(name: str | Callable[..., Any]) -> dict[str, str]:
    """Check an integrator (registry ``integrator``) on a 2-DOF chain with a spring specimen.

    The factory is called as ``factory(model, T, substeps=, physical_stiffness_N_m=,
    physical_damping_N_s_m=)``.
    """
    label, factory = _factory("integrator", name)

    def build():
        return factory(_chain_model(), MAIN_S, substeps=5,
                       physical_stiffness_N_m=np.array([[K_SPEC]]), physical_damping_N_s_m=None)

    integ = build()
    if not isinstance(integ, Integrator):
        _fail(label, "does not satisfy the Integrator protocol")
    first = _integrator_run(label, integ)
    _same(label, "a repeated run from start()", first, _integrator_run(label, integ))
    _same(label, "a second build", first, _integrator_run(label, build()))
    # state round trip: the continuation from a restored state is the same
    _integrator_run(label, integ, steps=10)
    x = np.array(integ.state_vector(), float)
    integ.set_state_vector(x.copy())
    if not np.array_equal(np.asarray(integ.state_vector()), x):
        _fail(label, "set_state_vector(state_vector()) changes the state")
    report = {"linear_model": _linear_slot(label, integ)}
    if report["linear_model"] == "yes":
        _check_integrator_linear_model(label, build())
    return report


def _check_integrator_linear_model(label: str, integ: Any) -> None:
    """``A x`` equals one free step (no force, no specimen) from the state ``x``."""
    lm = integ.linear_model()
    A = np.asarray(lm.A)
    rng = np.random.default_rng(7)
    x0 = rng.standard_normal(A.shape[0]) * 1e-3
    integ.start()
    integ.set_state_vector(x0.copy())
    n_if = integ.model.n_interface
    integ.target(np.zeros(integ.model.n_dof))
    if integ.substep_feedback:
        for k in range(1, integ.p + 1):
            integ.substep_target(k, np.zeros(n_if))
    integ.complete(np.zeros(n_if))
    x1 = np.asarray(integ.state_vector())
    if not np.allclose(A @ x0, x1, rtol=1e-9, atol=1e-15):
        _fail(label, "linear_model().A does not reproduce one main step")


# ----------------------------------------------------------------- predictors
def _signal(k: int, n: int = N_IF) -> np.ndarray:
    """Desired displacement (m) at main point ``k``: two sines, 1 Hz and 1.5 Hz, 5 mm."""
    t = k * MAIN_S
    return 5e-3 * np.sin(2 * np.pi * np.array([1.0, 1.5])[:n] * t)


def _predictor_run(label: str, pred: Any) -> list[np.ndarray]:
    delay, amp = np.full(N_IF, 8e-3), np.full(N_IF, 0.95)
    out = []
    for k in range(1, 60):
        c = _vector(label, "command()", pred.command(_signal(k), delay, amp), N_IF)
        out.append(c.copy())
        for j in range(1, 6):
            d_sub = _signal(k - 1) + (_signal(k) - _signal(k - 1)) * j / 5
            out.append(_vector(label, "substep()", pred.substep(d_sub, delay, amp), N_IF).copy())
    return out


def check_predictor(name: str | Callable[..., Any]) -> dict[str, str]:
    """Check a predictor (registry ``predictor``) on two sines; factory ``(T, n, d0, table, t)``."""
    label, factory = _factory("predictor", name)

    def build():
        return factory(MAIN_S, N_IF, np.zeros(N_IF), {}, SUB_S)

    pred = build()
    if not isinstance(pred, Predictor):
        _fail(label, "does not satisfy the Predictor protocol")
    _same(label, "a second build", _predictor_run(label, pred), _predictor_run(label, build()))
    _predictor_linear(label, build)
    return {"linear_model": _linear_slot(label, pred)}


def _predictor_linear(label: str, build: Callable[[], Any]) -> None:
    """The frozen-estimate linear model (when there is one) reproduces ``command()``."""
    delay, amp = np.full(N_IF, 8e-3), np.full(N_IF, 0.95)
    pred = build()
    try:
        lm = pred.linear_model(delay_s=delay, amplitude_factor=amp)
    except NotImplementedError:
        return
    x = np.zeros(lm.A.shape[0])
    for k in range(1, 30):
        u = _signal(k)
        want = pred.command(u, delay, amp)
        got = lm.C @ x + lm.D @ u
        x = lm.A @ x + lm.B @ u
        if not np.allclose(got, want, rtol=1e-9, atol=1e-15):
            _fail(label, f"linear_model() differs from command() at main step {k}")


# ----------------------------------------------------------------- estimators
def _estimator_run(label: str, est: Any) -> list[np.ndarray]:
    """Feed a delayed (4 sub-steps), 0.9-scaled response; the estimates after each update."""
    out = []
    for k in range(1, 400):
        t = k * SUB_S
        d_des = 5e-3 * np.sin(2 * np.pi * 2.0 * np.array([t, t]))
        d_act = 0.9 * 5e-3 * np.sin(2 * np.pi * 2.0 * np.array([t, t]) - 2 * np.pi * 2.0 * 4e-3)
        if est.rate == "main" and k % 5 == 0:
            d_next = 5e-3 * np.sin(2 * np.pi * 2.0 * np.array([t, t]) + 2 * np.pi * 2.0 * MAIN_S)
            delay, amp = est.update(t, d_des, d_act, d_next)
        elif est.rate == "sub":
            delay, amp = est.update(t, d_des, d_act)
        else:
            continue
        delay = _vector(label, "delay estimate", np.broadcast_to(delay, (N_IF,)), N_IF)
        amp = _vector(label, "amplitude estimate", np.broadcast_to(amp, (N_IF,)), N_IF)
        if np.any(delay < 0) or np.any(amp <= 0):
            _fail(label, f"estimates out of range: delay {delay} s, amplitude {amp}")
        out += [delay.copy(), amp.copy()]
    return out


def check_estimator(name: str | Callable[..., Any]) -> dict[str, str]:
    """Check an estimator (registry ``estimator``); factory ``(table, n, T, d0, record)``."""
    label, factory = _factory("estimator", name)
    record = {"time_s": np.linspace(0.0, 2.0, 201), "delay_s": np.full(201, 5e-3),
              "amplitude_factor": np.full(201, 0.95)}

    def build():
        return factory({}, N_IF, MAIN_S, np.zeros(N_IF), record)

    est = build()
    if not isinstance(est, Estimator):
        _fail(label, "does not satisfy the Estimator protocol")
    if est.rate not in ("main", "sub"):
        _fail(label, f"rate {est.rate!r} is neither 'main' nor 'sub'")
    _vector(label, "initial delay_s", np.broadcast_to(est.delay_s, (N_IF,)), N_IF)
    _vector(label, "initial amplitude_factor", np.broadcast_to(est.amplitude_factor, (N_IF,)),
            N_IF)
    _same(label, "a second build", _estimator_run(label, est), _estimator_run(label, build()))
    return {"linear_model": _linear_slot(label, est)}


# ---------------------------------------------------------------- outer loops
def _outer_run(label: str, ctrl: Any) -> list[np.ndarray]:
    """Close the loop on a first-order lag (5 ms) for 0.5 s of a 2 Hz demand."""
    y = np.zeros(N_IF)
    e = np.exp(-SUB_S / 5e-3)
    out = []
    for k in range(1, 500):
        t = k * SUB_S
        demand = 5e-3 * np.sin(2 * np.pi * 2.0 * np.array([t, 1.5 * t]))
        u = _vector(label, "modify()", ctrl.modify(t, demand, y), N_IF)
        y = e * y + (1 - e) * u
        out.append(u.copy())
        for g_name, g in ctrl.gains().items():
            out.append(_vector(label, f"gains()[{g_name!r}]", g, N_IF).copy())
    _vector(label, "delay_s", ctrl.delay_s, N_IF)
    _vector(label, "amplitude_factor", ctrl.amplitude_factor, N_IF)
    return out


def check_outer_loop(name: str | Callable[..., Any]) -> dict[str, str]:
    """Check an outer loop (registry ``outer loop``); factory ``(table, n, T, d0)``."""
    label, factory = _factory("outer loop", name)

    def build():
        return factory({}, N_IF, MAIN_S, np.zeros(N_IF))

    ctrl = build()
    if not isinstance(ctrl, OuterLoop):
        _fail(label, "does not satisfy the OuterLoop protocol")
    _same(label, "a second build", _outer_run(label, ctrl), _outer_run(label, build()))
    return {"linear_model": _linear_slot(label, ctrl)}


# ----------------------------------------------------------------- generators
def _generator_run(label: str, gen: Any, late: int) -> list[np.ndarray]:
    """Main-point commands pushed ``late`` sub-steps into each main step; every output."""
    p = round(MAIN_S / SUB_S)
    out = []
    for n in range(40):
        t_next = (n + 1) * MAIN_S
        for k in range(1, p + 1):
            if k == late + 1:
                gen.push(t_next, _signal(n + 1))
            c = _vector(label, f"next() (late {late})", gen.next(n * MAIN_S + k * SUB_S), N_IF)
            out.append(c.copy())
        if late == 0 and not np.allclose(out[-1], _signal(n + 1), rtol=0, atol=1e-12):
            _fail(label, "does not reach the main-step command at the main point when in time")
    return out


def check_generator(name: str | Callable[..., Any]) -> dict[str, str]:
    """Check a sub-step generator (registry ``generator``); factory ``(T, t, d0)``."""
    label, factory = _factory("generator", name)

    def build():
        return factory(MAIN_S, SUB_S, np.zeros(N_IF))

    gen = build()
    if not isinstance(gen, SubstepGenerator):
        _fail(label, "does not satisfy the SubstepGenerator protocol")
    for late in (0, 2):
        _same(label, "a second build", _generator_run(label, build(), late),
              _generator_run(label, build(), late))
    return {"linear_model": "not in protocol"}


# ---------------------------------------------------------------- cost models
def check_cost_model(name: str | Callable[..., Any]) -> dict[str, str]:
    """Check a task-cost model (registry ``cost model``); factory ``(scale=, sub_step_s=,
    main_step_s=)``: latency a whole number in ``[0, p)`` or an overrun, turnaround finite."""
    label, factory = _factory("cost model", name)
    p = round(MAIN_S / SUB_S)

    def timings():
        cost = factory(scale=1.0, sub_step_s=SUB_S, main_step_s=MAIN_S)
        out = []
        for w in (0.0, 2e-4, 1e-3):
            tm = cost.timing("newmark-explicit", 10, w, 1e-5)
            if tm.overrun is None:
                if not (isinstance(tm.latency_substeps, int) and 0 <= tm.latency_substeps < p):
                    _fail(label, f"latency {tm.latency_substeps!r} not a whole number in [0, {p})")
                if not (np.isfinite(tm.turnaround_s) and tm.turnaround_s >= 0):
                    _fail(label, f"turnaround {tm.turnaround_s!r} s not finite and >= 0")
            elif not isinstance(tm.overrun, str):
                _fail(label, "overrun must be None or a sentence")
            out.append(np.array([tm.latency_substeps, tm.turnaround_s]))
        return out

    _same(label, "a second build", timings(), timings())
    return {"linear_model": "not in protocol"}
