"""Errors shared by every layer of vlab.

Bad input raises :class:`ScenarioError` (or a subclass) with a one-line
message naming the offending key and value; the CLI turns it into exit
code 2.  A test that has to stop -- an interlock trips or the response
diverges -- is a *result*, raised inside the loop as :class:`TestAborted`
and recorded in ``summary.json`` by the executive.
"""

from __future__ import annotations

__all__ = ["VlabError", "ScenarioError", "ModelError", "TestAborted"]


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
        text = repr(value)
        if len(text) > 80:  # keep both ends: a long path ends in the file's name
            text = text[:38] + "..." + text[-39:]
        super().__init__(f"{key} = {text}: {reason}")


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
