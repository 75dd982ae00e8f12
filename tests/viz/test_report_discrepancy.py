"""The discrepancy reports (rig and column twins): units on every axis, 4 digits, the noise.

Short clean records (nothing found, so the workflows stop after the nominal
replay); one evidence round with 17-digit parameters is added to the rig
result so that the evidence tables are rendered too.
"""

import re
import tomllib

import pytest

import vlab.discrepancy.column_report as column_report
import vlab.discrepancy.report as report
from vlab.core.reference import REFERENCE_CITATION, REFERENCE_SHORT
from vlab.discrepancy.column import run_column_workflow
from vlab.discrepancy.column_synthetic import column_record
from vlab.discrepancy.column_twin import ColumnTwin
from vlab.discrepancy.driver import Round
from vlab.discrepancy.synthetic import case_record
from vlab.discrepancy.twin import Effect, Twin
from vlab.discrepancy.workflow import Settings, run_workflow

FAST = Settings(max_effects=1, n_fit=1, max_evaluations=4, fit_window_s=2.0,
                polish_evaluations=2)
_IMG = re.compile(r"<img src='data:image/png;base64,[^']+'>")
_NUMBER = re.compile(r"(?<![\w.])-?\d+\.\d+(?:e[-+]\d+)?")


def _capture(monkeypatch, module) -> list:
    """Axis labels of every figure the module embeds: ``[(title, [(xlabel, ylabel)])]``."""
    seen = []
    real = report._png

    def spy(fig):
        seen.append([(ax.get_xlabel(), ax.get_ylabel(), ax.get_label()) for ax in fig.axes])
        return real(fig)

    monkeypatch.setattr(module, "_png", spy)
    return seen


def _significant(number: str) -> int:
    mantissa = number.lstrip("-").split("e")[0].replace(".", "").lstrip("0")
    return len(mantissa)


@pytest.fixture(scope="module")
def rig():
    """``(page, findings, labels)`` of the rig twin on a clean 3 s record, plus one round."""
    meas = case_record("none_s3", duration_s=3.0)
    res = run_workflow(meas, Twin(), FAST)
    chosen = Effect("coulomb_friction", "carriage1", {"fc_N": 19.9948095610144})
    res.rounds.append(Round(
        gap_before=142.13107390069555, window_s=(1.0, 3.0),
        screened=[{"candidate": chosen, "reduction": 0.91470123456789}],
        tried=[{"effects": [chosen.as_dict()], "gap_val": 1.7201234567891,
                "criterion_change": -690.2345678912}],
        chosen=chosen, gap_after=1.0252784022895436))
    mp = pytest.MonkeyPatch()
    labels = _capture(mp, report)
    page = report.render_report(meas, res)
    mp.undo()
    return page, res.findings(), labels


@pytest.fixture(scope="module")
def column():
    meas = column_record(duration_s=2.0, seed=3)
    res = run_column_workflow(meas, ColumnTwin({}, []), Settings(n_fit=1, max_evaluations=4))
    mp = pytest.MonkeyPatch()
    labels = _capture(mp, column_report)
    page = column_report.render_report(meas, res)
    mp.undo()
    return page, res.findings(), labels


def test_rig_overlays_carry_units(rig):
    _, findings, labels = rig
    overlays = labels[0]
    assert [y for _, y, _ in overlays] == [
        "act1_force (N)", "c1_disp (mm)", "c2_disp (mm)", "c3_disp (mm)",
        "c1_acc (m/s²)", "c2_acc (m/s²)", "c3_acc (m/s²)"]
    assert overlays[-1][0] == "time t (s)"
    # residual maps: time and frequency axes in their units, the ratio marked (-)
    assert [x for x, _, _ in labels[1][:2]] == ["time t (s)", "time t (s)"]
    assert labels[1][2][1] == "log10(RMS residual / noise RMS) (-)"  # the colour bar
    assert labels[2][0][:2] == ("frequency band (Hz)", "residual PSD / noise floor (-)")


def test_rig_report_numbers_have_four_digits(rig):
    page, findings, _ = rig
    text = _IMG.sub("", page)
    numbers = _NUMBER.findall(text)
    assert numbers and max(map(_significant, numbers)) <= 4, numbers
    # the 17-digit parameters of the round, as written on the page
    assert "<b>coulomb_friction</b> at <b>carriage1</b> (fc_N = 19.99), gap 142.1 &rarr; 1.025" \
        in page
    assert "<td>fc_N = 19.99</td><td class='num'>1.72</td><td class='num'>-690.2</td>" in page
    # noise RMS in the display unit: a displacement channel's metres shown as mm
    noise_mm = findings["noise"]["c1_disp"] * 1e3
    assert f"<tr><td>c1_disp</td><td>mm</td><td class='num'>{noise_mm:.4g}</td>" in page


def test_rig_report_compares_the_final_gap_with_the_estimated_noise(rig):
    page, findings, _ = rig
    assert set(findings["noise"]) == {"act1_force", "c1_disp", "c2_disp", "c3_disp", "c1_acc",
                                      "c2_acc", "c3_acc"}
    assert (f"The final gap is {findings['gap_after']:.4g} times the noise level the workflow "
            f"estimated from the record (before the update: {findings['gap_before']:.4g} "
            "times); the noise RMS of each of the 7 channels") in page
    assert f"refer to {REFERENCE_CITATION}." in page


def test_gap_sentence_says_nothing_without_a_noise_estimate():
    assert report.gap_sentence({"gap_before": 3.0, "gap_after": 1.2}) == ""
    said = report.gap_sentence({"gap_before": 3.0, "gap_after": 1.2, "noise": {"a": 1.0},
                                "effects": [{}]})
    assert said.startswith("The final gap is 1.2 times the noise level") and "3 times" in said


def test_column_report_units_and_digits(column):
    page, findings, labels = column
    assert [y for _, y, _ in labels[0]] == ["act1_force residual (N)", "act2_force residual (N)"]
    assert [(x, y) for x, y, _ in labels[1]] == [("storey 1 drift (mm)", "storey shear (kN)"),
                                                  ("storey 2 drift (mm)", "storey shear (kN)")]
    assert f"Storey shear vs drift (Figure 7.8 of {REFERENCE_SHORT})" in page
    numbers = _NUMBER.findall(_IMG.sub("", page))
    assert numbers and max(map(_significant, numbers)) <= 4, numbers
    assert f"The final gap is {findings['gap_after']:.4g} times the noise level" in page
    assert "No round:" in page


def test_model_file_comments_are_rounded_but_values_are_not():
    fc = 19.9948095610144
    text = report.scenario_toml({"rig.coulomb_N": [fc, 0.0, 0.0]}, {"description": "rig"}, 1,
                                [Effect("coulomb_friction", "carriage1", {"fc_N": fc})], "twin")
    assert "# effects: coulomb_friction at carriage1 (fc_N = 19.99)" in text
    assert tomllib.loads(text)["rig"]["coulomb_N"] == [fc, 0.0, 0.0]  # full precision kept
