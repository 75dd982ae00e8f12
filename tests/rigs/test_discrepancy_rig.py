"""The discrepancy reference configuration (docs/discrepancy.md) and its hidden effects.

Nominal twin: act1 (0.23 kg load cell) - 65.2 - 85 kg - 44 - 85 kg - 44 - 85 kg -
65.2 kN/m - ground; 15 N.s/m per spring, 60 N.s/m per bearing.  Each hidden
effect is checked against its physical law on the MuJoCo model, and the
nominal and gapped rigs reproduce the lab example data (docs/discrepancy.md).
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.signal import find_peaks, savgol_filter

import vlab.data
from vlab.core import ScenarioError
from vlab.rigs import CarriageRig, configs
from vlab.rigs.configs import DISCREPANCY_RIG, discrepancy_rig
from vlab.rigs.params import LOAD_CELL_REACTING_MASS_KG

K = DISCREPANCY_RIG["springs_N_m"]
#: the example lab records shipped with vlab (vlab/data/discrepancy, with their answers)
DATA = Path(vlab.data.__file__).parent / "discrepancy"
STIFF_BEARINGS = {"bearing_damping_N_s_m": 3000.0}  # settles a static test in < 1 s


def _rig(**kw):
    return CarriageRig(discrepancy_rig(**kw), meshes=False)


def _settle(rig, xa, duration_s=1.5):
    rig.prescribe("act1", xa)
    rig.step(int(duration_s / rig.timestep_s))
    return rig.measure()


def _net_spring_force(r, carriage):
    """Spring force on carriage i (N, +x): tension of the spring on its right minus the left."""
    i = int(carriage[-1])
    return r[f"spring{i + 1}.force_N"] - r[f"spring{i}.force_N"]


# ---------------------------------------------------------------- nominal twin
def test_nominal_twin_matches_the_reference_configuration():
    rig = _rig()
    cfg = rig.config
    assert [c.mass_kg for c in cfg.carriages] == [85.0, 85.0, 85.0]
    assert [rig.moving_mass_kg(c) for c in rig.carriage_names] == pytest.approx([85.0] * 3)
    assert [s.stiffness_N_m for s in cfg.springs] == [65.2e3, 44.0e3, 44.0e3, 65.2e3]
    assert {s.damping_N_s_m for s in cfg.springs} == {15.0}
    assert {(c.damping_N_s_m, c.friction_N) for c in cfg.carriages} == {(60.0, 0.0)}
    assert rig.interface_names == ("act1",)  # actuator 2 locked: a fixed support
    assert not any(n.endswith("stop_force_N") for n in rig.readout_names)
    # load cell = k0 (x_act - x1) + c0 (v_act - v1) + 0.23 a_act
    rig.set_state("carriage1", 0.003, 0.02)
    rig.prescribe("act1", 0.001, vel_m_s=-0.05, acc_m_s2=2.0)
    expect = K[0] * (0.001 - 0.003) + 15.0 * (-0.05 - 0.02) + LOAD_CELL_REACTING_MASS_KG * 2.0
    assert rig.read("act1.force_N") == pytest.approx(expect, rel=1e-9)


def test_nominal_free_decay_frequencies_match_eigenvalues():
    rig = _rig(bearing_damping_N_s_m=0.0, spring_damping_N_s_m=0.0)
    k0, k1, k2, k3 = K
    stiff = np.array([[k0 + k1, -k1, 0], [-k1, k1 + k2, -k2], [0, -k2, k2 + k3]])
    f_exact = np.sqrt(eigh(stiff, 85.0 * np.eye(3), eigvals_only=True)) / (2 * np.pi)
    rig.prescribe("act1", 0.0)
    rig.set_state("carriage1", 0.01)
    rig.set_state("carriage3", 0.004)
    decim, n = 10, 12000  # 12 s at 1 ms
    x = np.empty(n)
    for i in range(n):
        rig.step(decim)
        x[i] = rig.read("carriage1.disp_m")  # carriage 1 takes part in every mode
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(n), 16 * n))
    f = np.fft.rfftfreq(16 * n, decim * rig.timestep_s)
    idx, props = find_peaks(spec, prominence=spec.max() * 0.01)
    peaks = np.sort(f[idx[np.argsort(props["prominences"])[::-1][:3]]])
    np.testing.assert_allclose(peaks, f_exact, atol=0.1)


@pytest.mark.parametrize("example, hidden", [
    ("example_none", {}),
    ("example_gap", {"gap_m": (-1.0, -1.0, 0.004), "gap_k_N_m": 3.0e5}),
])
def test_replay_of_lab_examples_at_the_noise_level(example, hidden):
    """Replaying act1_disp through the twin (with the answer's effect) leaves only noise."""
    d = np.genfromtxt(DATA / f"{example}.csv", delimiter=",", names=True, skip_header=2,
                      max_rows=10000)  # first 10 s
    t, xa = d["t"], d["act1_disp"]
    rig = _rig(**hidden)
    sub = int(round((t[1] - t[0]) / rig.timestep_s))
    sim = {k: np.empty(t.size) for k in ("c1_disp", "c2_disp", "c3_disp", "act1_force")}
    names = {"c1_disp": "carriage1.disp_m", "c2_disp": "carriage2.disp_m",
             "c3_disp": "carriage3.disp_m", "act1_force": "act1.force_N"}
    xs = savgol_filter(xa, 21, 3)  # the input carries a few µm of LVDT noise
    for i in range(t.size):
        for k, name in names.items():
            sim[k][i] = rig.read(name)
        if i + 1 < t.size:
            v = (xs[i + 1] - xs[i]) / (t[1] - t[0])
            rig.prescribe("act1", xs[i], v)
            rig.step(sub)
    noise = {"c1_disp": 5e-6, "c2_disp": 5e-6, "c3_disp": 5e-6, "act1_force": 2.0}  # record noise
    for k in sim:
        resid = np.sqrt(np.mean((d[k] - sim[k]) ** 2))
        assert resid < 1.5 * noise[k], (k, resid)
        assert np.sqrt(np.mean(d[k] ** 2)) > 50 * noise[k]  # mm and 100s of N of signal


# ---------------------------------------------------------------- hidden effects
@pytest.mark.parametrize("xa", [0.02, 0.04])
def test_hardening_spring_static_force(xa):
    k3 = 5.0e8
    rig = _rig(hardening_N_m3=(k3, 0.0, 0.0, 0.0), **STIFF_BEARINGS)
    r = _settle(rig, xa)
    e = r["carriage1.disp_m"] - xa  # extension of spring0 (compressed: < 0)
    f_law = K[0] * e + k3 * e ** 3
    assert r["spring1.force_N"] == pytest.approx(f_law, rel=1e-6)
    assert abs(k3 * e ** 3) > 0.05 * abs(K[0] * e)  # the cubic term matters here
    # the MuJoCo equilibrium agrees: the carriages carry the same force in series
    for c in ("carriage1", "carriage2", "carriage3"):
        assert abs(_net_spring_force(r, c)) < 1e-3 * abs(f_law)
    assert r["act1.force_N"] == pytest.approx(-f_law, rel=1e-4)


def test_backlash_dead_zone_and_offset_law():
    b = 0.004
    rig = _rig(backlash_m=(b, 0.0, 0.0, 0.0), **STIFF_BEARINGS)
    r = _settle(rig, 0.0015)  # inside the free play: nothing is pushed
    assert r["act1.force_N"] == 0.0 and abs(r["carriage1.disp_m"]) < 1e-12
    for xa in (0.02, -0.03):
        r = _settle(rig, xa)
        e = r["carriage1.disp_m"] - xa
        assert abs(e) > b / 2
        assert r["spring1.force_N"] == pytest.approx(np.sign(e) * K[0] * (abs(e) - b / 2),
                                                     rel=1e-6)
        assert abs(_net_spring_force(r, "carriage1")) < 1e-3 * abs(r["spring1.force_N"])
        assert r["spring2.force_N"] == pytest.approx(r["spring1.force_N"], rel=1e-3)


def test_jenkins_element_hysteresis_loop_area():
    kh, fy, c = 1.0e5, 50.0, 15.0
    spec = discrepancy_rig(hysteresis_k_N_m=(kh, 0, 0, 0), hysteresis_fy_N=(fy, 0, 0, 0)).springs[0]
    assert discrepancy_rig().springs[0].hysteresis_slip_N == 0.0
    f_hz = 0.5
    for u_max in (0.005, 0.01):
        rig = CarriageRig(configs.spring_test(spec), meshes=False)  # carriage end held
        dt = rig.timestep_s
        t = np.arange(int(2 / f_hz / dt)) * dt  # two cycles; the second is the steady loop
        w = 2 * np.pi * f_hz
        x = u_max * np.sin(w * t)
        force = np.empty(t.size)
        for i in range(t.size):
            rig.prescribe("act1", x[i], u_max * w * np.cos(w * t[i]),
                          -u_max * w * w * np.sin(w * t[i]))
            force[i] = rig.read("act1.force_N")
            rig.step(1)
        last = t >= 1 / f_hz
        area = np.trapezoid(force[last], x[last])
        expect = 4 * fy * (u_max - fy / kh) + np.pi * c * w * u_max ** 2  # Jenkins + viscous
        assert area == pytest.approx(expect, rel=0.02)
        assert force[last].max() == pytest.approx(spec.stiffness_N_m * u_max + fy, rel=0.01)


@pytest.mark.parametrize("side", [1, -1])
def test_gapped_stop_zero_before_the_gap_then_k_times_overtravel(side):
    g, ks = 0.004, 3.0e5
    rig = _rig(gap_m=(-1.0, -1.0, g), gap_k_N_m=ks, gap_side=side, **STIFF_BEARINGS)
    assert [n for n in rig.readout_names if n.endswith("stop_force_N")] == [
        "carriage3.stop_force_N"]
    r = _settle(rig, side * 0.01)  # carriage3 travels ~2 mm < g
    assert 0 < side * r["carriage3.disp_m"] < g
    assert r["carriage3.stop_force_N"] == 0.0
    assert abs(_net_spring_force(r, "carriage3")) < 1e-3 * abs(r["spring4.force_N"])
    r = _settle(rig, side * 0.05)  # past the gap
    x3 = r["carriage3.disp_m"]
    assert side * x3 > g
    assert r["carriage3.stop_force_N"] == pytest.approx(ks * (x3 - side * g), rel=1e-9)
    # MuJoCo equilibrium of carriage3: springs balance the stop reaction
    assert _net_spring_force(r, "carriage3") == pytest.approx(r["carriage3.stop_force_N"],
                                                              rel=2e-3)


@pytest.mark.parametrize("where", ["carriage1", "carriage2"])
def test_bearing_coulomb_break_away(where):
    fc = 25.0
    i = int(where[-1])
    rig = _rig(coulomb_N=tuple(fc if j == i else 0.0 for j in (1, 2, 3)))
    rig.prescribe("act1", 0.0, vel_m_s=2e-4)  # net force on the carriage ramps at ~13-26 N/s
    moved = False
    for _ in range(80000):
        rig.step(1)
        if abs(rig.read(f"{where}.vel_m_s")) > 1e-4:
            moved = True
            break
        assert abs(rig.read(f"{where}.disp_m")) < 1e-5  # stuck before break-away
    assert moved
    assert abs(_net_spring_force(rig.measure(), where)) == pytest.approx(fc, rel=0.02)


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, key", [
    ({"springs_N_m": (65.2e3, 44e3, 44e3)}, "rig.springs_N_m"),
    ({"masses_kg": (85.0, -1.0, 85.0)}, "rig.masses_kg"),
    ({"backlash_m": -0.001}, "rig.backlash_m"),
    ({"hardening_N_m3": "big"}, "rig.hardening_N_m3"),
    ({"coulomb_N": float("nan")}, "rig.coulomb_N"),
    ({"hysteresis_k_N_m": 1e5}, "rig.hysteresis_fy_N"),
    ({"gap_m": 0.004}, "rig.gap_k_N_m"),
    ({"gap_m": 0.004, "gap_k_N_m": 3e5, "gap_side": 2}, "rig.gap_side"),
])
def test_bad_values_name_the_key(kw, key):
    with pytest.raises(ScenarioError) as err:
        discrepancy_rig(**kw)
    assert err.value.key == key
    assert key in str(err.value) and "\n" not in str(err.value)
