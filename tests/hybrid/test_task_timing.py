"""Task timing in the executive (section 6.2): late main-step results, extrapolation, continuity.

The main-step task's result arrives a turnaround ``c`` after the main step
begins; the generator extrapolates ``L = ceil(c / t) - 1`` sub-steps first
(docs/task-timing.md).  Checked here on the 50-DOF chain of section 6.8
with a perfect transfer system:

* ``L = 0`` (cost model ``none``/``zero``, or tasks too fast to matter)
  gives exactly the behaviour without task timing (bit-identical).
* Tasks of a fixed 155 us each (measured model, deterministic CPU clock):
  ``c = 155 + 4 x 155 = 775 us`` -> 3 extrapolated sub-steps in every main
  step but the first (no sub-step measured yet), and the command stays
  continuous when the result arrives.
* The DSP model: Newmark explicit at 50 DOFs extrapolates 3 sub-steps with
  a 713 us turnaround (Table 6.4); CAAM overruns at 20 DOFs (section 6.7).
"""

import itertools
import math

import numpy as np
import pytest

from vlab.cli import main
from vlab.cli.run import run_scenario
from vlab.core.errors import ScenarioError
from vlab.hybrid.generator import lagrange3
from vlab.scenarios.build import build_experiment
from vlab.scenarios.loader import load_scenario

T, t, P = 5e-3, 2e-4, 25  # mdof50 clocks
BASE = ["plant=ideal"]


def run(*overrides, duration=2.0, task_us=None):
    """Run mdof50; ``task_us``: every timed task takes exactly this long (fake CPU clock)."""
    exp = build_experiment(load_scenario("mdof50", [f"duration_s={duration}", *BASE, *overrides]))
    if task_us is not None:
        ticks = itertools.count()
        exp.executive.cpu_clock = lambda: next(ticks) * task_us * 1e-6
    return exp.executive.run(exp.duration_s)


def arrivals(result, L):
    """Indices of the sub-steps at which the main-step results arrived (k = L + 1)."""
    return np.arange(1, result.extrapolated_per_main.size) * P + L


def own_change(c, idx):
    """The signal's own change per sub-step around ``idx`` (before and after)."""
    return np.maximum(np.abs(c[idx - 1] - c[idx - 2]), np.abs(c[idx + 1] - c[idx]))


