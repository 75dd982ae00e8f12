"""The model-discrepancy workflow names the missing effect and shrinks the gap.

Synthetic records come from the MuJoCo rig with a known hidden effect
(sine sweep, docs/discrepancy.md noise levels); the lab examples are checked against
their own answers file.  Full workflows on 30 s records are slow.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import vlab.data
from vlab.cli import main
from vlab.discrepancy.candidates import physical_candidates, screen
from vlab.discrepancy.data import load_measured
from vlab.discrepancy.localise import gap, missing_forces
from vlab.discrepancy.synthetic import MATRIX, case_record, synthetic_record, write_csv
from vlab.discrepancy.twin import Twin, replay
from vlab.discrepancy.workflow import Settings, run_workflow

#: the example lab records shipped with vlab (vlab/data/discrepancy, with their answers)
DATA = Path(vlab.data.__file__).parent / "discrepancy"
FAST = Settings(max_effects=2, n_fit=2, max_evaluations=10, fit_window_s=5.0,
                polish_evaluations=6)

#: The representative handful screened in the default suite (the rest of MATRIX is slow).
SCREENED = ["coulomb_c3_40", "gap_c1_1mm", "hardening_s3_3e9", "stiffness_s1_p8k",
            "viscous_c2_400", "mass_c3_p15"]
PHYSICAL = [n for n, c in MATRIX.items() if len(c["effects"]) == 1
            and not c["effects"][0][0].startswith("sensor_")]


@pytest.fixture(scope="module")
def records():
    return {}


def _record(records, name):
    if name not in records:
        records[name] = case_record(name)
    return records[name]


def _check_findings(f, name):
    """Effect, part, main parameter (20 %), gap near the noise floor; nothing on clean data."""
    expect = MATRIX[name]["effects"]
    if not expect:
        assert f["effects"] == [] and f["conclusion"] == "no missing effect"
        assert f["gap_before"] == f["gap_after"] < 1.3
        return
    got = {(e["effect"], e["where"]): e for e in f["effects"]}
    assert set(got) == {(e, w) for e, w, _, _ in expect}
    for eff, where, param, value in expect:
        assert got[(eff, where)]["parameters"][param] == pytest.approx(value, rel=0.2)
    assert f["gap_after"] < 5.0  # near the noise floor (1)
    assert f["gap_after"] < 0.3 * f["gap_before"]


@pytest.mark.parametrize("name", [n for n in SCREENED])
def test_screening_names_effect_component_and_size(records, name):
    """Equation-error localisation alone picks the effect, the part and its size (20 %)."""
    meas = _record(records, name)
    (effect, where, param, value), = MATRIX[name]["effects"]
    mf = missing_forces(meas, Twin())
    best = screen(mf, [], physical_candidates(mf))[0]
    assert (best["candidate"].effect, best["candidate"].where) == (effect, where)
    assert best["reduction"] > 0.6  # explains most of the missing force
    eff = best["candidate"].to_effect(best["amplitude"], best["nl"])
    if effect != "backlash":  # a grid start value only: the replay fit sizes the play
        assert eff.parameters[param] == pytest.approx(value, rel=0.2)
    if effect == "gap":
        assert eff.parameters["side"] == MATRIX[name]["hidden"]["gap_side"]


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in PHYSICAL if n not in SCREENED])
def test_screening_rest_of_the_matrix(records, name):
    test_screening_names_effect_component_and_size(records, name)


def test_no_hidden_effect_reports_nothing(records):
    res = run_workflow(_record(records, "none_s3"), Twin(), FAST)
    assert res.effects == []
    _check_findings(res.findings(), "none_s3")
    assert 0.9 < res.gap_before < 1.3  # the nominal twin is at the noise level


def test_coulomb_found_fitted_and_gap_shrinks(records):
    one = Settings(max_effects=1, n_fit=1, max_evaluations=8, fit_window_s=4.0,
                   polish_evaluations=4)
    f = run_workflow(_record(records, "coulomb_c1_20"), Twin(), one).findings()
    _check_findings(f, "coulomb_c1_20")
    assert f["gap_after"] < 0.1 * f["gap_before"]


def test_sensor_offset_found_on_the_replay_residual(records):
    one = Settings(max_effects=1, n_fit=1, max_evaluations=6, fit_window_s=4.0,
                   polish_evaluations=2)
    _check_findings(run_workflow(_record(records, "sensor_offset_c3"), Twin(), one).findings(),
                    "sensor_offset_c3")


@pytest.mark.slow
@pytest.mark.parametrize("name", list(MATRIX))
def test_workflow_on_the_synthetic_matrix(records, name):
    """The full workflow (default settings) on every matrix case (docs/discrepancy.md)."""
    f = run_workflow(_record(records, name), Twin(), Settings()).findings()
    print("MATRIX", name, json.dumps({k: f[k] for k in ("gap_before", "gap_after", "effects")}))
    _check_findings(f, name)


# ---------------------------------------------------------------- lab examples
def _answers():
    return json.loads((DATA / "examples_answers.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("example", ["example_none", "example_coulomb", "example_gap"])
def test_lab_examples_against_their_answers(example, tmp_path):
    expect = _answers()[example]["effects"]
    rc = main(["discrepancy", "--scenario", "discrepancy-rig", "--measured",
               str(DATA / f"{example}.csv"), "--out", str(tmp_path)])
    assert rc == 0
    f = json.loads((tmp_path / "findings.json").read_text())
    assert [(e["effect"], e["where"]) for e in f["effects"]] == [
        (e["effect"], e["where"]) for e in expect]
    for got, want in zip(f["effects"], expect, strict=True):
        for k, v in want["parameters"].items():
            assert got["parameters"][k] == pytest.approx(v, rel=0.2)
    if expect:
        assert f["gap_after"] < 0.05 * f["gap_before"]
    else:
        assert f["gap_before"] == f["gap_after"] < 1.3
    html = (tmp_path / "report.html").read_text()
    assert "data:image/png;base64," in html and "<script" not in html
    # the updated twin replays to the reported gap
    from vlab.discrepancy.twins import twin_from_scenario
    from vlab.scenarios.loader import load_scenario

    twin = twin_from_scenario(load_scenario(str(tmp_path / "model.toml")))
    meas = load_measured(DATA / f"{example}.csv")
    sim = replay(twin, meas, 0, 5000)
    noise = f["noise"]
    assert gap(meas, sim, noise, slice(0, 5000)) < 3.0 * max(1.0, f["gap_after"])


# ---------------------------------------------------------------- bad input

def _good_csv(tmp_path):
    meas = synthetic_record(1.0, seed=1)
    return write_csv(meas, tmp_path / "good.csv")


def _edit(path, out, fn):
    lines = path.read_text().splitlines()
    out.write_text("\n".join(fn(lines)) + "\n")
    return out


@pytest.mark.parametrize("case, column", [
    ("missing", "c2_acc"), ("nan", "c1_disp"), ("time", "t"), ("mm", "c3_disp"),
    ("kN", "act1_force"), ("text", "act1_force"),
])
def test_bad_csv_exits_2_naming_the_column(tmp_path, capsys, case, column):
    good = _good_csv(tmp_path)
    header = good.read_text().splitlines()[1].split(",")
    j = header.index(column)

    def fn(lines):
        head, rows = lines[:2], [r.split(",") for r in lines[2:]]
        if case == "missing":
            return [head[0], ",".join(h for h in header if h != column)] + [
                ",".join(c for i, c in enumerate(r) if i != j) for r in rows]
        if case == "nan":
            rows[100][j] = "nan"
        elif case == "time":
            rows[300][0], rows[301][0] = rows[301][0], rows[300][0]
        elif case in ("mm", "kN"):
            f = 1e3 if case == "mm" else 1e-3
            for r in rows:
                r[j] = f"{float(r[j]) * f:.8e}"
        elif case == "text":
            rows[7][j] = "12 N"
        return head + [",".join(r) for r in rows]

    bad = _edit(good, tmp_path / "bad.csv", fn)
    out = tmp_path / "out"
    rc = main(["discrepancy", "--scenario", "discrepancy-rig", "--measured", str(bad),
               "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert f"column {column}" in err and "\n" not in err and "Traceback" not in err
    assert not out.exists()  # nothing written


def test_bad_scenario_value_exits_2(tmp_path, capsys):
    good = _good_csv(tmp_path)
    sc = tmp_path / "sc.toml"
    sc.write_text('name = "x"\ndescription = "x"\n[rig]\nconfig = "discrepancy_rig"\n'
                  "masses_kg = [85.0, -1.0, 85.0]\n")
    rc = main(["discrepancy", "--scenario", str(sc), "--measured", str(good),
               "--out", str(tmp_path / "o")])
    assert rc == 2 and "rig.masses_kg" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_gap_is_one_at_the_noise_level():
    """The gap definition: pure noise of the estimated level gives ~1."""
    rng = np.random.default_rng(0)
    t = np.arange(5000) * 1e-3
    from vlab.discrepancy.data import Measured, estimate_noise

    y = 1e-3 * np.sin(2 * np.pi * 2 * t)
    meas = Measured(t, {"c1_disp": y + rng.normal(0, 5e-6, t.size)}, "x")
    sigma = estimate_noise(meas.channels["c1_disp"], 1e-3)
    assert sigma == pytest.approx(5e-6, rel=0.1)
    assert gap(meas, {"c1_disp": y}, {"c1_disp": sigma}) == pytest.approx(1.0, rel=0.1)
