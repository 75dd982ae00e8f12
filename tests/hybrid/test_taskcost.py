"""Task-cost models (section 6.2, 6.6, 6.7): DSP calibration to Tables 6.3/6.4, latency, errors."""

import math

import numpy as np
import pytest

from vlab.core.errors import ScenarioError
from vlab.hybrid.taskcost import (
    DSP_SUBSTEP_TOL_US,
    DSP_TURNAROUND_TOL_US,
    SUBSTEP_FEEDBACK,
    SUBSTEP_OVERRUN_NDOF,
    TABLE_6_3,
    TABLE_6_4,
    TABLE_6_4_NDOF,
    TABLE_6_7,
    TABLE_SUB_STEP_S,
    DSPCost,
    MeasuredCost,
    ZeroCost,
    dsp_calibration,
    latency_from_turnaround,
    make_task_cost,
    turnaround_s,
)
from vlab.numerical.integrators import INTEGRATORS

t = TABLE_SUB_STEP_S
DSP = DSPCost()


def simulate_turnaround(work_s, sub_s, sub_step_s):
    """Figure 6.1 tick by tick: the sub-step task first, the main-step task in what is left."""
    left, tick = work_s, 0
    while True:
        free = sub_step_s - sub_s
        if left <= free + 1e-15:
            return tick * sub_step_s + sub_s + left
        left -= free
        tick += 1


def test_scheme_names_are_the_integrator_registry():
    assert set(TABLE_6_4) | {"cdm"} == set(INTEGRATORS)
    assert SUBSTEP_FEEDBACK == {n for n, e in INTEGRATORS.items() if e.factory.substep_feedback}
    for name in INTEGRATORS:
        assert dsp_calibration(name).calibrated == (name != "cdm")


def test_table_6_3_is_the_10_dof_column_of_table_6_4():
    i = TABLE_6_4_NDOF.index(10)
    for scheme, (sub, main) in TABLE_6_3.items():
        assert (TABLE_6_4[scheme][0][i], TABLE_6_4[scheme][1][i]) == (sub, main)


@pytest.mark.parametrize("scheme", list(TABLE_6_4))
def test_dsp_model_reproduces_table_6_4(scheme):
    subs, mains, extrap = TABLE_6_4[scheme]
    for n, s_us, c_us, k in zip(TABLE_6_4_NDOF, subs, mains, extrap, strict=True):
        tm = DSP.timing(scheme, n)
        if c_us is None:  # "N/A, task overrun"
            assert tm.overrun is not None and tm.overrun.startswith("sub-step task overrun")
            continue
        assert tm.overrun is None
        assert abs(tm.turnaround_s * 1e6 - c_us) <= DSP_TURNAROUND_TOL_US
        assert abs(tm.sub_cpu_s * 1e6 - s_us) <= DSP_SUBSTEP_TOL_US
        assert tm.latency_substeps == k  # the table's extrapolation counts


def test_table_6_3_cpu_times_at_10_dofs():
    for scheme, (sub, main) in TABLE_6_3.items():
        tm = DSP.timing(scheme, 10)
        assert abs(tm.turnaround_s * 1e6 - main) <= DSP_TURNAROUND_TOL_US
        assert abs(tm.sub_cpu_s * 1e6 - sub) <= DSP_SUBSTEP_TOL_US
        assert tm.latency_substeps == 0  # "all tasks ... without requiring any extrapolation"


@pytest.mark.parametrize("scheme", list(INTEGRATORS))
def test_cost_increases_with_dofs(scheme):
    ns = range(1, 61)
    timings = [DSP.timing(scheme, n) for n in ns]
    ok = [tm for tm in timings if tm.overrun is None]
    c = np.array([tm.turnaround_s for tm in ok])
    assert np.all(np.diff(c) > 0)
    assert np.all(np.diff([tm.latency_substeps for tm in ok]) >= 0)
    # once the tasks overrun, they overrun for every larger model
    first = next((i for i, tm in enumerate(timings) if tm.overrun), len(timings))
    assert all(tm.overrun for tm in timings[first:])


def test_overruns_where_the_thesis_reports_them():
    # section 6.7: the sub-step feedback schemes overrun from 20 DOFs, the others reach 50
    for scheme in TABLE_6_4:
        first = next((n for n in range(1, 51) if DSP.timing(scheme, n).overrun), None)
        if scheme in SUBSTEP_FEEDBACK:
            assert first == SUBSTEP_OVERRUN_NDOF
        else:
            assert first is None
    # at 50 DOFs (section 6.8): Newmark explicit solves within 4 sub-steps, Chang within 7,
    # the OSMs need 8; every one of the four extrapolates
    at50 = {s: DSP.timing(s, 50).latency_substeps for s in ("newmark-explicit", "chang", "osm")}
    assert at50 == {"newmark-explicit": 3, "chang": 6, "osm": 7}
    assert DSP.timing("cdm", 50).latency_substeps == at50["newmark-explicit"]


