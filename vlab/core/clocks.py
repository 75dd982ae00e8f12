"""The two explicit clocks of a hybrid test (section 6.2 of the reference).

The numerical substructure and the main-step compensation run on the main
step ``T``; the command generator, controller and data acquisition run on
the sub-step ``t`` (0.2 ms, the 5 kHz rate of the Instron 8800 inner loop).
``T`` must be a whole multiple of ``t``; this is checked when the clocks are
created, not discovered later as drift.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vlab.core.errors import ParameterError, ScenarioError

__all__ = ["RATIO_TOL", "Clocks", "steps_per_period"]

#: relative tolerance of "a whole number of steps per period" (float round-off of ms -> s)
RATIO_TOL = 1e-9


def steps_per_period(period_s: float, step_s: float, *, key: str = "step_s",
                     value: object = None, reason: str | None = None) -> int:
    """The whole number ``period_s / step_s`` (>= 1): the one clock-divisibility check.

    Every pair of nested rates in vlab (main step / sub-step, controller
    period / physics step, logging period / replay step) is checked here,
    with one tolerance (:data:`RATIO_TOL`, relative).

    Parameters
    ----------
    period_s, step_s : float
        The slower period and the faster step (s), both > 0.
    key : str
        Parameter named in the error (the caller's own name; the scenario
        layer renames it to its TOML key).
    value : object, optional
        Value shown in the error (default ``step_s``).
    reason : str, optional
        Message (default "must divide the period P ms").

    Raises
    ------
    ParameterError
        ``step_s`` does not divide ``period_s`` into a whole number >= 1 of steps.
    """
    ratio = period_s / step_s
    n = round(ratio)
    if n < 1 or abs(ratio - n) > RATIO_TOL * max(1.0, ratio):
        raise ParameterError(key, step_s if value is None else value,
                             reason or f"must divide the period {period_s * 1e3:g} ms")
    return int(n)


@dataclass(frozen=True)
class Clocks:
    """Main step and sub-step of an experiment.

    Parameters
    ----------
    main_step_s : float
        Main (integration) step ``T`` in seconds, > 0.
    sub_step_s : float
        Sub-step ``t`` in seconds, > 0; ``T / t`` must be a whole number.

    Attributes
    ----------
    substeps_per_main : int
        ``p = T / t``.
    """

    main_step_s: float
    sub_step_s: float

    def __post_init__(self) -> None:
        for key, val in (("main_step_s", self.main_step_s), ("sub_step_s", self.sub_step_s)):
            if not isinstance(val, (int, float)) or not math.isfinite(val) or val <= 0:
                raise ScenarioError(key, val, "time step must be a finite number > 0")
        try:
            steps_per_period(self.main_step_s, self.sub_step_s)
        except ParameterError:
            raise ScenarioError(
                "main_step_ms",
                self.main_step_s * 1e3,
                f"main step must be a whole multiple of the sub-step {self.sub_step_s * 1e3:g} ms",
            ) from None

    @classmethod
    def from_ms(cls, main_step_ms: float, sub_step_ms: float = 0.2) -> Clocks:
        """Build from milliseconds (scenario units), validating each value."""
        for key, val in (("main_step_ms", main_step_ms), ("sub_step_ms", sub_step_ms)):
            if isinstance(val, bool) or not isinstance(val, (int, float)):
                raise ScenarioError(key, val, "must be a number of milliseconds")
            if not math.isfinite(val) or val <= 0:
                raise ScenarioError(key, val, "time step must be > 0 ms")
        return cls(main_step_ms * 1e-3, sub_step_ms * 1e-3)

    @property
    def substeps_per_main(self) -> int:
        return int(round(self.main_step_s / self.sub_step_s))

    def main_steps_for(self, duration_s: float) -> int:
        """Number of whole main steps covering ``duration_s`` seconds."""
        return int(math.floor(duration_s / self.main_step_s + 1e-9))
