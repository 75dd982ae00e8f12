"""Chapter 6 studies on the MuJoCo rig: mdof10 (section 6.6), mdof50 (6.8), DOF scaling (6.7).

Measures (``vlab.studies.chapter6.compare``) on the numerical interface
displacement (mass ``n``, Figure 6.5) at the main steps:

* error -- ``100 RMS(x - x_ref) / RMS(x_ref)`` against the reference solution
  (whole emulated system, Newmark explicit at 1 ms, section 6.6) driven by the
  excitation actuator's *actual* rod motion (the rig's input actuator lags its
  sweep by ~5 ms, which alone makes an 18 % difference against the nominal
  sweep and would hide the schemes);
* mode shifts -- relative shift of the spectral peaks of modes 2-5
  (2.7-7.6 Hz): > 0 is period shrinkage, < 0 elongation.

The fast tests use short sweeps (0-10 Hz in a few seconds); the full 40 s
studies are ``@pytest.mark.slow``.
"""

import numpy as np
import pytest

from vlab.hybrid.taskcost import TABLE_6_4, TABLE_6_4_NDOF
from vlab.studies import chapter6 as c6

SIX = ("newmark-explicit", "chang", "osm", "alpha-osm", "caam", "alpha-method")


def _cases(study, pred):
    return [c for c in c6.STUDIES[study] if pred(c)]


def _mujoco10(scheme):
    return lambda c: c.label == f"{scheme} mujoco"


def _compare(runs, scenario):
    return {r.scheme if scenario == "mdof10" else (r.scheme, r.main_step_ms):
            (r, c6.compare(r, c6.reference_from_base(r, scenario))) for r in runs}


# ----------------------------------------------------------------- fast (short sweeps)
@pytest.fixture(scope="module")
def mdof10_short():
    cases = [c for s in SIX for c in _cases("mdof10", _mujoco10(s))]
    return _compare(c6.run_study("mdof10", cases=cases, duration_s=3.5,
                                 scheduler="synchronous"), "mdof10")


def test_mdof10_short_all_six_stable_newmark_explicit_most_accurate(mdof10_short):
    err = {s: cp.rel_error_pct for s, (r, cp) in mdof10_short.items()}
    for s, (r, cp) in mdof10_short.items():
        assert r.status == "completed", (s, r.abort_reason)
        assert r.plant == "mujoco"
        assert abs(cp.peak_error_pct) < 5.0, s
        assert r.mean_crit < 3.0, s
    assert min(err, key=err.get) == "newmark-explicit", err
    assert err["newmark-explicit"] < 6.0


def test_reference_is_the_whole_system_driven_at_the_base(mdof10_short):
    r, _ = mdof10_short["newmark-explicit"]
    nominal = c6.reference_for(r, "mdof10")
    actual = c6.reference_from_base(r, "mdof10")
    assert nominal.step_s == 1e-3 and nominal.modes_hz.size == 11  # 10 numerical + 1 physical
    assert nominal.modes_hz[0] == pytest.approx(0.91, abs=0.01)
    assert nominal.modes_hz[-1] == pytest.approx(12.96, abs=0.02)
    # the excitation actuator follows the 3 mm sweep, lagging it
    assert 2.8e-3 < np.max(np.abs(r.base_m)) < 3.3e-3
    assert c6.compare(r, nominal).rel_error_pct > 2.0 * c6.compare(r, actual).rel_error_pct


@pytest.fixture(scope="module")
def mdof50_short():
    want = {("newmark-explicit", 15.0), ("newmark-explicit", 20.0), ("newmark-explicit", 25.0),
            ("chang", 25.0), ("osm", 25.0), ("alpha-osm", 25.0)}
    cases = [c for c in c6.STUDIES["mdof50"]
             if (c6._opt(c.overrides, "integrator"), c.x) in want]
    return {(r.scheme, r.main_step_ms): r for r in c6.run_study("mdof50", cases=cases,
                                                                duration_s=3.0,
                                                                scheduler="synchronous")}


