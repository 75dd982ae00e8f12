"""Frequency responses and their low-order fits: the numerics of the transfer identification.

The transfer system (actuator, valve, oil column, PIDL inner loop, friction
and the specimen it drives) is summarised in two ways, both after the
actuator-performance view of section 4.3 of the reference thesis (Oxford,
multi-axis real-time substructure testing): a delay and an amplitude factor
(Eq. 4.1), and -- for the loop analysis -- a pure delay times a low-order
rational transfer function

``H(s) = exp(-s tau) B(s / w0) / A(s / w0)``,  ``A(0) = 1``, so ``B(0)`` is
the low-frequency gain (the amplitude factor of Eq. 4.1 at low frequency).

* :func:`frf_ratio` -- the frequency response of a transient record (the
  system at rest before and after): the ratio of the discrete Fourier
  transforms of output and input at every bin of the band;
* :func:`fit_delay_gain` -- least-squares pure delay plus gain (the
  "option (a)" transfer model, a constant delay and amplitude factor);
* :func:`fit_rational` -- least-squares delay plus rational part
  (:func:`scipy.optimize.least_squares` on the relative complex error,
  started from a Sanathanan-Koerner linear fit);
* :func:`rational_frf` -- the model's response;
* :func:`discrete_delay_model` -- the model at a DSP sub-step: rational
  part by the bilinear (Tustin) map, delay as whole sub-steps and a
  linear-interpolation fraction (scipy); :func:`discrete_frf` its response.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from vlab.core.errors import ParameterError

__all__ = [
    "FitError",
    "RationalFit",
    "discrete_delay_model",
    "discrete_frf",
    "fit_delay_gain",
    "fit_error",
    "fit_rational",
    "frf_ratio",
    "rational_frf",
]

#: frequency scale of the rational coefficients (rad/s): keeps them near 1
W0_RAD_S = 2.0 * np.pi * 10.0


@dataclass(frozen=True)
class FitError:
    """Relative complex error ``|H_fit - H_meas| / |H_meas|`` of a fit over a band.

    Attributes
    ----------
    max, rms : float
        Largest and root-mean-square relative error over the frequencies of
        ``band_hz`` (dimensionless; 0.01 = 1 %).
    band_hz : tuple of float
        The band (Hz) the error is taken over.
    """

    max: float
    rms: float
    band_hz: tuple[float, float]

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {"max": self.max, "rms": self.rms, "band_hz": list(self.band_hz)}


@dataclass(frozen=True)
class RationalFit:
    """A fitted ``exp(-s tau) B(s/w0) / A(s/w0)``.

    Attributes
    ----------
    delay_s : float
        Pure delay tau (s).
    numerator, denominator : ndarray
        Coefficients of ``B`` and ``A`` in powers of ``s / w0``, lowest
        first (``denominator[0] = 1``).
    w0_rad_s : float
        The frequency scale w0 (rad/s).
    """

    delay_s: float
    numerator: np.ndarray
    denominator: np.ndarray
    w0_rad_s: float = W0_RAD_S

    @property
    def order(self) -> tuple[int, int]:
        """``(zeros, poles)`` of the rational part."""
        return len(self.numerator) - 1, len(self.denominator) - 1

    @property
    def gain(self) -> float:
        """Low-frequency gain ``B(0) / A(0)``."""
        return float(self.numerator[0])

    def tf_s(self) -> tuple[np.ndarray, np.ndarray]:
        """Numerator and denominator in powers of ``s`` (rad/s), highest first (scipy order)."""
        k_b = self.w0_rad_s ** -np.arange(len(self.numerator))
        k_a = self.w0_rad_s ** -np.arange(len(self.denominator))
        return (self.numerator * k_b)[::-1], (self.denominator * k_a)[::-1]

    def poles_rad_s(self) -> np.ndarray:
        """Poles of the rational part (rad/s)."""
        if len(self.denominator) < 2:
            return np.zeros(0, complex)
        return np.roots(self.denominator[::-1]) * self.w0_rad_s

    @property
    def stable(self) -> bool:
        """Every pole strictly in the left half plane."""
        return bool(np.all(self.poles_rad_s().real < 0))

    def response(self, frequencies_hz: np.ndarray) -> np.ndarray:
        """Complex response at ``frequencies_hz``."""
        return rational_frf(self, frequencies_hz)

    def pruned(self, limit_rad_s: float) -> RationalFit:
        """The fit without its poles and zeros above ``limit_rad_s`` (DC gain kept).

        A root far beyond the measured band (a least-squares fit often puts
        one at 1e6 Hz) is a factor ``1 - s / r`` equal to 1 in the band;
        dropping it lowers the order without changing the fitted response
        there.
        """
        def keep(c: np.ndarray) -> np.ndarray:
            if len(c) < 2 or c[0] == 0:
                return c
            r = np.roots(c[::-1])
            r = r[np.abs(r) * self.w0_rad_s <= limit_rad_s]
            out = np.real(np.poly(r))[::-1] if len(r) else np.ones(1)
            return c[0] * out / out[0]

        return RationalFit(self.delay_s, keep(self.numerator), keep(self.denominator),
                           self.w0_rad_s)


def frf_ratio(u: np.ndarray, y: np.ndarray, dt_s: float,
              band_hz: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Frequency response ``Y(f) / U(f)`` of a transient record at the bins of a band.

    Exact for a linear system at rest before the record and settled at its
    end (the DFT of a finite record of a causal system, no leakage), so the
    sweep must be followed by a quiet tail.

    Parameters
    ----------
    u, y : ndarray
        Input and output samples (equal length), ``y[k]`` at the time of ``u[k]``.
    dt_s : float
        Sample period (s).
    band_hz : tuple of float
        Frequencies kept (Hz); bins where ``|U|`` is below 5 % of its median
        over the band (a chirp's spectral ripple) are dropped.

    Returns
    -------
    frequencies_hz, H : ndarray
    """
    u = np.asarray(u, float)
    y = np.asarray(y, float)
    if u.shape != y.shape or u.ndim != 1:
        raise ParameterError("y", y.shape, f"must be one-dimensional like u {u.shape}")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise ParameterError("y", "nan", "records must be finite")
    f = np.fft.rfftfreq(len(u), dt_s)
    U, Y = np.fft.rfft(u), np.fft.rfft(y)
    sel = (f >= band_hz[0]) & (f <= band_hz[1])
    if not np.any(sel):
        raise ParameterError("band_hz", band_hz, "no frequency bin in the band")
    keep = sel & (np.abs(U) >= 0.05 * np.median(np.abs(U[sel])))
    return f[keep], Y[keep] / U[keep]


