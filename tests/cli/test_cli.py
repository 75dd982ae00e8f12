"""The ``vlab`` command: list, run, and bad input (exit code 2, one line naming key and value)."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from vlab.cli import main


def run_cli(*args):
    proc = subprocess.run(
        [sys.executable, "-m", "vlab.cli", *args], capture_output=True, text=True, timeout=300
    )
    return proc.returncode, proc.stdout, proc.stderr


def test_list_names_every_scenario_with_a_description():
    rc, out, err = run_cli("list")
    assert rc == 0, err
    lines = dict(line.split("\t", 1) for line in out.strip().splitlines())
    assert {"mdof10", "mdof50"} <= set(lines)
    assert "10-DOF" in lines["mdof10"] and "50-DOF" in lines["mdof50"]


MATRIX_SCENARIO = """
name = "matrix-case"
description = "2-DOF from matrices"
integrator = "newmark-explicit"
plant = "none"
duration_s = 0.1
[numerical]
model = "matrices"
masses_kg = [10.0, 10.0]
stiffness_N_m = {K}
interface_dofs = [1]
"""


@pytest.mark.parametrize(
    ("overrides", "key", "value"),
    [
        (["integrator=leapfrog"], "integrator", "leapfrog"),
        (["numerical.top_mass_kg=-5"], "numerical.top_mass_kg", "-5"),
        (["main_step_ms=0"], "main_step_ms", "0"),
        (["main_step_ms=5.1"], "main_step_ms", "5.1"),
        (["sub_step_ms=-0.2"], "sub_step_ms", "-0.2"),
        (["duration_s=0"], "duration_s", "0"),
        (["compensation.delay_ms=-1"], "compensation.delay_ms", "-1"),
        (["compensation.predictor=crystal-ball"], "compensation.predictor", "crystal-ball"),
        (["plant=wind-tunnel"], "plant", "wind-tunnel"),
        (["numerical.n_dof=ten"], "numerical.n_dof", "ten"),
        (["numerical.colour=1"], "numerical.colour", "1"),
        (["alpha=-0.5", "integrator=alpha-osm"], "alpha", "-0.5"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_key_and_value(
    overrides, key, value, capsys, tmp_path
):
    args = ["run", "mdof10", "--out", str(tmp_path / "out"), "--quiet"]
    for o in overrides:
        args += ["--set", o]
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert key in err and value in err
    assert not (tmp_path / "out").exists()  # nothing written half


@pytest.mark.parametrize(
    ("K", "reason"),
    [
        ("[[2e4, -1e4], [-0.5e4, 1e4]]", "not symmetric"),
        ("[[1e4, -2e4], [-2e4, 1e4]]", "not positive semi-definite"),
    ],
)
def test_bad_stiffness_matrix_is_rejected(K, reason, tmp_path, capsys):
    path = tmp_path / "matrix.toml"
    path.write_text(textwrap.dedent(MATRIX_SCENARIO.format(K=K)))
    rc = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "numerical.stiffness_N_m" in err and reason in err and err.count("\n") == 1


def test_unknown_scenario_exits_2(capsys):
    assert main(["run", "no-such-test"]) == 2
    err = capsys.readouterr().err
    assert "no-such-test" in err and "mdof10" in err


def test_run_writes_summary_timeseries_recording_and_report(tmp_path):
    out = tmp_path / "run"
    rc, stdout, err = run_cli(
        "run",
        "mdof10",
        "--set",
        "duration_s=2.0",
        "--set",
        "plant=ideal",
        "--set",
        "compensation.delay_ms=0",
        "--out",
        str(out),
        "--quiet",
    )
    assert rc == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "mdof10"
    assert summary["status"] == "completed" and summary["stable"] is True
    assert summary["plant"] == "ideal" and summary["integrator"] == "newmark-explicit"
    assert summary["main_step_s"] == pytest.approx(0.005) and summary[
        "sub_step_s"
    ] == pytest.approx(0.0002)
    assert summary["sim_duration_s"] == pytest.approx(2.0)
    act = summary["actuators"]["act1"]
    # perfect transfer system: actual output = command = desired output (no delay to compensate)
    assert act["mean_crit"] < 1e-9 and act["rms_crit"] < 1e-9
    assert 0 < act["peak_disp_m"] < 0.075 and act["peak_force_N"] > 0
    data = np.load(out / "timeseries.npz")
    assert data["d_des"].shape == (10000, 1)
    assert (out / "report.html").read_text().count("<img") >= 2
    assert (out / "recording.rrd").stat().st_size > 1000


def test_no_record_skips_the_recording(tmp_path):
    out = tmp_path / "run"
    rc = main(
        ["run", "mdof10", "--set", "duration_s=0.2", "--out", str(out), "--no-record", "--quiet"]
    )
    assert rc == 0
    assert (out / "summary.json").exists() and not (out / "recording.rrd").exists()


def test_non_numeric_list_is_rejected(capsys, tmp_path):
    rc = main(
        ["run", "mdof10", "--set", 'physical.masses_kg=["heavy"]', "--out", str(tmp_path / "o")]
    )
    err = capsys.readouterr().err
    assert rc == 2 and "physical.masses_kg" in err and "heavy" in err


BUILDING = """
name = "building"
description = "40% 20-storey building, numerical only"
integrator = "newmark-explicit"
main_step_ms = 10.0
plant = "none"
duration_s = 6.0
[numerical]
model = "building-20storey"
scale = 0.4
[excitation]
kind = "ground-motion"
record = "elcentro_1940_ns_peer"
scale = 0.4
"""


def test_building_under_el_centro_runs_numerically(tmp_path):
    path = tmp_path / "building.toml"
    path.write_text(BUILDING)
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--no-record"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["numerical"]["n_dof"] == 20
    roof = np.load(out / "timeseries.npz")["main_disp_m"][:, -1]
    # first 6 s of El Centro x0.4 on a 0.475 Hz building: tens of millimetres at the roof
    assert 0.02 < np.max(np.abs(roof)) < 0.3
    with_ideal = main(["run", str(path), "--set", "plant=ideal", "--out", str(tmp_path / "x")])
    assert with_ideal == 2
