"""The RTHS benchmark's criteria J1-J9 and its reference structure (Silva et al. 2020)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import eigh
from scipy.signal import butter, cont2discrete, dlsim, sosfiltfilt

from vlab.analysis import benchmark_criteria as bc
from vlab.analysis.benchmark_criteria import evaluate, format_table, reference_response
from vlab.hybrid.excitation import load_ground_motion
from vlab.numerical.benchmark_problem import load_benchmark

FS = 4096.0


def _band_limited(n, seed, ncol=1):
    rng = np.random.default_rng(seed)
    sos = butter(4, 20.0, fs=FS, output="sos")
    return sosfiltfilt(sos, rng.standard_normal((n, ncol)), axis=0)


def _case(c="1"):
    case = load_benchmark()["cases"][c]
    return (np.array(case["M"]), np.array(case["K"]), np.array(case["C"]),
            np.array(case["zetas"]))


@pytest.mark.parametrize("lag, j1", [(10, 2.4), (0, 0.0), (1, 0.2), (49, 12.0)])
def test_j1_is_the_delay_of_a_shifted_signal(lag, j1):
    s = _band_limited(20000 + 60, seed=lag)[:, 0]
    x_t = s[60:]
    x_m = s[60 - lag : len(s) - lag]  # x_m[k] = x_t[k - lag]
    ref = _band_limited(20000, seed=99, ncol=3)
    out = evaluate(x_m, x_t, ref, ref)
    assert out["J1"] == j1
    assert out["J1"] == round(10000 * lag / 4096) / 10


def test_amplitude_errors_are_the_published_percentages():
    ref = _band_limited(30000, seed=5, ncol=3)
    x_t = _band_limited(30000, seed=6)[:, 0]
    out = evaluate(1.02 * x_t, x_t, ref, ref * np.array([1.0, 1.05, 0.9]))
    assert out["J1"] == 0.0
    assert (out["J2"], out["J3"]) == (2.00, 2.00)
    assert (out["J6"], out["J8"]) == (5.00, 5.00)
    assert (out["J7"], out["J9"]) == (10.00, 10.00)
    # J4/J5: the measured displacement against the reference's floor 1
    out = evaluate(0.97 * ref[:, 0], x_t, ref, ref)
    assert (out["J4"], out["J5"]) == (3.00, 3.00)
    assert (out["J6"], out["J7"], out["J8"], out["J9"]) == (0.0, 0.0, 0.0, 0.0)
    # J3 is a peak error: a single 1 % spike of the peak shows in J3, hardly in J2
    x_m = x_t.copy()
    k = int(np.argmax(np.abs(x_t)))
    x_m[k] += 0.01 * abs(x_t[k])
    out = evaluate(x_m, x_t, ref, ref)
    assert out["J3"] == 1.00 and out["J2"] < 0.1


def _ivp_reference(M, K, C, t, ag, hold):
    """Independent check: the equations of motion integrated interval by interval."""
    n = M.shape[0]
    Mi = np.linalg.inv(M)

    def rhs(tt, z, k):
        a = ag[k] if hold == "zoh" else np.interp(tt, t[k : k + 2], ag[k : k + 2])
        x, v = z[:n], z[n:]
        return np.concatenate([v, -Mi @ (K @ x + C @ v) - a])

    z = np.zeros(2 * n)
    out = [z[:n]]
    for k in range(len(t) - 1):
        sol = solve_ivp(rhs, (t[k], t[k + 1]), z, args=(k,), method="DOP853", rtol=1e-11,
                        atol=1e-14)
        z = sol.y[:, -1]
        out.append(z[:n])
    return np.array(out)


@pytest.mark.parametrize("hold", ["foh", "zoh"])
def test_reference_response_of_case_1_under_el_centro(hold):
    M, K, C, _ = _case("1")
    gm = load_ground_motion("elcentro_1940_ns_peer", scale=0.4)
    keep = gm.time_s <= gm.time_s[0] + 3.0 + 1e-9  # a 3 s excerpt at 0.01 s
    t, ag = gm.time_s[keep] - gm.time_s[0], gm.accel_m_s2[keep]
    x = reference_response(M, K, C, ag, 0.01, hold=hold)
    x_ivp = _ivp_reference(M, K, C, t, ag, hold)
    assert x.shape == (len(ag), 3)
    peak = np.max(np.abs(x_ivp), axis=0)
    print(f"{hold}: peaks {peak} m, rel. error {np.max(np.abs(x - x_ivp), axis=0) / peak}")
    assert np.all(peak > 1e-4)
    assert np.all(np.max(np.abs(x - x_ivp), axis=0) < 1e-4 * peak)


def test_reference_response_modal_path_equals_the_matrix_run(monkeypatch):
    M, K, C, _ = _case("2")
    ag = 3.0 * _band_limited(8192, seed=2)[:, 0]
    for hold in ("foh", "zoh"):
        x = reference_response(M, K, C, ag, 1 / FS, hold=hold)
        with monkeypatch.context() as mp:
            mp.setattr(bc, "_COND_MAX", 0.0)  # force the dlsim path
            x_d = reference_response(M, K, C, ag, 1 / FS, hold=hold)
        assert np.max(np.abs(x - x_d)) < 1e-9 * np.max(np.abs(x_d)), hold
    # and scipy's own foh discretisation (its state equals x when ag[0] = 0)
    ag[0] = 0.0
    n = 3
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    B = np.concatenate([np.zeros(n), -np.ones(n)])[:, None]
    Cy = np.hstack([np.eye(n), np.zeros((n, n))])
    _, y, _ = dlsim(cont2discrete((A, B, Cy, np.zeros((n, 1))), 1 / FS, method="foh"), ag)
    x = reference_response(M, K, C, ag, 1 / FS)
    assert np.max(np.abs(x - y)) < 1e-9 * np.max(np.abs(y))


def test_case_1_natural_frequencies_and_damping():
    M, K, C, zetas = _case("1")
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    f = np.sqrt(lam) / (2 * np.pi)
    print("case 1 natural frequencies (Hz):", np.round(f, 4))
    w2, phi = eigh(K, M)
    assert np.sqrt(w2) / (2 * np.pi) == pytest.approx(f, rel=1e-10)
    for i in range(3):
        r = K @ phi[:, i] - w2[i] * M @ phi[:, i]
        assert np.linalg.norm(r) < 1e-8 * np.linalg.norm(K @ phi[:, i])
    assert 1.0 < f[0] < f[1] < f[2] < 100.0
    # C is classical damping with the json's modal damping ratios
    cm = phi.T @ C @ phi
    assert np.max(np.abs(cm - np.diag(np.diag(cm)))) < 1e-9 * np.max(np.abs(cm))
    assert np.diag(cm) / (2 * np.sqrt(w2)) == pytest.approx(zetas, abs=1e-4)


def test_bad_inputs_raise_value_error():
    ref = _band_limited(500, seed=1, ncol=3)
    x = ref[:, 0]
    with pytest.raises(ValueError, match="equal length"):
        evaluate(x[:-1], x, ref, ref)
    with pytest.raises(ValueError, match="shape"):
        evaluate(x, x, ref[:-1], ref)
    with pytest.raises(ValueError, match="shape"):
        evaluate(x, x, ref, ref[:, :2])
    bad = x.copy()
    bad[7] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        evaluate(bad, x, ref, ref)
    with pytest.raises(ValueError, match="non-finite"):
        evaluate(x, x, ref, np.where(ref > 0, np.inf, ref))
    with pytest.raises(ValueError, match="samples"):
        evaluate(x[:40], x[:40], ref[:40], ref[:40])
    with pytest.raises(ValueError, match="constant"):
        evaluate(x, np.zeros_like(x), ref, ref)
    M, K, C, _ = _case("1")
    with pytest.raises(ValueError, match="dt_s"):
        reference_response(M, K, C, x, 0.0)
    with pytest.raises(ValueError, match="square"):
        reference_response(M[:2], K, C, x, 0.01)
    with pytest.raises(ValueError, match="finite"):
        reference_response(M, K, C, bad, 0.01)
    with pytest.raises(ValueError, match="hold"):
        reference_response(M, K, C, x, 0.01, hold="linear")


def test_format_table_has_one_row_per_label():
    rows = {"nominal": {f"J{i}": float(i) for i in range(1, 10)},
            "perturbed 1": {"J1": 2.4, "J2": 2.0}}
    text = format_table(rows)
    lines = text.splitlines()
    assert len(lines) == 4
    assert lines[0].startswith("| case | J1 (ms) | J2 (%)") and lines[0].endswith("J9 (%) |")
    assert lines[2] == ("| nominal | 1.0 | 2.00 | 3.00 | 4.00 | 5.00 | 6.00 | 7.00 | 8.00 "
                        "| 9.00 |")
    assert lines[3].startswith("| perturbed 1 | 2.4 | 2.00 | - |")