def fit_error(measured: np.ndarray, fitted: np.ndarray, frequencies_hz: np.ndarray,
              band_hz: tuple[float, float]) -> FitError:
    """Max and rms of ``|fitted - measured| / |measured|`` over ``band_hz``."""
    sel = (frequencies_hz >= band_hz[0]) & (frequencies_hz <= band_hz[1])
    e = np.abs(fitted[sel] - measured[sel]) / np.abs(measured[sel])
    return FitError(float(np.max(e)), float(np.sqrt(np.mean(e * e))),
                    (float(band_hz[0]), float(band_hz[1])))


def _band(frequencies_hz, H, band_hz):
    sel = (frequencies_hz >= band_hz[0]) & (frequencies_hz <= band_hz[1])
    if np.count_nonzero(sel) < 4:
        raise ParameterError("fit_band_hz", band_hz, "fewer than 4 measured frequencies in it")
    return 2.0 * np.pi * frequencies_hz[sel], np.asarray(H)[sel]


def fit_delay_gain(frequencies_hz: np.ndarray, H: np.ndarray,
                   band_hz: tuple[float, float]) -> tuple[float, float]:
    """Least-squares pure delay and gain ``A exp(-j w tau)`` over ``band_hz``.

    The constant delay and amplitude factor (Eq. 4.1) that best match the
    response in relative complex error; started from the slope of the
    unwrapped phase.

    Returns
    -------
    delay_s, amplitude : float
    """
    w, Hb = _band(frequencies_hz, H, band_hz)
    phase = np.unwrap(np.angle(Hb))
    tau0 = -np.polyfit(w, phase, 1)[0] if len(w) > 1 else 0.0

    def residual(p):
        e = (p[0] * np.exp(-1j * w * p[1]) - Hb) / np.abs(Hb)
        return np.concatenate([e.real, e.imag])

    p = least_squares(residual, [float(np.mean(np.abs(Hb))), tau0], x_scale=[1.0, 1e-3]).x
    return float(p[1]), float(p[0])


