"""Contract checker of the discrepancy twins (:class:`vlab.core.protocols.Twin`).

:func:`check_twin` asserts what the workflow (docs/discrepancy.md) relies on
from every twin it drives: the protocol's members; immutability (a frozen
dataclass, :meth:`with_effect` returns a new twin and leaves the original
unchanged); a deterministic, side-effect free replay (two replays of one
record are bit-identical, and neither the twin nor the record changes);
channels that cover the compared outputs of the record, one finite value per
sample; and a non-empty vocabulary whose every entry the twin accepts (adds
and replays).
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np

from vlab.contracts import ContractError
from vlab.core.protocols import Twin

__all__ = ["check_twin"]


def _fail(name: str, promise: str) -> None:
    raise ContractError(f"twin {name}: {promise}")


def _snapshot(measured) -> dict:
    return {c: np.array(v, copy=True) for c, v in measured.channels.items()}


def _check_channels(name: str, label: str, sim, twin, measured) -> None:
    """``sim`` holds every compared channel of the record, ``measured.n`` finite values each."""
    if not isinstance(sim, dict):
        _fail(name, f"{label} returns {type(sim).__name__}, not a dict of channels")
    for c in twin.compared:
        if c not in measured.channels:
            _fail(name, f"compares {c}, which the record does not have")
        if c not in sim:
            _fail(name, f"{label} lacks the compared channel {c}")
        y = np.asarray(sim[c])
        if y.shape != (measured.n,):
            _fail(name, f"{label} gives {c} with shape {y.shape}, the record has {measured.n}")
        if not np.all(np.isfinite(y)):
            _fail(name, f"{label} gives non-finite values of {c}")


def _identical(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        np.asarray(a[c]).dtype == np.asarray(b[c]).dtype
        and np.asarray(a[c]).tobytes() == np.asarray(b[c]).tobytes() for c in a)


def check_twin(twin, measured, *, timestep_s: float = 1e-4, name: str | None = None) -> None:
    """Assert that ``twin`` honours the :class:`~vlab.core.protocols.Twin` protocol on ``measured``.

    Parameters
    ----------
    twin : Twin
        A twin (nominal or with effects).
    measured : Measured
        A record the twin can replay (short: the check replays it
        ``2 + len(vocabulary)`` times).
    timestep_s : float
        Physics step of the replays, s.
    name : str, optional
        Name in the messages (default the class name).

    Raises
    ------
    ContractError
        Naming the twin and the broken promise.
    """
    name = name or type(twin).__name__
    if not isinstance(twin, Twin):
        missing = [m for m in ("effects", "compared", "from_scenario", "with_effect", "replay",
                               "apply_sensors", "vocabulary", "example_effect")
                   if not hasattr(twin, m)]
        _fail(name, f"does not satisfy the Twin protocol (missing {missing})")
    if not (dataclasses.is_dataclass(twin) and twin.__dataclass_params__.frozen):
        _fail(name, "is not a frozen dataclass (twins are immutable)")
    before, record = copy.deepcopy(twin), _snapshot(measured)
    first = twin.replay(measured, timestep_s=timestep_s)
    second = twin.replay(measured, timestep_s=timestep_s)
    _check_channels(name, "replay", first, twin, measured)
    if not _identical(first, second):
        _fail(name, "two replays of one record differ (replay must be deterministic)")
    if twin != before:
        _fail(name, "replay changed the twin (replay must be side-effect free)")
    if not _identical(record, _snapshot(measured)):
        _fail(name, "replay changed the record (replay must be side-effect free)")
    vocabulary = list(twin.vocabulary())
    if not vocabulary or len(set(vocabulary)) != len(vocabulary):
        _fail(name, f"vocabulary {vocabulary} is empty or repeats a name")
    for effect_name in vocabulary:
        effect = twin.example_effect(effect_name)
        trial = twin.with_effect(effect)
        if twin != before or len(twin.effects) != len(before.effects):
            _fail(name, f"with_effect({effect_name}) changed the original twin")
        if trial is twin or effect not in trial.effects:
            _fail(name, f"with_effect({effect_name}) does not return a new twin holding it")
        _check_channels(name, f"replay with {effect_name}",
                        trial.replay(measured, timestep_s=timestep_s), trial, measured)
