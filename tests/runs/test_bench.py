"""``vlab bench``: the table and JSON of a short benchmark (slow: it times real runs)."""

import json

import pytest

from vlab.cli import main
from vlab.runs.bench import PARTS, format_table


@pytest.mark.slow
def test_bench_writes_the_split_and_the_physics_share(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "test-a", "--duration", "2", "--repeat", "2", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert set(res) >= {"machine", "scenarios"} and list(res["scenarios"]) == ["test-a"]
    row = res["scenarios"]["test-a"]  # the notes/contracts.md layout: one entry per name
    assert row["realtime_factor"] == row["realtime_factor_median"] > 0
    assert row["status"] == "completed" and row["kernels"] == "compiled"
    assert row["simulated_s"] == pytest.approx(2.0) and row["sub_steps"] == 4000
    assert row["wall_s_min"] <= row["wall_s_median"] <= row["wall_s_max"]
    # the parts add up to the wall time per sub-step (bookkeeping is the remainder)
    split = row["per_sub_step_us"]
    assert set(split) == set(PARTS) and min(split.values()) >= 0
    assert sum(split.values()) == pytest.approx(row["us_per_sub_step"], rel=0.02)
    # physics: 5 physics steps per 0.5 ms sub-step at the measured mj_step cost
    assert split["physics"] == pytest.approx(5 * row["mj_step_us"], rel=1e-9)
    assert 0 < row["physics_share"] < 1 and 0 < row["startup_s"] < 30
    assert row["peak_rss_MB"] > 50
    assert "`test-a`" in capsys.readouterr().out


def test_table_marks_a_failed_scenario():
    text = format_table([{"scenario": "x", "status": "failed", "error": "boom"}])
    assert "failed: boom" in text.splitlines()[-1]


def test_bad_duration_is_bad_input(capsys):
    assert main(["bench", "test-a", "--duration", "-1"]) == 2
    assert "--duration" in capsys.readouterr().err


def test_unknown_scenario_is_bad_input_before_any_run(capsys):
    assert main(["bench", "no-such-scenario"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_a_bad_value_is_caught_when_the_scenario_builds(capsys):
    assert main(["bench", "test-a", "--set", "kernels=fast"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "kernels" in err and "fast" in err