def _poly(c: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    return np.polynomial.polynomial.polyval(sigma, c)


def _sk_start(sigma, Hd, n_zeros, n_poles, iterations=8):
    """Sanathanan-Koerner iterations: the linear fit ``B - Hd A ~ 0`` weighted by ``1/|A_prev|``."""
    a = np.zeros(n_poles + 1)
    a[0] = 1.0
    b = np.zeros(n_zeros + 1)
    wgt = 1.0 / np.abs(Hd)
    for _ in range(iterations):
        wk = wgt / np.abs(_poly(a, sigma))
        cols = [sigma ** k for k in range(n_zeros + 1)]
        cols += [-Hd * sigma ** k for k in range(1, n_poles + 1)]
        M = np.column_stack(cols) * wk[:, None]
        rhs = Hd * wk
        Mr = np.vstack([M.real, M.imag])
        x = np.linalg.lstsq(Mr, np.concatenate([rhs.real, rhs.imag]), rcond=None)[0]
        b = x[: n_zeros + 1]
        a = np.concatenate([[1.0], x[n_zeros + 1:]])
    return b, a


def fit_rational(frequencies_hz: np.ndarray, H: np.ndarray, order: tuple[int, int],
                 band_hz: tuple[float, float]) -> RationalFit:
    """Least-squares ``exp(-s tau) B(s/w0)/A(s/w0)`` of ``order = (zeros, poles)`` over a band.

    Minimises the relative complex error ``(H_fit - H) / |H|`` at every
    measured frequency of ``band_hz`` over the delay and the coefficients,
    the delay and the denominator's coefficients bounded to ``>= 0`` (a
    causal delay; positive coefficients are necessary for stable poles and
    sufficient up to two, Routh-Hurwitz)
    (:func:`scipy.optimize.least_squares`, trust-region reflective), from
    the pure-delay fit and a Sanathanan-Koerner start on the response with
    that delay removed.

    Parameters
    ----------
    frequencies_hz, H : ndarray
        Measured frequency response.
    order : tuple of int
        ``(zeros, poles)``, ``zeros <= poles``.
    band_hz : tuple of float
        Band fitted (Hz).
    """
    nz, npol = (int(order[0]), int(order[1]))
    if not 0 <= nz <= npol:
        raise ParameterError("order", order, "need 0 <= zeros <= poles")
    w, Hb = _band(frequencies_hz, H, band_hz)
    if len(w) <= nz + npol + 2:
        raise ParameterError("order", order, f"too many parameters for {len(w)} frequencies")
    tau0, _ = fit_delay_gain(frequencies_hz, H, band_hz)
    sigma = 1j * w / W0_RAD_S
    b0, a0 = _sk_start(sigma, Hb * np.exp(1j * w * tau0), nz, npol)

    def model(p):
        b = p[1: nz + 2]
        a = np.concatenate([[1.0], p[nz + 2:]])
        return np.exp(-1j * w * p[0]) * _poly(b, sigma) / _poly(a, sigma)

    def residual(p):
        e = (model(p) - Hb) / np.abs(Hb)
        return np.concatenate([e.real, e.imag])

    # a causal delay, and a denominator with positive coefficients (necessary for
    # stable poles, sufficient up to second order: Routh-Hurwitz)
    p0 = np.concatenate([[max(tau0, 0.0)], b0, np.maximum(a0[1:], 1e-6)])
    scale = np.concatenate([[1e-3], np.ones(len(p0) - 1)])
    lower = np.full(len(p0), -np.inf)
    lower[0] = 0.0
    lower[nz + 2:] = 0.0
    p = least_squares(residual, p0, x_scale=scale, method="trf", bounds=(lower, np.inf)).x
    return RationalFit(float(p[0]), np.array(p[1: nz + 2]),
                       np.concatenate([[1.0], p[nz + 2:]]))


def rational_frf(fit: RationalFit, frequencies_hz: np.ndarray) -> np.ndarray:
    """``exp(-j w tau) B(j w / w0) / A(j w / w0)`` at ``frequencies_hz``."""
    w = 2.0 * np.pi * np.asarray(frequencies_hz, float)
    sigma = 1j * w / fit.w0_rad_s
    return (np.exp(-1j * w * fit.delay_s) * _poly(fit.numerator, sigma)
            / _poly(fit.denominator, sigma))


def _delay_ss(delay_s: float, dt_s: float):
    """``tau = (k + phi) dt`` as a shift register: ``(1 - phi) x[n-k] + phi x[n-k-1]``."""
    steps = max(delay_s, 0.0) / dt_s
    k = int(np.floor(steps + 1e-6))  # within 1e-6 of a sub-step: whole sub-steps
    phi = min(max(steps - k, 0.0), 1.0)
    if phi < 1e-6:
        phi = 0.0
    m = k + 1 if phi > 0 else k  # states z_i[n] = x[n - i], i = 1..m
    A = np.eye(m, k=-1)
    B = np.zeros((m, 1))
    C = np.zeros((1, m))
    D = np.zeros((1, 1))
    if m:
        B[0, 0] = 1.0
    taps = [(k, 1.0 - phi), (k + 1, phi)]
    for lag, w in taps:
        if w == 0.0:
            continue
        if lag == 0:
            D[0, 0] += w
        else:
            C[0, lag - 1] += w
    return A, B, C, D


def discrete_delay_model(fit: RationalFit, dt_s: float):
    """The fit in discrete state space at the sample period ``dt_s``: ``(A, B, C, D)``.

    The rational part is mapped by the bilinear (Tustin) transform
    (:func:`scipy.signal.cont2discrete`), which keeps its frequency response
    up to the negligible warping ``tan(w dt / 2)`` (the measured response is
    already that of sampled command to sampled measurement, so no hold is
    added); the delay ``tau = (k + phi) dt`` becomes ``k`` whole samples and
    a linear interpolation ``(1 - phi) x[n-k] + phi x[n-k-1]``, i.e. the
    transfer function ``((1 - phi) z + phi) / z^(k+1)``, in series before it.
    A negative fitted delay (non-causal) is taken as zero.

    Returns
    -------
    A, B, C, D : ndarray
        ``x[n+1] = A x[n] + B u[n]``, ``y[n] = C x[n] + D u[n]``; the delay's
        states first.
    """
    from scipy.signal import cont2discrete, tf2ss

    if not (isinstance(dt_s, int | float) and dt_s > 0):
        raise ParameterError("sub_step_s", dt_s, "must be > 0 s")
    num, den = fit.tf_s()
    if len(den) == 1:
        Ar, Br, Cr = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))
        Dr = np.array([[num[0] / den[0]]])
    else:
        nd, dd, _ = cont2discrete((num, den), dt_s, method="bilinear")
        Ar, Br, Cr, Dr = tf2ss(np.atleast_2d(nd)[0], dd)
    Ad, Bd, Cd, Dd = _delay_ss(fit.delay_s, dt_s)
    nd_, nr = Ad.shape[0], Ar.shape[0]
    A = np.zeros((nd_ + nr, nd_ + nr))
    A[:nd_, :nd_] = Ad
    A[nd_:, :nd_] = Br @ Cd
    A[nd_:, nd_:] = Ar
    B = np.vstack([Bd, Br @ Dd])
    C = np.hstack([Dr @ Cd, Cr])
    D = Dr @ Dd
    return A, B, C, D


def discrete_frf(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, dt_s: float,
                 frequencies_hz: np.ndarray) -> np.ndarray:
    """``C (zI - A)^-1 B + D`` at ``z = exp(j w dt)``: shape ``(outputs, inputs, frequencies)``."""
    f = np.asarray(frequencies_hz, float)
    n = A.shape[0]
    out = np.empty((C.shape[0], B.shape[1], len(f)), complex)
    for i, fi in enumerate(f):
        z = np.exp(2j * np.pi * fi * dt_s)
        out[:, :, i] = D + (C @ np.linalg.solve(z * np.eye(n) - A, B) if n else 0.0)
    return out
