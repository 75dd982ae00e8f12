"""report.html is a test sheet: verdict, headline numbers, set-up, provenance, 4 digits.

Uses the session's short mdof10 run (``mdof_run``, 0.6 s, MuJoCo rig, completed):
the numbers on the sheet are those of its ``summary.json`` and ``scenario.toml``.
"""

import html
import json
import re
import tomllib

import numpy as np
import pytest

from vlab.core.reference import REFERENCE_CITATION, REFERENCE_SHORT
from vlab.runs import load_run
from vlab.transfer.registry import InterlockParams
from vlab.viz import figures as fg
from vlab.viz.report import write_report
from vlab.viz.report_sheet import fmt_num, fmt_value, setup_html, verdict_html

_LONG_FLOAT = re.compile(r"\d\.\d{10,}")


@pytest.fixture(scope="module")
def sheet(mdof_run):
    """``(page, summary, scenario)`` of the completed run."""
    page = (mdof_run / "report.html").read_text()
    summary = json.loads((mdof_run / "summary.json").read_text())
    scenario = tomllib.loads((mdof_run / "scenario.toml").read_text())
    return page, summary, scenario


def test_verdict_banner_opens_the_sheet(sheet):
    page, summary, _ = sheet
    assert summary["status"] == "completed" and summary["stable"] is True
    banner = ('<div class="verdict ok">completed<small>0.6 s simulated, response stable'
              "</small></div>")
    assert banner in page
    assert page.index(banner) < page.index("<h2>Headline numbers</h2>") < page.index("<figure")
    assert "verdict bad" not in page


def test_headline_numbers_are_the_summary_with_units(sheet):
    page, summary, _ = sheet
    act = summary["actuators"]["act2"]
    # Eq. 5.10 criteria in %, 4 significant digits
    assert f'<tr><th>rms error criterion</th><td class="num">{act["rms_crit"]:.4g} %</td>' in page
    assert f'<tr><th>mean error criterion</th><td class="num">{act["mean_crit"]:.4g} %</td>' in page
    assert f"Eq. 5.10 of {REFERENCE_SHORT}" in page
    # residual delay at the zero crossings, ms
    assert (f'<td class="num">{act["zc_delay_mean_ms"]:.4g} ms ± '
            f'{act["zc_delay_std_ms"]:.4g}</td>') in page
    # peak force against the (default) 12.5 kN load-cell interlock of the MuJoCo plant
    limit_N = InterlockParams().force_kN * 1e3
    pct = 100 * act["peak_force_N"] / limit_N
    assert (f'<td class="num">{act["peak_force_N"] / 1e3:.4g} kN ({pct:.4g} % of limit)</td>'
            in page)
    assert "load-cell force interlock 12.5 kN (the default interlock)" in page
    # the real-time factor with its definition and its two times
    rtf = summary["sim_duration_s"] / summary["wall_s"]
    assert f'<tr><th>real-time factor</th><td class="num">{rtf:.4g}</td>' in page
    assert (f"Simulated time / wall time of the run loop = 0.6 s / {summary['wall_s']:.4g} s"
            in page)


def test_setup_echoes_the_scenario(sheet):
    page, _, scenario = sheet
    assert scenario["integrator"] == "newmark-explicit" and scenario["main_step_ms"] == 5.0
    assert "<tr><th>integrator and main step</th><td>newmark-explicit, main step 5 ms</td></tr>" \
        in page
    assert "<tr><th>sub-step</th><td>0.2 ms (25 sub-steps per main step)</td></tr>" in page
    assert ("<tr><th>compensation</th><td>predictor poly3, estimator constant, delay 5 ms, "
            "amplitude factor 1</td></tr>") in page
    assert "<tr><th>actuators</th><td>interface act2, excitation act1," in page
    assert ("<tr><th>excitation</th><td>kind sine-sweep, applied to physical, amplitude 3 mm, "
            "f start 0 Hz, f end 10 Hz</td></tr>") in page
    assert "<tr><th>structure (numerical model)</th><td>emulated-mdof: n dof 10," in page
    # every key once more, collapsed
    assert "<details><summary>All scenario keys (scenario.toml)</summary>" in page
    assert "<td><code>numerical.spring_N_mm</code></td><td>250</td>" in page


def test_provenance_and_citation(sheet):
    page, summary, _ = sheet
    prov = summary["provenance"]
    assert f"<code>{html.escape(prov['command'])}</code>" in page
    assert prov["command"].startswith("vlab run mdof10 --set duration_s=0.6")
    assert f"<tr><th>vlab version</th><td>{prov['vlab_version']}</td></tr>" in page
    assert f"<tr><th>run date</th><td>{prov['date_utc']}</td></tr>" in page
    assert f"Equations, figures and sections refer to {html.escape(REFERENCE_CITATION)}." in page
    assert f"<h2>Synchronisation (Figure 5.4 of {REFERENCE_SHORT})</h2>" in page


