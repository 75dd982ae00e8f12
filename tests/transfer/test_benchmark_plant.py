"""The RTHS benchmark's plant (Silva et al. 2020): model, published FRF, instrumentation."""

import math

import numpy as np
import pytest

from vlab.core.errors import ScenarioError, TestAborted
from vlab.core.protocols import Plant
from vlab.numerical.benchmark_problem import load_benchmark, nominal_params, perturbed_params
from vlab.transfer.benchmark import (
    ACTUATOR_FORCE_LIMIT_N,
    FS_HZ,
    BenchmarkPlant,
    continuous_state_space,
    quantize,
    transfer_function,
)

DT = 1.0 / 4096.0
Q = 2.0 ** -18


def _frf(params, f_hz):
    A, B, C, _ = continuous_state_space(params)
    w = 2 * np.pi * f_hz
    return (C @ np.linalg.solve(1j * w * np.eye(5) - A, B))[:, 0]  # [X_m/u, F/u]


def _gain_delay_ms(h, f_hz):
    return abs(h), -np.angle(h) / (2 * np.pi * f_hz) * 1e3


def test_state_space_equals_the_published_transfer_function():
    p = nominal_params()
    g = transfer_function(p)
    for f in np.geomspace(0.1, 50.0, 40):
        h_ss = _frf(p, f)[0]
        h_tf = complex(g(2j * np.pi * f))
        assert abs(h_ss / h_tf - 1.0) < 1e-9, f
    # and for a perturbed plant (k_e, c_e, beta1, beta2, a3 all moved)
    q = perturbed_params(1, seed=3)[0]
    g = transfer_function(q)
    for f in (0.5, 5.0, 20.0):
        assert abs(_frf(q, f)[0] / complex(g(2j * np.pi * f)) - 1.0) < 1e-9


def test_force_output_is_the_specimen_force_of_the_displacement():
    """F = (m_e s^2 + c_e s + k_e) X_m: measured force and displacement belong together."""
    p = nominal_params()
    for f in (0.5, 5.0, 30.0):
        s = 2j * np.pi * f
        x, force = _frf(p, f)
        assert force == pytest.approx((p.m_e_kg * s**2 + p.c_e_N_s_m * s + p.k_e_N_m) * x,
                                      rel=1e-9)


@pytest.mark.parametrize("f_hz, delay_ms, gain, tol_ms, tol_gain", [
    (0.5, 25.0, 1.0, 2.0, 0.05),
    (5.0, 22.7, 0.85, 1.5, 0.04),
    (10.0, 19.0, 0.63, 1.5, 0.04),
])
def test_nominal_plant_matches_the_published_frequency_response(f_hz, delay_ms, gain, tol_ms,
                                                                 tol_gain):
    g, d = _gain_delay_ms(_frf(nominal_params(), f_hz)[0], f_hz)
    print(f"{f_hz} Hz: gain {g:.4f}, delay {d:.2f} ms")
    assert d == pytest.approx(delay_ms, abs=tol_ms)
    assert g == pytest.approx(gain, abs=tol_gain)


def _run(plant, commands):
    out = np.empty((len(commands), 2))
    for k, c in enumerate(commands):
        plant.command(np.array([c]))
        plant.advance()
        m = plant.measure()
        out[k] = m.disp_m[0], m.force_N[0]
    return out


def test_discrete_plant_reaches_the_continuous_gain_and_delay_at_5_hz():
    f, amp = 5.0, 0.004
    plant = BenchmarkPlant(nominal_params(), DT, noise=False)
    assert isinstance(plant, Plant)
    plant.reset(np.zeros(1))
    n = 3 * 4096
    t = np.arange(n) * DT
    y = _run(plant, amp * np.sin(2 * np.pi * f * t))[:, 0]
    tm = t[-4096:] + DT  # measured at the end of each sub-step; last 1 s = 5 periods
    basis = np.column_stack([np.sin(2 * np.pi * f * tm), np.cos(2 * np.pi * f * tm)])
    a, b = np.linalg.lstsq(basis, y[-4096:], rcond=None)[0]
    g_d, d_d = math.hypot(a, b) / amp, -math.atan2(b, a) / (2 * np.pi * f) * 1e3
    g_c, d_c = _gain_delay_ms(_frf(nominal_params(), f)[0], f)
    print(f"discrete {g_d:.4f} {d_d:.3f} ms, continuous {g_c:.4f} {d_c:.3f} ms")
    assert g_d == pytest.approx(g_c, rel=0.01)
    assert d_d == pytest.approx(d_c, abs=0.3)