def test_mdof50_newmark_explicit_limit_on_the_rig(mdof50_short):
    assert mdof50_short[("newmark-explicit", 15.0)].status == "completed"
    for T in (20.0, 25.0):
        r = mdof50_short[("newmark-explicit", T)]
        assert r.status == "aborted" and r.plant == "mujoco"
        assert r.sim_duration_s < 3.0, r.abort_reason  # exponential growth


def test_mdof50_unconditionally_stable_schemes_do_not_diverge_numerically_at_25_ms(mdof50_short):
    # unlike Newmark explicit, the numerical response stays bounded (the rig's later
    # velocity-interlock trips of the full 40 s runs are in test_mdof50_full_*)
    for s in ("chang", "osm", "alpha-osm"):
        r = mdof50_short[(s, 25.0)]
        assert r.status == "completed", (s, r.abort_reason)
        assert np.max(np.abs(r.interface_m)) < 15e-3


def test_dof_scaling_wiring():
    cases = _cases("dof-scaling", lambda c: c.label in (
        "newmark-explicit 2 DOF", "newmark-explicit 50 DOF", "newmark-explicit 400 DOF",
        "caam 2 DOF", "caam 15 DOF", "caam 20 DOF", "caam 400 DOF"))
    res = {r.label: r for r in c6.run_study("dof-scaling", cases=cases, duration_s=0.2,
                                            scheduler="synchronous")}
    for r in res.values():
        if r.n_dof not in TABLE_6_4_NDOF:
            continue
        i = TABLE_6_4_NDOF.index(r.n_dof)
        k = TABLE_6_4[r.scheme][2][i]
        if k is None:  # "N/A, task overrun": the executive aborts at t = 0
            assert r.dsp_model["overrun"].startswith("sub-step task overrun")
            assert r.dsp_run_status == "aborted" and "overrun" in r.dsp_run_abort_reason
        else:
            assert r.dsp_model["extrapolated"] == k == r.dsp_run_extrapolated
    # The CPU times measured in this process (the O(n^2) products showing beyond 50 DOFs,
    # the feedback schemes' sub-step task far heavier than the interpolation) depend on the
    # machine's load, so they are reported by `python benchmarks/chapter6.py --study
    # dof-scaling`, not asserted here; what is asserted is that they were measured.
    for r in res.values():
        assert r.sub_cpu_us_mean > 0 and np.isfinite(r.main_cpu_us_median)


# ------------------------------------------- mdof50 at 25 ms: the linear hybrid loop
_PHYS = ("physical.masses_kg=[151.0]", "physical.springs_N_mm=[290.0, 317.0]",
         "physical.spring_damping_N_s_m=10.0")
_MASSLESS = ("physical.masses_kg=[]", "physical.springs_N_mm=[151.4]")  # same static stiffness
_ALPHA = {"chang": {}, "osm": {}, "alpha-osm": {"alpha": -1.0 / 3.0}}


def _rho(scheme, T_ms, **kw):
    return c6.loop_spectral_radius(scheme, T_ms * 1e-3, **_ALPHA.get(scheme, {}), **kw)


