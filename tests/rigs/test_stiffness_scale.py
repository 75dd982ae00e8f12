"""``rig.stiffness_scale``: the physical stiffness ratio of a named carriage configuration."""

import numpy as np
import pytest

from vlab.core.errors import ScenarioError
from vlab.rigs import configs
from vlab.rigs.configs import with_stiffness_scale
from vlab.scenarios.build import build_experiment
from vlab.scenarios.loader import load_scenario


def _interface_K(overrides):
    exp = build_experiment(load_scenario("test-c", [*overrides, "duration_s=0.01"]))
    rig = exp.executive.plant.rig
    return rig.interface_stiffness(["act1", "act2"])[0]


def test_scale_multiplies_every_spring_and_the_interface_stiffness():
    """Test C (section 5.3.4): 2.0 and 2.1 kN/mm on the rods, 1.02 kN/mm coupling
    (in series through the carriage, -k1 k2 / (k1 + k2) off the diagonal, statically)."""
    cfg = with_stiffness_scale(configs.test_c(), 1.5)
    assert [s.stiffness_N_m for s in cfg.springs] == pytest.approx([3.0e6, 3.15e6])
    built = configs.test_c().springs
    assert [s.damping_N_s_m for s in cfg.springs] == [s.damping_N_s_m for s in built]
    K1, K15 = _interface_K([]), _interface_K(["rig.stiffness_scale=1.5"])
    assert np.diag(K1) == pytest.approx([2.0e6, 2.1e6])
    assert K15 == pytest.approx(1.5 * K1)


@pytest.mark.parametrize("value", [0, -1.0, "x", float("nan")])
def test_bad_scale_names_the_key(value):
    with pytest.raises(ScenarioError, match="rig.stiffness_scale"):
        with_stiffness_scale(configs.test_c(), value)


def test_scale_needs_a_named_carriage_configuration():
    with pytest.raises(ScenarioError, match="rig.stiffness_scale"):
        build_experiment(load_scenario("column-elcentro", ["rig.stiffness_scale=2"]))
