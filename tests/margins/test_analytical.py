"""The analytical margins against the classical results they must reproduce.

* an uncompensated delay is the negative damping ``k tau`` of a spring specimen
  (Horiuchi et al. 1996; section 2.3.1 of the reference);
* the third-order polynomial extrapolator's ``omega tau`` bounds (section 2.3.2:
  below 0.5 accurate, beyond about 1.5 unstable);
* an explicit scheme's step limit ``T < 2 / omega`` (section 6.4);
* gain/phase margins and the spectral radius agree on the verdict.
"""

from __future__ import annotations

import math
from pathlib import Path

import control
import numpy as np
import pytest

from vlab.compensation.predictors import make_predictor
from vlab.margins.analytical import analytical_edge, critical_delay_mismatch, loop_margins
from vlab.margins.loop import linear_loop

SDOF = str(Path(__file__).parent / "data" / "sdof-spring.toml")
M_KG, K_NUM, K_PHYS, C_NUM = 100.0, 100e3, 100e3, 178.9  # the scenario file's values
OMEGA = math.sqrt((K_NUM + K_PHYS) / M_KG)  # 44.7 rad/s


def test_uncompensated_delay_is_negative_damping_k_tau():
    under = critical_delay_mismatch(SDOF, span_s=5e-3, tol_s=1e-6, sides=("under",))["under"]
    tau_crit = -under.critical
    assert tau_crit == pytest.approx(C_NUM / K_PHYS, rel=0.01)  # 1.79 ms
    assert under.frequency_hz == pytest.approx(OMEGA / (2 * math.pi), rel=0.01)
    for tau in (2.5e-3, 4e-3):  # growth rate = (k tau - c) / 2m
        growth = linear_loop(SDOF, delay_s=tau).mode().growth_per_s
        assert growth == pytest.approx((K_PHYS * tau - C_NUM) / (2 * M_KG), rel=0.04)


def test_poly3_extrapolator_omega_tau_bounds_of_section_2_3_2():
    # delay-spaced points (T = tau): the extrapolated spring force is k G(theta) x,
    # G = H(e^{i theta}) e^{-i theta}, theta = omega tau; Im G < 0 is negative damping
    pred = make_predictor("poly3", 1.0, 1, np.zeros(1))
    lm = pred.linear_model(delay_s=1.0, amplitude_factor=1.0)
    sys = control.ss(lm.A, lm.B, lm.C, lm.D, lm.dt_s)
    theta = np.linspace(0.05, 2.0, 400)
    G = np.squeeze(sys(np.exp(1j * theta))) * np.exp(-1j * theta)
    late = theta > 0.5  # below, Im G is O(theta^5): rounding decides its sign
    crossing = theta[late][np.argmax(G.imag[late] < 0)]
    assert 1.45 < crossing < 1.65  # "below 1.5 for stable calculations"
    assert np.all(np.abs(G[theta <= 0.5] - 1) < 0.065)  # "below 0.5 for accurate": 6 % at 0.5
    assert np.max(np.abs(G[(theta > 0.9) & (theta < 1.5)] - 1)) > 0.25


def test_newmark_explicit_step_limit_two_over_omega():
    edge = analytical_edge(SDOF, "main_step_ms", 20.0, 60.0, tol=0.2)
    assert edge.stable_side == "below"
    assert edge.critical * 1e-3 == pytest.approx(2.0 / OMEGA, rel=0.03)  # 44.7 ms


def test_gain_and_phase_margins_agree_with_the_spectral_radius():
    cases = {}
    for est in (4.7, 3.0, 2.0):
        loop = linear_loop("delay-estimate", [f"compensation.delay_ms={est}"],
                           delay_s=4.7e-3, amplitude=1.0)
        cases[est] = (loop.mode().rho, loop_margins(loop))
    for rho, m in cases.values():
        assert m["open_loop_stable"]
        assert (rho < 1.0) == (m["gain_margin"] > 1.0) == (m["phase_margin_deg"] > 0.0)
    # the delay margin at matched compensation is the tolerated under-compensation
    under = critical_delay_mismatch("delay-estimate", ["compensation.delay_ms=4.7"],
                                    span_s=4e-3, tol_s=4e-5, sides=("under",))["under"]
    assert cases[4.7][1]["delay_margin_s"] == pytest.approx(-under.critical, rel=0.05)
    # the mode that goes unstable is the second mode of the 2-DOF system (7.86 Hz)
    assert under.frequency_hz == pytest.approx(7.86, abs=0.1)


