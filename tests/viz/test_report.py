"""report.html is self-contained and shows the run's numbers; vlab report / vlab compare."""

import base64
import html
import json
import re
import struct

import numpy as np
import pytest

from vlab.cli import main
from vlab.cli.run import run_scenario
from vlab.runs import load_run
from vlab.viz.figures import amplitude_spectrum, sync_figures
from vlab.viz.report import write_report

_SRC = re.compile(r"""(?:src|href)\s*=\s*["']([^"']*)["']""", re.I)


def _images(page: str) -> list[tuple[int, int]]:
    """(width, height) of every embedded PNG (read from its IHDR chunk)."""
    out = []
    for b64 in re.findall(r'src="data:image/png;base64,([^"]+)"', page):
        png = base64.b64decode(b64)
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        out.append(struct.unpack(">II", png[16:24]))
    return out


@pytest.fixture(scope="module")
def abort_run(tmp_path_factory):
    """mdof10 with a 2 mm stroke interlock: aborts after about 0.24 s."""
    out = tmp_path_factory.mktemp("rep") / "abort"
    run_scenario("mdof10", ["duration_s=1.5", "safety.stroke_mm=2"], out, record=True)
    return out


@pytest.fixture(scope="module")
def ideal_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "ideal"
    run_scenario("mdof10", ["duration_s=0.6", "plant=ideal"], out, record=True)
    return out


def test_report_is_self_contained_with_its_figures(mdof_run):
    page = (mdof_run / "report.html").read_text()
    assert all(s.startswith("data:") for s in _SRC.findall(page))
    assert "url(" not in page and "<script" not in page and "<link" not in page
    sizes = _images(page)
    assert len(sizes) >= 5 and all(w > 300 and h > 150 for w, h in sizes)
    for caption in ("act2: synchronisation plots", "act2: time histories",
                    "interface response spectrum", "force-displacement loops"):
        assert f"<figcaption>{caption}</figcaption>" in page
    summary = json.loads((mdof_run / "summary.json").read_text())
    crit = summary["actuators"]["act2"]["rms_crit"]
    assert f"<td>actuators.act2.rms_crit</td><td>{crit:.4g}</td>" in page


def test_synchronisation_plots_are_those_of_figure_5_4(mdof_run):
    summary, data, names = load_run(mdof_run)
    ((caption, fig),) = sync_figures(data, names)
    a1, a2, a3 = fig.axes
    x, y = a3.lines[0].get_data()
    np.testing.assert_allclose(x, data["d_des"][:, 0] * 1e3)
    np.testing.assert_allclose(y, data["d_act"][:, 0] * 1e3)
    x, y = a1.lines[0].get_data()
    np.testing.assert_allclose(x, data["d_com"][:, 0] * 1e3)
    # the command leads the desired output: the d_com/d_des loop is wider than d_act/d_des
    width = [np.std(ax.lines[0].get_data()[1] - ax.lines[0].get_data()[0]) for ax in (a2, a3)]
    assert width[0] > width[1]


def test_amplitude_spectrum_peaks_at_the_sine():
    t = np.arange(0, 8, 1e-3)
    f, a = amplitude_spectrum(t, 3.0 * np.sin(2 * np.pi * 5.0 * t))
    assert f[np.argmax(a)] == pytest.approx(5.0, abs=0.2)
    assert a.max() == pytest.approx(3.0, rel=0.02)


def test_aborted_run_shows_the_reason_and_the_last_seconds(abort_run):
    summary = json.loads((abort_run / "summary.json").read_text())
    assert summary["status"] == "aborted"
    page = (abort_run / "report.html").read_text()
    # the reason without its own " at t=0.24 s": the banner states the time
    reason = summary["abort_reason"].rsplit(" at t=", 1)[0]
    assert "stroke limit" in reason
    assert (f'<div class="verdict bad">aborted at t = {summary["abort_time_s"]:.4g} s: '
            f"{html.escape(reason)}<small>") in page
    assert page.index("verdict bad") < page.index("last seconds before the abort") < page.index(
        "<h2>Full summary</h2>")
    # the criteria are not computed on a run aborted before 1 s: "-" and why
    assert summary["actuators"]["act2"]["rms_crit"] is None
    assert ('<tr><th>rms error criterion</th><td class="num">-</td>' in page
            and "Not computed (-) when the run stopped before 1 s." in page)
    assert not re.search(r"\d\.\d{10,}", page)
    assert len(_images(page)) >= 5


def test_vlab_report_regenerates_and_rejects_other_folders(abort_run, tmp_path, capsys):
    (abort_run / "report.html").unlink()
    assert main(["report", str(abort_run)]) == 0
    assert (abort_run / "report.html").is_file()
    assert main(["report", str(tmp_path)]) == 2
    assert "run_dir" in capsys.readouterr().err


def test_vlab_compare_puts_metrics_side_by_side(mdof_run, abort_run, tmp_path):
    out = tmp_path / "cmp.html"
    assert main(["compare", str(mdof_run), str(abort_run), "--out", str(out)]) == 0
    page = out.read_text()
    assert all(s.startswith("data:") for s in _SRC.findall(page))
    peak = [json.loads((d / "summary.json").read_text())["actuators"]["act2"]["peak_force_N"]
            for d in (mdof_run, abort_run)]
    assert (f"<tr><td>actuators.act2.peak_force_N</td><td>{peak[0]:.4g}</td>"
            f"<td>{peak[1]:.4g}</td></tr>") in page
    assert not re.search(r"\d\.\d{10,}", page)  # 4 significant digits, as on the run report
    assert "<tr><td>status</td><td>completed</td><td>aborted</td></tr>" in page
    assert f"<th>{mdof_run.name}</th><th>{abort_run.name}</th>" in page
    assert len(_images(page)) == 4  # d_act, sync error, energy, spectrum


def test_ideal_plant_recording_has_the_stick_model_but_no_rig(ideal_run):
    from conftest import entities

    found = entities(ideal_run / "recording.rrd")
    assert "/scene/numerical/stick" in found
    assert not any(e.startswith("/scene/rig") for e in found)


def test_report_of_an_open_loop_run_uses_the_actuator_spectrum(sdof_run, tmp_path):
    summary, data, names = load_run(sdof_run)
    page = write_report(tmp_path / "r.html", summary, data, names).read_text()
    assert "numerical substructure" not in page
    assert "<figcaption>interface response spectrum</figcaption>" in page


def test_aborted_recording_ends_at_the_abort_with_its_reason(abort_run):
    from conftest import column, scalars

    summary = json.loads((abort_run / "summary.json").read_text())
    t, text = column(abort_run / "recording.rrd", "/events", "TextLog:text")
    assert t[0] == pytest.approx(summary["abort_time_s"], abs=1e-9)
    assert summary["abort_reason"] in text[0][0]
    t, _ = scalars(abort_run / "recording.rrd", "/actuators/act2/d_act_mm")
    assert t[-1] == pytest.approx(summary["sim_duration_s"], abs=1e-9)
