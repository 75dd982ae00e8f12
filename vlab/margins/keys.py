"""Which scenario keys a stability margin can be taken over, and how a value is set.

One rule for the analytical and the measured margins:

* the key must be a scenario key (:data:`vlab.scenarios.schema.KEYS`) of a
  number type, or a list of numbers;
* not bookkeeping (:data:`NON_PHYSICAL`: ``name``, ``description``,
  ``record.*``, ``output*``);
* not a parameter of a component the scenario does not use (a registry
  entry's key whose entry is not selected, e.g. ``compensation.lsq_order``
  with ``poly3``, or ``physical.*`` on a plant other than ``ideal``);
* the experiment must build at both ends of the range.

A list-valued key (``physical.masses_kg``, ``rig.springs_N_m``) is swept as
a *ratio*: the value is a factor on every entry of the scenario's list, so
its critical value is the critical stiffness or mass ratio of the physical
part.  ``main_step_ms`` is kept on whole multiples of the sub-step (the
two clocks of section 6.2), whole-number keys on whole numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from vlab.core.errors import ScenarioError

__all__ = ["NON_PHYSICAL", "MarginKey", "margin_key"]

#: keys that cannot change a run's stability: bookkeeping, not physics
NON_PHYSICAL = ("name", "description", "record.", "output")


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
    quantum : float or None
        Spacing the value must keep: the sub-step (ms) for ``main_step_ms``,
        1 for whole-number keys, ``None`` otherwise.
    """

    def __init__(self, key: str, base, ratio: bool, quantum: float | None) -> None:
        self.key, self.base, self.ratio, self.quantum = key, base, ratio, quantum

    @property
    def whole(self) -> bool:
        """A whole-number key."""
        return self.quantum == 1.0 and self.key != "main_step_ms"

    def snap(self, value: float) -> float:
        """The nearest admissible value (a multiple of :attr:`quantum`, at least one)."""
        if self.quantum is None:
            return float(value)
        k = max(1, round(value / self.quantum))
        return round(k * self.quantum, 12)

    def clean(self, value: float) -> float:
        """A value as run and named: snapped, otherwise to 6 significant digits."""
        return self.snap(value) if self.quantum is not None else float(f"{value:.6g}")

    def override(self, value: float) -> str:
        """The ``--set`` override that puts the key at ``value``."""
        if self.ratio:
            return f"{self.key}=[{', '.join(repr(float(b) * value) for b in self.base)}]"
        v = self.clean(value)
        return f"{self.key}={int(v)}" if self.whole else f"{self.key}={v!r}"


def _selected(sc, key_info) -> tuple[str, str] | None:
    """``(selector key, selected entry)`` of the registry a key's parameters belong to."""
    from vlab.core.registry import REGISTRIES
    from vlab.scenarios.schema import FIELD_DEFAULTS

    role = key_info.source.removeprefix("registry ")
    reg = REGISTRIES.get(role) if key_info.source.startswith("registry ") else None
    if reg is None or not key_info.used_by:
        return None
    return reg.key, str(sc.get(reg.key, FIELD_DEFAULTS.get(reg.key)))


def _kind(key: str, types: set, base) -> tuple[bool, bool]:
    """``(ratio, whole)``; refuses a non-numeric key."""
    if bool in types:
        raise ScenarioError("--param", key, "not a numeric key")
    if isinstance(base, (list, tuple)):
        if not base or not all(isinstance(b, (int, float)) and not isinstance(b, bool)
                               for b in base):
            raise ScenarioError("--param", key, f"not a numeric key (value {base!r})")
        return True, False
    if not types <= {int, float}:
        raise ScenarioError("--param", key, "not a numeric key")
    return False, types == {int}


def margin_key(scenario: str, key: str, lo: float, hi: float,
               overrides: Sequence[str] = ()) -> MarginKey:
    """Check ``key`` and the range ``[lo, hi]`` for ``scenario`` (the rule above).

    Raises
    ------
    ScenarioError
        Naming the key (``--param``) or the range (``--range``) and the value.
    """
    from vlab.scenarios.build import build_experiment
    from vlab.scenarios.loader import load_scenario
    from vlab.scenarios.schema import KEYS

    if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
        raise ScenarioError("--range", f"{lo:g}:{hi:g}", "must be finite with LO < HI")
    if key not in KEYS:
        raise ScenarioError("--param", key, "unknown scenario key")
    if key.startswith(NON_PHYSICAL):
        raise ScenarioError("--param", key, "bookkeeping key: it cannot change stability")
    sc = load_scenario(scenario, list(overrides))
    base = sc.get(key)
    ratio, whole = _kind(key, set(KEYS[key].info.types), base)
    if ratio and lo < 0:
        raise ScenarioError("--range", f"{lo:g}:{hi:g}", "a ratio must be >= 0")
    sel = _selected(sc, KEYS[key])
    if sel is not None and sel[1] not in KEYS[key].used_by:
        raise ScenarioError("--param", key, f"unused by this scenario ({sel[0]} = {sel[1]!r}; "
                            f"used by {', '.join(KEYS[key].used_by)}): it cannot change stability")
    if key.startswith("physical.") and sc.get("plant", "mujoco") != "ideal":
        raise ScenarioError("--param", key, "physical.* is used only with plant = \"ideal\"")
    quantum = float(sc.get("sub_step_ms")) if key == "main_step_ms" else (1.0 if whole else None)
    mk = MarginKey(key, base, ratio, quantum)
    for v in (lo, hi):
        build_experiment(load_scenario(scenario, [*overrides, mk.override(v)]))
    return mk
