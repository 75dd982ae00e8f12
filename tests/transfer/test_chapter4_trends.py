"""Chapter 4 trends emerge from the actuator physics (section 4.4, docs/actuator-calibration.md).

Quick (shortened) sweeps; the studies run on a real Dask process pool.
Signs and rough magnitudes only -- no fit to single numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from vlab.studies.actuator import STUDIES, run_case, run_study, window_stats


@pytest.fixture(scope="module")
def table41():
    return {r.label: r for r in run_study("table-4.1", quick=True, scheduler="synchronous")}


def test_bare_actuator_delay_and_amplitude_factor_table_4_1(table41):
    for r in table41.values():
        assert r.status == "completed"
        assert 4.5 < r.delay_mean_ms < 6.0           # "4.5-6 ms for a well-tuned system"
        assert 0.97 < r.amplitude_factor_mean < 1.03
    # piston position: no significant effect on the mean delay
    pos = [table41[k].delay_mean_ms for k in ("central, 5 mm", "20 mm inwards, 5 mm",
                                              "40 mm outwards, 5 mm")]
    assert np.ptp(pos) < 0.2
    # smaller oscillations: worse delay, in mean and in spread
    small, big = table41["40 mm outwards, 1 mm"], table41["40 mm outwards, 5 mm"]
    assert small.delay_mean_ms > big.delay_mean_ms
    assert small.delay_std_ms > 1.5 * big.delay_std_ms


def test_higher_proportional_gain_lowers_delay_and_spread():
    res = run_study("p-gain", quick=True, scheduler="synchronous")
    mean = [r.delay_mean_ms for r in res]
    std = [r.delay_std_ms for r in res]
    assert mean[0] > mean[1] > mean[2]
    assert std[0] > std[2]


def test_delay_grows_about_1_2_ms_per_kN_per_mm():
    res = run_study("stiffness", quick=True, scheduler="synchronous")
    k = np.array([r.x for r in res])
    d = np.array([r.delay_mean_ms for r in res])
    assert np.all(np.diff(d) > 0)
    slope = np.polyfit(k, d, 1)[0]
    assert 0.6 < slope < 2.4


def test_delay_grows_with_mean_load():
    res = run_study("mean-load", quick=True, scheduler="synchronous")
    d = np.array([r.delay_mean_ms for r in res])
    load = np.array([r.mean_load_N for r in res])
    assert load[0] == pytest.approx(1.7e3, rel=0.1) and load[-1] == pytest.approx(7.6e3, rel=0.1)
    assert np.all(np.diff(d) > 0)
    assert 0.3 < d[-1] - d[0] < 2.0                   # "just under 1 ms" from 17 % to 76 %
    assert d[-1] - d[-2] > d[1] - d[0] - 0.05         # larger effect at high loads


@pytest.mark.slow
def test_sdof_properties_barely_matter_table_4_3():
    cases = [c for c in STUDIES["sdof"] if c.label in
             ("104 kg, 65 N/mm", "47 kg, 24 N/mm", "bare actuator")]
    d = [run_case(c, quick=True).delay_mean_ms for c in cases]
    assert np.ptp(d) < 0.6


def test_amplitude_factor_varies_most_at_resonance():
    """Figure 4.9: the amplitude factor varies most while passing the 5.9 Hz resonance."""
    (r,) = run_study("resonance", quick=True, scheduler="synchronous")

    def af_std(f):
        return window_stats(r, f, 0.6)["amplitude_factor_std"]
    # a fast (quick) sweep rings the specimen up just past f_n: take the worse of the two windows
    during = max(af_std(5.9), af_std(7.0))
    assert during > 2.0 * af_std(4.0) and during > 2.0 * af_std(11.0)


@pytest.mark.slow
def test_active_opposition_spoils_consistency_not_the_mean():
    still, opposed = run_study("opposition", quick=True, scheduler="synchronous")
    assert abs(opposed.zc_delay_mean_ms - still.zc_delay_mean_ms) < 0.6
    assert opposed.zc_delay_std_ms > 1.5 * still.zc_delay_std_ms
