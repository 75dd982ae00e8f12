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

__all__ = ["ContractError"]


class ContractError(AssertionError):
    """A component breaks its protocol (the message names the component and the promise)."""
