"""Errors shared by every layer of vlab.

Bad input raises :class:`ScenarioError` (or a subclass) with a one-line
message naming the offending key and value; the CLI turns it into exit
code 2.  A test that has to stop -- an interlock trips or the response
diverges -- is a *result*, raised inside the loop as :class:`TestAborted`
and recorded in ``summary.json`` by the executive.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager

__all__ = ["ModelError", "ParameterError", "ScenarioError", "TestAborted", "VlabError",
           "renamed"]


class VlabError(Exception):
    """Base class of every error vlab raises on purpose."""


class ScenarioError(VlabError, ValueError):
    """Bad input: an unknown or impossible scenario key or value.

    Parameters
    ----------
    key : str
        Dotted scenario key (e.g. ``"numerical.masses_kg"``) or argument name.
    value : object
        The offending value, shown with ``repr`` (beyond 80 characters its first
        38 and last 39, so a long path keeps its file name).
    reason : str
        Short explanation, e.g. ``"must be > 0"``.
    """

    def __init__(self, key: str, value: object, reason: str) -> None:
        self.key = key
        self.value = value
        self.reason = reason
        if value is None:  # nothing was given: no "= None"
            super().__init__(f"{key}: {reason}")
            return
        text = repr(value)
        if len(text) > 80:  # keep both ends: a long path ends in the file's name
            text = text[:38] + "..." + text[-39:]
        super().__init__(f"{key} = {text}: {reason}")


class ParameterError(ScenarioError):
    """Bad input found by domain code, naming its *own* parameter (``main_step_s``).

    Raised below the scenario layer, which knows the TOML key the parameter
    came from and re-raises it under that key with :func:`renamed`.  Being a
    :class:`ScenarioError`, it still reaches the CLI as exit code 2 when
    domain code is called directly from Python.
    """


@contextmanager
def renamed(keys: Mapping[str, str | tuple[str, float]] | None = None, *,
            prefix: str = "") -> Iterator[None]:
    """Re-raise a :class:`ParameterError` under the scenario key it came from.

    Parameters
    ----------
    keys : mapping, optional
        Parameter name -> scenario key, or -> ``(key, scale)`` when the key
        has another unit (``{"main_step_s": ("main_step_ms", 1e3)}`` shows the
        value in ms).
    prefix : str
        Prepended to a parameter not in ``keys`` (``"compensation."``).

    Examples
    --------
    >>> with renamed({"main_step_s": ("main_step_ms", 1e3)}):
    ...     raise ParameterError("main_step_s", 0.0, "must be > 0")
    Traceback (most recent call last):
    ...
    vlab.core.errors.ScenarioError: main_step_ms = 0.0: must be > 0
    """
    try:
        yield
    except ParameterError as exc:
        target = (keys or {}).get(exc.key)
        if target is None and not prefix:
            raise
        if target is None:
            key, scale = prefix + exc.key, None
        else:
            key, scale = (target, None) if isinstance(target, str) else target
        value = exc.value
        if scale is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
            value = value * scale
        raise ScenarioError(key, value, exc.reason) from None


class ModelError(ScenarioError):
    """A structural model that cannot exist (negative mass, K not SPD, ...)."""


class TestAborted(VlabError):
    """The experiment stopped: interlock, instability detection or divergence.

    Parameters
    ----------
    reason : str
        Lab-style sentence, e.g. ``"actuator act1 stroke limit reached"``.
    time_s : float
        Experiment time at which the test stopped, in seconds.
    """

    __test__ = False  # not a pytest test class

    def __init__(self, reason: str, time_s: float) -> None:
        self.reason = reason
        self.time_s = float(time_s)
        super().__init__(f"{reason} at t={self.time_s:.3f} s")
