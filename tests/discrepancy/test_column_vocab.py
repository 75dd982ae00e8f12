"""The discrepancy workflow on the column rig (chapter 7): vocabulary, fits, CLI.

Synthetic records from the MuJoCo column rig with a hidden effect
(:mod:`vlab.discrepancy.column_synthetic`: quasi-static storey drifts growing
to 13 mm, just past first yield; 1 um and 3 N noise).  The default suite
runs one full workflow (yield at storey 1), the screening of a storey-2
stiffness change, the clean record (nothing found) and the CLI; ``-m slow``
runs every hidden effect through the workflow with the scenario's settings.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vlab.cli import main
from vlab.discrepancy.column import _Problem, _screen, load_column, run_column_workflow
from vlab.discrepancy.column_synthetic import column_record, write_csv
from vlab.discrepancy.column_twin import ColumnTwin, replay
from vlab.discrepancy.data import estimate_noise
from vlab.discrepancy.workflow import Settings
from vlab.rigs.column import ColumnRigConfig

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = str(ROOT / "scenarios" / "discrepancy-column.toml")
FAST = Settings(n_fit=1, max_evaluations=6)


def _dk(hidden: dict, storey: int) -> float:
    return (ColumnRigConfig(**hidden).elastic_storey_stiffness_N_m(storey)
            - ColumnRigConfig().elastic_storey_stiffness_N_m(storey))


@pytest.fixture(scope="module")
def clean():
    return column_record(duration_s=3.0, seed=3)


@pytest.fixture(scope="module")
def clean_csv(tmp_path_factory, clean):
    return write_csv(clean, tmp_path_factory.mktemp("col") / "clean.csv", "nominal column")


def test_yield_at_storey1_named_sized_and_gap_to_noise():
    meas = column_record({"storey_fy_Pa": (280e6, 340e6)}, duration_s=3.0)
    res = run_column_workflow(meas, ColumnTwin({}, []), FAST)
    f = res.findings()
    assert [(e["effect"], e["where"]) for e in f["effects"]] == [("yield", "storey1")]
    assert f["effects"][0]["parameters"]["fy_MPa"] == pytest.approx(280.0, rel=0.2)
    assert f["gap_before"] > 10 and f["gap_after"] < 1.3 < 0.1 * f["gap_before"]


def test_screening_names_storey2_stiffness_and_its_size():
    hidden = {"ei_factor": (1.0, 0.9)}
    meas = column_record(hidden, duration_s=3.0, peak_drift_m=0.013)
    twin = ColumnTwin({}, [])
    noise = {c: estimate_noise(meas.channels[c], meas.dt_s) for c in ("act1_force", "act2_force")}
    prob = _Problem(meas, noise, 1e-4)
    ranked = _screen(prob, twin, prob.sim(twin), set())
    top = {(d["effect"], d["where"]) for d in ranked[:2]}
    # in the linear range an EI change and a connection flexibility are one pattern
    assert top == {("stiffness_change", "storey2"), ("connection_flexibility", "storey2")}
    best = next(d for d in ranked if d["effect"] == "stiffness_change")
    assert best["reduction"] > 0.95
    assert best["z_start"] == pytest.approx(0.9, rel=0.02)
    assert max(d["reduction"] for d in ranked if d["where"] != "storey2") < 0.2


def test_clean_record_reports_nothing(clean):
    res = run_column_workflow(clean, ColumnTwin({}, []), FAST)
    assert res.findings()["effects"] == [] and res.gap_after < 1.3
    assert res.n_replays == 1


def test_replay_of_the_nominal_twin_is_at_the_noise_level():
    meas = column_record(duration_s=2.0, noise_disp_m=0.0, noise_force_N=0.0)
    sim = replay(ColumnTwin({}, []), meas)
    late = meas.t_s > 0.1  # after the start transient (~30 N on act2 over 50 ms)
    for c in sim:  # without noise: the input path costs ~1.5 N on forces of several kN
        assert np.sqrt(np.mean((meas.channels[c] - sim[c])[late] ** 2)) < 2.5
        assert np.max(np.abs(meas.channels[c])) > 2e3


def test_cli_end_to_end_on_clean_data(tmp_path, clean_csv):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "vlab.cli", "discrepancy", "--scenario", SCENARIO,
                           "--measured", str(clean_csv), "--out", str(out)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    f = json.loads((out / "findings.json").read_text())
    assert f["effects"] == [] and f["gap_after"] < 1.3
    assert (out / "report.html").read_text().startswith("<!doctype html>")
    # the updated twin loads again as a scenario and rebuilds the same rig
    from vlab.scenarios.loader import load_scenario

    sc = load_scenario(str(out / "model.toml"))
    assert ColumnTwin.from_scenario(sc).config() == ColumnTwin.from_scenario(
        load_scenario(SCENARIO)).config()


@pytest.mark.parametrize("case, column", [
    ("missing", "act2_force"), ("nan", "act1_force"), ("time", "t"), ("kN", "act1_force"),
    ("mm", "act2_disp")])
def test_bad_csv_exits_2_naming_the_column(tmp_path, capsys, clean, case, column):
    ch = {k: v.copy() for k, v in clean.channels.items()}
    t = clean.t_s.copy()
    if case == "nan":
        ch["act1_force"][100] = math.nan
    elif case == "time":
        t[50], t[51] = t[51], t[50]
    elif case == "kN":
        ch["act1_force"] /= 1e3
    elif case == "mm":
        ch["act2_disp"] *= 1e3
    cols = [c for c in ("act1_disp", "act2_disp", "act1_force", "act2_force")
            if not (case == "missing" and c == column)]
    bad = tmp_path / "bad.csv"
    bad.write_text("t," + ",".join(cols) + "\n" + "\n".join(
        ",".join(f"{v:.9g}" for v in row)
        for row in np.column_stack([t] + [ch[c] for c in cols])) + "\n")
    out = tmp_path / "out"
    rc = main(["discrepancy", "--scenario", SCENARIO, "--measured", str(bad), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and f"column {column}" in err
    assert not out.exists()


def test_bad_column_scenario_value_exits_2(tmp_path, capsys, clean_csv):
    sc = tmp_path / "sc.toml"
    sc.write_text(Path(SCENARIO).read_text().replace("fy_MPa = 340.0", "fy_MPa = -5.0"))
    rc = main(["discrepancy", "--scenario", str(sc), "--measured", str(clean_csv),
               "--out", str(tmp_path / "o")])
    assert rc == 2 and "rig.fy_MPa" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_load_column_accepts_the_format(clean_csv):
    meas = load_column(clean_csv, ColumnTwin({}, []))
    assert set(meas.channels) == {"act1_disp", "act2_disp", "act1_force", "act2_force"}


# ---- the matrix (slow): every entry through the workflow with the scenario's settings ----

MATRIX = {  # case: (hidden, sensor, record keywords, expected [(effect, where, key, true)])
    "none": ({}, None, {}, []),
    "stiffness_s2_m10": ({"ei_factor": (1.0, 0.9)}, None, {},
                         [("stiffness_change", "storey2", "factor", 0.9)]),
    "stiffness_s1_m10": ({"ei_factor": (0.9, 1.0)}, None, {},
                         [("stiffness_change", "storey1", "factor", 0.9)]),
    "yield_s1_280": ({"storey_fy_Pa": (280e6, 340e6)}, None, {},
                     [("yield", "storey1", "fy_MPa", 280)]),
    "yield_s2_300": ({"storey_fy_Pa": (340e6, 300e6)}, None, {},
                     [("yield", "storey2", "fy_MPa", 300)]),
    "connection_s1": ({"connection_stiffness_Nm_rad": (4.55e6, math.inf)}, None, {},
                      [("connection_flexibility", "storey1", "kc_Nm_rad", 4.55e6)]),
    "connection_s2_13mm": ({"connection_stiffness_Nm_rad": (math.inf, 3e6)}, None,
                           {"peak_drift_m": 0.013},
                           [("connection_flexibility", "storey2", "kc_Nm_rad", 3e6)]),
    "friction_30": ({"bearing_friction_N": 30.0}, None, {},
                    [("coulomb_friction", "beam2", "fc_N", 30.0)]),
    "gain_act1": ({}, {"act1_force": {"gain": 1.05}}, {},
                  [("sensor_gain", "act1_force", "gain", 1.05)]),
}
_TWINS = {"stiffness_change", "connection_flexibility"}


@pytest.mark.slow
@pytest.mark.parametrize("case", list(MATRIX))
def test_matrix(case):
    from vlab.discrepancy.workflow import settings_from_scenario
    from vlab.scenarios.loader import load_scenario

    hidden, sensor, kw, expect = MATRIX[case]
    meas = column_record(hidden, sensor=sensor, **kw)
    sc = load_scenario(SCENARIO)
    res = run_column_workflow(meas, ColumnTwin.from_scenario(sc), settings_from_scenario(sc))
    f = res.findings()
    assert len(f["effects"]) == len(expect)
    assert f["gap_after"] < 1.3
    for e, (name, where, key, true) in zip(f["effects"], expect, strict=True):
        assert e["where"] == where
        if name in _TWINS:
            s = 0 if where == "storey1" else 1
            assert e["parameters"]["dk_N_m"] == pytest.approx(_dk(hidden, s), rel=0.2)
        if name in _TWINS and kw.get("peak_drift_m", 0.02) < 0.015:
            # below ~1.3 x first-yield drift: one elastic pattern, either name, the other flagged
            assert e["effect"] in _TWINS
            other = (_TWINS - {e["effect"]}).pop()
            assert f"{other} at {where}" in e["indistinguishable_from"]
            if e["effect"] != name:
                continue
        else:
            assert e["effect"] == name and not e.get("indistinguishable_from")
        assert e["parameters"][key] == pytest.approx(true, rel=0.2)
        assert e["gap_after"] < 0.3 * e["gap_before"]
