"""The Chapter 7 column study: loops, stiffness, yielding, step limits, TMD (sections 7.4-7.5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vlab.core import ScenarioError
from vlab.studies.chapter7 import (
    command_oscillation,
    cycles_above,
    linear_reference,
    loop_energies,
    newmark_limit_s,
    run_case,
    run_study,
    storey_loops,
    storey_stiffness,
)

#: section 7.4: first- and second-storey stiffness read from Figure 7.8
K_REF_N_MM = (702.0, 693.0)


# ---------------------------------------------------------------- the analysis on known signals

def test_storey_loops_map_interface_forces_to_column_shears():
    """force_N = -4 F_cell; V2 = F_cell,2, V1 = F_cell,1 + F_cell,2 (beam equilibrium)."""
    k1, k2 = 702e3, 693e3
    x = np.column_stack([np.linspace(-0.01, 0.01, 50), np.linspace(-0.021, 0.021, 50)])
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    force = -4.0 * x @ K.T  # what the executive records (restoring, x4)
    drift, shear = storey_loops(x, force, 4.0)
    np.testing.assert_allclose(shear[:, 0], k1 * drift[:, 0], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(shear[:, 1], k2 * drift[:, 1], rtol=1e-12, atol=1e-9)
    k, r2 = storey_stiffness(drift[:, 0], shear[:, 0])
    assert k == pytest.approx(k1, rel=1e-9) and r2 == pytest.approx(1.0)


def test_loop_energy_of_an_elliptic_loop():
    """V = k x + c xdot on x = a sin(wt): E = pi c w a^2 per cycle, zeta_eq = c w / (2 k)."""
    k, c, a, w = 7e5, 3e3, 0.01, 2 * math.pi * 0.5
    t = np.arange(0, 7.0, 1e-3)
    x = a * np.sin(w * t)
    v = k * x + c * a * w * np.cos(w * t)
    e, z = loop_energies(x, v)
    assert e.size == 2  # upward crossings at 2, 4, 6 s -> 2 whole cycles
    np.testing.assert_allclose(e, math.pi * c * w * a**2, rtol=2e-3)
    zeta = math.pi * c * w * a**2 / (4 * math.pi * 0.5 * a * math.hypot(k * a, c * w * a))
    np.testing.assert_allclose(z, zeta, rtol=2e-3)
    assert storey_stiffness(x, v)[0] == pytest.approx(k, rel=0.01)


def test_cycles_above_threshold():
    t = np.arange(0, 10.0, 1e-3)
    x = 0.15 * np.exp(-t / 3) * np.sin(2 * math.pi * t)  # decaying, 1 Hz
    n_cyc, n_half = cycles_above(x, 0.1)
    # |x| > 0.1 while 0.15 exp(-t/3) > 0.1 -> t < 1.22 s: half-cycle peaks at 0.25, 0.75 s
    assert n_half == 2 and n_cyc == 1


def test_command_oscillation_separates_a_shift_from_an_oscillation():
    dt, T = 2e-4, 0.03
    t = np.arange(0, 8.0, dt)
    des = 0.01 * np.sin(2 * math.pi * 0.47 * t)[:, None]
    shifted = 0.01 * np.sin(2 * math.pi * 0.47 * (t + 0.008))[:, None]
    ringing = shifted + 2e-4 * np.sin(2 * math.pi * 8.0 * t)[:, None]  # 8 Hz < 1/(2T)
    assert command_oscillation(t, shifted, des, T)[0] < 0.05
    assert command_oscillation(t, ringing, des, T)[0] == pytest.approx(
        100 * 2e-4 / math.sqrt(2) / (0.01 / math.sqrt(2)), rel=0.05)


def test_newmark_limit_is_25_ms():
    """Shortest period 80 ms -> T_max = 2 / omega_max ~ 25 ms (section 7.4)."""
    assert 0.024 < newmark_limit_s() < 0.027


def test_linear_analysis_roof_peaks_and_tmd():
    """A linear analysis of the stated properties gives ~120 mm at 40 %, ~180 at 60 %."""
    r40, r60 = linear_reference(0.4), linear_reference(0.6)
    assert r40["peak_mm"]["floor20"] == pytest.approx(120.0, rel=0.03)
    assert r60["peak_mm"]["floor20"] == pytest.approx(1.5 * r40["peak_mm"]["floor20"], rel=1e-6)
    tmd = linear_reference(0.6, tmd=True)
    drop = 1 - tmd["peak_mm"]["floor20"] / r60["peak_mm"]["floor20"]
    assert 0.02 < drop < 0.08  # "about 5 %" (section 7.5.2)
    assert tmd["cycles_above_100mm"] <= r60["cycles_above_100mm"] / 3


def test_bad_case_key():
    with pytest.raises(ScenarioError, match="case"):
        run_case("40-15-cubic")


# ---------------------------------------------------------------- short hybrid runs

#: the short runs: past the 5.3 s pulse, where the column yields at 60 % (one loop closed)
SHORT_S = 6.6  # a whole number of 10, 20 and 30 ms steps


@pytest.fixture(scope="module")
def short():
    """6.6 s: 40 % and 60 % at 10 ms, poly3/Laguerre at 30 ms, Newmark explicit at 30 ms."""
    return run_study(["40-10-poly3", "60-10-poly3", "40-30-poly3", "40-30-laguerre", "nm-30"],
                     duration_s=SHORT_S, scheduler="synchronous")


def test_storey_stiffness_from_the_40pc_loops(short):
    r = short["40-10-poly3"]
    assert r.status == "completed"
    assert r.peak_shear_kN[0] > 3.0  # loops several kN wide
    for k, k_ref, r2 in zip(r.stiffness_N_mm, K_REF_N_MM, r.stiffness_r2, strict=True):
        assert k == pytest.approx(700.0, rel=0.10)
        assert k == pytest.approx(k_ref, rel=0.03)
        assert r2 > 0.99
    assert r.plastic_rotation_mrad == (0.0, 0.0)  # 40 %: elastic (first yield ~8 kN)
    assert max(r.zeta_eq_max) < 0.01  # closed loops
    lin = linear_reference(0.4, duration_s=SHORT_S)  # the hybrid loop = the linear building
    for floor in ("floor1", "floor2", "floor20"):
        assert r.peak_mm[floor] == pytest.approx(lin["peak_mm"][floor], rel=0.02)


def test_figure_7_8_loops_open_and_soften_at_60pc(short):
    """The numbers of Figure 7.8 (``benchmarks/chapter7.py --figures``), from the arrays it draws.

    Section 7.4: at 60 % "the specimen starts to undergo slight yielding and
    hysteresis"; the 40 % loops are linear at 702 / 693 N/mm.
    """
    r40, r60 = short["40-10-poly3"], short["60-10-poly3"]
    assert r40.status == r60.status == "completed"
    for j, k_ref in enumerate(K_REF_N_MM):
        x40, v40 = r40.arrays["drift_m"][:, j], r40.arrays["shear_N"][:, j]
        x60, v60 = r60.arrays["drift_m"][:, j], r60.arrays["shear_N"][:, j]
        e40, z40 = loop_energies(x40, v40)
        e60, z60 = loop_energies(x60, v60)
        assert e60.max() > 10 * e40.max()  # the loop opens (45 J against 0.2 J over 40 s)
        assert z60[np.argmax(e60)] > 0.01 > 0.002 > z40[np.argmax(e40)]
        k40 = storey_stiffness(x40, v40)[0]
        i40, i60 = np.argmax(np.abs(x40)), np.argmax(np.abs(x60))
        sec40, sec60 = v40[i40] / x40[i40], v60[i60] / x60[i60]
        assert 1e-3 * k40 == pytest.approx(k_ref, rel=0.03)
        assert sec40 == pytest.approx(k40, rel=0.01)  # 40 %: the peak lies on the linear branch
        assert sec60 < 0.93 * sec40  # 60 %: softened past first yield (~11 %)
        assert r60.shear_at_zero_drift_kN[j] > 10 * r40.shear_at_zero_drift_kN[j]
    assert min(r60.plastic_rotation_mrad) > 1.0 and r40.plastic_rotation_mrad == (0.0, 0.0)


def test_newmark_explicit_aborts_at_30ms_chang_runs(short):
    nm = short["nm-30"]
    assert nm.status == "aborted" and nm.abort_time_s < 3.0  # beyond the 25 ms limit: diverges
    for key in ("40-30-poly3", "40-30-laguerre"):
        r = short[key]
        assert r.status == "completed" and r.sim_duration_s == pytest.approx(SHORT_S, abs=1e-3)
        assert max(r.rms_crit_pct) < 5.0
        # as accurate as at 10 ms: same roof peak within 2 %
        assert r.peak_mm["floor20"] == pytest.approx(short["40-10-poly3"].peak_mm["floor20"],
                                                     rel=0.02)


def test_poly3_oscillates_more_than_laguerre_at_30ms(short):
    p3, lg = short["40-30-poly3"].oscillation_pct, short["40-30-laguerre"].oscillation_pct
    assert p3[0] > 1.1 * lg[0]  # actuator 1: the command rings around the desired signal
    assert p3[1] > lg[1]


# ---------------------------------------------------------------- the 40 s record

@pytest.fixture(scope="module")
def full():
    return run_study(["40-10-poly3", "60-10-poly3", "60-30-laguerre", "60-30-laguerre-tmd"])


@pytest.mark.slow
def test_60pc_loop_opens_and_the_column_yields(full):
    r40, r60 = full["40-10-poly3"], full["60-10-poly3"]
    assert r40.status == r60.status == "completed"
    assert r60.plastic_rotation_mrad[0] > 0.0 and r40.plastic_rotation_mrad == (0.0, 0.0)
    assert r60.peak_shear_kN[0] > 9.0  # past the ~8 kN first yield
    assert r60.loop_energy_max_J[0] > 2.0 * r40.loop_energy_max_J[0]
    assert r60.zeta_eq_max[0] > r40.zeta_eq_max[0]
    for r in (r40, r60):  # the linear part of the loops stays ~700 N/mm
        for k in r.stiffness_N_mm:
            assert k == pytest.approx(700.0, rel=0.10)


@pytest.mark.slow
def test_tmd_reduces_large_cycles(full):
    off, on = full["60-30-laguerre"], full["60-30-laguerre-tmd"]
    assert off.status == on.status == "completed"
    assert on.peak_mm["floor20"] < off.peak_mm["floor20"]
    assert on.cycles_above_100mm <= off.cycles_above_100mm / 2
    assert on.peak_mm["tmd"] > on.peak_mm["floor20"]  # the damper mass swings past the roof
