"""``vlab compare SCENARIO --over ...``: comparison sets and their Table 5.x layout."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from vlab.cli import main
from vlab.core.errors import ScenarioError
from vlab.studies.compare import parse_over, plan_set


@pytest.fixture(scope="module")
def test_a_set(tmp_path_factory):
    """test-a, 4 s, predictor none vs poly3 (constant 5 ms), through the CLI on two processes."""
    base = tmp_path_factory.mktemp("set") / "cmp"
    rc = main(["compare", "test-a", "--over", "compensation.predictor=none,poly3",
               "--set", "duration_s=4", "--out-dir", str(base), "--workers", "2"])
    assert rc == 0
    return base


def _summary(base, label):
    return json.loads((base / label / "summary.json").read_text())


def test_table_rows_and_verdicts(test_a_set):
    base = test_a_set
    rows = list(csv.DictReader((base / "table.csv").open()))
    assert [r["scheme"] for r in rows] == ["none", "poly3"]
    none, poly3 = rows
    s_none = _summary(base, "none")
    md = (base / "table.md").read_text().splitlines()
    md_none = next(line for line in md if line.startswith("| none |"))
    if s_none["status"] == "aborted":  # uncompensated: the 5 ms lag destabilises the loop
        assert s_none["abort_time_s"] < 4.0
        assert none["result"].startswith(f"instability (t = {s_none['abort_time_s']:.2f} s")
        assert "instability (t = " in md_none
        assert none["act1_mean_crit"] == "" and none["act1_rms_crit"] == ""
    else:
        assert float(none["act1_rms_crit"]) > float(poly3["act1_rms_crit"])
    # poly3 with the correct constant delay completes and is the reference scheme:
    # its criteria equal the own-denominator values of its summary
    s_poly3 = _summary(base, "poly3")
    assert s_poly3["status"] == "completed" and poly3["reference"] == "poly3"
    own = s_poly3["actuators"]["act1"]
    assert float(poly3["act1_mean_crit"]) == pytest.approx(own["mean_crit"])
    assert float(poly3["act1_rms_crit"]) == pytest.approx(own["rms_crit"])
    assert 0.0 < float(poly3["act1_rms_crit"]) < 5.0  # synchronised to a few % of the motion
    # Tables 5.3/5.4 columns: the main-step task includes a sub-step, so costs more
    assert float(poly3["main_step_cpu_us"]) > float(poly3["sub_step_cpu_us"]) > 0.0
    md_poly3 = next(line for line in md if line.startswith("| poly3 |"))
    assert f"{float(poly3['act1_rms_crit']):.2f}" in md_poly3
    assert (base / "compare.html").stat().st_size > 0


def test_reference_denominator(test_a_set):
    """Eq. (5.10) across runs: denominators come from the poly3/constant run's d_des."""
    from vlab.studies.compare import SetRun, table_rows

    base = test_a_set
    runs = [SetRun("poly3", "poly3", ())]
    rows, ref, acts = table_rows(base, runs)
    z = np.load(base / "poly3" / "timeseries.npz")
    err = z["d_act"][:, 0] - z["d_des"][:, 0]
    expected = 100 * np.sqrt(np.sum(err**2) / np.sum(z["d_des"][:, 0] ** 2))
    assert ref == "poly3" and acts == ["act1"]
    assert rows[0]["crit"]["act1"][1] == pytest.approx(expected, rel=1e-12)


def test_folder_mode_still_overlays(test_a_set, tmp_path):
    out = tmp_path / "overlay.html"
    assert main(["compare", str(test_a_set / "none"), str(test_a_set / "poly3"),
                 "--out", str(out)]) == 0
    assert "none" in out.read_text() and "poly3" in out.read_text()


@pytest.mark.parametrize("over", ["compensation.bogus=1,2",
                                  "compensation.estimator=constant,nope",
                                  "compensation.predictor"])
def test_bad_over_exits_2_and_writes_nothing(tmp_path, capsys, over):
    out = tmp_path / "never"
    assert main(["compare", "test-a", "--over", over, "--out-dir", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("vlab: error:")
    assert not out.exists()


def test_cartesian_product_plan():
    over = parse_over(["compensation.predictor=poly3,lpa", "compensation.delay_ms=4,5,6"])
    runs = plan_set(over, ["duration_s=2"])
    assert len(runs) == 6
    assert runs[0].overrides == ("duration_s=2", "compensation.predictor=poly3",
                                 "compensation.delay_ms=4")
    assert runs[-1].label == "predictor=lpa, delay_ms=6"
    assert len({r.folder for r in runs}) == 6
    assert parse_over(["numerical.masses_kg=[1,2],[3,4]"])[0][1] == ["[1,2]", "[3,4]"]
    with pytest.raises(ScenarioError):
        parse_over(["compensation.predictor=poly3,poly3"])
