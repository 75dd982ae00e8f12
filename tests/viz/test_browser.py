"""Reports open in headless Chromium (Debian ``chromium``) with every image decoded.

Each report is copied alone into an empty folder, so it can only load what it
embeds.  A small probe script (added to the copy only) lists each image's
decoded size, the verdict banner's box and colour, and every element whose
right edge passes the 1200 px window (text or a table overflowing the page).
Skipped when no Chromium is installed (``apt-get install chromium`` brings it).
"""

import base64
import html
import json
import re
import shutil
import struct
import subprocess

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
WIDTH = 1200
_PROBE = (
    "<script>window.addEventListener('load',()=>{const r=[...document.images].map("
    "i=>i.complete+':'+i.naturalWidth+'x'+i.naturalHeight);const v=document.querySelector"
    "('.verdict');const b=v?v.getBoundingClientRect():null;const wide=[...document.body"
    ".querySelectorAll('*')].filter(e=>e.getBoundingClientRect().right>window.innerWidth+1)"
    ".map(e=>e.tagName+':'+(e.textContent||'').slice(0,60));const out={images:r,wide:wide,"
    "scroll:document.documentElement.scrollWidth,inner:window.innerWidth,banner:v?{text:"
    "v.textContent,top:b.top,height:b.height,width:b.width,bg:getComputedStyle(v)"
    ".backgroundColor}:null};const p=document.createElement('pre');p.id='probe';"
    "p.textContent=JSON.stringify(out);document.body.appendChild(p);});</script>"
)

pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")


def _png_sizes(page: str) -> list[str]:
    out = []
    for b64 in re.findall(r"""src=["']data:image/png;base64,([^"']+)["']""", page):
        w, h = struct.unpack(">II", base64.b64decode(b64)[16:24])
        out.append(f"true:{w}x{h}")
    return out


def _render(page: str, tmp_path) -> tuple[dict, str]:
    """``(probe, dumped DOM)`` of ``page`` opened alone in headless Chromium."""
    alone = tmp_path / "alone"
    alone.mkdir()
    (alone / "report.html").write_text(page.replace("</body>", _PROBE + "</body>"))
    res = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=5000",
         f"--window-size={WIDTH},900", "--dump-dom", (alone / "report.html").as_uri()],
        capture_output=True, text=True, timeout=60,
    )
    found = re.search(r'<pre id="probe">([^<]*)</pre>', res.stdout)
    assert found, res.stderr[-500:]
    return json.loads(html.unescape(found.group(1))), res.stdout


def _check_layout(probe: dict, page: str) -> None:
    assert probe["images"] == _png_sizes(page)  # every image complete, at its PNG size
    assert probe["inner"] == WIDTH
    assert probe["wide"] == [] and probe["scroll"] <= probe["inner"]  # nothing overflows


@pytest.fixture(scope="module")
def aborted_page(tmp_path_factory):
    """mdof10 with a 2 mm stroke interlock (aborts after about 0.24 s)."""
    from vlab.runs import run_scenario

    out = tmp_path_factory.mktemp("browser") / "abort"
    run_scenario("mdof10", ["duration_s=1.5", "safety.stroke_mm=2"], out, record=False)
    return (out / "report.html").read_text()


def test_completed_report_renders_with_its_green_banner(mdof_run, tmp_path):
    page = (mdof_run / "report.html").read_text()
    probe, dom = _render(page, tmp_path)
    _check_layout(probe, page)
    assert len(probe["images"]) >= 5
    assert "<h1>vlab run: mdof10</h1>" in dom
    banner = probe["banner"]
    assert banner["text"].startswith("completed")
    assert banner["height"] > 20 and banner["width"] > 500 and 0 <= banner["top"] < 200
    assert banner["bg"] == "rgb(30, 123, 52)"  # #1e7b34


def test_aborted_report_renders_with_its_red_banner(aborted_page, tmp_path):
    probe, _ = _render(aborted_page, tmp_path)
    _check_layout(probe, aborted_page)
    banner = probe["banner"]
    assert re.match(r"aborted at t = 0\.2\d* s: actuator act1 stroke limit", banner["text"])
    assert banner["height"] > 20 and 0 <= banner["top"] < 200
    assert banner["bg"] == "rgb(176, 0, 32)"  # #b00020


def test_discrepancy_report_renders(tmp_path):
    from vlab.discrepancy.report import render_report
    from vlab.discrepancy.synthetic import case_record
    from vlab.discrepancy.twin import Twin
    from vlab.discrepancy.workflow import Settings, run_workflow

    meas = case_record("none_s3", duration_s=3.0)
    page = render_report(meas, run_workflow(meas, Twin(), Settings(max_effects=0)))
    probe, dom = _render(page, tmp_path)
    _check_layout(probe, page)
    assert len(probe["images"]) == 3 and probe["banner"] is None
    assert "times the noise level the workflow estimated" in dom
