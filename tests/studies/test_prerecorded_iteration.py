"""Pre-recorded iteration with increasing amplitude (section 5.2.3.4, vlab/studies/prerecorded.py).

The fast test runs test A shortened to 6 s (the 0-10 Hz sweep in 6 s): the
iteration 0.5 -> 1.0 -> 1.0 against the one-pass procedure (constant at full
amplitude, then pre-recorded).  The slow test is the full 40 s test A with
0.25 -> 0.5 -> 1.0 -> 1.0.
"""

import numpy as np
import pytest

from vlab.core.errors import ScenarioError
from vlab.studies.prerecorded import amplitude_overrides, iterate_prerecorded

SHORT = ["duration_s=6"]


def _rms(stage):
    return stage.rms_crit["act1"]


def _check(iterated, one_pass):
    # every stage completed and produced a record
    assert all(s.status == "completed" and s.record_out is not None for s in iterated)
    assert [s.estimator for s in iterated] == ["constant"] + ["pre-recorded"] * (len(iterated) - 1)
    assert iterated[-1].scale == 1.0 and iterated[-1].record_in == iterated[-2].record_out
    # the records replace the constant 5 ms by a history that varies with the sweep
    lo, hi = iterated[-1].delay_ms["act1"]
    assert lo < 5.0 < hi
    # pre-recorded beats the constant inputs of the same scenario by a wide margin
    assert _rms(iterated[-1]) < 0.5 * _rms(one_pass[0])
    assert _rms(one_pass[1]) < 0.5 * _rms(one_pass[0])
    # the final full-amplitude iteration is not worse than the one-pass procedure
    assert _rms(iterated[-1]) <= 1.02 * _rms(one_pass[1])
    assert iterated[-1].mean_crit["act1"] <= 1.02 * one_pass[1].mean_crit["act1"]


def test_iteration_short_test_a(tmp_path):
    it = iterate_prerecorded("test-a", tmp_path / "it", scales=(0.5, 1.0), overrides=SHORT)
    one = iterate_prerecorded("test-a", tmp_path / "one", scales=(1.0,), overrides=SHORT)
    assert [s.scale for s in it] == [0.5, 1.0, 1.0] and len(one) == 2
    _check(it, one)
    # the records are the zero-phase-filtered playback input: finite, physical delays
    with np.load(it[-1].record_out) as z:
        assert np.all(np.isfinite(z["delay_s"])) and np.all(z["delay_s"] >= 0)
        assert 0.5 < np.median(z["amplitude_factor"]) < 1.5


def test_amplitude_overrides_and_bad_input():
    assert amplitude_overrides("test-a", 0.5) == ["excitation.amplitude_mm=1.0"]
    with pytest.raises(ScenarioError, match="scales"):
        amplitude_overrides("test-a", 0.0)
    with pytest.raises(ScenarioError, match="scales"):
        iterate_prerecorded("test-a", "/tmp/unused", scales=(1.0, 0.5))


@pytest.mark.slow
def test_iteration_full_test_a(tmp_path):
    it = iterate_prerecorded("test-a", tmp_path / "it", scales=(0.25, 0.5, 1.0))
    one = iterate_prerecorded("test-a", tmp_path / "one", scales=(1.0,))
    _check(it, one)