def test_mdof50_loop_mode_near_12_hz_unstable_at_25_ms_through_the_physical_mass():
    for s in ("chang", "osm", "alpha-osm"):
        r25 = _rho(s, 25.0)
        assert r25.rho > 1.01 and 11.0 < r25.frequency_hz < 12.5, (s, r25)
    # a residual (uncompensated) actuator lag makes it worse, monotonically
    r = [_rho("chang", 25.0, lag_s=lag).rho for lag in (0.0, 0.5e-3, 1e-3)]
    assert r[0] < r[1] < r[2]
    for s in ("chang", "osm"):
        # the mass is what matters: a massless spring of the same static stiffness is stable
        assert _rho(s, 25.0, overrides=_MASSLESS).rho < 1.0, s
        assert _rho(s, 15.0).rho < 1.0, s  # 15 ms: omega T of the 12 Hz mode ~ 1.1
        # the cubic sub-step interpolation (Eq. 6.1-6.3) lags a 12 Hz motion sampled at
        # 40 Hz by ~2.7 ms; a straight line between the main points does not, and is stable
        assert _rho(s, 25.0, generator="linear").rho < 1.0, s
    # ~1200 N s/m of bearing damping on the physical mass (Table 6.2: 180) stabilises all
    for s in ("chang", "alpha-osm"):
        damped = (*_PHYS, "physical.absolute_damping_N_s_m=1200.0")
        assert _rho(s, 25.0, overrides=damped).rho < 1.0, s
    # Newmark explicit: the 26 Hz top mode, linear limit 2 / omega_max = 12 ms (section 6.8.1)
    assert _rho("newmark-explicit", 10.0).rho < 1.0 < _rho("newmark-explicit", 12.5).rho


def test_loop_model_predicts_the_executive_growth_on_the_ideal_plant():
    from scipy.signal import butter, hilbert, sosfiltfilt

    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    exp = build_experiment(load_scenario("mdof50", [
        "plant=ideal", "integrator=chang", "main_step_ms=25", "numerical.nonlinear=false"]))
    res = exp.executive.run(8.0)  # the 40 s sweep's first 8 s (0-2 Hz)
    t = res.main_time_s
    x = res.main_disp_m[:, exp.executive.model.interface_dofs[0]]
    sos = butter(4, [10.8, 12.8], btype="band", fs=1.0 / (t[1] - t[0]), output="sos")
    env = np.abs(hilbert(sosfiltfilt(sos, x)))
    sel = (t > 2.0) & (t < 7.0)
    growth_per_s = np.polyfit(t[sel], np.log(env[sel]), 1)[0]
    pred = _rho("chang", 25.0)
    assert np.exp(growth_per_s * 0.025) == pytest.approx(pred.rho, abs=2e-3)


# ----------------------------------------------------------------- full studies (slow)
@pytest.fixture(scope="module")
def mdof10_full():
    cases = [c for s in (*SIX, "cdm") for c in _cases("mdof10", _mujoco10(s))]
    return _compare(c6.run_study("mdof10", cases=cases), "mdof10")


@pytest.mark.slow
def test_mdof10_full_accuracy_and_period_errors(mdof10_full):
    six = {s: mdof10_full[s] for s in SIX}
    for s, (r, cp) in six.items():
        assert r.status == "completed", s
        assert abs(cp.peak_error_pct) < 2.0, s       # peak interface response
        assert abs(cp.period_change_pct) < 1.0, s    # spectral peaks within 1 %
        assert cp.rel_error_pct < 15.0, s
        assert r.mean_crit < 2.0, s
    err = {s: cp.rel_error_pct for s, (r, cp) in six.items()}
    assert min(err, key=err.get) == "newmark-explicit" and err["newmark-explicit"] < 5.0
    # section 6.6: Newmark explicit the only scheme with period shrinkage
    shrink = [s for s, (r, cp) in six.items() if cp.period_change_pct < 0]
    assert shrink == ["newmark-explicit"]
    for s, (_r, cp) in six.items():
        modes = [m for m in cp.shifts if m < 8.0]
        signs = {np.sign(cp.shifts[m]) for m in modes if abs(cp.shifts[m]) > 5e-4}
        assert signs == ({1.0} if s == "newmark-explicit" else {-1.0}), (s, cp.shifts)
    # the CDM (not among the reference's six) shares Newmark explicit's shrinkage
    assert mdof10_full["cdm"][1].period_change_pct < 0


@pytest.fixture(scope="module")
def mdof50_full():
    return _compare(c6.run_study("mdof50"), "mdof50")


