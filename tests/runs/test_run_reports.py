"""Reports of run folders through vlab.runs: ``vlab report`` and ``vlab compare DIR ...``."""

from __future__ import annotations

import numpy as np
import pytest

from vlab.cli import main
from vlab.runs import read_run, report_run_dir, write_compare, write_run


def _sine_run(folder, lag_s: float):
    """A 2 s, 1 Hz sine run whose actual output lags the desired one by ``lag_s``."""
    t = np.arange(0.0, 2.0, 1e-3)
    des = 0.01 * np.sin(2 * np.pi * t)[:, None]
    act = 0.01 * np.sin(2 * np.pi * (t - lag_s))[:, None]
    data = {"time_s": t, "d_des": des, "d_com": des, "d_act": act, "force_N": 1e3 * act,
            "main_time_s": t[::10], "main_disp_m": act[::10],
            "actuator_names": np.array(["act1"]), "dof_names": np.array(["m1"])}
    summary = {"scenario": "sine", "status": "completed", "stable": True,
               "actuators": {"act1": {"mean_crit": 1.0, "rms_crit": 2.0}}}
    return write_run(folder, summary, data, {"name": "sine"}, actuator_names=["act1"],
                     dof_names=["m1"], record=False)


def test_report_regenerates_the_run_folders_report(tmp_path, capsys):
    run = _sine_run(tmp_path / "a", 0.004)
    (run / "report.html").unlink()
    assert main(["report", str(run)]) == 0
    assert capsys.readouterr().out.strip() == str(run / "report.html")
    assert "vlab run: sine" in (run / "report.html").read_text()
    assert report_run_dir(run, tmp_path / "r.html") == tmp_path / "r.html"


def test_compare_overlays_the_folders_in_one_page(tmp_path):
    runs = [_sine_run(tmp_path / name, lag) for name, lag in (("a", 0.0), ("b", 0.01))]
    out = write_compare(tmp_path / "c.html", runs)
    page = out.read_text()
    assert "vlab compare: a, b" in page and page.count("data:image/png;base64") >= 4
    assert read_run(runs[1]).data["d_act"].shape == (2000, 1)


@pytest.mark.parametrize("command", [["report"], ["compare", "--out", "x.html"]])
def test_a_folder_that_is_no_run_exits_2_in_one_line(tmp_path, capsys, command):
    empty = tmp_path / "empty"
    empty.mkdir()
    rc = main([command[0], str(empty), *command[1:]])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err
    assert "run_dir" in err and "no summary.json" in err
    assert not (empty / "report.html").exists()
