"""One registry idiom for every pluggable component of vlab.

A :class:`Registry` holds the entries of one *role* (integrators,
sub-step generators, predictors, estimators, outer loops, task-cost models,
plants, rigs, numerical models, excitations, discrepancy twins).  Each entry
is a name, a factory, a parameters dataclass (fields made with
:func:`vlab.core.params.param`, carrying unit, bounds and a one-line doc)
and a one-line description.  The scenario selects an entry by the registry's
scenario key (``integrator``, ``compensation.predictor``, ...); the schema
of that key and of the entry's parameters is generated from the registry,
and the contract checker (:mod:`vlab.contracts`) runs over every entry.

Registering, in the module that defines the component::

    INTEGRATORS = Registry("integrator", key="integrator")

    @INTEGRATORS.register("newmark-explicit", params=NewmarkParams,
                          doc="Newmark explicit, Eq. (6.4)")
    class NewmarkExplicit(RTSIntegrator): ...

Looking up: ``INTEGRATORS.entry(name)`` (unknown names raise
:class:`~vlab.core.errors.ScenarioError` naming the scenario key and the
choices), ``INTEGRATORS.make(name, *args, **kwargs)``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from vlab.core.errors import ScenarioError
from vlab.core.params import ParamInfo, param_info

__all__ = ["REGISTRIES", "Entry", "Registry"]


@dataclass(frozen=True)
class Entry:
    """One registered component.

    Attributes
    ----------
    name : str
        Name used in scenario files (``"newmark-explicit"``).
    factory : callable
        Class or function that builds the component.
    params : type, mapping or None
        Parameters dataclass of the component (fields made with
        :func:`~vlab.core.params.param`), ``None`` when it takes none; or,
        for a component configured by several scenario tables (the MuJoCo
        plant: ``rig.*``, ``actuator.*``, ``controller.*``, ``interlock.*``),
        a mapping of absolute key prefix -> dataclass.
    doc : str
        One-line description (with the reference's equation or section).
    aliases : tuple of str
        Other accepted names (``"zero"`` for the ``none`` cost model).
    """

    name: str
    factory: Callable[..., Any]
    params: type | Mapping[str, type] | None = None
    doc: str = ""
    aliases: tuple[str, ...] = ()

    def sections(self, prefix: str = "") -> list[tuple[str, type]]:
        """``(key prefix, dataclass)`` of every parameter table; ``prefix`` for a single one."""
        if self.params is None:
            return []
        if isinstance(self.params, Mapping):
            return list(self.params.items())
        return [(prefix, self.params)]

    def parameters(self) -> list[ParamInfo]:
        """The declared parameters of every table (empty without parameters)."""
        return [info for _, cls in self.sections() for info in param_info(cls)]

    def parameter_keys(self, prefix: str = "") -> dict[str, ParamInfo]:
        """Scenario key (``prefix + field``, or each table's own prefix) -> declared parameter."""
        return {pre + info.name: info for pre, cls in self.sections(prefix)
                for info in param_info(cls)}


class Registry(Mapping[str, Entry]):
    """Named components of one role, in registration order.

    Parameters
    ----------
    role : str
        What the entries are, singular (``"integrator"``): used in messages.
    key : str, optional
        Scenario key that selects an entry (``"compensation.predictor"``).
    prefix : str
        Scenario-key prefix of the entries' parameters: the field ``lsq_order``
        of a predictor is the key ``compensation.lsq_order`` with prefix
        ``"compensation."``; ``""`` for top-level keys (``alpha``).
    protocol : type, optional
        The :mod:`vlab.core.protocols` protocol the built components satisfy
        (checked by :mod:`vlab.contracts`).
    """

    def __init__(self, role: str, *, key: str | None = None, prefix: str = "",
                 protocol: type | None = None) -> None:
        self.role = role
        self.key = key or role
        self.prefix = prefix
        self.protocol = protocol
        self._entries: dict[str, Entry] = {}
        self._aliases: dict[str, str] = {}
        if role in REGISTRIES:
            raise ValueError(f"a registry of {role!r} exists already")
        REGISTRIES[role] = self

    # ------------------------------------------------------------------ Mapping
    def __getitem__(self, name: str) -> Entry:
        return self._entries[self._aliases.get(name, name)]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self._aliases.get(name, name) in self._entries

    def __repr__(self) -> str:
        return f"Registry({self.role!r}, key={self.key!r}, entries={list(self._entries)})"

    # ---------------------------------------------------------------- register
    def register(self, name: str, factory: Callable[..., Any] | None = None, *,
                 params: type | None = None, doc: str = "", aliases: tuple[str, ...] = ()):
        """Register ``factory`` under ``name``; used as a decorator without ``factory``.

        Raises
        ------
        ValueError
            ``name`` (or an alias) already registered: a programming error,
            not bad input.
        """
        def add(obj: Callable[..., Any]) -> Callable[..., Any]:
            for n in (name, *aliases):
                if n in self:
                    raise ValueError(f"{self.role} {n!r} registered twice")
            text = doc or next(iter((obj.__doc__ or "").strip().splitlines()), "")
            self._entries[name] = Entry(name, obj, params, text, tuple(aliases))
            self._aliases.update({a: name for a in aliases})
            return obj

        return add if factory is None else add(factory)

    # ------------------------------------------------------------------ lookup
    def names(self) -> list[str]:
        """Registered names, in registration order (aliases left out)."""
        return list(self._entries)

    def entry(self, name: object) -> Entry:
        """The entry called ``name`` (or one of its aliases).

        Raises
        ------
        ScenarioError
            Naming :attr:`key`: not a registered name.
        """
        if name not in self:
            raise ScenarioError(self.key, name,
                                f"unknown {self.role}; choose one of {', '.join(self)}")
        return self[name]  # type: ignore[index]

    def make(self, name: object, *args: Any, **kwargs: Any) -> Any:
        """Build the component ``name`` with its factory's arguments."""
        return self.entry(name).factory(*args, **kwargs)

    def parameter_keys(self) -> dict[str, ParamInfo]:
        """Scenario key (``prefix + field``) -> declared parameter, over every entry.

        Entries may share a parameter (the Darby schemes' ``amplitude_gain``);
        a shared name must be declared with the same types.

        Raises
        ------
        ValueError
            Two entries declare one key with different types (a programming error).
        """
        out: dict[str, ParamInfo] = {}
        for entry in self._entries.values():
            for key, info in entry.parameter_keys(self.prefix).items():
                if key in out and out[key].types != info.types:
                    raise ValueError(f"{self.role} parameter {key} declared with two types")
                out.setdefault(key, info)
        return out


#: every registry, by role (filled as the component modules are imported; two
#: registries may share a scenario key: estimators and outer loops are both chosen by
#: ``compensation.estimator``)
REGISTRIES: dict[str, Registry] = {}
