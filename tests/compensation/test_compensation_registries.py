"""Predictor / estimator / outer-loop registries (chapter 5) and the keys derived from them."""

from __future__ import annotations

import numpy as np
import pytest

from vlab.compensation import _params
from vlab.compensation.registry import ESTIMATORS, OUTER_LOOPS, make_estimator
from vlab.core.errors import ScenarioError
from vlab.core.protocols import OuterLoop

#: the ``[compensation]`` keys of each algorithm as written by hand before the registries
LEGACY_ALGORITHM_KEYS = {
    "lsq": {"lsq_order", "lsq_points"},
    "laguerre": {"laguerre_order", "laguerre_alpha_per_s"},
    "darby": {"darby_cp_s_per_m", "darby_cv_s_per_m", "amplitude_gain",
              "amplitude_threshold_mm", "amplitude_sides"},
    "modified-darby": {"darby_cv_s_per_m", "darby_gain", "amplitude_gain",
                       "amplitude_threshold_mm", "amplitude_sides"},
    "zero-crossing": {"zc_threshold_mm", "zc_hysteresis_mm", "zc_gain", "zc_max_delay_ms"},
    "pre-recorded": {"record", "record_cutoff_hz", "record_poles"},
    "mcsmd": {"mcsmd_alpha", "mcsmd_beta_ratio", "mcsmd_order", "mcsmd_actuator_ms",
              "mcsmd_reference_ms", "mcsmd_zeta", "mcsmd_lead_ms", "mcsmd_gain_limit",
              "mcsmd_unit_mm"},
    "ats": {"ats_window_s", "ats_filter_hz", "ats_update_every", "ats_start_s", "ats_a1_max_s",
            "ats_a2_max_s2"},
    "ff-pi": {"ff_lowpass_hz", "ff_kp", "ff_ki", "ff_integral_limit_mm"},
}


def test_the_derived_key_tables_equal_the_hand_written_ones():
    assert {k: set(v) for k, v in _params.ALGORITHM_KEYS.items()} == LEGACY_ALGORITHM_KEYS
    assert _params.LIMIT_KEYS == {"delay_min_ms", "delay_max_ms", "amplitude_min",
                                  "amplitude_max", "max_delay_step_ms", "max_amplitude_step"}
    assert _params.GENERAL_KEYS == {"predictor", "estimator", "delay_ms", "amplitude_factor"}


def test_mcsmd_is_an_outer_loop_chosen_by_the_estimator_key():
    """``compensation.estimator = "mcsmd"`` (section 5.2.4) builds an OuterLoop."""
    assert "mcsmd" in OUTER_LOOPS and "mcsmd" not in ESTIMATORS
    assert OUTER_LOOPS.key == ESTIMATORS.key == "compensation.estimator"
    ctrl = make_estimator("mcsmd", {"delay_ms": 5.0}, 2, 5e-3)
    assert isinstance(ctrl, OuterLoop)
    assert set(ctrl.gains()) == {"mcsmd_KR"}
    np.testing.assert_array_equal(ctrl.gains()["mcsmd_KR"], ctrl.K_RE)


def test_an_unknown_estimator_lists_estimators_and_outer_loops():
    with pytest.raises(ScenarioError) as err:
        make_estimator("kalman", {}, 1, 5e-3)
    assert err.value.key == "compensation.estimator"
    assert "'zero-crossing'" in err.value.reason and "'mcsmd'" in err.value.reason


def test_zero_crossing_declares_its_own_step_limits():
    """Per-crossing limits (5 ms, 0.05) against per-main-step ones (1 ms, 0.01), section 5.2.3."""
    est = make_estimator("zero-crossing", {}, 1, 5e-3)
    darby = make_estimator("darby", {}, 1, 5e-3)
    assert est.limits.max_delay_step_s == pytest.approx(5e-3)
    assert est.limits.max_amplitude_step == pytest.approx(0.05)
    assert darby.limits.max_delay_step_s == pytest.approx(1e-3)
    assert darby.limits.max_amplitude_step == pytest.approx(0.01)