@pytest.mark.slow
def test_mdof50_full_stability_verdicts(mdof50_full):
    status = {k: r.status for k, (r, cp) in mdof50_full.items()}
    for T in (5.0, 10.0, 15.0):
        assert status[("newmark-explicit", T)] == "completed"
    for T in (20.0, 25.0):
        assert status[("newmark-explicit", T)] == "aborted"
    for s in ("chang", "osm", "alpha-osm"):
        assert status[(s, 5.0)] == "completed"
        # vlab differs from section 6.8.2 (docs/validation.md): on the rig the 25 ms runs
        # trip the interface actuator's velocity interlock after a few seconds, while the
        # numerical response stays bounded (no numerical divergence as for Newmark explicit):
        # the ~12 Hz hybrid-loop mode of the physical mass (loop_spectral_radius > 1)
        r25 = mdof50_full[(s, 25.0)][0]
        assert r25.status == "aborted" and "velocity limit" in r25.abort_reason
        assert r25.sim_duration_s > 3.0 and np.max(np.abs(r25.interface_m)) < 15e-3
    for (s, T), (r, _cp) in mdof50_full.items():
        if r.status == "completed":
            assert r.mean_crit < 2.0, (s, T)  # Table 6.6: "always below 2 %"


@pytest.mark.slow
def test_mdof50_alpha_osm_damps_the_5_to_10_hz_modes(mdof50_full):
    # at 5 ms (the 25 ms runs do not complete on the rig): alpha = -1/3 takes the most
    # 5-10 Hz content out of the interface response; Newmark explicit none
    band = {s: mdof50_full[(s, 5.0)][1].band_ratio_5_10
            for s in ("newmark-explicit", "chang", "osm", "alpha-osm")}
    assert min(band, key=band.get) == "alpha-osm"
    assert band["alpha-osm"] < band["osm"] - 0.01 and abs(band["newmark-explicit"] - 1) < 0.02


@pytest.mark.slow
def test_mdof50_rig_trip_at_25_ms_is_the_12_hz_loop_mode():
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    def run(*extra):
        sets = [*c6.MDOF50_COMPENSATION, "integrator=chang", "main_step_ms=25", *extra]
        exp = build_experiment(load_scenario("mdof50", sets))
        return exp.executive.run(12.0)

    res = run()
    assert res.status == "aborted" and "act2 velocity limit" in res.abort_reason
    t, d_des, d_com = res.time_s, res.d_des[:, 0], res.d_com[:, 0]
    last = t > res.abort_time_s - 1.0
    x = d_des[last] - d_des[last].mean()
    f = np.fft.rfftfreq(8 * x.size, t[1] - t[0])
    f_dom = f[np.argmax(np.abs(np.fft.rfft(x * np.hanning(x.size), 8 * x.size)))]
    assert 11.0 < f_dom < 12.5  # the loop mode, not the sweep (below 3 Hz by then)
    # the 5 ms forward prediction turns the generator's kinks at the main points into
    # command steps: the command moves several times faster than the desired signal
    v_des = np.abs(np.gradient(d_des[last], t[1] - t[0])).max()
    v_com = np.abs(np.gradient(d_com[last], t[1] - t[0])).max()
    assert v_com > 3.0 * v_des
    # modified Darby does not run away: near the actuator's 5 ms while the mode grows
    # (1-5 s), scattered +-2 ms only once the 12 Hz motion dominates its zero crossings
    d_ms = 1e3 * res.delay_estimate_s[:, 0]
    early = d_ms[(t > 1.0) & (t < 5.0)]
    assert 4.0 < early.min() and early.max() < 6.0
    assert 4.5 < d_ms[t > 1.0].mean() < 5.5
    # not an interlock artefact: with the velocity trip raised the force limit trips instead
    high = run("interlock.velocity_m_s=5.0")
    assert high.status == "aborted" and "force limit" in high.abort_reason
