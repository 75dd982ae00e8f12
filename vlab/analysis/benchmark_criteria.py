"""Evaluation criteria J1-J9 of the RTHS benchmark (Silva et al. 2020).

Silva, Gomez, Dyke et al., "Benchmark control problem for real-time hybrid
simulation", Mechanical Systems and Signal Processing 142 (2020) 106617; the
definitions are those of ``F4_evaluation.m`` of the public MATLAB code
(json ``evaluation`` of ``vlab/data/rths_benchmark/benchmark.json``):

* J1: tracking delay (ms), the lag of 0..49 samples at ``fs`` that maximises
  the correlation between the measured interface displacement ``x_m`` and the
  numerical target ``x_t``, rounded to 0.1 ms;
* J2, J3: normalised RMS and peak tracking error of ``x_m`` against ``x_t`` (%);
* J4, J5: the same of ``x_m`` against the reference structure's floor 1 (%);
* J6, J7: normalised RMS error of the numerical substructure's floors 2 and 3
  against the reference (%); J8, J9: their peak errors (%).

J2..J9 are rounded to 0.01 % as the MATLAB code does (``round`` there rounds
half away from zero; so does :func:`evaluate`).  :func:`reference_response`
computes the reference: the whole 3-storey structure (json ``cases``) under
the ground acceleration.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.linalg import expm
from scipy.signal import dlsim, lfilter

__all__ = ["CRITERIA", "evaluate", "format_table", "reference_response"]

#: criterion -> unit
CRITERIA = {"J1": "ms", **{f"J{i}": "%" for i in range(2, 10)}}
_MAX_LAG = 50  # MATLAB's jj = 1..50, lags 0..49 samples
_COND_MAX = 1e6  # eigenvector condition number above which the modal run is not trusted


def _mround(x: float) -> float:
    """MATLAB's ``round``: to the nearest integer, ties away from zero."""
    return math.copysign(math.floor(abs(x) + 0.5), x)


def reference_response(M: np.ndarray, K: np.ndarray, C: np.ndarray, ag_m_s2: np.ndarray,
                       dt_s: float, *, hold: str = "foh") -> np.ndarray:
    """Floor displacements relative to the ground of the whole structure (the reference).

    Solves ``M x'' + C x' + K x = -M iota ag`` from rest, exactly for an input
    held between samples: linearly interpolated (``hold="foh"``, as vlab's
    ground motions are) or constant (``"zoh"``).  The continuous model is
    discretised once (the matrix exponential of the augmented system, as
    :func:`scipy.signal.cont2discrete` does) and run mode by mode on the
    eigenvectors of the discrete state matrix (:func:`scipy.signal.lfilter`),
    or by :func:`scipy.signal.dlsim` when those are ill-conditioned.  The
    structure starts at rest, ``x = 0``, even when ``ag[0] != 0``.

    Parameters
    ----------
    M, K, C : array_like
        Mass (kg), stiffness (N/m) and damping (N s/m) matrices, ``n x n``.
    ag_m_s2 : array_like
        Ground acceleration samples (m/s^2), one every ``dt_s``.
    dt_s : float
        Sample period (s).
    hold : {"foh", "zoh"}
        Interpolation of the input between samples.

    Returns
    -------
    ndarray
        ``(len(ag_m_s2), n)`` relative displacements (m); row 0 is at rest.
    """
    M, K, C = (np.asarray(a, float) for a in (M, K, C))
    n = M.shape[0] if M.ndim == 2 else 0
    if n == 0 or any(a.shape != (n, n) for a in (M, K, C)):
        raise ValueError(f"M, K, C must be square and of equal size, got "
                         f"{M.shape}, {K.shape}, {C.shape}")
    ag = np.asarray(ag_m_s2, float)
    if ag.ndim != 1 or ag.size < 1:
        raise ValueError(f"ag_m_s2 must be a non-empty 1-D array, got shape {ag.shape}")
    if not (np.all(np.isfinite(M)) and np.all(np.isfinite(K)) and np.all(np.isfinite(C))
            and np.all(np.isfinite(ag))):
        raise ValueError("M, K, C and ag_m_s2 must be finite")
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    if hold not in ("foh", "zoh"):
        raise ValueError(f"hold must be 'foh' or 'zoh', got {hold!r}")
    MiK, MiC = np.linalg.solve(M, K), np.linalg.solve(M, C)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-MiK, -MiC]])
    B = np.concatenate([np.zeros(n), -np.ones(n)])  # -M^-1 M iota
    # exact hold: x[k+1] = Phi x[k] + G0 ag[k] + G1 ag[k+1] (the blocks of
    # scipy.signal.cont2discrete's "zoh"/"foh"; kept on the physical state so x[0] = 0)
    h, m2 = float(dt_s), 2 * n
    E = np.zeros((m2 + 2, m2 + 2))
    E[:m2, :m2], E[:m2, m2], E[m2, m2 + 1] = A * h, B * h, 1.0
    ms = expm(E)
    Phi, G0, G1 = ms[:m2, :m2], ms[:m2, m2], ms[:m2, m2 + 1]
    if hold == "zoh":
        G1 = np.zeros(m2)
    else:
        G0 = G0 - G1
    lam, V = np.linalg.eig(Phi)
    if np.linalg.cond(V) > _COND_MAX:  # run the matrices instead (state xi = x - G1 ag)
        sysd = (Phi, (Phi @ G1 + G0)[:, None], np.eye(m2), G1[:, None], h)
        _, X, _ = dlsim(sysd, ag, x0=-G1 * ag[0])
        return np.asarray(X)[:, :n]
    w0, w1 = np.linalg.solve(V, G0), np.linalg.solve(V, G1)
    Z = np.empty((ag.size, m2), complex)
    for j in range(m2):
        # z[k] = lam z[k-1] + w0 ag[k-1] + w1 ag[k], z[0] = 0
        Z[:, j], _ = lfilter([w1[j], w0[j]], [1.0, -lam[j]], ag, zi=[-w1[j] * ag[0]])
    return (Z @ V[:n].T).real


