"""The reference's two-pass procedure from the command line alone (section 5.2.3.4).

``vlab run test-a --set compensation.estimator=pre-recorded --set
compensation.record=runs/test-a-constant`` measures the delay and amplitude
factor along the earlier run and replays them: the same record, and so the
same run to the bit, as the ``.npz`` written by ``prerecord_from_run``.
"""

import json

import numpy as np
import pytest

from vlab.cli import main
from vlab.runs import run_scenario
from vlab.studies.compare import prerecord_from_run

SHORT = ["--set", "duration_s=4", "--no-record", "--quiet"]


@pytest.fixture(scope="module")
def first_pass(tmp_path_factory):
    out = tmp_path_factory.mktemp("pass1") / "test-a-constant"
    run_scenario("test-a", ["duration_s=4"], out, record=False, report=False)
    return out


def _summary(folder):
    return json.loads((folder / "summary.json").read_text())


def test_a_run_folder_is_a_record_and_gives_the_npz_route_to_the_bit(first_pass, tmp_path):
    pre = ["--set", "compensation.estimator=pre-recorded"]
    by_folder, by_file = tmp_path / "folder", tmp_path / "file"
    npz = prerecord_from_run(first_pass, tmp_path / "record.npz")
    assert main(["run", "test-a", *SHORT, *pre, "--set", f'compensation.record="{first_pass}"',
                 "--out", str(by_folder)]) == 0
    run_scenario("test-a", ["duration_s=4", "compensation.estimator=pre-recorded",
                            f'compensation.record="{npz}"'], by_file, record=False, report=False)
    a, b = _summary(by_folder)["actuators"], _summary(by_file)["actuators"]
    assert a == b
    with np.load(by_folder / "timeseries.npz") as x, np.load(by_file / "timeseries.npz") as y:
        np.testing.assert_array_equal(x["d_act"], y["d_act"])
        delay = x["delay_estimate_s"][:, 0]
    # the replayed delay is the measured one of the first pass: near the 4-5 ms of Test A's
    # actuator, and it varies along the sweep (a constant estimate would not)
    assert 3e-3 < np.median(delay) < 7e-3 and np.ptp(delay[len(delay) // 2:]) > 1e-5


def test_an_aborted_or_missing_run_folder_is_refused_in_one_line(capsys, tmp_path):
    bad = tmp_path / "aborted"
    bad.mkdir()
    (bad / "summary.json").write_text('{"status": "aborted"}')
    np.savez(bad / "timeseries.npz", time_s=np.zeros(3), d_com=np.zeros(3), d_act=np.zeros(3))
    (bad / "scenario.toml").write_text("")
    rc = main(["run", "test-a", *SHORT, "--set", "compensation.estimator=pre-recorded",
               "--set", f'compensation.record="{bad}"', "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "need a completed run" in err[0]
