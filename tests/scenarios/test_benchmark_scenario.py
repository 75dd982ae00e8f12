"""The RTHS benchmark scenario (Silva et al. 2020): partition, plant draw, J1-J9 in the summary."""

import numpy as np
import pytest

from vlab.core.errors import ScenarioError
from vlab.numerical.benchmark_problem import benchmark_frame, load_benchmark, plant_draw
from vlab.scenarios.build import build_experiment
from vlab.scenarios.loader import load_scenario


def _exp(*sets):
    return build_experiment(load_scenario("rths-benchmark", list(sets)))


def test_numerical_part_is_the_frame_minus_the_specimen_of_the_same_draw():
    """json physical_substructure.placement: MN = M - ME, KN = K - KE, CN = C - CE, with the
    perturbed k_e of the draw (F1_input_file.m partitions with the perturbed KE)."""
    case = load_benchmark()["cases"]["2"]
    M, K = np.array(case["M"]), np.array(case["K"])
    for draw in (0, 3):
        exp = _exp("numerical.case=2", f"numerical.plant_draw={draw}")
        spec = plant_draw(draw)
        model = exp.executive.integ.model if hasattr(exp.executive.integ, "model") else None
        num = benchmark_frame(2, spec)
        assert num.M[0, 0] == pytest.approx(M[0, 0] - 29.13)
        assert num.K_lin[0, 0] == pytest.approx(K[0, 0] - spec.k_e_N_m)
        assert np.allclose(num.K_lin[1:, 1:], K[1:, 1:]) and num.interface_dofs == (0,)
        assert exp.executive.plant.params == spec
        if model is not None:
            assert np.allclose(model.K_lin, num.K_lin)
    assert plant_draw(3).k_e_N_m != plant_draw(0).k_e_N_m  # the draw moves the specimen


def test_numerical_part_carries_the_whole_frames_ground_force():
    """The specimen is fixed to the lab floor, so -M iota a_g of the whole frame acts on the
    numerical substructure (the benchmark's B_ns = -(MN \\ M) iota)."""
    whole, num = benchmark_frame(1, whole=True), benchmark_frame(1)
    assert np.allclose(num.ground_force(2.0), whole.ground_force(2.0))
    assert num.ground_force(2.0)[0] == pytest.approx(-1000.0 * 2.0)


@pytest.mark.parametrize("sets,key", [(["numerical.case=5"], "numerical.case"),
                                      (["numerical.plant_draw=-1"], "numerical.plant_draw"),
                                      (["sub_step_ms=0.2", "main_step_ms=1.0"], "sub_step_ms"),
                                      (["benchmark.perturbed_plants=-1"],
                                       "benchmark.perturbed_plants")])
def test_bad_benchmark_settings_name_their_key(sets, key):
    with pytest.raises(ScenarioError) as exc:
        _exp(*sets)
    assert exc.value.key == key


def test_the_benchmark_plant_needs_the_benchmark_frame():
    with pytest.raises(ScenarioError) as exc:
        build_experiment(load_scenario("delay-estimate", ["plant=benchmark"]))
    assert exc.value.key == "plant" and "rths-benchmark" in exc.value.reason


def test_short_run_scores_the_compensated_test_and_the_uncompensated_one_lags():
    """5 s of El Centro x 0.4: poly3 with the plant's 25 ms delay tracks with J1 = 0 (the
    lag of best correlation) and a few % J2; with no compensation the measured motion lags
    by the plant's delay, beyond J1's 0-49 sample window (12 ms), or the test goes unstable."""
    from vlab.scenarios.benchmark_eval import run_criteria

    exp = _exp("duration_s=5", "benchmark.perturbed_plants=0", "compensation.predictor=poly3",
               "compensation.estimator=constant")
    res = exp.executive.run(exp.duration_s)
    j = run_criteria(exp.scenario, res)
    assert res.status == "completed"
    assert j["J1"] <= 0.5 and 0.5 < j["J2"] < 20.0
    assert set(j) == {f"J{i}" for i in range(1, 10)}
    none = _exp("duration_s=5", "compensation.predictor=none", "compensation.estimator=constant")
    r0 = none.executive.run(none.duration_s)
    j0 = run_criteria(none.scenario, r0)
    assert j0 is None or (j0["J1"] >= 11.9 and j0["J2"] > 3 * j["J2"])


def test_report_carries_the_j_table(tmp_path):
    from vlab.viz.report import write_report

    nominal = {f"J{i}": float(i) for i in range(1, 10)}
    summary = {"scenario": "rths-benchmark", "status": "completed",
               "benchmark": {"case": 1, "nominal": nominal, "mean": nominal, "worst": None,
                             "perturbed_plants": 2, "aborted": [{"plant_draw": 2}]}}
    text = write_report(tmp_path / "report.html", summary, {}, ["act1"]).read_text()
    assert "Silva, Gomez, Dyke" in text and "<td>J2 (%)</td><td>2.00</td>" in text
    assert "1 aborted, so no worst case" in text and "benchmark.nominal" not in text


def test_linear_loop_of_the_benchmark_uses_its_published_plant():
    """The benchmark's plant is linear: the loop is built on it (no identification).
    Uncompensated, the 25 ms delay's negative damping k_e tau destabilises the frame's first
    mode (3.6 Hz in case 1); poly3 with the plant's 25 ms delay restores it; the predicted
    critical delay estimate lies where the remaining lag's negative damping meets the first
    mode's damping."""
    from vlab.margins.analytical import analytical_edge
    from vlab.margins.loop import linear_loop

    poly3 = ["compensation.predictor=poly3", "compensation.estimator=constant"]
    good = linear_loop("rths-benchmark", poly3).mode()
    none = linear_loop("rths-benchmark", [*poly3, "compensation.delay_ms=0"]).mode()
    assert good.rho < 1.0 < none.rho
    assert none.frequency_hz == pytest.approx(3.6, abs=0.2)
    edge = analytical_edge("rths-benchmark", "compensation.delay_ms", 0.0, 25.0,
                           overrides=tuple(poly3), tol=0.2)
    assert edge.stable_side == "above" and 5.0 < edge.critical < 12.0


def test_ground_chirp_sweeps_linearly_and_is_scored():
    """The benchmark's chirp option: a(t) = A sin(2 pi (f0 t + (f1 - f0) t^2 / 2T)); its
    zero crossings count the integral of the linearly rising frequency."""
    from vlab.hybrid.excitation import GroundChirp

    g = GroundChirp(0.4, 0.0, 10.0, 20.0)
    t = np.arange(0.0, 20.0, 1e-4)
    a = np.array([g(x) for x in t])
    crossings = np.count_nonzero(np.diff(np.signbit(a)))
    assert crossings == pytest.approx(2 * 10.0 * 20.0 / 2, abs=2)  # 2 per cycle, 100 cycles
    assert np.max(np.abs(a)) == pytest.approx(0.4, rel=1e-3)
    assert g(-0.1) == g(20.1) == 0.0


def test_no_excitation_has_nothing_to_score_and_does_not_fail():
    exp = _exp("excitation.kind=none", "duration_s=0.5")
    res = exp.executive.run(exp.duration_s)
    from vlab.scenarios.benchmark_eval import benchmark_summary

    b = benchmark_summary(exp.scenario, res, build=build_experiment)
    assert res.status == "completed" and b["nominal"] is None and b["worst"] is None
    assert b["perturbed"] == [] and b["aborted"] == []
