"""The integrator registry: typed errors and parameter declarations (chapter 6)."""

from __future__ import annotations

import pytest

from vlab.core.errors import ParameterError, ScenarioError, renamed
from vlab.numerical.integrators import INTEGRATORS, make_integrator
from vlab.numerical.stability import sdof_model


def test_a_bad_main_step_names_the_parameter_in_seconds_and_renames_to_milliseconds():
    with pytest.raises(ParameterError) as err:
        make_integrator("newmark-explicit", sdof_model(1.0), -5e-3)
    assert (err.value.key, err.value.value) == ("main_step_s", -5e-3)
    with pytest.raises(ScenarioError, match=r"^main_step_ms = -5\.0: time step must be > 0$"):
        with renamed({"main_step_s": ("main_step_ms", 1e3)}):
            make_integrator("newmark-explicit", sdof_model(1.0), -5e-3)


def test_unknown_names_and_parameters_name_the_scenario_key():
    with pytest.raises(ScenarioError) as err:
        make_integrator("rk4", sdof_model(1.0), 1e-3)
    assert err.value.key == "integrator" and "alpha-method" in err.value.reason
    with pytest.raises(ScenarioError) as err:
        make_integrator("cdm", sdof_model(1.0), 1e-3, alpha=-0.1)
    assert err.value.key == "integrator.alpha" and "none" in err.value.reason


@pytest.mark.parametrize(("name", "alpha"), [("osm", 0.0), ("alpha-osm", -0.1),
                                             ("caam", 0.0), ("alpha-method", -0.3)])
def test_the_declared_alpha_is_the_one_the_scheme_uses(name, alpha):
    """Section 6.6 values; the parameters dataclass is the one place they are written."""
    entry = INTEGRATORS[name]
    assert [p.default for p in entry.parameters() if p.name == "alpha"] == [alpha]
    assert make_integrator(name, sdof_model(1.0), 1e-3, substeps=2).alpha == alpha
