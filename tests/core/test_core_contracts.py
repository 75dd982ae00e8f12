"""The core seams: parameter fields, the registry idiom, typed errors, the one clock check."""

from dataclasses import dataclass

import numpy as np
import pytest

from vlab.core.clocks import Clocks, steps_per_period
from vlab.core.errors import ParameterError, ScenarioError, renamed
from vlab.core.params import check_params, param, param_info, params_from
from vlab.core.protocols import LinearModel
from vlab.core.registry import REGISTRIES, Registry


@dataclass(frozen=True)
class _Sweep:
    amplitude_mm: float = param(2.0, unit="mm", lo=0.0, lo_open=True, doc="amplitude")
    points: int = param(4, lo=2, hi=10, doc="points")
    shape: str = param("sine", choices=("sine", "triangle"), doc="wave shape")


def test_param_fields_declare_unit_bounds_and_doc():
    info = {i.name: i for i in param_info(_Sweep)}
    assert info["amplitude_mm"].types == (int, float) and info["points"].types == (int,)
    assert info["amplitude_mm"].describe() == "amplitude, mm (> 0)"
    assert info["points"].describe() == "points (>= 2, <= 10)"
    assert info["shape"].default == "sine"


@pytest.mark.parametrize("kw, message", [
    ({"amplitude_mm": 0.0}, "amplitude_mm = 0.0: must be > 0"),
    ({"amplitude_mm": float("nan")}, "amplitude_mm = nan: must be finite"),
    ({"points": 11}, "points = 11: must be <= 10"),
    ({"points": 2.5}, "points = 2.5: must be a whole number"),
    ({"points": True}, "points = True: must be a whole number"),
    ({"shape": "saw"}, "shape = 'saw': choose one of sine, triangle"),
])
def test_bad_parameters_raise_a_typed_error_naming_the_field(kw, message):
    with pytest.raises(ParameterError) as err:
        check_params(_Sweep(**kw))
    assert str(err.value) == message


def test_params_from_refuses_unknown_fields():
    assert params_from(_Sweep, {"points": 3}).points == 3
    with pytest.raises(ParameterError, match="not a parameter of _Sweep"):
        params_from(_Sweep, {"pionts": 3})


def test_renamed_reraises_under_the_scenario_key_in_its_unit():
    with pytest.raises(ScenarioError) as err, renamed({"main_step_s": ("main_step_ms", 1e3)}):
        raise ParameterError("main_step_s", 0.0025, "must divide the period 5 ms")
    assert str(err.value) == "main_step_ms = 2.5: must divide the period 5 ms"
    assert not isinstance(err.value, ParameterError)
    with pytest.raises(ScenarioError, match=r"^compensation.lsq_order = 9"), \
            renamed(prefix="compensation."):
        raise ParameterError("lsq_order", 9, "must be <= 5")


def test_registry_lookup_aliases_and_parameter_keys():
    reg = Registry("test component", key="tests.component", prefix="tests.")
    try:
        reg.register("sweep", _Sweep, params=_Sweep, doc="a sweep")

        @reg.register("none", aliases=("zero",))
        def _none():
            """Nothing at all."""

        assert reg.names() == ["sweep", "none"] and reg.entry("zero").name == "none"
        assert reg.entry("none").doc == "Nothing at all."
        assert set(reg.parameter_keys()) == {"tests.amplitude_mm", "tests.points", "tests.shape"}
        assert reg.make("sweep", points=3).points == 3
        with pytest.raises(ScenarioError) as err:
            reg.entry("sweeep")
        assert str(err.value) == ("tests.component = 'sweeep': unknown test component; "
                                  "choose one of sweep, none")
        with pytest.raises(ValueError, match="registered twice"):
            reg.register("zero", _Sweep)
    finally:
        REGISTRIES.pop("test component")


@pytest.mark.parametrize("period, step, n", [(5e-3, 2e-4, 25), (2e-4, 1e-4, 2), (1e-3, 1e-3, 1),
                                             (0.0123, 0.0123 / 7, 7)])
def test_steps_per_period_accepts_whole_ratios(period, step, n):
    assert steps_per_period(period, step) == n


@pytest.mark.parametrize("period, step", [(5e-3, 3e-4), (2e-4, 3e-4), (1e-3, 1e-3 * (1 + 1e-6))])
def test_steps_per_period_refuses_the_rest(period, step):
    with pytest.raises(ParameterError, match="must divide the period"):
        steps_per_period(period, step, key="timestep_s")


def test_clocks_use_the_one_check():
    assert Clocks.from_ms(25.0, 0.2).substeps_per_main == 125
    with pytest.raises(ScenarioError, match="main_step_ms = 5.0: main step must be a whole"):
        Clocks.from_ms(5.0, 0.3)


def test_linear_model_checks_its_shapes():
    A, B, C, D = np.eye(2), np.ones((2, 1)), np.ones((3, 2)), np.zeros((3, 1))
    assert LinearModel(A, B, C, D, dt_s=1e-3).dt_s == 1e-3
    with pytest.raises(ValueError, match="LinearModel.D has shape"):
        LinearModel(A, B, C, np.zeros((1, 1)))


def test_an_entry_may_declare_several_parameter_tables():
    @dataclass(frozen=True)
    class _Limits:
        force_kN: float = param(12.5, unit="kN", doc="force limit")

    reg = Registry("test multi", key="tests.multi", prefix="tests.")
    try:
        reg.register("rig", _Sweep, params={"wave.": _Sweep, "interlock.": _Limits})
        keys = reg.parameter_keys()
        assert set(keys) == {"wave.amplitude_mm", "wave.points", "wave.shape",
                             "interlock.force_kN"}
        assert keys["interlock.force_kN"].describe() == "force limit, kN"
        assert [i.name for i in reg.entry("rig").parameters()][-1] == "force_kN"
    finally:
        REGISTRIES.pop("test multi")


def test_plain_dataclass_fields_are_described_by_name_and_default():
    @dataclass(frozen=True)
    class Plain:
        gain: float = 11.5

    (info,) = param_info(Plain)
    assert info.describe() == "Plain.gain (default 11.5)" and info.types == (int, float)
