"""Bad input met the way a user meets it: one line naming the key and value, exit code 2.

Each case is one the product review found ending in a traceback or accepted
as nonsense.  They go through the command's entry point in process
(:func:`vlab.cli.main`: the same parsing, checks and messages as the
console command, without a new interpreter per case).
"""

import json

import numpy as np
import pytest

from vlab.cli import main

QUICK = ["--no-record", "--quiet"]

#: (scenario and --set items, text the one-line message must hold)
CASES = [
    (["mdof10", "--set", "duration_s=1e300"], "duration_s = 1e+300"),
    (["test-a", "--set", "duration_s=1e9"], "GiB of memory"),
    (["mdof10", "--set", "duration_s=1" + "0" * 400], "duration_s = "),
    (["mdof10", "--set", "main_step_ms=1" + "0" * 400], "main_step_ms = "),
    (["mdof10", "--set", "sub_step_ms=1" + "0" * 400], "sub_step_ms = "),
    (["mdof10", "--set", "numerical.model=chain", "--set", "numerical.n_dof=100000"],
     "numerical.n_dof"),
    (["mdof10", "--set", "numerical.n_dof=" + "1" + "0" * 30], "numerical.n_dof"),
    (["mdof10", "--set", "physical.spring_damping_N_s_m=1e300"], "spring_damping_N_s_m"),
    (["test-a", "--set", "controller.input_latency_s=1e300"], "controller.input_latency_s"),
    (["test-a", "--set", "controller.input_latency_s=1e6"], "must be <= 1 s"),
    (["test-a", "--set", "seed=-1"], "seed = -1"),
    (["column-elcentro", "--set", "plant=none", "--set", "compensation.estimator=mcsmd"],
     "needs interface actuators"),
    (["mdof10", "--set", "numerical.spring_N_mm=1e300"], "numerical.spring_N_mm"),
    (["actuator-stiffness", "--set", "rig.spring_N_mm=1e300"], "rig.spring_N_mm"),
    (["test-a", "--set", "physical.force_scale=-1"], "physical.force_scale = -1.0: must be > 0"),
    (["test-a", "--set", "physical.force_scale=0"], "physical.force_scale = 0.0: must be > 0"),
    (["mdof10", "--set", "numerical.interface_dofs=[0.5]"], "numerical.interface_dofs"),
    (["mdof10", "--set", "numerical.masses_kg=[[45.0]]"], "numerical.masses_kg"),
    (["mdof50", "--set", "numerical.model=chain", "--set", "numerical.masses_kg=[[45.0]]",
      "--set", "numerical.springs_N_mm=[1]"], "numerical.masses_kg"),
    (["actuator-opposition", "--set", "opposition.f_end_hz=-1"], "opposition.f_end_hz"),
    (["mdof10", "--set", "excitation.f_end_hz=1e300"], "excitation.f_end_hz"),
    (["column-elcentro", "--set", "rig.fy_MPa=-1"], "rig.fy_MPa = -1.0: must be > 0"),
    (["test-a", "--set", "interlock.force_kN=0"], "interlock.force_kN = 0.0"),
    (["test-a", "--set", "rig.timestep_ms=-1"], "rig.timestep_ms = -1.0"),
    (["test-a", "--set", "main_step_ms=abc"], "expected a number"),
    (["mdof10", "--record-rate", "inf"], "--record-rate"),
    (["mdof1"], "did you mean mdof10"),
    (["no/such/file.toml"], "file not found"),
    (["../pyproject"], "must end in .toml"),
    (["discrepancy-rig"], "vlab discrepancy --scenario discrepancy-rig"),
    (["test-a", "--set", "controller.p_gain=2", "--set", "plant=ideal"], "not used with plant"),
]


def _run(capsys, argv):
    capsys.readouterr()
    rc = main(argv)
    return rc, capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize("argv, says", CASES, ids=[" ".join(c[0])[:60] for c in CASES])
def test_bad_input_is_one_line_naming_the_key_with_exit_2(capsys, tmp_path, argv, says):
    short = [argv[0], "--set", "duration_s=0.2", *argv[1:]]  # a case's own duration wins
    rc, err = _run(capsys, ["run", *short, *QUICK, "--out", str(tmp_path / "run")])
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith("vlab: error: ") and says in err[0], err[0]
    assert "= None" not in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "run").exists()  # refused before anything was written


