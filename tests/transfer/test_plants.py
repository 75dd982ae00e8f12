"""The ideal plant: exact first-order-hold integration of the physical substructure."""

import numpy as np
import pytest

from vlab.hybrid.excitation import SineSweep
from vlab.transfer.plants import IdealPlant, NoPlant, physical_chain


def test_static_interface_stiffness_is_springs_in_series():
    ph = physical_chain([151.0], [290e3, 317e3], 10.0, 180.0)
    k_series = 290e3 * 317e3 / (290e3 + 317e3)
    assert ph.interface_stiffness()[0, 0] == pytest.approx(k_series, rel=1e-12)
    plant = IdealPlant(ph, 2e-4)
    plant.reset(np.array([0.002]))
    for _ in range(5):
        plant.command(np.array([0.002]))
        plant.advance()
    assert plant.measure().force_N[0] == pytest.approx(-k_series * 0.002, rel=1e-9)


def test_free_vibration_of_the_physical_mass_has_the_right_frequency():
    """Interface held, support stepped: the mass rings at sqrt((k1 + k2) / m)."""
    m, k1, k2 = 151.0, 290e3, 317e3
    ph = physical_chain([m], [k1, k2])
    step = 0.001
    plant = IdealPlant(ph, 2e-4, support_motion=lambda t: (np.array([step]), np.zeros(1)))
    plant.reset(np.zeros(1))
    plant._z[:] = 0.0  # start away from the new equilibrium
    xs = []
    for _ in range(20000):
        plant.command(np.zeros(1))
        plant.advance()
        xs.append(plant.internal_state()[0][0])
    x = np.array(xs) - k2 * step / (k1 + k2)
    omega = np.sqrt((k1 + k2) / m)
    t = 2e-4 * np.arange(1, 20001)
    exact = -k2 * step / (k1 + k2) * np.cos(omega * t)
    assert np.max(np.abs(x - exact)) < 1e-9


def test_support_sweep_reaches_the_interface_force():
    """Quasi-static sweep: the support pushes the interface with the series stiffness."""
    ph = physical_chain([151.0], [290e3, 317e3], 0.0, 5000.0)  # damped: start transient gone
    sweep = SineSweep(0.003, 0.1, 0.1, 100.0)
    plant = IdealPlant(ph, 2e-4, support_motion=sweep)
    plant.reset(np.zeros(1))
    f, s = [], []
    for _ in range(12500):  # 2.5 s, a quarter period of 0.1 Hz
        plant.command(np.zeros(1))
        plant.advance()
        f.append(plant.measure().force_N[0])
        s.append(sweep(plant.time_s)[0][0])
    k_series = 290e3 * 317e3 / (290e3 + 317e3)
    # support pushes the interface spring: force on the numerical side = +k_series * s
    assert f[-1] == pytest.approx(k_series * s[-1], rel=1e-3)


def test_no_plant_returns_zero_force_and_follows_the_command():
    plant = NoPlant(2, 2e-4)
    plant.reset(np.zeros(2))
    plant.command(np.array([1e-3, -2e-3]))
    plant.advance()
    y = plant.measure()
    assert np.all(y.force_N == 0.0)
    assert y.disp_m.tolist() == [1e-3, -2e-3]
