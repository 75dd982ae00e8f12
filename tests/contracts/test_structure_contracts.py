"""Every numerical model and excitation honours its contract; every registry has a checker."""

import dataclasses

import numpy as np
import pytest

import vlab.discrepancy  # noqa: F401  (fills the twin registry)
import vlab.rigs  # noqa: F401  (fills the rig registry)
import vlab.scenarios.schema  # noqa: F401  (fills the loop, model, excitation, plant registries)
from vlab.contracts import CHECKERS, ContractError, checker
from vlab.contracts.structure import check_excitation, check_numerical_model
from vlab.core.params import param
from vlab.core.registry import REGISTRIES, Registry
from vlab.hybrid.excitation import EXCITATIONS, SineSweep
from vlab.numerical.builders import MODELS

#: required parameters of each entry, the plant it is built for, (DOFs, interface DOFs)
MODEL_CASES = {
    "emulated-mdof": ({}, "ideal", (10, 1)),  # Table 6.2: ten numerical DOFs
    "chain": ({"masses_kg": [150.0, 150.0], "springs_N_mm": [250.0, 250.0]}, "ideal", (2, 1)),
    "matrices": ({"masses_kg": [1.0, 2.0], "stiffness_N_m": [[2e3, -1e3], [-1e3, 1e3]]},
                 "ideal", (2, 1)),
    "building-20storey": ({}, "mujoco", (20, 2)),  # section 7.2.1: floors 1 and 2 on the rig
    "rths-benchmark": ({"case": 3}, "benchmark", (3, 1)),  # Silva et al. 2020: floor 1 tested
}
EXCITATION_CASES = {
    "none": {},
    "sine-sweep": {"amplitude_mm": 2.0, "f_end_hz": 10.0},
    "ground-motion": {},
    "triangle": {"amplitude_mm": 6.0, "frequency_hz": 2.0},
    "ground-chirp": {},
}


def test_every_registry_has_a_checker():
    assert set(REGISTRIES) - set(CHECKERS) == set()
    for role in CHECKERS:
        assert callable(checker(role))


def test_the_cases_cover_every_entry():
    assert set(MODEL_CASES) == set(MODELS.names())
    assert set(EXCITATION_CASES) == set(EXCITATIONS.names())


@pytest.mark.parametrize("name", list(MODEL_CASES))
def test_numerical_model_contract(name):
    values, plant, (n_dof, n_if) = MODEL_CASES[name]
    report = check_numerical_model(name, values, plant=plant)
    assert (report["n_dof"], report["n_interface"]) == (n_dof, n_if)


@pytest.mark.parametrize("name", list(EXCITATION_CASES))
def test_excitation_contract(name):
    assert check_excitation(name, EXCITATION_CASES[name]) in ("none", "support", "ground")


# ------------------------------------------------------ the checkers catch faults
@dataclasses.dataclass(frozen=True)
class _Amp:
    applies = "support"
    amplitude_mm: float = param(2.0, unit="mm")


def _fake_registry(role: str) -> Registry:
    reg = Registry(role, key=f"tests.{role.replace(' ', '_')}")
    return reg


def test_a_velocity_that_is_not_the_derivative_is_caught():
    reg = _fake_registry("fake excitation")
    try:
        @reg.register("double-speed", params=_Amp)
        def _fast(p, length_s):
            sweep = SineSweep(p.amplitude_mm * 1e-3, 0.0, 5.0, length_s)
            return lambda t: (sweep(t)[0], 2.0 * sweep(t)[1])

        with pytest.raises(ContractError, match="not the derivative"):
            check_excitation("double-speed", registry=reg)
    finally:
        REGISTRIES.pop("fake excitation")


def test_a_non_symmetric_stiffness_is_caught():
    class _Model:
        n_dof, dof_names, interface_dofs = 2, ("x1", "x2"), (1,)
        M, C = np.eye(2), np.zeros((2, 2))
        K_lin = np.array([[2.0, -1.0], [-0.5, 1.0]])

    reg = _fake_registry("fake model")
    try:
        @dataclasses.dataclass(frozen=True)
        class _None:
            pass

        reg.register("lopsided", lambda p, plant: (_Model(), None), params=_None)
        with pytest.raises(ContractError, match="K_lin is not symmetric"):
            check_numerical_model("lopsided", registry=reg)
    finally:
        REGISTRIES.pop("fake model")