def test_a_binary_scenario_file_is_refused_in_one_line(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\x00\x01\xff\xfe binary")
    rc, err = _run(capsys, ["run", str(bad), *QUICK])
    assert rc == 2 and len(err) == 1 and err[0].startswith("vlab: error: scenario = ")
    assert err[0].endswith("bad.toml': not a text (UTF-8) TOML file")


def test_characterise_refuses_strings_objects_and_an_unwritable_json(capsys, tmp_path):
    np.savez(tmp_path / "s.npz", time_s=np.array(["a", "b"]), d_com=np.zeros(2),
             d_act=np.zeros(2))
    np.savez(tmp_path / "o.npz", time_s=np.array([1, "x"], dtype=object), d_com=np.zeros(2),
             d_act=np.zeros(2))
    (tmp_path / "file").write_text("x")
    for argv, says in ((["s.npz"], "must hold numbers"), (["o.npz"], "not Python objects"),
                       (["s.npz", "--json", "file/out.json"], "--json")):
        rc, err = _run(capsys, ["characterise", str(tmp_path / argv[0]), *(
            [argv[1], str(tmp_path / argv[2])] if len(argv) > 1 else [])])
        assert rc == 2 and len(err) == 1 and says in err[0], err


def test_discrepancy_refuses_short_semicolon_missing_records_and_bad_out(capsys, tmp_path):
    from vlab.discrepancy.data import resolve_measured

    rows = resolve_measured("example_none").read_text().splitlines()
    (tmp_path / "short.csv").write_text("\n".join(rows[:251]) + "\n")  # 250 data rows
    (tmp_path / "semi.csv").write_text("\n".join(r.replace(",", ";") for r in rows[:400]))
    (tmp_path / "file").write_text("x")
    cases = (("short.csv", "run", "record too short"), ("semi.csv", "run", "semicolons"),
             ("none.csv", "run", "file not found; shipped examples: example_none"),
             ("short.csv", "file/run", "--out"))
    for measured, out, says in cases:
        rc, err = _run(capsys, ["discrepancy", "--scenario", "discrepancy-rig", "--measured",
                                str(tmp_path / measured), "--out", str(tmp_path / out)])
        assert rc == 2 and len(err) == 1 and says in err[0], err
    assert not (tmp_path / "run").exists()


def test_a_shipped_example_is_found_by_name():
    from vlab.discrepancy.data import EXAMPLE_NAMES, resolve_measured

    for name in EXAMPLE_NAMES:
        path = resolve_measured(name)
        assert path.is_file() and path.name == f"{name}.csv"
        assert path.read_text().startswith(("t,", "#"))


def test_mujoco_divergence_aborts_the_run_with_its_reason():
    """MuJoCo resets a diverging state and goes on; the plant must abort instead of
    reporting a run that restarted from rest as stable."""
    from vlab.core.errors import TestAborted
    from vlab.scenarios.build import build_experiment
    from vlab.scenarios.loader import load_scenario

    exp = build_experiment(load_scenario("actuator-stiffness", ["duration_s=0.2"]))
    plant = exp.executive.plant
    plant.reset(np.zeros(1))
    plant.command(np.zeros(1))
    plant.advance()
    plant.data.qvel[:] = 1e30  # what a blown-up rig integrates to
    with pytest.raises(TestAborted, match="rig physics diverged: MuJoCo found a NaN, Inf or "
                                          "huge value"):
        for _ in range(5):
            plant.advance()


def test_the_report_of_a_diverged_run_is_written(tmp_path):
    from vlab.viz.report import write_report

    t = np.arange(2000) * 2e-4
    with np.errstate(over="ignore"):
        huge = np.exp(np.linspace(0.0, 700.0, t.size))[:, None] * 1e300
    data = {"time_s": t, "d_des": np.zeros((t.size, 1)), "d_com": huge, "d_act": huge,
            "force_N": huge, "main_time_s": t[::25], "main_disp_m": huge[::25]}
    summary = {"scenario": "x", "status": "aborted", "stable": False, "abort_time_s": 0.39,
               "abort_reason": "numerical divergence at t=0.39 s", "actuators": {"act1": {}}}
    page = write_report(tmp_path / "report.html", summary, data, ["act1"]).read_text()
    assert "aborted at t = 0.39 s" in page and "Not drawn" in page
    json.dumps(summary)  # the summary stays plain JSON