def test_open_and_closed_loop_maps_agree():
    loop = linear_loop("delay-estimate", ["compensation.delay_ms=3.0"], delay_s=4.7e-3,
                       amplitude=1.0)
    ol, cl = loop.open, loop.closed
    assert np.max(np.abs(ol.A + ol.B @ ol.C - cl.A)) < 1e-9 * np.max(np.abs(cl.A))


def test_no_edge_reports_the_dominant_mode_and_flags_one_outside_the_identified_band():
    from vlab.margins.analytical import _out_of_band, bisect_edge
    from vlab.margins.loop import Mode

    def rho(x):  # unstable everywhere, at 443 Hz
        return Mode(rho=1.15 + 0.01 * x, frequency_hz=443.0, growth_per_s=140.0)

    edge = bisect_edge(rho, 1.0, 2.0, 0.05)
    assert edge.critical is None and edge.frequency_hz == 443.0
    assert edge.rho_lo == pytest.approx(1.16) and edge.rho_hi == pytest.approx(1.17)
    flagged = _out_of_band(edge, [0.5, 12.0])
    assert "unstable at every point" in flagged.reason and "443 Hz" in flagged.reason
    assert "0.5-12 Hz" in flagged.reason
    assert _out_of_band(edge, []) == edge  # an ideal plant: no identified band
    inside = bisect_edge(lambda x: Mode(rho=x, frequency_hz=8.0, growth_per_s=0.0), 0.5, 1.5, 0.01)
    assert inside.critical == pytest.approx(1.0, abs=0.01)
    assert _out_of_band(inside, [0.5, 12.0]) == inside  # 8 Hz lies inside the band


@pytest.mark.slow
def test_test_c_is_identified_at_small_signal_and_its_linear_loop_flagged():
    """Test C (section 5.3.4): the 3 mm identification sweep trips the rig (the held
    actuator and the carriage form a lightly damped in-phase mode), so the loop is
    identified at 0.1 mm.  Poly3 extrapolating 9 main steps (Eq. 5.1) excites the main
    step's Nyquist band, which a pure delay passes and the actuator filters: the linear
    loop is unstable at a mode far above the identified band, and the edge says so."""
    loop = linear_loop("test-c")
    assert loop.notes["small_signal"]["amplitude_m"] == pytest.approx(1e-4)
    assert "force limit" in loop.notes["small_signal"]["why"]
    delays = loop.notes["identified"]["delay_s"]
    assert all(5.5e-3 < d < 8.0e-3 for d in delays)  # small signal: shorter than 9 ms
    mode = loop.mode()
    assert mode.rho > 1.0 and mode.frequency_hz > 200.0
    edge = analytical_edge("test-c", "rig.stiffness_scale", 1.0, 2.0, scan=1, tol=0.5)
    assert edge.critical is None and "far above the band" in edge.reason


def test_a_key_the_scenario_leaves_unset_is_bisected_without_an_own_value():
    """``rig.stiffness_scale`` is unset in delay-estimate: the scan runs from the low end.
    With the compensated delay equal to the actual one (4.7 ms, section 4.2) a stiffer
    or softer specimen spring stays stable."""
    edge = analytical_edge("delay-estimate", "rig.stiffness_scale", 0.5, 2.0, scan=1, tol=0.5,
                           delay_s=4.7e-3, amplitude=1.0)
    assert edge.critical is None and edge.reason == "stable at every point of the range"
    assert edge.rho_lo < 1.0 and edge.rho_hi < 1.0
