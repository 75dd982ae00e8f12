"""The discrepancy workflow on the actuator alone: command vs measured displacement and force.

Synthetic records come from the servo-hydraulic MuJoCo plant of the
``discrepancy-actuator`` scenario (47 kg / 65 N/mm SDOF specimen, 3 s sine
sweep 0.5-10 Hz, 2 mm; 6 s in the slow matrix) with a hidden effect, the plant's in-loop transducer
noise and 3 um / 2 N logging noise.  The workflow must name exactly the
hidden effect and its part, size it within 20 %, bring the gap to the noise
level, and say "no missing effect" on clean data.  The rest of
``ACT_MATRIX`` (other sizes, seeds, two-effect records) is ``-m slow``.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from vlab.cli import main
from vlab.discrepancy.actuator import run_actuator_workflow, twin_from_scenario
from vlab.discrepancy.actuator_twin import ACT_MATRIX, replay_actuator, synthetic_record, write_csv
from vlab.discrepancy.localise import gap
from vlab.discrepancy.workflow import settings_from_scenario
from vlab.scenarios.loader import load_scenario

SCENARIO = "discrepancy-actuator"
# one effect of each kind in the default suite (a sensor and a transfer-system effect); the
# rest of the matrix, including command delay and saturation, under -m slow
FAST = ["sensor_delay_disp_3ms", "friction_150N"]
SLOW = [n for n in ACT_MATRIX if n not in (*FAST, "none", "sensor_gain_force")]


@pytest.fixture(scope="module")
def setup():
    sc = load_scenario(SCENARIO)
    return sc, twin_from_scenario(sc), settings_from_scenario(sc)


def _record(twin, name, duration_s=3.0):
    hidden, seed = ACT_MATRIX[name]
    return synthetic_record(twin.replaced(hidden), duration_s, seed=seed)


def _check(findings, hidden):
    """Exactly the hidden effects and parts, each parameter within 20 %, gap at noise."""
    found = {(e["effect"], e["where"]): e["parameters"] for e in findings["effects"]}
    assert set(found) == {(e.effect, e.where) for e in hidden}, findings["effects"]
    for e in hidden:
        for key, true in e.parameters.items():
            est = found[(e.effect, e.where)][key]
            if key == "gain":  # the factor's departure from 1 is what is estimated
                assert abs((est - 1) - (true - 1)) <= 0.2 * abs(true - 1), (key, est, true)
            else:
                assert abs(est - true) <= 0.2 * abs(true), (key, est, true)
    assert findings["gap_after"] <= 1.3  # the scenario's noise_gap
    if hidden:  # most of the residual energy above the noise (gap 1) is explained
        g0, g1 = findings["gap_before"], findings["gap_after"]
        assert g1**2 - 1 < 0.3 * (g0**2 - 1)


def test_no_missing_effect_on_clean_data(setup):
    _, twin, settings = setup
    res = run_actuator_workflow(_record(twin, "none"), twin, settings)
    f = res.findings()
    assert f["effects"] == [] and f["conclusion"] == "no missing effect"
    assert f["gap_before"] == f["gap_after"] <= 1.3


@pytest.mark.parametrize("name", FAST)
def test_workflow_names_and_sizes_the_hidden_effect(setup, name):
    _, twin, settings = setup
    res = run_actuator_workflow(_record(twin, name), twin, settings)
    _check(res.findings(), ACT_MATRIX[name][0])


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW)
def test_workflow_matrix(setup, name):
    _, twin, settings = setup
    res = run_actuator_workflow(_record(twin, name, 6.0), twin, settings)
    _check(res.findings(), ACT_MATRIX[name][0])


def test_cli_end_to_end_and_model_round_trip(setup, tmp_path):
    """A force-calibration error through ``python -m vlab.cli``; model.toml is the updated twin."""
    _, twin, _ = setup
    meas = _record(twin, "sensor_gain_force")
    csv = write_csv(meas, tmp_path / "lab.csv")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "vlab.cli", "discrepancy", "--scenario",
                           SCENARIO, "--measured", str(csv), "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "sensor_gain at act1_force" in proc.stdout
    f = json.loads((out / "findings.json").read_text())
    _check(f, ACT_MATRIX["sensor_gain_force"][0])
    assert set(f["effects"][0]) >= {"effect", "where", "parameters", "gap_before", "gap_after"}
    assert "<img src='data:image/png;base64," in (out / "report.html").read_text()
    updated = twin_from_scenario(load_scenario(str(out / "model.toml")))
    assert [(e.effect, e.where) for e in updated.effects] == [("sensor_gain", "act1_force")]
    noise = {c: f["noise"][c] for c in ("act1_disp", "act1_force")}
    assert gap(meas, replay_actuator(updated, meas), noise) == pytest.approx(f["gap_after"],
                                                                             rel=1e-6)


def _bad(path, kind):
    lines = path.read_text().splitlines()
    head = [i for i, ln in enumerate(lines) if ln.startswith("t,")][0]
    cols = lines[head].split(",")
    rows = [ln.split(",") for ln in lines[head + 1:]]
    if kind == "missing":
        j = cols.index("act1_force")
        cols.pop(j)
        for r in rows:
            r.pop(j)
    elif kind == "nan":
        rows[100][cols.index("act1_com")] = "nan"
    elif kind == "time":
        rows[50][0], rows[51][0] = rows[51][0], rows[50][0]
    elif kind == "mm":
        j = cols.index("act1_disp")
        for r in rows:
            r[j] = repr(float(r[j]) * 1e3)
    elif kind == "kN":
        j = cols.index("act1_force")
        for r in rows:
            r[j] = repr(float(r[j]) * 1e-3)
    path.write_text("\n".join([",".join(cols)] + [",".join(r) for r in rows]) + "\n")
    return path


@pytest.mark.parametrize("kind, column", [("missing", "act1_force"), ("nan", "act1_com"),
                                          ("time", "column t"), ("mm", "act1_disp"),
                                          ("kN", "act1_force")])
def test_bad_csv_exits_2_naming_the_column_and_writes_nothing(setup, tmp_path, capsys, kind,
                                                              column):
    _, twin, _ = setup
    csv = write_csv(synthetic_record(twin, 1.0, seed=1), tmp_path / "lab.csv")
    _bad(csv, kind)
    out = tmp_path / "out"
    rc = main(["discrepancy", "--scenario", SCENARIO, "--measured", str(csv), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and column in err and "Traceback" not in err
    assert not out.exists()


def test_saturation_twin_keeps_the_small_signal_loop(setup):
    """The valve-limit entry changes only what exceeds the limit: a 0.2 mm sweep
    (peak speed 13 mm/s) replays identically with v_max = 0.07 m/s, a 2 mm one does not."""
    _, twin, _ = setup
    from vlab.discrepancy.twin import Effect

    sat = twin.with_effect(Effect("valve_saturation", "act1", {"v_max_m_s": 0.07}))
    for amp, same in ((2e-4, True), (2e-3, False)):
        meas = synthetic_record(twin, 2.0, seed=1, amplitude_m=amp)
        a, b = replay_actuator(twin, meas), replay_actuator(sat, meas)
        diff = float(np.max(np.abs(a["act1_disp"] - b["act1_disp"])))
        assert (diff < 0.5e-6) == same, diff