def test_full_summary_is_last_collapsed_and_rounded(sheet):
    page, summary, _ = sheet
    assert page.rindex("<figure") < page.index("<h2>Full summary</h2>") < page.index("<footer>")
    wall = summary["wall_s"]
    assert f"<tr><td>wall_s</td><td>{wall:.4g}</td></tr>" in page
    assert not _LONG_FLOAT.search(page), _LONG_FLOAT.search(page)


def test_constant_panels_are_left_out_and_said_why(sheet, mdof_run):
    page, summary, _ = sheet
    _, data, names = load_run(mdof_run)
    assert summary["compensation"]["estimator"] == "constant"
    assert summary["tasks"]["cost_model"] == "none"
    assert not np.any(data["turnaround_us"])
    assert [c for c, _ in fg.estimate_figures(data, names)] == ["task timing"]
    assert fg.constant_channels(data) == {"delay_estimate_s": 5.0, "amplitude_estimate": 1.0,
                                          "turnaround_us": 0.0, "extrapolated": 0.0}
    assert ("Left out, constant throughout the run: delay estimate (ms) = 5; amplitude factor "
            "A (-) = 1; turnaround (µs) = 0; extrapolated sub-steps (count) = 0.") in page
    assert "without a measured task-cost model (tasks.cost_model = none)" in page


def test_every_axis_carries_a_unit(mdof_run):
    _, data, names = load_run(mdof_run)
    figs = (fg.sync_figures(data, names) + fg.history_figures(data, names)
            + fg.spectrum_figures(data, names) + fg.estimate_figures(data, names)
            + fg.loop_figures(data, names) + fg.abort_figures(data, names, 0.5, "test"))
    for caption, fig in figs:
        for ax in fig.axes:
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                assert not label or re.search(r"\(.+\)$", label), (caption, label)
            assert ax.get_ylabel(), caption
        fg.plt.close(fig)


def test_synchronisation_labels_stay_inside_the_figure(mdof_run):
    _, data, names = load_run(mdof_run)
    ((_, fig),) = fg.sync_figures(data, names)
    fig.draw_without_rendering()
    box, renderer = fig.bbox, fig.canvas.get_renderer()
    for ax in fig.axes:  # the drawn extent of each panel: ticks, tick labels, axis labels
        ext = ax.get_tightbbox(renderer)
        assert (box.x0 <= ext.x0 and ext.x1 <= box.x1 and box.y0 <= ext.y0
                and ext.y1 <= box.y1), ax.get_xlabel()
        assert ax.xaxis.label.get_window_extent().y0 >= box.y0
    fg.plt.close(fig)


def test_old_folder_without_scenario_or_provenance(tmp_path):
    summary = {"scenario": "old", "status": "completed", "stable": True, "sim_duration_s": 1.0,
               "actuators": {"act1": {"mean_crit": 1.2345678901234, "rms_crit": 2.0}}}
    page = write_report(tmp_path / "r.html", summary, {}, ["act1"]).read_text()
    assert "<h2>Test set-up</h2>" not in page and "<h2>Provenance</h2>" not in page
    assert '<div class="verdict ok">completed' in page
    assert '<td class="num">1.235 %</td>' in page and '<td class="num">2 %</td>' in page
    assert setup_html(None) == ""


def test_banner_of_an_aborted_summary_states_time_and_reason():
    banner = verdict_html({"status": "aborted", "abort_time_s": 3.14159265358979,
                           "abort_reason": "divergence at t=3.14 s", "stable": False})
    assert banner.startswith('<div class="verdict bad">aborted at t = 3.142 s: divergence<small>')


@pytest.mark.parametrize("x, text", [
    (1.6100021951147232, "1.61"), (326.5380859375, "326.5"), (12500.0, "12500"),
    (0.0005, "0.0005"), (1.2345e-05, "1.234e-05"), (5.0, "5"), (0.0, "0"),
    (-28.208798166472572, "-28.21"), (3.4e7, "3.4e+07"),
])
def test_four_significant_digits(x, text):
    assert fmt_num(x) == text


def test_values_of_every_kind():
    assert fmt_value(None) == "-" and fmt_value(True) == "true" and fmt_value(3) == "3"
    assert fmt_value([0.123456789, "a"]) == "[0.1235, a]"


def test_banner_of_an_interrupted_run():
    reason = "interrupted by a signal (Ctrl-C or SIGTERM)"
    banner = verdict_html({"status": "interrupted", "abort_time_s": 1.5, "stable": None,
                           "abort_reason": f"{reason} at t=1.50 s"})
    assert banner.startswith('<div class="verdict bad">interrupted at t = 1.5 s: interrupted by '
                             "a signal (Ctrl-C or SIGTERM)<small>Stopped from outside")