def _check(x_m, x_t, ref, num) -> tuple[np.ndarray, ...]:
    x_m, x_t = np.asarray(x_m, float), np.asarray(x_t, float)
    ref, num = np.asarray(ref, float), np.asarray(num, float)
    if x_m.ndim != 1 or x_t.shape != x_m.shape:
        raise ValueError(f"x_m and x_t must be 1-D of equal length, got {x_m.shape}, {x_t.shape}")
    n = x_m.size
    for name, a in (("ref", ref), ("num", num)):
        if a.ndim != 2 or a.shape[0] != n or a.shape[1] < 3:
            raise ValueError(f"{name} must have shape ({n}, 3) (one column per floor), "
                             f"got {a.shape}")
    if n < _MAX_LAG + 2:
        raise ValueError(f"need at least {_MAX_LAG + 2} samples, got {n}")
    for name, a in (("x_m", x_m), ("x_t", x_t), ("ref", ref), ("num", num)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} has non-finite values")
    for name, a in (("x_t", x_t), ("ref[:, 0]", ref[:, 0]), ("ref[:, 1]", ref[:, 1]),
                    ("ref[:, 2]", ref[:, 2])):
        if np.ptp(a) == 0.0:
            raise ValueError(f"{name} is constant: the normalised errors are undefined")
    return x_m, x_t, ref, num


def evaluate(x_m: np.ndarray, x_t: np.ndarray, ref: np.ndarray, num: np.ndarray,
             fs_hz: float = 4096.0) -> dict[str, float]:
    """The benchmark's criteria J1..J9 of one run (``F4_evaluation.m``).

    Parameters
    ----------
    x_m : array_like
        Measured interface displacement (m), one sample per ``1/fs_hz``.
    x_t : array_like
        Numerical target: floor 1 of the numerical substructure's response
        (what the actuator is asked to follow), same samples.
    ref : array_like
        ``(n, 3)`` reference structure response (:func:`reference_response`).
    num : array_like
        ``(n, 3)`` numerical substructure response (floors 2, 3 used).
    fs_hz : float
        Sampling rate (Hz) of the records.

    Returns
    -------
    dict
        ``{"J1": ms, "J2": %, ..., "J9": %}``.
    """
    x_m, x_t, ref, num = _check(x_m, x_t, ref, num)
    if not (isinstance(fs_hz, (int, float)) and math.isfinite(fs_hz) and fs_hz > 0):
        raise ValueError(f"fs_hz must be a finite number > 0, got {fs_hz!r}")
    n = x_m.size
    r = np.full(_MAX_LAG, -np.inf)
    for lag in range(_MAX_LAG):  # MATLAB jj = lag + 1: corr(x(jj:end), xt(1:end-jj+1))
        a, b = x_m[lag:], x_t[: n - lag]
        if np.ptp(a) > 0.0 and np.ptp(b) > 0.0:
            r[lag] = np.corrcoef(a, b)[0, 1]
    if not np.any(np.isfinite(r)):
        raise ValueError("x_m is constant: the tracking delay is undefined")
    lag = int(np.argmax(r))  # first maximum, as MATLAB's max
    out = {"J1": _mround(10000.0 * (lag * (1.0 / float(fs_hz)))) / 10.0}

    def sd(a: np.ndarray) -> float:  # MATLAB std: N - 1
        return float(np.std(a, ddof=1))

    def pk(a: np.ndarray) -> float:
        return float(np.max(np.abs(a)))

    # the operations in F4_evaluation.m's order (J4, J6, J7 divide before scaling)
    e1, er = x_m - x_t, x_m - ref[:, 0]
    out["J2"] = _mround(10000.0 * sd(e1) / sd(x_t)) / 100.0
    out["J3"] = _mround(10000.0 * pk(e1) / pk(x_t)) / 100.0
    out["J4"] = _mround(10000.0 * (sd(er) / sd(ref[:, 0]))) / 100.0
    out["J5"] = _mround(10000.0 * pk(er) / pk(ref[:, 0])) / 100.0
    out["J6"] = _mround(10000.0 * (sd(num[:, 1] - ref[:, 1]) / sd(ref[:, 1]))) / 100.0
    out["J7"] = _mround(10000.0 * (sd(num[:, 2] - ref[:, 2]) / sd(ref[:, 2]))) / 100.0
    out["J8"] = _mround(10000.0 * pk(num[:, 1] - ref[:, 1]) / pk(ref[:, 1])) / 100.0
    out["J9"] = _mround(10000.0 * pk(num[:, 2] - ref[:, 2]) / pk(ref[:, 2])) / 100.0
    return {k: float(v) for k, v in out.items()}


def format_table(rows: Mapping[str, Mapping[str, float]]) -> str:
    """A markdown table, one row per label, columns J1 (ms) .. J9 (%)."""
    head = "| case | " + " | ".join(f"{k} ({u})" for k, u in CRITERIA.items()) + " |"
    sep = "|---|" + "---:|" * len(CRITERIA)
    lines = [head, sep]
    for label, j in rows.items():
        cells = []
        for k in CRITERIA:
            v = j.get(k)
            cells.append("-" if v is None else (f"{v:.1f}" if k == "J1" else f"{v:.2f}"))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
