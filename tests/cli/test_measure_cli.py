"""``vlab measure`` (section 3.2.5 from the command line) recovers the model's properties."""

import json
import subprocess
import sys

import pytest

from vlab.cli import main
from vlab.rigs.configs import discrepancy_rig
from vlab.rigs.params import DIE_SPRING_RATES_N_M, LOAD_CELL_REACTING_MASS_KG


def _run(tmp_path, *argv):
    out = tmp_path / "res.json"
    assert main(["measure", *argv, "--json", str(out)]) == 0
    return json.loads(out.read_text())["parameters"]


def test_weigh_recovers_configured_masses(tmp_path, capsys):
    masses = (80.0, 85.0, 97.5)
    p = _run(tmp_path, "weigh", "--config", "discrepancy_rig", "--set", "masses_kg=[80, 85, 97.5]")
    cfg = discrepancy_rig(masses_kg=masses)
    for i, c in enumerate(cfg.carriages, start=1):
        assert p[f"carriage{i}.mass_kg"]["measured"] == pytest.approx(c.mass_kg, rel=0.02)
        assert p[f"carriage{i}.mass_kg"]["unit"] == "kg"
    assert p["act1.mass_kg"]["measured"] == pytest.approx(11.0, rel=0.02)  # piston + load cell
    assert "act2.mass_kg" not in p  # actuator 2 is locked in this configuration
    text = capsys.readouterr().out
    assert "carriage3.mass_kg      kg" in text and "measured" in text


@pytest.mark.parametrize("rate", ["medium", "stiff"])
def test_spring_test_recovers_stiffness(tmp_path, rate):
    # 8 s sweep (0-6 Hz, 25 mm) instead of the lab's 50 s: same fit, 6x faster
    p = _run(tmp_path, "spring", "--config", rate, "--set", "duration_s=8",
             "--set", "damping_N_s_m=15.0")
    k = 65.2e3 if rate == "stiff" else DIE_SPRING_RATES_N_M[rate]
    assert p["stiffness_N_m"]["measured"] == pytest.approx(k, rel=0.02)
    assert p["stiffness_N_m"]["model"] == k
    assert abs(p["stiffness_N_m"]["error_percent"]) < 2.0
    assert p["damping_N_s_m"]["measured"] == pytest.approx(15.0, rel=0.1)
    assert p["reacting_mass_kg"]["measured"] == pytest.approx(LOAD_CELL_REACTING_MASS_KG,
                                                              rel=0.02)


def test_bearing_test_recovers_coulomb_and_viscous(tmp_path):
    p = _run(tmp_path, "bearing", "--config", "85kg", "--set", "friction_N=25.0",
             "--set", "damping_N_s_m=60.0", "--set", "velocities_m_s=[0.005, 0.1, 0.4]",
             "--set", "max_stroke_s=0.5")
    assert p["coulomb_N"]["measured"] == pytest.approx(25.0, rel=0.1)
    assert p["viscous_N_s_m"]["measured"] == pytest.approx(60.0, rel=0.1)
    assert p["linear_damping_N_s_m"]["model"] is None


@pytest.mark.parametrize("argv, key", [
    (["weigh", "--config", "discrepancy_rig", "--set", "backlash_m=-0.001"], "backlash_m"),
    (["weigh", "--config", "discrepancy_rig", "--set", "masses_kg=[85, 85]"], "masses_kg"),
    (["weigh", "--set", "colour=3"], "colour"),
    (["spring", "--set", "duration_s=abc"], "duration_s"),
    (["spring", "--set", "stiffness_N_m=-5"], "stiffness_N_m"),
    (["bearing", "--set", "velocities_m_s=3"], "velocities_m_s"),
    (["spring", "--config", "rubber"], "--config"),
])
def test_bad_set_value_exits_2_with_one_line(tmp_path, capsys, argv, key):
    out = tmp_path / "res.json"
    assert main(["measure", *argv, "--json", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and key in err and "Traceback" not in err
    assert not out.exists()


def test_console_command_exit_code(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "vlab.cli", "measure", "weigh", "--config",
                           "discrepancy_rig", "--set", "gap_side=2", "--set", "gap_m=0.004",
                           "--set", "gap_k_N_m=3e5"], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "vlab: error: rig.gap_side = 2: choose +1, -1 or 0 (both sides)"]