def test_table_6_7_predicted_by_pre_emption():
    """Heavier sub-step task (Laguerre, Table 6.7): the counts follow without refitting."""
    for scheme, (sub_us, c_us, k) in TABLE_6_7.items():
        extra_s = (sub_us - dsp_calibration(scheme).sub_at(50)) * 1e-6
        tm = DSPCost(substep_extra_s=extra_s).timing(scheme, 50)
        assert tm.latency_substeps == k
        assert tm.turnaround_s * 1e6 == pytest.approx(c_us, rel=0.03)
    # a single added sub-step task (no pre-emption) would leave the OSM at 7, not 8
    sub_us, c_us, k = TABLE_6_7["osm"]
    c_no_pre = TABLE_6_4["osm"][1][-1] + (sub_us - dsp_calibration("osm").sub_at(50))
    assert latency_from_turnaround(c_no_pre * 1e-6, t) == k - 1


def test_turnaround_matches_a_tick_by_tick_simulation():
    rng = np.random.default_rng(3)
    for _ in range(200):
        s = rng.uniform(0.0, 0.9) * t
        w = rng.uniform(1e-7, 30 * t)
        assert turnaround_s(w, s, t) == pytest.approx(simulate_turnaround(w, s, t), rel=1e-9)
    assert turnaround_s(1e-4, t, t) == math.inf


def test_latency_rule_on_sub_step_boundaries():
    assert latency_from_turnaround(0.5 * t, t) == 0
    assert latency_from_turnaround(t, t) == 0  # ready exactly at the first sub-step
    assert latency_from_turnaround(1.01 * t, t) == 1
    with pytest.raises(ValueError):
        latency_from_turnaround(math.inf, t)


def test_measured_cost_scales_with_the_factor():
    w, s = 300e-6, 20e-6
    base = MeasuredCost(1.0).timing("osm", 3, w, s)
    assert base.turnaround_s == pytest.approx(w + 2 * s)
    assert base.latency_substeps == 1
    prev = 0
    for scale in (0.5, 1.0, 2.0, 4.0):
        tm = make_task_cost("measured", scale=scale).timing("osm", 3, w, s)
        assert tm.main_work_s == pytest.approx(scale * w)
        assert tm.sub_cpu_s == pytest.approx(scale * s)
        assert tm.turnaround_s == pytest.approx(simulate_turnaround(scale * w, scale * s, t))
        assert tm.latency_substeps >= prev
        prev = tm.latency_substeps
    assert prev == latency_from_turnaround(simulate_turnaround(4 * w, 4 * s, t), t) == 9


def test_overrun_reasons_and_zero_cost():
    m = MeasuredCost(1.0)  # T = 5 ms, p = 25
    tm = m.timing("osm", 3, 1e-4, 1.2 * t)
    assert tm.overrun.startswith("sub-step task overrun") and tm.latency_substeps == 25
    tm = m.timing("osm", 3, 5.1e-3, 0.0)  # not ready even for the main point itself
    assert tm.overrun.startswith("main-step task overrun") and tm.latency_substeps == 25
    tm = m.timing("osm", 3, 4.9e-3, 0.0)  # ready for the last sub-step, the main point
    assert tm.overrun is None and tm.latency_substeps == 24
    z = ZeroCost(scale=3.0)
    assert z.timing("caam", 50, 1.0, 1.0).latency_substeps == 0


@pytest.mark.parametrize(
    ("kind", "params", "key"),
    [
        ("measured", {"scale": 0.0}, "tasks.cost_scale"),
        ("measured", {"scale": -2.0}, "tasks.cost_scale"),
        ("dsp", {"scale": float("nan")}, "tasks.cost_scale"),
        ("none", {"scale": "fast"}, "tasks.cost_scale"),
        ("dsp", {"scale": True}, "tasks.cost_scale"),
        ("gpu", {}, "tasks.cost_model"),
        ("dsp", {"substep_extra_s": -1e-6}, "tasks.substep_extra_us"),
        ("measured", {"substep_extra_s": 1e-5}, "tasks.substep_extra_us"),
        ("dsp", {"turbo": 1}, "tasks.turbo"),
        ("dsp", {"main_step_s": 5.1e-3}, "main_step_ms"),
        ("dsp", {"sub_step_s": 0.0}, "sub_step_ms"),
    ],
)
def test_bad_values_name_the_key(kind, params, key):
    with pytest.raises(ScenarioError) as exc:
        make_task_cost(kind, **params)
    assert exc.value.key == key
    assert str(exc.value).startswith(key)


def test_bad_scheme_and_dof_count():
    with pytest.raises(ScenarioError) as exc:
        DSP.timing("runge-kutta", 10)
    assert exc.value.key == "integrator"
    with pytest.raises(ScenarioError) as exc:
        DSP.timing(["osm"], 10)
    assert exc.value.key == "integrator"
    with pytest.raises(ScenarioError) as exc:
        DSP.timing("osm", 0)
    assert exc.value.key == "n_dof"
