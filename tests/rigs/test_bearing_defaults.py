"""Mass-scaled bearing defaults (vlab.rigs.params; docs/actuator-calibration.md,
"Section 4.2 stability edge")."""

import pytest

from vlab.rigs.measure import BEARING_TEST_VELOCITIES_M_S
from vlab.rigs.params import (
    BEARING_DAMPING_N_S_M,
    BEARING_FRICTION_N,
    BEARING_REFERENCE_LINEAR_N_S_M,
    BEARING_REFERENCE_MASS_KG,
    CarriageSpec,
)


def _linear_equivalent(c: CarriageSpec) -> float:
    """Through-origin fit of F_c + c v over the section 3.2.5 velocities, N.s/m."""
    v = BEARING_TEST_VELOCITIES_M_S
    return c.damping_N_s_m + c.friction_N * sum(v) / sum(x * x for x in v)


def test_table_6_2_carriage_has_180_N_s_m_linear_equivalent():
    c = CarriageSpec(BEARING_REFERENCE_MASS_KG)
    assert _linear_equivalent(c) == pytest.approx(BEARING_REFERENCE_LINEAR_N_S_M, rel=1e-12)
    assert c.friction_N / c.damping_N_s_m == pytest.approx(0.2)  # the 1 N : 5 N.s/m split


@pytest.mark.parametrize("mass, fc, c, lin", [(45.0, 6.28, 31.41, 53.6),
                                              (85.0, 11.87, 59.33, 101.3),
                                              (105.0, 14.66, 73.29, 125.2)])
def test_bearings_scale_with_the_moving_mass(mass, fc, c, lin):
    spec = CarriageSpec(mass)
    assert spec.friction_N == pytest.approx(fc, abs=0.01)
    assert spec.damping_N_s_m == pytest.approx(c, abs=0.01)
    assert _linear_equivalent(spec) == pytest.approx(lin, abs=0.1)


def test_empty_carriage_constants_and_explicit_values_win():
    assert CarriageSpec(45.0).friction_N == BEARING_FRICTION_N
    assert CarriageSpec(45.0).damping_N_s_m == BEARING_DAMPING_N_S_M
    spec = CarriageSpec(45.0, friction_N=20.0, damping_N_s_m=100.0)
    assert (spec.friction_N, spec.damping_N_s_m) == (20.0, 100.0)
    assert CarriageSpec(85.0, friction_N=0.0).damping_N_s_m == pytest.approx(59.33, abs=0.01)
