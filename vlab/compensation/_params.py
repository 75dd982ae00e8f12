"""Validation of compensation parameters (private helpers).

Every bad value raises :class:`~vlab.core.errors.ScenarioError` with the key
``compensation.<param>`` so the CLI can name the offending scenario key.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.core.params import param_info

__all__ = [
    "ALGORITHM_KEYS",  # noqa: F822 - module __getattr__
    "GENERAL_KEYS",  # noqa: F822
    "LIMIT_KEYS",  # noqa: F822
    "check_known",
    "check_table",
    "flag",
    "integer",
    "key",
    "number",
    "per_actuator",
    "read",
]

@functools.cache
def _derived() -> tuple[dict[str, frozenset[str]], frozenset[str], frozenset[str]]:
    """``(ALGORITHM_KEYS, LIMIT_KEYS, GENERAL_KEYS)`` from the registries' parameter dataclasses."""
    from vlab.compensation.predictors import PREDICTORS
    from vlab.compensation.registry import ESTIMATORS, OUTER_LOOPS
    from vlab.compensation.settings import InitialParams, LimitParams

    initial = frozenset(f.name for f in dataclasses.fields(InitialParams))
    shared = frozenset(f.name for f in dataclasses.fields(LimitParams))
    algorithm: dict[str, frozenset[str]] = {}
    for registry in (PREDICTORS, ESTIMATORS, OUTER_LOOPS):
        for name, entry in registry.items():
            own = frozenset(p.name for p in entry.parameters()) - shared
            if own:
                algorithm[name] = own
    selectors = frozenset(r.key.removeprefix("compensation.") for r in (PREDICTORS, ESTIMATORS))
    return algorithm, shared - initial, selectors | initial


def __getattr__(name: str):
    """``ALGORITHM_KEYS`` (parameters of each predictor / estimator / outer loop),
    ``LIMIT_KEYS`` (limits every adaptive estimator applies) and ``GENERAL_KEYS``
    (keys shared by every algorithm): derived from the registries on first use."""
    names = ("ALGORITHM_KEYS", "LIMIT_KEYS", "GENERAL_KEYS")
    if name in names:
        return _derived()[names.index(name)]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def read(params: Mapping[str, object], cls: type) -> Any:
    """The parameters dataclass ``cls`` filled from the ``[compensation]`` table.

    Absent keys take the field's default; numbers are checked against the
    field's bounds (:func:`number`, :func:`integer` for ``int`` fields and
    those in ``cls.WHOLE``); fields in ``cls.PER_ACTUATOR`` and names are
    passed through for the builder to check (:func:`per_actuator`).

    Raises
    ------
    ScenarioError
        ``compensation.<field>`` for a bad value.
    """
    whole = getattr(cls, "WHOLE", frozenset())
    raw = getattr(cls, "PER_ACTUATOR", frozenset())
    values: dict[str, object] = {}
    for info in param_info(cls):
        name = info.name
        if name not in params:
            continue
        if name in raw or info.types == (str,):
            values[name] = params[name]
        elif info.types == (int,) or name in whole:
            values[name] = integer(params, name, info.default, lo=int(info.lo), hi=int(info.hi))
        else:
            values[name] = number(params, name, info.default, lo=info.lo, hi=info.hi,
                                  lo_open=info.lo_open)
    return cls(**values)


def key(name: str) -> str:
    """Scenario key of a compensation parameter."""
    return f"compensation.{name}"


def check_known(params: Mapping[str, object], known: Iterable[str], what: str) -> None:
    """Reject parameters that ``what`` (e.g. ``"predictor 'lsq'"``) does not take."""
    known = sorted(known)
    for name, value in params.items():
        if name not in known:
            raise ScenarioError(
                key(name), value, f"not a parameter of the {what}; known: {known or 'none'}"
            )


def check_table(params: Mapping[str, object]) -> None:
    """Reject keys that no compensation algorithm knows (typos in a scenario).

    Keys of algorithms other than the selected ones are tolerated so that a
    scenario can carry settings for several schemes.
    """
    algorithm, limit_keys, general = _derived()
    known = set(general) | set(limit_keys)
    for names in algorithm.values():
        known |= names
    check_known(params, known, "compensation table")


def number(
    params: Mapping[str, object],
    name: str,
    default: float,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
) -> float:
    """A finite real parameter within ``[lo, hi]`` (``(lo, hi]`` when ``lo_open``)."""
    value = params.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ScenarioError(key(name), value, "must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise ScenarioError(key(name), value, "must be finite")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise ScenarioError(key(name), value, f"must be {'>' if lo_open else '>='} {lo:g}")
    if hi is not None and value > hi:
        raise ScenarioError(key(name), value, f"must be <= {hi:g}")
    return value


def integer(params: Mapping[str, object], name: str, default: int, *, lo: int, hi: int) -> int:
    """An integer parameter within ``[lo, hi]``."""
    value = params.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ScenarioError(key(name), value, "must be a whole number")
    if not lo <= value <= hi:
        raise ScenarioError(key(name), value, f"must be between {lo} and {hi}")
    return int(value)


def flag(params: Mapping[str, object], name: str, default: bool) -> bool:
    """A boolean parameter."""
    value = params.get(name, default)
    if not isinstance(value, (bool, np.bool_)):
        raise ScenarioError(key(name), value, "must be true or false")
    return bool(value)


def per_actuator(value: object, n: int, name: str, *, lo: float, lo_open: bool) -> np.ndarray:
    """Broadcast a scalar or ``(n,)`` value to a finite ``(n,)`` array above ``lo``."""
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise ScenarioError(key(name), value, f"must be a number or {n} numbers") from None
    if not np.all(np.isfinite(arr)) or np.any(arr < lo) or (lo_open and np.any(arr == lo)):
        raise ScenarioError(key(name), value, f"must be finite and {'>' if lo_open else '>='} {lo}")
    return arr
