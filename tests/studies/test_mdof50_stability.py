"""Section 6.8 with a perfect transfer system: which schemes stay bounded at which main step.

``plant = "ideal"`` is the 151 kg / 290 / 317 N/mm physical substructure
modelled numerically and driven exactly.  Findings asserted here:

* Newmark explicit is stable at 10 ms and diverges (run aborted) at 20 and
  25 ms: the numerical substructure's 26 Hz top mode limits it to about
  12 ms linear, 17 ms with yielding (section 6.8.1).
* The unconditionally stable schemes stay bounded at 25 ms when the physical
  substructure is a static spring.
* Chang and OSM are NOT bounded at 25 ms with the 151 kg mass: the coupled
  mode dominated by the physical mass (about 12 Hz, omega*T close to 2) is
  fed back once per main step, explicitly, whatever the scheme.  Their
  unconditional stability covers the numerical substructure and the
  stiffness of the physical one, not its inertia; alpha-OSM with alpha = -0.1
  stays bounded (its numerical damping acts on that mode).  (The thesis' lab runs
  at 25 ms had real actuators and a Laguerre predictor in the loop.)
"""

import numpy as np
import pytest

from vlab.cli.run import run_scenario

MASSLESS = [
    "physical.masses_kg=[]",
    "physical.springs_N_mm=[151.4498]",
    "physical.spring_damping_N_s_m=10.0",
]


#: run length of the bounded-response checks, s (the first 10 s of the 0-10 Hz sweep: 400 main
#: steps at 25 ms, long enough for a growing mode to show; the full 40 s runs are
#: benchmarks/chapter6.py and test_chapter6 -m slow)
DURATION_S = 10.0


def run(tmp_path, *overrides, duration=DURATION_S):
    out = tmp_path / "run"
    _, summary = run_scenario(
        "mdof50", [f"duration_s={duration}", "plant=ideal", *overrides], out, record=False
    )
    data = np.load(out / "timeseries.npz")
    return summary, data


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    summary, data = run(
        tmp_path_factory.mktemp("ref"), "integrator=newmark-explicit", "main_step_ms=10"
    )
    return summary, data


def test_newmark_explicit_is_stable_at_10_ms(reference):
    summary, data = reference
    assert summary["status"] == "completed" and summary["stable"] is True
    assert summary["sim_duration_s"] == pytest.approx(DURATION_S)
    # bounded: the interface stays within a few times the 3 mm input
    assert 3e-3 < summary["actuators"]["act1"]["peak_disp_m"] < 10e-3


@pytest.mark.parametrize("step_ms", [20, 25])
def test_newmark_explicit_diverges_at_20_and_25_ms(tmp_path, step_ms):
    summary, _ = run(
        tmp_path, "integrator=newmark-explicit", f"main_step_ms={step_ms}", duration=10.0
    )
    assert summary["status"] == "aborted" and summary["stable"] is False
    assert "diverged" in summary["abort_reason"]
    assert summary["sim_duration_s"] < 5.0  # exponential growth, not a slow drift


@pytest.mark.parametrize("scheme", ["chang", pytest.param("osm", marks=pytest.mark.slow),
                                    pytest.param("alpha-osm", marks=pytest.mark.slow)])
def test_unconditionally_stable_schemes_bounded_at_25_ms_on_a_static_physical_spring(
    tmp_path, scheme, reference
):
    summary, data = run(tmp_path, f"integrator={scheme}", "main_step_ms=25", *MASSLESS)
    assert summary["status"] == "completed", summary["abort_reason"]
    peak = summary["actuators"]["act1"]["peak_disp_m"]
    assert peak < 2.0 * reference[0]["actuators"]["act1"]["peak_disp_m"]


@pytest.mark.slow
def test_alpha_osm_bounded_at_25_ms_with_the_physical_mass(tmp_path, reference):
    # alpha = -0.1 (the default); alpha = -1/3 is not bounded on this coupling,
    # see docs/validation.md
    summary, _ = run(tmp_path, "integrator=alpha-osm", "main_step_ms=25")
    assert summary["status"] == "completed", summary["abort_reason"]
    assert (
        summary["actuators"]["act1"]["peak_disp_m"]
        < 3.0 * reference[0]["actuators"]["act1"]["peak_disp_m"]
    )


@pytest.mark.slow  # the same mode by the loop model in 2 s: test_chapter6 (fast)
@pytest.mark.parametrize("scheme", ["chang", "osm"])
def test_physical_mass_mode_limits_chang_and_osm_at_25_ms(tmp_path, scheme):
    ok, _ = run(tmp_path / "20", f"integrator={scheme}", "main_step_ms=20", duration=30.0)
    assert ok["status"] == "completed", ok["abort_reason"]
    bad, data = run(tmp_path / "25", f"integrator={scheme}", "main_step_ms=25", duration=30.0)
    assert bad["status"] == "aborted" and "stroke" in bad["abort_reason"]
    # the growing oscillation is the physical-mass mode near 12 Hz
    t, d = data["time_s"], data["d_act"][:, 0]
    window = t > t[-1] - 1.5
    x = (d[window] - d[window].mean()) * np.hanning(window.sum())
    f = np.fft.rfftfreq(x.size, t[1] - t[0])
    f_peak = f[np.argmax(np.abs(np.fft.rfft(x)))]
    assert 10.5 < f_peak < 13.5
