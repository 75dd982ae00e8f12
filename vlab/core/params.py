"""Parameter dataclasses: one field per setting, with its unit, bounds and a one-line doc.

Every pluggable component (integrator, predictor, estimator, plant, rig,
...) declares its settings as a frozen dataclass whose fields are made with
:func:`param`.  The field carries what a user needs to know -- default,
unit, bounds, allowed names, one-line doc -- and the scenario schema, its
defaults and the key table of ``docs/scenarios.md`` are generated from it
(:mod:`vlab.core.registry`, :mod:`vlab.scenarios.schema`), so a default is
written once.

Validation raises :class:`~vlab.core.errors.ParameterError` naming the
*field*; the scenario layer re-raises it with the TOML key
(:func:`vlab.core.errors.renamed`).

Examples
--------
>>> from dataclasses import dataclass
>>> @dataclass(frozen=True)
... class SweepParams:
...     amplitude_mm: float = param(2.0, unit="mm", lo=0.0, lo_open=True,
...                                 doc="displacement amplitude")
>>> check_params(SweepParams(amplitude_mm=-1.0))
Traceback (most recent call last):
...
vlab.core.errors.ParameterError: amplitude_mm = -1.0: must be > 0
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import MISSING, dataclass
from typing import Any

from vlab.core.errors import ParameterError

__all__ = ["ParamInfo", "check_params", "check_value", "param", "param_info", "params_from"]


def param(
    default: Any = MISSING,
    *,
    unit: str = "",
    doc: str = "",
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: tuple[str, ...] | None = None,
    default_factory: Any = MISSING,
) -> Any:
    """A dataclass field that documents and bounds one setting.

    Parameters
    ----------
    default : object
        Default value (omit for a required field).
    unit : str
        SI (or scenario) unit of the value, e.g. ``"ms"``, ``"N/m"``; ``""``
        for a dimensionless number or a name.
    doc : str
        One-line description, shown in error messages and in the key table.
    lo, hi : float, optional
        Bounds of a number (inclusive unless ``lo_open`` / ``hi_open``).
    choices : tuple of str, optional
        Allowed values of a name.
    default_factory : callable, optional
        For mutable defaults (lists).
    """
    meta = {"unit": unit, "doc": doc, "lo": lo, "hi": hi, "lo_open": lo_open,
            "hi_open": hi_open, "choices": choices}
    if default_factory is not MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


@dataclass(frozen=True)
class ParamInfo:
    """What one parameter field declares (for schemas, docs and the contract checker).

    Attributes
    ----------
    name : str
        Field name (the last part of its scenario key).
    types : tuple of type
        Python types a value may have (``(int, float)`` for a real number).
    default : object
        Default, or ``None`` for a required field / no default.
    unit, doc : str
        Unit and one-line description.
    lo, hi : float or None
        Bounds; ``lo_open``/``hi_open`` make them strict.
    choices : tuple of str or None
        Allowed names.
    """

    name: str
    types: tuple[type, ...]
    default: Any
    unit: str
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] | None = None

    def describe(self) -> str:
        """``doc`` with unit, bounds and choices, e.g. ``"main step T, ms (> 0)"``."""
        text = self.doc or self.name
        if self.unit:
            text += f", {self.unit}"
        bounds = []
        if self.lo is not None:
            bounds.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            bounds.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        if self.choices:
            bounds.append(" | ".join(self.choices))
        return f"{text} ({', '.join(bounds)})" if bounds else text


_NUMBER = (int, float)


def _types(hint: Any) -> tuple[type, ...]:
    """Accepted value types of a field annotation (``float`` accepts ints)."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        out: tuple[type, ...] = ()
        for arg in typing.get_args(hint):
            if arg is not type(None):
                out += tuple(t for t in _types(arg) if t not in out)
        return out
    if origin in (list, tuple) or hint in (list, tuple):
        return (list,)
    if hint is float:
        return _NUMBER
    if isinstance(hint, type):
        return (hint,)
    return (object,)


def _plain_doc(cls: type, f: dataclasses.Field, default: Any) -> str:
    """The doc of a field made without :func:`param`: ``"Class.field (default x)"``."""
    if f.metadata:
        return ""
    return f"{cls.__name__}.{f.name}" + ("" if default is None else f" (default {default!r})")


def param_info(cls: type) -> list[ParamInfo]:
    """The :class:`ParamInfo` of every field of a parameter dataclass, in order."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        meta = f.metadata
        if f.default is not MISSING:
            default = f.default
        elif f.default_factory is not MISSING:
            default = f.default_factory()
        else:
            default = None
        out.append(ParamInfo(
            name=f.name, types=_types(hints[f.name]), default=default,
            unit=meta.get("unit", ""), doc=meta.get("doc") or _plain_doc(cls, f, default),
            lo=meta.get("lo"),
            hi=meta.get("hi"), lo_open=meta.get("lo_open", False),
            hi_open=meta.get("hi_open", False), choices=meta.get("choices"),
        ))
    return out


def check_value(info: ParamInfo, value: Any) -> None:
    """Check one value against a field's declaration (see :func:`check_params`).

    Raises
    ------
    ParameterError
        Naming ``info.name``.
    """
    _check_value(info, value)


def _check_value(info: ParamInfo, value: Any) -> None:
    if value is None:
        return
    if info.choices is not None:
        if value not in info.choices:
            raise ParameterError(info.name, value, f"choose one of {', '.join(info.choices)}")
        return
    if info.types == _NUMBER or info.types == (int,):
        if isinstance(value, bool) or not isinstance(value, info.types):
            what = "a whole number" if info.types == (int,) else "a number"
            raise ParameterError(info.name, value, f"must be {what}")
        if not math.isfinite(value):
            raise ParameterError(info.name, value, "must be finite")
        if info.lo is not None and (value < info.lo or (info.lo_open and value == info.lo)):
            raise ParameterError(info.name, value,
                                 f"must be {'>' if info.lo_open else '>='} {info.lo:g}")
        if info.hi is not None and (value > info.hi or (info.hi_open and value == info.hi)):
            raise ParameterError(info.name, value,
                                 f"must be {'<' if info.hi_open else '<='} {info.hi:g}")


def check_params(obj: Any) -> Any:
    """Check every field of a parameter dataclass instance against its declaration.

    Returns
    -------
    object
        ``obj`` itself, so ``check_params(Params(...))`` reads as a constructor.

    Raises
    ------
    ParameterError
        Naming the field: a number out of its bounds or not finite, a name
        not among its choices.
    """
    for info in param_info(type(obj)):
        _check_value(info, getattr(obj, info.name))
    return obj


def params_from(cls: type, values: dict[str, Any]) -> Any:
    """Build and check ``cls`` from a mapping of field values (unknown keys refused).

    Raises
    ------
    ParameterError
        An unknown field name, or a value :func:`check_params` refuses.
    """
    names = {f.name for f in dataclasses.fields(cls)}
    for key, value in values.items():
        if key not in names:
            raise ParameterError(key, value, f"not a parameter of {cls.__name__} "
                                             f"(accepted: {', '.join(sorted(names)) or 'none'})")
    return check_params(cls(**values))
