"""Stability of the RTS integrators from their numerical amplification matrices.

Reference: chapter 6 of the thesis (Table 6.1, Eq. 2.5, Tables 6.2 and 6.5,
section 6.8.1).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vlab.core.errors import ScenarioError
from vlab.numerical.integrators import INTEGRATORS, make_integrator
from vlab.numerical.model import StructuralModel
from vlab.numerical.stability import (
    amplification_matrix,
    critical_step,
    integrator_amplification_matrix,
    spectral_radius,
)

ALL = ["newmark-explicit", "cdm", "chang", "osm", "alpha-osm", "caam", "alpha-method"]
UNCONDITIONAL = ["chang", "osm", "alpha-osm", "caam", "alpha-method"]
CONDITIONAL = ["newmark-explicit", "cdm"]


def emulated_chain(
    masses: list[float], springs: list[float], c_rel: float = 10.0, c_abs: float = 180.0
) -> StructuralModel:
    """Lumped-mass chain, DOF 0 at the free top, spring ``i`` from mass ``i`` to ``i+1``.

    The last spring goes to the fixed base.  ``c_rel`` (N s/m) is a relative
    damper in parallel with every spring, ``c_abs`` (N s/m) an absolute damper
    on every mass (Table 6.2 of the thesis).
    """
    n = len(masses)
    K = np.zeros((n, n))
    C = np.diag(np.full(n, c_abs))
    for i, k in enumerate(springs):
        for mat, val in ((K, k), (C, c_rel)):
            mat[i, i] += val
            if i + 1 < n:
                mat[i + 1, i + 1] += val
                mat[i, i + 1] -= val
                mat[i + 1, i] -= val
    return StructuralModel(mass_kg=masses, damping_N_s_m=C, stiffness_N_m=K)


def table_6_2_chain() -> StructuralModel:
    """The complete 11-mass emulated system of the 10-DOF tests (Table 6.2)."""
    return emulated_chain([150.0] * 10 + [151.0], [250e3] * 9 + [290e3, 317e3])


def chain_50dof() -> StructuralModel:
    """The 50-DOF variant of section 6.8.1 plus the same physical part (51 masses)."""
    return emulated_chain([10.0] + [150.0] * 49 + [151.0], [250e3] * 49 + [290e3, 317e3])


def highest_frequency_hz(model: StructuralModel) -> float:
    lam = np.linalg.eigvals(np.linalg.solve(model.M, model.K0)).real
    return float(np.sqrt(lam.max()) / (2.0 * math.pi))


def rho(A: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A))))


# -- registry -----------------------------------------------------------------


def test_registry_names_and_flags():
    assert sorted(INTEGRATORS) == sorted(ALL)
    for name in ALL:
        assert INTEGRATORS[name].factory.name == name
        assert INTEGRATORS[name].factory.unconditionally_stable == (name in UNCONDITIONAL)
        assert INTEGRATORS[name].factory.substep_feedback == (name in ("caam", "alpha-method"))


def test_registry_defaults_and_errors():
    model = StructuralModel(mass_kg=[1.0], damping_N_s_m=[[0.0]], stiffness_N_m=[[1.0]])
    assert make_integrator("alpha-osm", model, 0.01).alpha == pytest.approx(-0.1)
    assert make_integrator("alpha-method", model, 0.01).alpha == pytest.approx(-0.3)
    assert make_integrator("osm", model, 0.01).alpha == 0.0
    assert make_integrator("caam", model, 0.01).alpha == 0.0
    a = make_integrator("alpha-method", model, 0.01, alpha=-1.0 / 3.0)
    assert a.beta == pytest.approx(4.0 / 9.0) and a.gamma == pytest.approx(5.0 / 6.0)
    b = make_integrator("alpha-osm", model, 0.01, alpha=-0.1)
    assert b.beta == pytest.approx(0.3025) and b.gamma == pytest.approx(0.6)  # section 6.3.6
    with pytest.raises(ScenarioError) as err:
        make_integrator("rk4", model, 0.01)
    assert err.value.key == "integrator" and "newmark-explicit" in str(err.value)
    for bad in (-0.5, 0.1, float("nan")):
        with pytest.raises(ScenarioError) as err:
            make_integrator("alpha-method", model, 0.01, alpha=bad)
        assert err.value.key == "integrator.alpha"
    with pytest.raises(ScenarioError) as err:
        make_integrator("osm", model, 0.01, alpha=-0.2)
    assert err.value.key == "integrator.alpha"
    with pytest.raises(ScenarioError) as err:
        make_integrator("chang", model, 0.01, alpha=-0.1)
    assert err.value.key == "integrator.alpha"
    with pytest.raises(ScenarioError) as err:
        make_integrator("caam", model, 0.01, eos_gain=2.5)
    assert err.value.key == "integrator.eos_gain"


# -- SDOF spectral radius -------------------------------------------------------

OMEGA_GRID = np.concatenate([np.geomspace(0.01, 100.0, 25), [1.99, 2.0, 2.01, math.pi]])


@pytest.mark.parametrize("name", UNCONDITIONAL)
@pytest.mark.parametrize("xi", [0.0, 0.05])
def test_unconditionally_stable_spectral_radius(name, xi):
    radii = [spectral_radius(name, W, xi, substeps=3) for W in OMEGA_GRID]
    assert max(radii) <= 1.0 + 1e-9
    if xi > 0:  # physical damping makes every mode decay
        assert max(radii) < 1.0


@pytest.mark.parametrize("name", CONDITIONAL)
def test_conditional_stability_limit_omega_T_2(name):
    # Eq. (2.5): omega T < 2, for the undamped and the damped SDOF alike
    for xi in (0.0, 0.05):
        assert spectral_radius(name, 1.99, xi) <= 1.0 + 1e-9
        assert spectral_radius(name, 2.01, xi) > 1.1
    # exact roots of lambda^2 - (2 - W^2) lambda + 1 = 0 beyond the limit (undamped)
    W = 2.01
    b = 2.0 - W * W
    assert spectral_radius(name, W) == pytest.approx(abs(b - math.sqrt(b * b - 4)) / 2, rel=1e-9)
    assert spectral_radius(name, 10.0) > 90.0


@pytest.mark.parametrize("name", ALL)
def test_amplification_matrix_includes_history(name):
    # the state vector carries the n-1 terms: CDM d_{n-1}; alpha schemes n-side forces;
    # sub-step schemes S_n, S_{n-1}, d^p_n
    sizes = {"newmark-explicit": 3, "chang": 3, "cdm": 3, "osm": 4, "alpha-osm": 4}
    A = amplification_matrix(name, 0.7, substeps=2)
    assert A.shape == ((sizes.get(name, 7),) * 2)


# -- MDOF critical steps (Table 6.2, section 6.8.1) ------------------------------


def test_table_6_2_chain_frequencies():
    model = table_6_2_chain()
    f = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(model.M, model.K0)).real)) / (2 * math.pi)
    expected = [0.9, 2.7, 4.4, 6.1, 7.6, 9.0, 10.2, 11.3, 12.1, 12.7, 13.0]  # Table 6.2
    assert np.allclose(f, expected, atol=0.06)
    assert highest_frequency_hz(model) == pytest.approx(12.96, abs=0.005)


@pytest.mark.parametrize("name", CONDITIONAL)
def test_critical_step_10dof_emulated_system(name):
    model = table_6_2_chain()
    Tc = critical_step(model, name)
    w_max = 2.0 * math.pi * highest_frequency_hz(model)
    # "a stability limit of 24ms for the 10DOF numerical system tested" (section 6.6);
    # the viscous damping does not move the gamma = 1/2 limit 2/omega_max = 24.56 ms
    assert 0.0240 < Tc < 0.0250
    assert Tc == pytest.approx(2.0 / w_max, rel=1e-4)


def test_critical_step_50dof_variant():
    model = chain_50dof()
    assert highest_frequency_hz(model) == pytest.approx(26.0, abs=0.05)
    Tc = critical_step(model, "newmark-explicit")
    # "from 24ms to 12ms (assuming linear structural behaviour)", section 6.8.1
    assert 0.0120 < Tc < 0.0125
    assert Tc == pytest.approx(2.0 / (2.0 * math.pi * highest_frequency_hz(model)), rel=1e-4)


@pytest.mark.parametrize("name", ["chang", "osm", "alpha-osm"])
def test_unconditional_schemes_have_no_critical_step_on_10dof(name):
    assert critical_step(table_6_2_chain(), name, t_max_s=0.5) == math.inf


def test_caam_substep_no_critical_step_without_specimen():
    assert critical_step(table_6_2_chain(), "caam", substeps=2, t_max_s=0.5) == math.inf


# -- hybrid loop closed on a spring: K_phys in Chang's beta matrices ----------------


def _spring_loop(name: str, ratio: float, omega_T: float, with_kphys: bool, **kw) -> float:
    """Spectral radius of SDOF (m = 1, k_num = 1) + ideal spring k_s = ratio at the interface."""
    k_num, k_s = 1.0, ratio
    model = StructuralModel(
        mass_kg=[1.0], damping_N_s_m=[[0.0]], stiffness_N_m=[[k_num]], interface_dofs=[0]
    )
    T = omega_T / math.sqrt(k_num + k_s)  # omega of the emulated (combined) system
    extra = {"physical_stiffness_N_m": [[k_s]]} if with_kphys else {}
    integ = make_integrator(name, model, T, **extra, **kw)
    return rho(integrator_amplification_matrix(integ, [[k_s]]))


@pytest.mark.parametrize("name", ["chang", "osm", "alpha-osm"])
@pytest.mark.parametrize("omega_T", [3.0, 10.0, 100.0])
def test_kphys_keeps_hybrid_loop_bounded(name, omega_T):
    # with K_phys = true spring the coupled linear loop is unconditionally stable ...
    assert _spring_loop(name, 1.0, omega_T, with_kphys=True) <= 1.0 + 1e-9
    # ... built from the numerical K0 only, it is not (the spring acts as an extra
    # stiffness evaluated at the explicit target)
    assert _spring_loop(name, 1.0, omega_T, with_kphys=False) > 1.1


def test_chang_with_kphys_matches_caam_of_combined_system():
    # Chang's scheme with beta matrices from K0 + K_phys has the CAAM amplification of
    # the emulated system: compare the principal eigenvalues
    model = StructuralModel(
        mass_kg=[2.0], damping_N_s_m=[[0.3]], stiffness_N_m=[[50.0]], interface_dofs=[0]
    )
    comb = StructuralModel(mass_kg=[2.0], damping_N_s_m=[[0.3]], stiffness_N_m=[[80.0]])
    T = 0.4
    lam_h = np.linalg.eigvals(
        integrator_amplification_matrix(
            make_integrator("chang", model, T, physical_stiffness_N_m=[[30.0]]), [[30.0]]
        )
    )
    lam_c = np.linalg.eigvals(integrator_amplification_matrix(make_integrator("osm", comb, T)))

    def principal(lam: np.ndarray) -> np.ndarray:
        return np.sort_complex(lam[np.argsort(-np.abs(lam))[:2]])

    assert np.allclose(principal(lam_h), principal(lam_c), atol=1e-12)


def test_newmark_explicit_spring_loop_limit_uses_combined_frequency():
    # explicit scheme + spring measured at the target: the limit is omega_total T = 2
    assert _spring_loop("newmark-explicit", 1.0, 1.99, with_kphys=False) <= 1.0 + 1e-9
    assert _spring_loop("newmark-explicit", 1.0, 2.05, with_kphys=False) > 1.1


# -- state vectors: the amplification matrix is the real step -----------------------


@pytest.mark.parametrize("name", ALL)
def test_amplification_matrix_reproduces_simulated_free_vibration(name):
    W, xi = 0.8, 0.03
    A = amplification_matrix(name, W, xi, substeps=3)
    model = StructuralModel(mass_kg=[1.0], damping_N_s_m=[[2 * xi * W]], stiffness_N_m=[[W * W]])
    integ = make_integrator(name, model, 1.0, substeps=3)
    integ.start(d0=[1.0], v0=[-0.4])
    x = integ.state_vector()
    for _ in range(12):
        integ.target(np.zeros(1))
        for k in range(1, integ.p + 1) if integ.substep_feedback else ():
            integ.substep_target(k, np.zeros(0))
        integ.complete(np.zeros(0))
        x_next = integ.state_vector()
        assert np.allclose(x_next, A @ x, rtol=1e-12, atol=1e-13)
        x = x_next


@pytest.mark.parametrize("name", ALL)
def test_set_state_vector_round_trip_in_hybrid_loop(name):
    model = StructuralModel(
        mass_kg=[2.0, 3.0],
        damping_N_s_m=[[0.5, -0.2], [-0.2, 0.4]],
        stiffness_N_m=[[40.0, -40.0], [-40.0, 70.0]],
        interface_dofs=[1],
    )
    integ = make_integrator(name, model, 0.05, substeps=3, physical_stiffness_N_m=[[20.0]])

    def step(n):
        d = integ.target(np.array([math.sin(0.3 * n), 0.0]))
        f = -20.0 * d[[1]]
        for k in range(1, integ.p + 1) if integ.substep_feedback else ():
            d = integ.substep_target(k, f)
            f = -20.0 * d[[1]]
        integ.complete(f)
        return integ.state_vector(), integ.d.copy()

    integ.start(d0=[0.01, -0.02], v0=[0.1, 0.0])
    for n in range(5):
        step(n)
    x = integ.state_vector()
    x1, d1 = step(5)
    integ.set_state_vector(x)
    x2, d2 = step(5)
    assert np.allclose(x1, x2, rtol=1e-13, atol=1e-15)
    assert np.allclose(d1, d2, rtol=1e-13, atol=1e-15)


def test_cdm_taylor_start_up():
    W = 0.6
    model = StructuralModel(mass_kg=[1.0], damping_N_s_m=[[0.1]], stiffness_N_m=[[W * W]])
    T = 0.5
    integ = make_integrator("cdm", model, T)
    integ.start(d0=[0.2], v0=[0.3], F0=[0.05])
    a0 = 0.05 - 0.1 * 0.3 - W * W * 0.2
    assert integ.a[0] == pytest.approx(a0, rel=1e-14)
    assert integ.d_prev[0] == pytest.approx(0.2 - T * 0.3 + 0.5 * T * T * a0, rel=1e-14)
    assert integ.target(np.zeros(1))[0] == pytest.approx(0.2 + T * 0.3 + 0.5 * T * T * a0)
