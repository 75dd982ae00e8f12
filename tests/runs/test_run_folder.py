"""The run folder (vlab.runs): complete or absent, summary.json last, read back as written."""

from __future__ import annotations

import json
import os
import tomllib

import numpy as np
import pytest

import vlab.runs.folder as folder_mod
from vlab.core.errors import ScenarioError
from vlab.runs import RUN_FILES, read_run, run_scenario, toml_dump, write_run
from vlab.scenarios.loader import load_scenario

#: The files of a run without a recording.
NO_RRD = set(RUN_FILES) - {"recording.rrd"}


@pytest.fixture(scope="module")
def mdof_run(tmp_path_factory):
    """A short mdof10 run written by run_scenario (no recording)."""
    out = tmp_path_factory.mktemp("run") / "mdof10"
    folder, summary = run_scenario("mdof10", ["duration_s=0.2"], out, record=False)
    return folder, summary


def _small(n: int = 5) -> tuple[dict, dict, dict]:
    """Summary, arrays and scenario of a tiny synthetic run (no figures: empty time_s)."""
    data = {"time_s": np.zeros(0), "d_des": np.zeros((0, 1)), "d_act": np.zeros((0, 1)),
            "main_disp_m": np.arange(n, dtype=float).reshape(-1, 1),
            "actuator_names": np.array(["act1"]), "dof_names": np.array(["m1"])}
    summary = {"scenario": "tiny", "status": "completed", "actuators": {"act1": {}}}
    scenario = {"name": "tiny", "duration_s": 0.1, "compensation": {"delay_ms": 4.7}}
    return summary, data, scenario


def _write(folder, **kw):
    summary, data, scenario = _small(**kw)
    return write_run(folder, summary, data, scenario, actuator_names=["act1"],
                     dof_names=["m1"], record=False)


def _partials(path) -> list[str]:
    return sorted(p.name for p in path.iterdir() if ".partial" in p.name)


def test_run_scenario_writes_the_complete_set_and_no_temporary(mdof_run):
    folder, summary = mdof_run
    assert {p.name for p in folder.iterdir()} == NO_RRD
    assert _partials(folder.parent) == [] and _partials(folder) == []
    assert json.loads((folder / "summary.json").read_text()) == summary


def test_read_run_gives_back_what_was_written(mdof_run):
    folder, summary = mdof_run
    rec = read_run(folder)
    assert rec.summary == summary and rec.status == summary["status"]
    with np.load(folder / "timeseries.npz") as z:
        assert sorted(rec.data) == sorted(z.files)
        for k in z.files:
            np.testing.assert_array_equal(rec.data[k], z[k])
    assert rec.scenario == tomllib.loads((folder / "scenario.toml").read_text())
    assert rec.scenario["name"] == "mdof10" and rec.scenario["duration_s"] == 0.2
    assert rec.scenario_values == dict(load_scenario("mdof10", ["duration_s=0.2"]).values)
    assert rec.actuator_names == list(summary["actuators"])
    part = read_run(folder, arrays=("d_des", "d_act"))
    assert sorted(part.data) == ["d_act", "d_des"]


def test_read_run_names_what_is_missing(tmp_path, mdof_run):
    with pytest.raises(ScenarioError, match="not a run folder \\(no summary.json\\)"):
        read_run(tmp_path)
    with pytest.raises(ScenarioError, match="no_such_array"):
        read_run(mdof_run[0], arrays=("no_such_array",))


@pytest.mark.parametrize("exists", [False, True])
def test_absent_or_empty_folder_ends_up_complete(tmp_path, exists):
    out = tmp_path / "a" / "run"
    if exists:
        out.mkdir(parents=True)
    assert _write(out) == out
    assert {p.name for p in out.iterdir()} == NO_RRD
    assert _partials(out.parent) == []
    summary, data, scenario = _small()
    assert (out / "summary.json").read_text() == json.dumps(summary, indent=2) + "\n"
    assert (out / "scenario.toml").read_text() == toml_dump(scenario)
    rec = read_run(out)
    np.testing.assert_array_equal(rec.data["main_disp_m"], data["main_disp_m"])
    assert rec.scenario == scenario
    assert rec.scenario_values == {"name": "tiny", "duration_s": 0.1,
                                   "compensation.delay_ms": 4.7}


