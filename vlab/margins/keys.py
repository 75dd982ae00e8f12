"""Which scenario keys a stability margin can be taken over, and how a value is set.

A margin is taken over one numeric scenario key (``compensation.delay_ms``,
``main_step_ms``, ``rig.bearing_damping_N_s_m`` ...).  A list-valued key
(``physical.masses_kg``, ``rig.springs_N_m``) is swept as a *ratio*: the
value is a factor on every entry of the scenario's list, so the critical
value is the critical stiffness or mass ratio of the physical part.
Keys that describe, record or time the run rather than the loop cannot
change stability and are refused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from vlab.core.errors import ScenarioError
from vlab.scenarios import load_scenario

__all__ = ["NOT_DYNAMIC", "MarginKey", "margin_key"]

#: Keys (or key prefixes) that cannot change the stability of the loop.
NOT_DYNAMIC = ("name", "description", "duration_s", "record", "output", "viewer", "seed",
               "excitation.", "interlock.", "safety.", "experiment")


class MarginKey:
    """A validated margin key of one scenario.

    Attributes
    ----------
    key : str
        The scenario key.
    base : float or list of float
        Its value in the scenario (with the overrides).
    ratio : bool
        ``True`` for a list-valued key swept as a factor on its entries.
    integer_step : float or None
        For ``main_step_ms``: the sub-step (ms) the value must be a multiple of.
    """

    def __init__(self, key: str, base, ratio: bool, integer_step: float | None) -> None:
        self.key, self.base, self.ratio, self.integer_step = key, base, ratio, integer_step

    def override(self, value: float) -> str:
        """The ``--set`` override that puts the key at ``value``."""
        if self.ratio:
            return f"{self.key}=[{', '.join(repr(float(b) * value) for b in self.base)}]"
        if self.integer_step is not None:
            value = self.snap(value)
        return f"{self.key}={float(value)!r}"

    def snap(self, value: float) -> float:
        """``main_step_ms``: the nearest whole multiple of the sub-step (ms); else unchanged."""
        if self.integer_step is None:
            return float(value)
        k = max(1, round(value / self.integer_step))
        return round(k * self.integer_step, 12)


def margin_key(scenario: str, key: str, lo: float, hi: float,
               overrides: Sequence[str] = ()) -> MarginKey:
    """Check ``key`` and the range ``[lo, hi]`` for ``scenario``; one-line errors.

    Raises
    ------
    ScenarioError
        Unknown key, not numeric, one that cannot change stability, or a
        range that is not finite with ``lo < hi``.
    """
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
        raise ScenarioError("--range", f"{lo:g}:{hi:g}", "must be finite with LO < HI")
    if any(key == p or (p.endswith(".") and key.startswith(p)) for p in NOT_DYNAMIC):
        raise ScenarioError("--param", key, "cannot change the stability of the loop")
    sc = load_scenario(scenario, list(overrides))
    try:
        base = sc.get(key)
    except (KeyError, ScenarioError) as exc:
        raise ScenarioError("--param", key, "unknown scenario key") from exc
    ratio = isinstance(base, (list, tuple))
    numeric = all(isinstance(b, (int, float)) and not isinstance(b, bool)
                  for b in (base if ratio else [base]))
    if base is None or not numeric or (ratio and not base):
        raise ScenarioError("--param", key, f"not a numeric key (value {base!r})")
    if ratio and lo < 0:
        raise ScenarioError("--range", f"{lo:g}:{hi:g}", "a ratio must be >= 0")
    step = float(sc.get("sub_step_ms")) if key == "main_step_ms" else None
    return MarginKey(key, base, ratio, step)