def naive_jump(c, L):
    """Jump a generator *without* continuity would make at arrival: the cubic through the
    four newest main-step commands (the command at every main point) minus the last
    extrapolated sub-step."""
    n = np.arange(3, c.size // P)
    out = []
    for m in n:
        xs = np.array([m - 2, m - 1, m, m + 1]) * T
        ys = c[np.array([m - 2, m - 1, m, m + 1]) * P - 1][:, None]
        ta = (m * P + L + 1) * t
        out.append(abs(lagrange3(ta, xs, ys)[0] - c[m * P + L - 1]))
    return np.array(out), n * P + L


@pytest.fixture(scope="module")
def reference():
    return run()


def test_zero_latency_is_bit_identical_to_the_default(reference):
    zero = run("tasks.cost_model='zero'")
    decay = run("tasks.cost_model='none'", "tasks.generator='decay'")
    # 1 us per task, measured: c = 2 us, in time for the first sub-step
    fast = run("tasks.cost_model='measured'", task_us=1.0)
    assert fast.extrapolated_substeps_max == 0 and fast.turnaround_us_max == pytest.approx(2.0)
    for r in (zero, decay, fast):
        assert r.status == "completed" and r.extrapolated_per_main.max() == 0
        for key in ("d_com", "d_des", "d_act", "force_N", "main_disp_m"):
            assert np.array_equal(getattr(r, key), getattr(reference, key)), key


def test_measured_tasks_of_155_us_extrapolate_three_substeps_continuously(reference):
    r = run("tasks.cost_model='measured'", "tasks.cost_scale=155", task_us=1.0)
    assert r.status == "completed" and r.cost_model == "measured"
    e = r.extrapolated_per_main
    # W = s = 155 us: j = ceil(155 / 45) - 1 = 3, c = 155 + 4 * 155 = 775 us -> ceil(3.875) - 1
    assert e[0] == 0 and r.turnaround_us[0] == pytest.approx(155.0)
    assert np.all(e[1:] == 3) and np.allclose(r.turnaround_us[1:], 775.0)
    assert r.main_cpu_us == pytest.approx(np.ones(e.size))  # measured here, before the scale
    c = r.d_com[:, 0]
    a = arrivals(r, 3)
    tol = 0.02 * np.abs(np.diff(reference.d_com[:, 0])).max()
    assert np.all(np.abs(c[a] - c[a - 1]) <= own_change(c, a) + tol)
    # the late command is still the test's command: within 0.1 % of the in-time one
    assert np.abs(c - reference.d_com[:, 0]).max() < 1e-3 * np.abs(reference.d_com).max()


@pytest.mark.parametrize("generator", ["continuity", "decay"])
def test_long_latency_jump_at_arrival_vs_a_switch_without_continuity(reference, generator):
    # the DSP three times slower: W = 1714.5, s = 106.3 us -> c = 3731 us, 18 extrapolated
    r = run("tasks.cost_model='dsp'", "tasks.cost_scale=3", f"tasks.generator='{generator}'")
    assert r.status == "completed" and r.generator == generator
    assert set(r.extrapolated_per_main.tolist()) == {18}
    c = r.d_com[:, 0]
    tol = 0.02 * np.abs(np.diff(reference.d_com[:, 0])).max()
    naive, a = naive_jump(c, 18)
    # switching straight to the main-step cubic would jump well beyond the signal's change ...
    assert np.max(naive - own_change(c, a)) > 3 * tol
    jump = np.abs(c[a] - c[a - 1])
    if generator == "continuity":  # ... Eq. (6.2) keeps the command continuous
        assert np.all(jump <= own_change(c, a) + tol)
    else:  # ... the decaying correction steps by e / D (D = 25 - 18 = 7 sub-steps left)
        assert np.all(jump <= own_change(c, a) + naive / 7 + tol)


def test_measured_on_this_machine_follows_the_pre_emption_model():
    # real CPU times: on a loaded machine a scaled sub-step task can overrun (section 6.7),
    # which ends the run as it would on the DSP; the model must hold for every main step done
    r = run("tasks.cost_model='measured'", "tasks.cost_scale=4", duration=1.0)
    assert r.status == "completed" or "overrun" in r.abort_reason
    e, c_us, w_us = r.extrapolated_per_main, r.turnaround_us, r.main_cpu_us
    assert (e.size == 200 if r.status == "completed" else e.size < 200) and np.all(w_us > 0)
    assert np.all(c_us >= 4 * w_us - 1e-9)  # the scaled work plus its pre-emptions
    assert np.all(e == [max(math.ceil(c / (t * 1e6) - 1e-9) - 1, 0) for c in c_us])


def test_dsp_newmark_explicit_at_50_dof_extrapolates_three_substeps(tmp_path, reference):
    out = tmp_path / "run"
    _, s = run_scenario(
        "mdof50", ["duration_s=2.0", *BASE, "tasks.cost_model=dsp"], out, record=False
    )
    tasks = s["tasks"]
    assert s["status"] == "completed" and tasks["cost_model"] == "dsp"
    assert tasks["extrapolated_substeps_max"] == 3 and tasks["extrapolated_substeps_mean"] == 3.0
    assert tasks["turnaround_us_max"] == pytest.approx(713.0, abs=0.5)  # Table 6.4
    assert tasks["generator"] == "continuity" and tasks["main_step_cpu_us"] > 0
    data = np.load(out / "timeseries.npz")
    assert np.all(data["extrapolated"] == 3) and data["extrapolated"].size == 400
    assert np.allclose(data["turnaround_us"], 713.0, atol=0.5)
    # 0.6 ms of extrapolation barely changes the test (a few um on a mm-size response)
    assert np.abs(data["d_act"] - reference.d_act).max() < 0.01 * np.abs(reference.d_act).max()


def test_caam_reports_latency_and_aborts_on_the_substep_overrun(tmp_path):
    caam15 = ["integrator=caam", "numerical.n_dof=15", "tasks.cost_model=dsp"]
    r = run(*caam15, duration=0.5)
    ref = run("integrator=caam", "numerical.n_dof=15", duration=0.5)
    # Table 6.4: 2 extrapolated sub-steps at 15 DOFs; no generator (sub-step feedback)
    assert r.status == "completed" and np.all(r.extrapolated_per_main == 2)
    assert r.generator is None and r.turnaround_us_max == pytest.approx(537.0, abs=0.5)
    assert np.array_equal(r.d_com, ref.d_com)
    _, s = run_scenario(
        "mdof50",
        ["duration_s=1.0", *BASE, "integrator=caam", "numerical.n_dof=20", "tasks.cost_model=dsp"],
        tmp_path / "run",
        record=False,
    )
    assert s["status"] == "aborted" and s["stable"] is False
    assert s["abort_reason"].startswith("sub-step task overrun: caam with 20 DOFs needs 201 us")
    assert s["abort_time_s"] == 0.0 and s["sim_duration_s"] == 0.0


@pytest.mark.parametrize(
    ("overrides", "key", "value"),
    [
        (["tasks.cost_model=slow"], "tasks.cost_model", "slow"),
        (["tasks.cost_model=dsp", "tasks.cost_scale=-1"], "tasks.cost_scale", "-1"),
        (["tasks.cost_scale=true"], "tasks.cost_scale", "True"),
        (["tasks.cost_model=dsp", "tasks.substep_extra_us=-3"], "tasks.substep_extra_us", "-3"),
        (
            ["tasks.cost_model=measured", "tasks.substep_extra_us=10"],
            "tasks.substep_extra_us",
            "10",
        ),
        (["tasks.generator=spline"], "tasks.generator", "spline"),
        (["tasks.generator=decay", "tasks.decay_substeps=0"], "tasks.decay_substeps", "0"),
        (["tasks.decay_substeps=4"], "tasks.decay_substeps", "4"),
        (["tasks.decay_substeps=2.5"], "tasks.decay_substeps", "2.5"),
        (["tasks.latency=3"], "tasks.latency", "3"),
    ],
)
def test_bad_task_keys_exit_2_naming_the_key(overrides, key, value, capsys, tmp_path):
    args = ["run", "mdof50", "--out", str(tmp_path / "out"), "--quiet", "--set", "plant=ideal"]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert key in err and value in err
    assert not (tmp_path / "out").exists()
    with pytest.raises(ScenarioError) as exc:
        build_experiment(load_scenario("mdof50", ["plant=ideal", *overrides]))
    assert exc.value.key == key