def test_sensor_noise_has_the_std_of_its_power_and_reset_rewinds_it():
    inst = load_benchmark()["instrumentation"]
    plant = BenchmarkPlant(nominal_params(), DT, seed=11)
    plant.reset(np.zeros(1))
    y = _run(plant, np.zeros(40000))
    sd_x = math.sqrt(inst["displacement_noise_rms"] * FS_HZ)  # 16 um
    sd_f = math.sqrt(inst["force_noise_rms"] * FS_HZ)  # 2.18 N
    print(f"std x {y[:, 0].std():.4g} m (expected {sd_x:.4g}), "
          f"std F {y[:, 1].std():.4g} N (expected {sd_f:.4g})")
    assert y[:, 0].std() == pytest.approx(sd_x, rel=0.05)
    assert y[:, 1].std() == pytest.approx(sd_f, rel=0.05)
    assert abs(y[:, 1].mean()) < 5 * sd_f / math.sqrt(40000)
    # bit-identical after reset, with a moving plant; another seed differs
    c = 0.002 * np.sin(2 * np.pi * 2.0 * np.arange(1500) * DT)
    plant.reset(np.zeros(1))
    r1 = _run(plant, c)
    plant.reset(np.zeros(1))
    r2 = _run(plant, c)
    assert np.array_equal(r1, r2)
    other = BenchmarkPlant(nominal_params(), DT, seed=12)
    assert not np.array_equal(r1, _run(other, c))


def test_measure_is_side_effect_free_and_force_is_on_the_numerical_part():
    plant = BenchmarkPlant(nominal_params(), 4 * DT, noise=False)
    plant.reset(np.zeros(1))
    ramp = np.minimum(np.arange(1, 1025) / 512.0, 1.0) * 0.002  # to 2 mm, then hold
    _run(plant, ramp)
    m1, m2 = plant.measure(), plant.measure()
    assert m1.time_s == pytest.approx(1024 * 4 * DT) and m1 == m2
    assert np.array_equal(m1.disp_m, m2.disp_m) and np.array_equal(m1.force_N, m2.force_N)
    # at rest the specimen spring carries the force; the numerical part is pushed back
    k_e = nominal_params().k_e_N_m
    assert m1.force_N[0] == pytest.approx(-k_e * m1.disp_m[0], rel=2e-3)
    assert m1.disp_m[0] > 0.0019
    lin = plant.linear_model()
    assert lin.dt_s is None and lin.inputs == ("act1_com_m",)
    assert lin.outputs == ("act1_disp_m", "act1_force_N")
    dc = -lin.C @ np.linalg.solve(lin.A, lin.B)[:, 0]
    assert dc[1] == pytest.approx(-k_e * dc[0], rel=1e-9)
    assert plant.controller_gains() == {}


def test_converters_quantise_to_2_pow_minus_18():
    assert quantize(2.5 * Q, Q) == 3 * Q and quantize(-2.5 * Q, Q) == -3 * Q
    assert quantize(2.4 * Q, Q) == 2 * Q
    plant = BenchmarkPlant(nominal_params(), DT, noise=False)
    states = {}
    for frac in (0.0, 0.4, 0.6):
        plant.reset(np.zeros(1))
        y = _run(plant, np.full(200, 1000 * Q + frac * Q))[:, 0]
        states[frac] = plant.state()
        k = y / Q
        assert np.all(k == np.round(k))  # A/D: measured displacement on the grid
    # D/A: 0.4 of a step rounds to the same command, 0.6 to the next one
    assert np.array_equal(states[0.0], states[0.4])
    assert not np.array_equal(states[0.0], states[0.6])


