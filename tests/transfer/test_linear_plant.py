"""A linear plant with zero delay and unit gain on the ideal plant's substructure is that plant."""

from __future__ import annotations

import numpy as np

from vlab.transfer.linear import LinearPlant, delay_line
from vlab.transfer.plants import IdealPlant, physical_chain


def _pair(delay_s=0.0, amplitude=1.0):
    phys = physical_chain([151.0], [290e3, 317e3], spring_damping_N_s_m=10.0,
                          absolute_damping_N_s_m=5.0)
    t = 2e-4
    ideal = IdealPlant(phys, t)
    lin = LinearPlant(delay_line(delay_s, amplitude, t), ideal.linear_model(), t)
    return ideal, lin


def _drive(plant, c):
    out = []
    for ck in c:
        plant.command(np.array([ck]))
        plant.advance()
        y = plant.measure()
        out.append((y.disp_m[0], y.force_N[0]))
    return np.array(out)


def test_zero_delay_linear_plant_is_the_ideal_plant():
    ideal, lin = _pair()
    c = 2e-3 * np.sin(2 * np.pi * 7.0 * np.arange(2000) * 2e-4)
    a, b = _drive(ideal, c), _drive(lin, c)
    assert np.max(np.abs(a - b) / (np.abs(a).max(axis=0) + 1e-30)) < 1e-9
    # a 12 Hz resonance of the 151 kg mass on 607 N/mm: the force is not just k u
    assert np.max(np.abs(a[:, 1] + 290e3 * a[:, 0])) > 1.0


def test_delayed_linear_plant_lags_by_the_delay_and_scales():
    _, lin = _pair(delay_s=1e-3, amplitude=0.9)
    c = 2e-3 * np.sin(2 * np.pi * 3.0 * np.arange(1000) * 2e-4)
    d = _drive(lin, c)[:, 0]
    assert np.allclose(d[5:], 0.9 * c[:-5], atol=1e-15)  # 1 ms = 5 sub-steps
