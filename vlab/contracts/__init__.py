"""Contract checkers: every registered component honours its protocol.

In the spirit of Gymnasium's ``check_env``: each ``check_*`` function builds
or takes one component and asserts what its protocol
(:mod:`vlab.core.protocols`) promises -- ``reset`` really resets (a second
run is bit-identical), ``measure`` has no side effects, shapes and units are
right, bad parameters raise typed errors.  The tests run them over every
entry of every registry (:data:`vlab.core.registry.REGISTRIES`).

A failed check raises :class:`ContractError` naming the component and the
broken promise.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

__all__ = ["CHECKERS", "ContractError", "checker"]


class ContractError(AssertionError):
    """A component breaks its protocol (the message names the component and the promise)."""


#: registry role -> ``module:function`` of its checker (every registry has one; a test
#: keeps this complete, and each checker's test runs it over every entry of its registry)
CHECKERS: dict[str, str] = {
    "integrator": "vlab.contracts.loop:check_integrator",
    "predictor": "vlab.contracts.loop:check_predictor",
    "estimator": "vlab.contracts.loop:check_estimator",
    "outer loop": "vlab.contracts.loop:check_outer_loop",
    "generator": "vlab.contracts.loop:check_generator",
    "cost model": "vlab.contracts.loop:check_cost_model",
    "plant": "vlab.contracts.physical:check_plant",
    "rig": "vlab.contracts.physical:check_rig",
    "twin": "vlab.contracts.twins:check_twin",
    "numerical model": "vlab.contracts.structure:check_numerical_model",
    "excitation": "vlab.contracts.structure:check_excitation",
}


def checker(role: str) -> Callable[..., object]:
    """The checker of the registry of ``role`` (a key of :data:`CHECKERS`)."""
    module, name = CHECKERS[role].split(":")
    return getattr(importlib.import_module(module), name)
