"""Every entry of the loop's registries honours its protocol (vlab.contracts.loop).

Parametrised over the registries themselves, so a newly registered entry is
checked automatically; one deliberately broken fake per checker family shows
the checker catches it.
"""

from __future__ import annotations

import numpy as np
import pytest

from vlab.compensation.predictors import PREDICTORS, Poly3Predictor
from vlab.compensation.registry import ESTIMATORS, OUTER_LOOPS
from vlab.contracts import ContractError
from vlab.contracts.loop import (
    check_cost_model,
    check_estimator,
    check_generator,
    check_integrator,
    check_outer_loop,
    check_predictor,
)
from vlab.hybrid.generator import GENERATORS, SubstepGenerator
from vlab.hybrid.taskcost import COST_MODELS, ZeroCost
from vlab.numerical.integrators import INTEGRATORS, NewmarkExplicit

CHECKS = [
    (check_integrator, INTEGRATORS),
    (check_predictor, PREDICTORS),
    (check_estimator, ESTIMATORS),
    (check_outer_loop, OUTER_LOOPS),
    (check_generator, GENERATORS),
    (check_cost_model, COST_MODELS),
]


@pytest.mark.parametrize(
    ("check", "name"),
    [(check, name) for check, registry in CHECKS for name in registry],
    ids=[f"{registry.role}:{name}" for _, registry in CHECKS for name in registry],
)
def test_every_registered_entry_honours_its_protocol(check, name):
    report = check(name)
    assert report["linear_model"] in ("yes", "not yet", "not in protocol")


@pytest.mark.parametrize("name", list(INTEGRATORS))
def test_integrators_have_their_amplification_matrix_as_linear_model(name):
    assert check_integrator(name)["linear_model"] == "yes"


# ------------------------------------------------------------ broken fakes
class _DriftingNewmark(NewmarkExplicit):
    """Not deterministic: a hidden counter changes the target from one run to the next."""

    runs = 0

    def _start(self, F0, f0):
        type(self).runs += 1
        super()._start(F0, f0)

    def target(self, F_next):
        return super().target(F_next) + 1e-9 * type(self).runs


class _ShortPoly3(Poly3Predictor):
    """Wrong shape: drops the last actuator from the command."""

    def command(self, d_des_next, delay_s, amplitude_factor):
        return super().command(d_des_next, delay_s, amplitude_factor)[:-1]


class _NaNEstimator:
    rate = "sub"
    delay_s = np.zeros(2)
    amplitude_factor = np.ones(2)

    def update(self, time_s, d_des, d_act, d_des_next=None):
        return np.full(2, np.nan), np.ones(2)

    def linear_model(self):
        raise NotImplementedError


class _NoGainsLoop:
    """Not an OuterLoop: gains() is missing."""

    delay_s = np.zeros(2)
    amplitude_factor = np.ones(2)

    def modify(self, time_s, command, d_act_prev):
        return np.asarray(command, float)

    def linear_model(self):
        raise NotImplementedError


class _LaggingGenerator(SubstepGenerator):
    """Misses the main-step command at the main point by 1 um even when in time."""

    def next(self, time_s):
        return super().next(time_s) + 1e-6


class _LateCost(ZeroCost):
    """Latency beyond the main step without reporting an overrun."""

    def timing(self, *args, **kwargs):
        tm = super().timing(*args, **kwargs)
        return type(tm)(tm.sub_cpu_s, tm.main_work_s, tm.turnaround_s, 99, None)


@pytest.mark.parametrize(("check", "fake", "promise"), [
    (check_integrator, _DriftingNewmark, "bit-identical"),
    (check_predictor, lambda T, n, d0, table, t: _ShortPoly3(T, n, d0), "shape"),
    (check_estimator, lambda table, n, T, d0, record: _NaNEstimator(), "not finite"),
    (check_outer_loop, lambda table, n, T, d0: _NoGainsLoop(), "OuterLoop protocol"),
    (check_generator, _LaggingGenerator, "main point"),
    (check_cost_model, _LateCost, "latency"),
], ids=["integrator", "predictor", "estimator", "outer-loop", "generator", "cost-model"])
def test_each_checker_catches_a_broken_fake(check, fake, promise):
    with pytest.raises(ContractError, match=promise):
        check(fake)


# ------------------------------------------------------ parameter declarations
_TYPE_NAMES = {int: "int", float: "float", str: "str", list: "list"}


@pytest.mark.parametrize("registry", [r for _, r in CHECKS], ids=lambda r: r.role)
def test_declared_parameters_have_the_scenario_key_types(registry):
    """Each field's value types are those of its scenario key (tests/scenarios/schema_keys.json)."""
    import json
    from pathlib import Path

    keys = json.loads((Path(__file__).parents[1] / "scenarios" / "schema_keys.json").read_text())
    for key, info in registry.parameter_keys().items():
        assert sorted(_TYPE_NAMES[t] for t in info.types) == keys["keys"][key], key
        assert info.doc, f"{key} has no doc"


@pytest.mark.parametrize("registry", [r for _, r in CHECKS], ids=lambda r: r.role)
def test_declared_defaults_satisfy_their_own_bounds(registry):
    from vlab.core.params import check_params

    for entry in registry.values():
        if entry.params is not None:
            check_params(entry.params())
