"""Every discrepancy twin of :data:`vlab.discrepancy.twins.TWINS` honours the Twin contract.

Each entry is built from its scenario and checked (:func:`vlab.contracts.twins.check_twin`)
on a short synthetic record; broken fakes show the checker catches a twin that mutates
itself in ``with_effect`` or replays non-deterministically.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vlab.contracts import ContractError
from vlab.contracts.twins import check_twin
from vlab.core.protocols import Twin
from vlab.discrepancy.actuator_twin import ActuatorTwin
from vlab.discrepancy.actuator_twin import synthetic_record as actuator_record
from vlab.discrepancy.column_synthetic import column_record
from vlab.discrepancy.data import Measured
from vlab.discrepancy.synthetic import synthetic_record
from vlab.discrepancy.twin import Effect
from vlab.discrepancy.twins import TWINS
from vlab.scenarios.loader import load_scenario

#: entry -> (scenario, short record, replay step in s)
CASES = {
    "carriages": ("discrepancy-rig", lambda twin: synthetic_record(0.5, seed=1), 5e-4),
    "actuator": ("discrepancy-actuator",
                 lambda twin: actuator_record(ActuatorTwin(dict(twin.values)), 0.4, seed=1),
                 1e-4),
    "column": ("discrepancy-column",
               lambda twin: column_record(duration_s=0.4, peak_drift_m=0.005), 1e-4),
}


def test_every_registered_twin_has_a_case():
    assert set(TWINS.names()) == set(CASES)
    assert TWINS.key == "discrepancy.twin" and TWINS.protocol is Twin


@pytest.mark.parametrize("name", list(CASES))
def test_registered_twin_honours_the_contract(name):
    scenario, record, timestep_s = CASES[name]
    twin = TWINS.make(name, load_scenario(scenario))
    assert isinstance(twin, Twin)
    check_twin(twin, record(twin), timestep_s=timestep_s, name=name)


# ------------------------------------------------------------------ broken fakes
def _record(n: int = 200) -> Measured:
    t = np.arange(n) * 1e-3
    u = np.sin(2 * np.pi * 3.0 * t)
    return Measured(t, {"u": u, "y": 2.0 * u}, "fake")


class _Members:
    """The members of a toy twin ``y = (2 + sum of gains) u``."""

    compared = ("y",)

    @classmethod
    def from_scenario(cls, sc):
        return cls()

    def with_effect(self, effect):
        return dataclasses.replace(self, effects=(*self.effects, effect))

    def replay(self, measured, *, timestep_s):
        g = 2.0 + sum(e.parameters["gain"] for e in self.effects)
        return {"y": g * measured.channels["u"]}

    def apply_sensors(self, sim, dt_s):
        return dict(sim)

    def vocabulary(self):
        return ("gain_change",)

    def example_effect(self, name):
        return Effect(name, "y", {"gain": 0.1})


@dataclasses.dataclass(frozen=True)
class _Fake(_Members):
    """A correct toy twin."""

    effects: tuple = ()


@dataclasses.dataclass(frozen=True)
class _Mutating(_Fake):
    """Appends to its own effect list instead of returning a new twin."""

    effects: list = dataclasses.field(default_factory=list)

    def with_effect(self, effect):
        self.effects.append(effect)
        return self


@dataclasses.dataclass(frozen=True)
class _Drifting(_Fake):
    """Each replay differs from the last (hidden state)."""

    calls: list = dataclasses.field(default_factory=list)

    def replay(self, measured, *, timestep_s):
        self.calls.append(1)
        return {"y": (2.0 + 1e-12 * len(self.calls)) * measured.channels["u"]}


@dataclasses.dataclass(frozen=True)
class _Short(_Fake):
    """Replays one sample too few."""

    def replay(self, measured, *, timestep_s):
        return {"y": 2.0 * measured.channels["u"][:-1]}


def test_checker_passes_a_correct_fake():
    check_twin(_Fake(), _record())


@pytest.mark.parametrize(("fake", "promise"), [
    (_Mutating(), "changed the original twin"),
    (_Drifting(), "two replays of one record differ"),
    (_Short(), "shape"),
])
def test_checker_catches_a_broken_fake(fake, promise):
    with pytest.raises(ContractError, match=promise):
        check_twin(fake, _record())


def test_checker_catches_a_mutable_twin():
    @dataclasses.dataclass
    class Mutable(_Members):
        effects: tuple = ()

    with pytest.raises(ContractError, match="frozen"):
        check_twin(Mutable(), _record())
