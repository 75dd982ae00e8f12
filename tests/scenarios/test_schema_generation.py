"""The schema is generated from the parameter dataclasses and registries; defaults live once."""

import textwrap
from dataclasses import dataclass

import numpy as np
import pytest

from vlab.core.errors import ParameterError, ScenarioError
from vlab.core.params import param
from vlab.core.registry import REGISTRIES, Registry
from vlab.hybrid.excitation import EXCITATIONS, SineSweepParams
from vlab.numerical import builders
from vlab.numerical.builders import MODELS, EmulatedMdofParams
from vlab.scenarios import schema
from vlab.scenarios.build import build_experiment, build_numerical
from vlab.scenarios.loader import DEFAULTS, FIELD_DEFAULTS, SCHEMA, Scenario, load_scenario


def _scenario(tmp_path, body: str, overrides=()):
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent(body))
    return load_scenario(str(path), list(overrides))


CHAIN = """
    name = "chain"
    plant = "none"
    [numerical]
    model = "chain"
    masses_kg = [100.0, 50.0]
    springs_N_mm = {springs}
"""


def test_field_defaults_are_the_dataclass_defaults():
    em = EmulatedMdofParams()
    assert FIELD_DEFAULTS["numerical.n_dof"] == em.n_dof == 10
    assert FIELD_DEFAULTS["numerical.top_mass_kg"] == em.top_mass_kg
    assert FIELD_DEFAULTS["excitation.f_start_hz"] == SineSweepParams.__dataclass_fields__[
        "f_start_hz"].default == 0.0
    # context-dependent defaults are left to the builder (and said in the doc)
    for key in ("numerical.spring_damping_N_s_m", "numerical.right", "excitation.ramp_s",
                "numerical.interface_dofs", "physical.masses_kg"):
        assert key not in FIELD_DEFAULTS, key
    assert set(DEFAULTS) == set(schema.WRITTEN)


def test_get_falls_back_to_scenario_then_caller_then_field_default():
    sc = Scenario("x", {"numerical.n_dof": 3}, "x")
    assert sc.get("numerical.n_dof") == 3
    assert sc.get("numerical.mass_kg") == 150.0  # field default
    assert sc.get("physical.force_scale", 4.0) == 4.0  # the caller's default beats the field's
    assert sc.get("main_step_ms", 1.0) == 5.0  # a written default beats the caller's (as before)
    assert sc.get("rig.interface") == ["act1"] and sc.get("rig.interface") is not sc.get(
        "rig.interface")  # a fresh list each time
    assert sc.get("numerical.right") is None


def test_default_emulated_model_is_the_builder_default():
    model, em = build_numerical(Scenario("x", {"numerical.model": "emulated-mdof"}, "x"))
    ref = builders.emulated_mdof()
    assert model.n_dof == 10 and em is not None
    np.testing.assert_array_equal(model.M, ref.numerical.M)
    np.testing.assert_array_equal(model.C, ref.numerical.C)
    np.testing.assert_array_equal(model.K_lin, ref.numerical.K_lin)


@pytest.mark.parametrize(("springs", "k_last"), [("[10.0]", 1e4), ("[10.0, 20.0]", 3e4)])
def test_chain_right_end_default_follows_the_spring_count(tmp_path, springs, k_last):
    """n - 1 springs: free right end; n springs: the last one goes to a fixed support."""
    model, _ = build_numerical(_scenario(tmp_path, CHAIN.format(springs=springs)))
    assert model.K_lin[1, 1] == pytest.approx(k_last)
    assert list(model.interface_dofs) == [1]


def test_model_parameter_errors_name_the_toml_key(tmp_path):
    sc = _scenario(tmp_path, CHAIN.format(springs="[1.0, 2.0, 3.0, 4.0]"))
    with pytest.raises(ScenarioError, match=r"^numerical.springs_N_mm = 4: ends free/fixed"):
        build_numerical(sc)
    sc = Scenario("x", {"numerical.model": "emulated-mdof", "numerical.hardening_ratio": 1.0},
                  "x")
    with pytest.raises(ScenarioError, match=r"^numerical.hardening_ratio = 1.0: must be < 1"):
        build_numerical(sc)


def test_selector_choices_come_from_the_registries():
    assert MODELS.names() == ["emulated-mdof", "chain", "matrices", "building-20storey",
                              "rths-benchmark"]
    for name in MODELS.names():
        assert name in SCHEMA["numerical.model"][1]
    for name in EXCITATIONS.names():
        assert name in SCHEMA["excitation.kind"][1]


def test_a_key_declared_twice_with_other_types_is_refused():
    @dataclass(frozen=True)
    class Clash:
        stroke_mm: str = param("a", doc="not a number")

    reg = Registry("test clash", key="safety.kind", prefix="safety.")
    try:
        reg.register("x", lambda: None, params=Clash)
        keys = {}
        schema._merge(schema._from_dataclass("safety.", schema.SafetySection, "s"), keys)
        with pytest.raises(TypeError, match="safety.stroke_mm"):
            schema._merge(schema._from_registry(reg), keys)
    finally:
        REGISTRIES.pop("test clash")


def test_triangle_is_refused_in_a_hybrid_test(tmp_path):
    sc = _scenario(tmp_path, CHAIN.format(springs="[10.0]"),
                   ["excitation.kind=triangle", "excitation.amplitude_mm=1.0"])
    with pytest.raises(ScenarioError, match=r"^excitation.kind = 'triangle': choose none"):
        build_experiment(sc)


def test_integrator_errors_in_seconds_are_shown_as_main_step_ms(tmp_path, monkeypatch):
    import vlab.numerical.integrators as integrators

    def refuse(name, model, main_step_s, **kw):
        raise ParameterError("main_step_s", main_step_s, "too coarse for this model")

    monkeypatch.setattr(integrators, "make_integrator", refuse)
    sc = _scenario(tmp_path, CHAIN.format(springs="[10.0]"))
    with pytest.raises(ScenarioError) as err:
        build_experiment(sc)
    assert str(err.value) == "main_step_ms = 5.0: too coarse for this model"
