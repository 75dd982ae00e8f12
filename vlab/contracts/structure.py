"""Contract checkers of the scenario-built parts: numerical models and excitations.

* :func:`check_numerical_model` -- an entry of the numerical-model registry
  (``numerical.model``) builds a :class:`~vlab.numerical.model.StructuralModel`
  whose mass matrix is symmetric positive definite and whose linear stiffness
  and damping are symmetric positive semi-definite (the conditions of the
  RTS integrators, chapter 6), with valid interface DOFs and names; building
  it twice gives identical matrices.
* :func:`check_excitation` -- an entry of the excitation registry
  (``excitation.kind``) gives a deterministic, finite waveform of the kind
  its parameters declare (``applies``): a support displacement ``t -> (d,
  v)`` whose velocity is the derivative of its displacement, or a ground
  acceleration ``t -> a``.

Both raise :class:`~vlab.contracts.ContractError` naming the entry and the
broken promise.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vlab.contracts import ContractError
from vlab.core.params import params_from

__all__ = ["check_excitation", "check_numerical_model"]


def _fail(label: str, promise: str) -> None:
    raise ContractError(f"{label}: {promise}")


def _symmetric(label: str, name: str, A: np.ndarray, *, definite: bool) -> None:
    if not np.allclose(A, A.T, rtol=1e-12, atol=1e-9 * max(1.0, float(np.abs(A).max()))):
        _fail(label, f"{name} is not symmetric")
    eig = np.linalg.eigvalsh(0.5 * (A + A.T))
    scale = max(1.0, float(np.abs(eig).max()))
    if (definite and eig.min() <= 0) or eig.min() < -1e-9 * scale:
        _fail(label, f"{name} is not positive {'definite' if definite else 'semi-definite'} "
                     f"(smallest eigenvalue {eig.min():.3g})")


def check_numerical_model(name: str, values: dict[str, Any] | None = None, *,
                          plant: str = "ideal", registry=None) -> dict[str, Any]:
    """Build numerical model ``name`` from ``values`` twice and check it.

    Parameters
    ----------
    name : str
        Entry of the numerical-model registry.
    values : dict, optional
        Its parameters (field -> value; required fields must be given).
    plant : str
        The ``plant`` the model is built for.
    registry : Registry, optional
        Where ``name`` is looked up (default
        :data:`vlab.numerical.builders.MODELS`; a test may pass a fake).

    Returns
    -------
    dict
        ``n_dof`` and ``n_interface`` of the model.
    """
    if registry is None:
        import vlab.numerical.buildings  # noqa: F401  (registers building-20storey)
        from vlab.numerical.builders import MODELS

        registry = MODELS
    entry = registry.entry(name)
    label = f"numerical model {name}"
    built = [entry.factory(params_from(entry.params, dict(values or {})), plant=plant)[0]
             for _ in range(2)]
    model = built[0]
    n = model.n_dof
    for attr in ("M", "C", "K_lin"):
        A = np.asarray(getattr(model, attr), float)
        if A.shape != (n, n) or not np.all(np.isfinite(A)):
            _fail(label, f"{attr} is not a finite {n} x {n} matrix")
        if not np.array_equal(A, getattr(built[1], attr)):
            _fail(label, f"{attr} differs between two builds from the same parameters")
        _symmetric(label, attr, A, definite=attr == "M")
    if len(model.dof_names) != n:
        _fail(label, f"{len(model.dof_names)} DOF names for {n} DOFs")
    if any(not 0 <= d < n for d in model.interface_dofs):
        _fail(label, f"interface DOFs {model.interface_dofs} outside 0..{n - 1}")
    return {"n_dof": n, "n_interface": len(model.interface_dofs)}


def check_excitation(name: str, values: dict[str, Any] | None = None, *,
                     length_s: float = 2.0, registry=None) -> str:
    """Build excitation ``name`` from ``values`` twice and check its waveform.

    Parameters
    ----------
    name : str
        Entry of the excitation registry.
    values : dict, optional
        Its parameters (field -> value; required fields must be given).
    length_s : float
        Waveform length (s) asked of the factory.
    registry : Registry, optional
        Where ``name`` is looked up (default :data:`vlab.hybrid.excitation.EXCITATIONS`).

    Returns
    -------
    str
        What it applies: ``"support"``, ``"ground"`` or ``"none"``.
    """
    if registry is None:
        from vlab.hybrid.excitation import EXCITATIONS

        registry = EXCITATIONS
    entry = registry.entry(name)
    label = f"excitation {name}"
    params = params_from(entry.params, dict(values or {}))
    waves = [entry.factory(params, length_s) for _ in range(2)]
    applies = entry.params.applies
    if applies == "none":
        if waves[0] is not None:
            _fail(label, "applies to nothing but returned a waveform")
        return applies
    times = np.linspace(0.0, length_s, 2001)
    h = 1e-6
    for t in times:
        a, b = waves[0](float(t)), waves[1](float(t))
        if applies == "ground":
            if not (np.isfinite(a) and a == b):
                _fail(label, f"ground acceleration at t = {t:g} s not finite or not repeatable")
            continue
        (d, v), (d2, v2) = a, b
        if d.shape != (1,) or v.shape != (1,) or not np.all(np.isfinite([d, v])):
            _fail(label, f"support motion at t = {t:g} s is not a finite (d, v) pair of length 1")
        if not (np.array_equal(d, d2) and np.array_equal(v, v2)):
            _fail(label, f"support motion at t = {t:g} s differs between two builds")
        if 2 * h < t < length_s - 2 * h:
            (d_hi, v_hi), (d_lo, v_lo) = waves[0](t + h), waves[0](t - h)
            slope = (d_hi[0] - d_lo[0]) / (2 * h)
            kink = abs(v_hi[0] - v_lo[0]) > 0.1 * max(abs(v_hi[0]), abs(v_lo[0]))
            if not kink and abs(slope - v[0]) > 1e-5 * (1 + abs(v[0])):
                _fail(label, f"velocity {v[0]:.6g} m/s at t = {t:g} s is not the derivative "
                             f"{slope:.6g} m/s of the displacement")
    return applies