def test_files_have_the_permissions_of_a_plain_write(tmp_path):
    out = _write(tmp_path / "run")
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    plain_dir = tmp_path / "plain_dir"
    plain_dir.mkdir()
    assert out.stat().st_mode & 0o777 == plain_dir.stat().st_mode & 0o777
    for name in NO_RRD:
        assert (out / name).stat().st_mode & 0o777 == plain.stat().st_mode & 0o777


def test_non_empty_folder_is_refused_without_force_and_replaced_whole_with_it(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("kept")
    (out / "recording.rrd").write_text("stale recording of an earlier run")
    with pytest.raises(ScenarioError, match="not empty \\(use --force"):
        _write(out, n=7)
    assert {p.name for p in out.iterdir()} == {"notes.txt", "recording.rrd"}
    summary, data, scenario = _small(n=7)
    write_run(out, summary, data, scenario, actuator_names=["act1"], dof_names=["m1"],
              record=False, force=True)
    assert {p.name for p in out.iterdir()} == NO_RRD  # no stale recording beside the summary
    assert read_run(out).data["main_disp_m"].shape == (7, 1)
    assert _partials(tmp_path) == [] and [p.name for p in tmp_path.iterdir()] == ["run"]


@pytest.mark.parametrize("exists", [False, True])
def test_summary_json_is_moved_into_place_last(tmp_path, monkeypatch, exists):
    out = tmp_path / "run"
    if exists:
        out.mkdir()
        (out / "notes.txt").write_text("x")
    moved = []
    real = os.replace

    def spy(src, dst):
        moved.append(os.path.basename(dst))
        real(src, dst)

    monkeypatch.setattr(folder_mod.os, "replace", spy)
    summary, data, scenario = _small()
    write_run(out, summary, data, scenario, actuator_names=["act1"], dof_names=["m1"],
              record=False, force=exists)
    files = [m for m in moved if m in RUN_FILES]
    assert files[-1] == "summary.json" and sorted(files) == sorted(NO_RRD)
    assert moved[-1] == "run"  # the whole folder moved into place after its files


def _failing_report(*args, **kwargs):
    raise RuntimeError("disk full")


def test_failed_write_leaves_no_folder_and_no_temporary(tmp_path, monkeypatch):
    monkeypatch.setattr("vlab.viz.write_report", _failing_report)
    out = tmp_path / "run"
    with pytest.raises(RuntimeError, match="disk full"):
        _write(out)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_failed_forced_write_leaves_the_old_run_whole(tmp_path, monkeypatch):
    out = tmp_path / "run"
    _write(out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setattr("vlab.viz.write_report", _failing_report)
    summary, data, scenario = _small(n=3)
    with pytest.raises(RuntimeError, match="disk full"):
        write_run(out, summary, data, scenario, actuator_names=["act1"], dof_names=["m1"],
                  record=False, force=True)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert _partials(tmp_path) == []


def test_bad_scenario_copy_is_refused_before_anything_is_written(tmp_path):
    summary, data, _ = _small()
    out = tmp_path / "run"
    with pytest.raises(tomllib.TOMLDecodeError):
        write_run(out, summary, data, {"a b": 1}, actuator_names=["act1"], dof_names=["m1"],
                  record=False)
    assert list(tmp_path.iterdir()) == []


def test_symlinked_or_working_folder_is_written_in_place(tmp_path, monkeypatch):
    target = tmp_path / "target"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target, target_is_directory=True)
    _write(link)
    assert link.is_symlink() and {p.name for p in target.iterdir()} == NO_RRD
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    _write(".")
    assert {p.name for p in here.iterdir()} == NO_RRD and _partials(tmp_path) == []


def test_out_that_is_a_file_exits_2_before_the_run(tmp_path, capsys):
    from vlab.cli import main

    out = tmp_path / "file"
    out.write_text("x")
    assert main(["run", "mdof10", "--out", str(out), "--no-record", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--out" in err and str(out) in err
    assert out.read_text() == "x"