def test_da_saturates_the_command_at_3_8():
    plant = BenchmarkPlant(nominal_params(), DT, noise=False)
    after = {}
    for c in (4.0, 5.0, 3.7):
        plant.reset(np.zeros(1))
        plant.command(np.array([c]))
        plant.advance()  # one 1/4096 s step: the force is still far below the limit
        after[c] = plant.state()
    assert np.array_equal(after[4.0], after[5.0])  # both clipped to 3.8 m
    assert not np.array_equal(after[4.0], after[3.7])
    assert after[3.7][3] / after[4.0][3] == pytest.approx(quantize(3.7, Q) / 3.8, rel=1e-9)


def test_force_limit_aborts_the_test():
    assert load_benchmark()["instrumentation"]["actuator_force_limit_N"] == ACTUATOR_FORCE_LIMIT_N
    plant = BenchmarkPlant(nominal_params(), 2 * DT, noise=False)
    plant.reset(np.zeros(1))
    n = 2048  # 1 s ramp to 12 mm: k_e * 12 mm = 14.3 kN
    ramp = 0.012 * np.arange(1, n + 1) / n
    with pytest.raises(TestAborted) as exc:
        _run(plant, ramp)
    err = exc.value
    assert "actuator act1 force limit +/-8.9 kN reached" in err.reason
    # the spring reaches 8.9 kN at 7.5 mm, about 0.62 s into the ramp (plus the plant's lag)
    t_static = ACTUATOR_FORCE_LIMIT_N / nominal_params().k_e_N_m / 0.012
    assert t_static < err.time_s < t_static + 0.1
    assert plant.tripped == err.reason
    # a 5 mm sine does not trip it
    plant.reset(np.zeros(1))
    _run(plant, 0.005 * np.sin(2 * np.pi * np.arange(2048) * 2 * DT))


@pytest.mark.parametrize("sub_step_s", [1e-4, 2 * DT + 1e-11, 0.0, -DT, float("nan")])
def test_sub_step_must_be_a_multiple_of_the_sampling_period(sub_step_s):
    with pytest.raises(ScenarioError) as exc:
        BenchmarkPlant(nominal_params(), sub_step_s)
    assert exc.value.key == "sub_step_ms"
    assert "1/4096 s" in exc.value.reason
    if sub_step_s == 1e-4:
        assert exc.value.value == pytest.approx(0.1)


def test_sub_step_of_several_periods_advances_that_many_samples():
    plant = BenchmarkPlant(nominal_params(), 8 / 4096 + 1e-13)
    plant.reset(np.zeros(1))
    plant.command(np.zeros(1))
    plant.advance()
    assert plant.n_fs == 8 and plant.measure().time_s == pytest.approx(8 / 4096)


def test_perturbed_params_are_seeded_and_have_the_published_spread():
    b = load_benchmark()
    sigma = b["plant"]["uncertainty_sigma"]
    nom = nominal_params()
    assert perturbed_params(5, seed=1) == perturbed_params(5, seed=1)
    assert perturbed_params(5, seed=1) != perturbed_params(5, seed=2)
    draws = perturbed_params(2000, seed=7)
    for name, key in (("beta1", "beta1"), ("beta2", "beta2"), ("a3", "a3"),
                      ("k_e_N_m", "k_e_N_m")):
        v = np.array([getattr(d, name) for d in draws])
        assert np.all(v > 0)
        assert abs(v.mean() - getattr(nom, name)) < 0.1 * sigma[key], name
        assert v.std(ddof=1) == pytest.approx(sigma[key], rel=0.1), name
    for d in draws[:50]:
        assert d.c_e_N_s_m == pytest.approx(2 * d.zeta_e * math.sqrt(d.k_e_N_m * d.m_e_kg),
                                            rel=1e-12)
        assert (d.gain, d.a1_beta0, d.a2, d.m_e_kg) == (nom.gain, nom.a1_beta0, nom.a2,
                                                        nom.m_e_kg)
    c = np.array([d.c_e_N_s_m for d in draws])
    k = np.array([d.k_e_N_m for d in draws])
    assert np.corrcoef(c, k)[0, 1] > 0.999  # c_e follows k_e
    assert nom.c_e_N_s_m == pytest.approx(2 * 0.0097 * math.sqrt(1190e3 * 29.13))
