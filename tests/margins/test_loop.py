"""The linearised loop against constructions it does not share code with.

:func:`vlab.studies.chapter6.loop_spectral_radius` builds the section 6.8.2 loop by
hand (the physical mass integrated exactly under the cubic command, a pure lag);
:func:`vlab.margins.loop.linear_loop` steps the executive's own tasks on a linear
plant.  Their spectral radii must agree; so must the factorised and the
brute-force constructions of the main-step map, and a run of the executive on the
linear plant must grow at the rate the map predicts.
"""

from __future__ import annotations

import numpy as np
import pytest

from vlab.hybrid.linearise import main_step_map
from vlab.margins.loop import linear_loop
from vlab.studies import chapter6 as c6
from vlab.transfer.linear import delay_line


@pytest.mark.parametrize(("scheme", "T_ms", "lag_ms"), [("osm", 20.0, 0.0), ("chang", 25.0, 1.0)])
def test_loop_matches_the_hand_built_section_6_8_2_loop(scheme, T_ms, lag_ms):
    ours = linear_loop("mdof50", [f"integrator={scheme}", f"main_step_ms={T_ms}"],
                       delay_s=lag_ms * 1e-3).mode()
    theirs = c6.loop_spectral_radius(scheme, T_ms * 1e-3, lag_s=lag_ms * 1e-3)
    # the executive samples the cubic at 0.2 ms sub-steps; the hand-built loop is exact
    assert ours.rho == pytest.approx(theirs.rho, abs=5e-4)
    assert ours.frequency_hz == pytest.approx(theirs.frequency_hz, abs=0.05)


def test_factorised_map_is_the_brute_force_map():
    loop = linear_loop("delay-estimate", ["compensation.delay_ms=3.0"], delay_s=4.7e-3,
                       amplitude=0.98)
    exe = loop.experiment.executive
    for open_loop in (False, True):
        fast, _ = main_step_map(exe, open_loop=open_loop)
        slow, _ = main_step_map(exe, open_loop=open_loop, brute_force=True)
        assert np.max(np.abs(fast.A - slow.A)) < 1e-8 * np.max(np.abs(slow.A))


def test_a_run_on_the_linear_plant_grows_at_the_predicted_rate():
    # estimate 1.5 ms against 4.7 ms: the 7.9 Hz second mode grows.  A 10 Hz sine seeds
    # it; its amplitude is read at the mode's frequency over 2 s windows
    loop = linear_loop("delay-estimate", ["compensation.delay_ms=1.5", "duration_s=14",
                                          "excitation.f_start_hz=10.0", "excitation.f_end_hz=10.0",
                                          "excitation.amplitude_mm=1e-5"],
                       delay_s=4.7e-3, amplitude=1.0)
    mode = loop.mode()
    assert mode.growth_per_s > 0.3 and 7.8 < mode.frequency_hz < 8.0
    res = loop.experiment.executive.run(14.0)
    assert res.status == "completed"
    d, t = res.d_act[:, 0], res.time_s
    starts = np.arange(2.0, 13.0, 2.0)
    amps = [abs(np.sum(d[w] * np.exp(-2j * np.pi * mode.frequency_hz * t[w])))
            for w in ((t >= a) & (t < a + 2.0) for a in starts)]
    rate = np.polyfit(starts, np.log(amps), 1)[0]
    assert rate == pytest.approx(mode.growth_per_s, rel=0.03)


def test_delay_line_is_a_pure_delay_with_amplitude():
    lm = delay_line(0.5e-3, 0.9, 0.2e-3)  # 2.5 sub-steps
    x = np.zeros(lm.A.shape[0])
    c = np.sin(np.arange(40) * 0.2)
    out = []
    for ck in c:
        out.append((lm.C @ x + lm.D @ [ck])[0])
        x = lm.A @ x + lm.B @ [ck]
    k = np.arange(3, 40)
    expect = 0.9 * (0.5 * c[k - 2] + 0.5 * c[k - 3])
    assert np.allclose(np.array(out)[k], expect)
