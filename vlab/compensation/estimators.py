"""Delay and amplitude-factor estimators (performance estimation, section 5.2.3).

Every estimator has one call::

    delay_s, amplitude_factor = est.update(time_s, d_des, d_act, d_des_next=None)

returning per-actuator ``(n,)`` arrays used by the predictor for the next
command (``d_com = d_des(t + delay) / amplitude_factor``, section 5.2.1;
the amplitude factor is actual / command).  ``est.rate`` says when to call
it: ``"main"`` once per main step (Darby, modified Darby, constant) or
``"sub"`` once per sub-step (zero-crossing; pre-recorded accepts either).

The Darby-type and zero-crossing schemes compare the *desired* output with
the *actual* output (section 5.2.3.1, to avoid the wind-up of measuring
command against actual): what they measure is the *residual* delay and
amplitude error left by the current compensation, and they *update* the
previous estimate with it.  At a fixed point the actual output equals the
desired output and the estimate equals the actuator's own delay and
amplitude factor.  The pre-recorded scheme instead plays back absolute
histories measured (command against actual) in a previous run.

Every update is limited (``max_delay_step_ms``, ``max_amplitude_step``)
and the estimate clipped to ``[delay_min_ms, delay_max_ms]`` (never below
0) and ``[amplitude_min, amplitude_max]``: the velocity denominators of
Eq. (5.8)/(5.9) can approach zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vlab.compensation import _params
from vlab.core.errors import ScenarioError

__all__ = [
    "ConstantEstimator",
    "DarbyEstimator",
    "Limits",
    "ModifiedDarbyEstimator",
    "PreRecordedEstimator",
    "ZeroCrossingEstimator",
    "zero_phase_filter",
]


@dataclass(frozen=True)
class Limits:
    """Bounds on the estimates and on each update.

    Attributes
    ----------
    delay_min_s, delay_max_s : float
        Range of the delay estimate (s), ``0 <= min <= max``.
    amplitude_min, amplitude_max : float
        Range of the amplitude factor, ``0 < min <= max``.
    max_delay_step_s : float
        Largest change of the delay in one update (s).
    max_amplitude_step : float
        Largest change of the amplitude factor in one update.
    """

    delay_min_s: float = 0.0
    delay_max_s: float = 0.05
    amplitude_min: float = 0.5
    amplitude_max: float = 2.0
    max_delay_step_s: float = 1e-3
    max_amplitude_step: float = 0.01


class _Estimator:
    """State common to every estimator: the current per-actuator estimates."""

    name = ""
    rate = "main"

    def __init__(self, n: int, delay_s, amplitude_factor, limits: Limits | None = None) -> None:
        self.n = int(n)
        self.limits = limits or Limits()
        lim = self.limits
        self._delay = np.clip(
            np.broadcast_to(np.asarray(delay_s, float), (self.n,)), lim.delay_min_s, lim.delay_max_s
        )
        self._amp = np.clip(
            np.broadcast_to(np.asarray(amplitude_factor, float), (self.n,)),
            lim.amplitude_min,
            lim.amplitude_max,
        )

    @property
    def delay_s(self) -> np.ndarray:
        """Current delay estimate per actuator (s)."""
        return self._delay.copy()

    @property
    def amplitude_factor(self) -> np.ndarray:
        """Current amplitude factor per actuator (actual / command)."""
        return self._amp.copy()

    def linear_model(self):
        """Not yet: the estimator frozen at its current values (stability margins)."""
        raise NotImplementedError("estimator linear model not yet implemented")

    def _apply(self, d_delay, d_amp) -> tuple[np.ndarray, np.ndarray]:
        """Add limited, finite increments and clip to the ranges."""
        lim = self.limits
        d_delay = np.nan_to_num(np.asarray(d_delay, float), nan=0.0, posinf=0.0, neginf=0.0)
        d_amp = np.nan_to_num(np.asarray(d_amp, float), nan=0.0, posinf=0.0, neginf=0.0)
        step_d = np.clip(d_delay, -lim.max_delay_step_s, lim.max_delay_step_s)
        step_a = np.clip(d_amp, -lim.max_amplitude_step, lim.max_amplitude_step)
        self._delay = np.clip(self._delay + step_d, lim.delay_min_s, lim.delay_max_s)
        self._amp = np.clip(self._amp + step_a, lim.amplitude_min, lim.amplitude_max)
        return self.delay_s, self.amplitude_factor

    def update(self, time_s: float, d_des, d_act, d_des_next=None):  # pragma: no cover
        raise NotImplementedError


class ConstantEstimator(_Estimator):
    """Constant delay and amplitude factor given by the user (``constant``)."""

    name = "constant"

    def update(self, time_s: float, d_des, d_act, d_des_next=None):
        """Return the constant estimates (any rate)."""
        return self.delay_s, self.amplitude_factor


class _DarbyFamily(_Estimator):
    """Main-step estimators with the tanh peak discrimination of Darby et al. (2002).

    ``update(t^n, d_des^n, d_act^n, d_des^{n+1})`` is called once per main
    step, after ``d_des^{n+1}`` is produced and before the command for
    step n+1 is formed; it returns ``delta^{n+1}`` and ``A^{n+1}``.
    Without ``d_des_next`` the backward difference ``d_des^n - d_des^{n-1}``
    stands in for the velocity.

    Amplitude (section 5.2.3.1, "the local peak is the best place to measure
    the amplitude error"): one measurement per half-cycle of ``d_des`` about
    ``d0``.  A half-cycle ends when ``d_des`` passes beyond
    ``max(amplitude_threshold, |peak| / 4)`` on the other side of ``d0``
    (``peak``: the largest ``d_des - d0`` of the half-cycle so far).  If the
    peak is beyond the threshold, the peaks of the actual and desired outputs
    give the measured factor ``a = (peak_act / peak_des) A_c`` (Eq. 4.1).
    ``A_c`` is the factor that the command executed at the actual peak was
    divided by, i.e. the estimate returned ``k = round((delta + T) / T)`` steps
    earlier.  The update is ``A <- A + C_a (a_t - A)``, limited to
    ``max_amplitude_step``; with one factor (``amplitude_sides = 1``) the target
    ``a_t`` is the mean of the latest measurement on each side of ``d0`` (one
    full cycle), so that an amplitude error that differs between the two sides
    is averaged rather than chased: tracking the last half-cycle's ``a`` with
    ``C_a = 0.5`` makes ``A`` alternate by a third of the side difference, in
    anti-phase with the side it is applied to (4/3 of the error of the mean).
    Peaks of the half-cycle are used rather than every
    main-step sign change of ``d_des``: harmonics (a gapped spring, test B) or
    a higher mode (test C) make shoulders and wiggles that are not peaks, and
    there the ratio is dominated by the residual delay.  The quarter-peak
    band keeps zero crossings made by harmonics from splitting a half-cycle.
    With ``amplitude_sides = 2`` one factor is kept for each side of ``d0``
    (updated by that side's peaks) and the factor returned is that of the
    side of ``d_des^{n+1}``: for an actuator whose amplitude error differs on
    the two sides (a spring that only acts in compression), a single factor
    corrected at every peak is always half a cycle late, applying on one
    side the correction measured on the other.
    """

    def __init__(
        self,
        main_step_s: float,
        n: int,
        delay_s,
        amplitude_factor,
        *,
        cv_s_per_m: float,
        amplitude_gain: float,
        amplitude_threshold_m: float,
        amplitude_sides: int = 1,
        d0=None,
        limits: Limits | None = None,
    ) -> None:
        super().__init__(n, delay_s, amplitude_factor, limits)
        self.T = float(main_step_s)
        self.cv, self.ca, self.amp_threshold = cv_s_per_m, amplitude_gain, amplitude_threshold_m
        self.sides = int(amplitude_sides)
        self.d0 = np.zeros(self.n) if d0 is None else np.broadcast_to(np.asarray(d0, float), (n,))
        self._prev_des: np.ndarray | None = None
        # amplitude factor per side of d0: row 0 below, row 1 above (equal if sides == 1)
        self._amp_side = np.vstack([self._amp, self._amp])
        self._a_meas = self._amp_side.copy()  # measured factor used, per side (unfiltered)
        self._a_peak = self._amp_side.copy()  # latest peak measurement on each side
        self._seen = np.zeros((2, self.n), dtype=bool)  # side measured at least once
        self._side = np.zeros(self.n)  # +1 / -1 beyond the band, 0 not yet out of it
        self._pk_des = np.zeros(self.n)  # largest |x_des| of the current half-cycle (signed)
        self._pk_act = np.zeros(self.n)
        self._pk_amp = np.ones(self.n)  # factor the command at that peak was divided by
        self._amp_hist: list[np.ndarray] = []  # factors returned, newest last

    def _velocity_step(self, d_des, d_des_next) -> np.ndarray:
        if d_des_next is not None:
            return np.asarray(d_des_next, float) - d_des
        prev = d_des if self._prev_des is None else self._prev_des
        return d_des - prev

    def _lag_steps(self) -> np.ndarray:
        """Main steps between returning an estimate and measuring its effect."""
        return np.maximum(np.rint((self._delay + self.T) / self.T).astype(int), 1)

    def _command_amp(self) -> np.ndarray:
        """Amplitude factor the command now reaching the actuator was divided by."""
        k = self._lag_steps()
        h = self._amp_hist
        out = self._amp.copy()
        for j in range(self.n):
            if h:
                out[j] = h[max(len(h) - k[j], 0)][j]
        return out

    def _amplitude(self, x_des, x_act, x_next, a_cmd) -> None:
        """Half-cycle peak amplitude update (class docstring); sets ``self._amp``."""
        self._prev_des = x_des + self.d0
        # band: the threshold, or a quarter of the running peak (harmonic wiggles across d0
        # are not half-cycles)
        h = np.maximum(self.amp_threshold, 0.25 * np.abs(self._pk_des))
        side = np.where(x_des > h, 1.0, np.where(x_des < -h, -1.0, self._side))
        ended = (self._side != 0) & (side != self._side) & (np.abs(self._pk_des) > h)
        if self.ca > 0 and np.any(ended):
            lim = self.limits
            a_meas = self._pk_amp * self._pk_act / np.where(ended, self._pk_des, 1.0)
            for j in np.flatnonzero(ended & np.isfinite(a_meas)):
                s = int(self._pk_des[j] > 0)
                self._a_peak[s, j] = np.clip(a_meas[j], lim.amplitude_min, lim.amplitude_max)
                self._seen[s, j] = True
                if self.sides == 2:
                    r, target = s, self._a_peak[s, j]
                else:  # one factor: the mean of the latest peak on each side (a full cycle)
                    r, target = slice(None), float(np.mean(self._a_peak[self._seen[:, j], j]))
                self._a_meas[r, j] = target
                old = self._amp_side[r, j]
                step = np.clip(self.ca * (target - old), -lim.max_amplitude_step,
                               lim.max_amplitude_step)
                self._amp_side[r, j] = np.clip(old + step, lim.amplitude_min, lim.amplitude_max)
        new_half = side != self._side
        self._pk_des = np.where(new_half, 0.0, self._pk_des)
        self._pk_act = np.where(new_half, 0.0, self._pk_act)
        larger = (side != 0) & (x_des * side > np.abs(self._pk_des))
        self._pk_des = np.where(larger, x_des, self._pk_des)
        # the actual output's own peak on the same side (it lags the desired one)
        larger = (side != 0) & (x_act * side > self._pk_act * side)
        self._pk_act = np.where(larger, x_act, self._pk_act)
        self._pk_amp = np.where(larger, a_cmd, self._pk_amp)
        self._side = side
        if self.sides == 2:
            self._amp = np.where(x_next >= 0, self._amp_side[1], self._amp_side[0])
        else:
            self._amp = self._amp_side[0].copy()

    def _record(self) -> tuple[np.ndarray, np.ndarray]:
        """Keep the returned amplitude factors for the lag alignment; return estimates."""
        self._amp_hist.append(self._amp.copy())
        keep = int(self._lag_steps().max(initial=1)) + 2  # initial: no actuators at all
        if len(self._amp_hist) > keep:
            del self._amp_hist[: len(self._amp_hist) - keep]
        return self.delay_s, self.amplitude_factor


class DarbyEstimator(_DarbyFamily):
    """Darby et al. (2002) delay update, Eq. (5.7) (``darby``, main step).

    ``delta^{n+1} = delta^n + C_p (d_des^n - d_act^n) tanh(C_v (d_des^{n+1} - d_des^n) / T)``

    The real-time error is proportional to the residual delay and the
    velocity; the tanh term discards local peaks.  C_p (s/m) depends on the
    main step and the displacement units; the update rate is
    ``C_p |v| tanh(C_v |v|)`` per main step.  Displacements are measured
    from the initial position ``d0``.

    Parameters
    ----------
    main_step_s : float
        Main step T (s).
    n : int
        Number of actuators.
    delay_s, amplitude_factor : float or ndarray
        Initial estimates.
    cp_s_per_m, cv_s_per_m : float
        Gains C_p and C_v (s/m).
    amplitude_gain : float
        C_a of the peak-weighted amplitude update (0 disables it).
    amplitude_threshold_m : float
        Smallest ``|d_des - d0|`` used for the amplitude ratio (m).
    amplitude_sides : {1, 2}
        One amplitude factor, or one for each side of ``d0``.
    d0 : ndarray, optional
        Initial displacement (m).
    limits : Limits, optional
    """

    name = "darby"

    def __init__(self, main_step_s, n, delay_s, amplitude_factor, *, cp_s_per_m: float, **kw):
        super().__init__(main_step_s, n, delay_s, amplitude_factor, **kw)
        self.cp = float(cp_s_per_m)

    def update(self, time_s: float, d_des, d_act, d_des_next=None):
        """Eq. (5.7) at main step n; returns ``(delta^{n+1}, A^{n+1})``."""
        x_des = np.asarray(d_des, float) - self.d0
        x_act = np.asarray(d_act, float) - self.d0
        dd = self._velocity_step(x_des + self.d0, d_des_next)
        self._amplitude(x_des, x_act, x_des + dd, self._command_amp())
        d_delay = self.cp * (x_des - x_act) * np.tanh(self.cv * dd / self.T)
        self._apply(d_delay, 0.0)
        return self._record()


class ModifiedDarbyEstimator(_DarbyFamily):
    """Modified Darby delay update, Eq. (5.8)/(5.9) (``modified-darby``, main step).

    ``delta^{n+1} = delta^n + e^n T / Dd tanh(C_v |Dd| / T)``, ``Dd = d_des^{n+1} - d_des^n``

    The real-time error divided by the velocity is the residual delay
    (Figure 5.1), so only C_v is needed.  With amplitude correction,
    Eq. (5.9), the error is taken on the amplitude-corrected actual output,
    ``e^n = d_des^n - d_act^n A_cmd / a``: ``A_cmd`` is the factor the command
    now reaching the actuator was divided by (the estimate returned
    ``round((delta + T) / T)`` main steps earlier) and ``a`` the actuator's
    amplitude factor measured at the last half-cycle peak (on the side of
    ``d_des`` when ``amplitude_sides = 2``); ``A_fac = A_cmd / a`` in the
    notation of Eq. 5.9, whose ``(d_des / A_fac - d_act) A_fac`` equals
    ``d_des - A_fac d_act``.  The update then vanishes at ``delta = tau``
    whatever the amplitude estimate, also while it is still converging (it
    moves by at most ``max_amplitude_step`` per peak).  The update is limited
    (``max_delay_step_ms``) because the velocity denominator can vanish.

    Parameters
    ----------
    main_step_s : float
        Main step T (s).
    n : int
        Number of actuators.
    delay_s, amplitude_factor : float or ndarray
        Initial estimates.
    cv_s_per_m : float
        Gain C_v (s/m).
    gain : float
        Relaxation g in (0, 1] (vlab addition, ``darby_gain``): the update is
        multiplied by ``g T / (T + delta^n)``.  The measured residual reflects
        the estimate in force ``delta + T`` earlier, and the literal
        Eq. (5.8) (g = 1 with tanh -> 1 at speed) is then at or beyond the
        stability limit of a delayed integrator (``x_{n+1} = x_n - w x_{n-k}``
        is stable only for ``w < 2 sin(pi / (4k + 2))``: 1 for k = 1, 0.62 for
        k = 2); ``g = 0.5`` keeps about a third of that margin for any delay.
    amplitude_gain : float
        C_a of the peak-weighted amplitude update (0 disables it).
    amplitude_threshold_m : float
        Smallest ``|d_des - d0|`` used for the amplitude ratio (m).
    amplitude_sides : {1, 2}
        One amplitude factor, or one for each side of ``d0``.
    d0 : ndarray, optional
        Initial displacement (m).
    limits : Limits, optional
    """

    name = "modified-darby"

    def __init__(self, main_step_s, n, delay_s, amplitude_factor, *, gain: float = 0.5, **kw):
        super().__init__(main_step_s, n, delay_s, amplitude_factor, **kw)
        self.gain = float(gain)

    def update(self, time_s: float, d_des, d_act, d_des_next=None):
        """Eq. (5.9) at main step n; returns ``(delta^{n+1}, A^{n+1})``."""
        x_des = np.asarray(d_des, float) - self.d0
        x_act = np.asarray(d_act, float) - self.d0
        dd = self._velocity_step(x_des + self.d0, d_des_next)
        a_cmd = self._command_amp()
        self._amplitude(x_des, x_act, x_des + dd, a_cmd)
        # Eq. (5.9): the actual output divided by the amplitude factor it was
        # executed with, a_meas / A_cmd (a_meas measured at the last peak on the
        # side of d_des, A_cmd the factor the command then reaching the actuator
        # was divided by); A_fac = A_cmd / a_meas in the notation of Eq. (5.9)
        a_now = self._a_meas[1] if self.sides == 1 else np.where(
            x_des >= 0, self._a_meas[1], self._a_meas[0])
        err = x_des - x_act * a_cmd / a_now
        moving = np.abs(dd) > 1e-12
        inv_v = np.where(moving, self.T / np.where(moving, dd, 1.0), 0.0)
        relax = self.gain * self.T / (self.T + self._delay)
        d_delay = relax * err * inv_v * np.tanh(self.cv * np.abs(dd) / self.T)
        self._apply(d_delay, 0.0)
        return self._record()


class ZeroCrossingEstimator(_Estimator):
    """Zero-crossing "stopwatch" estimator, section 5.2.3.3 (``zero-crossing``, sub-step).

    Call ``update(t, d_des, d_act)`` at every sub-step.  A crossing of the
    threshold (by default the initial position ``d0``) is confirmed when the
    signal leaves the hysteresis band on the other side; its time is
    interpolated linearly between the two sub-steps around the crossing.
    When desired and actual outputs have crossed in the same direction
    within ``max_delay``, the residual delay ``t_act - t_des`` updates the
    delay, ``delta <- delta + g (t_act - t_des)``, and the ratio of their
    local peaks over the preceding half-cycle updates the amplitude factor,
    ``A <- A (1 + g (peak_act / peak_des - 1))``.  Nothing changes between
    crossings.

    Parameters
    ----------
    n : int
        Number of actuators.
    delay_s, amplitude_factor : float or ndarray
        Initial estimates.
    threshold_m : float or ndarray
        Crossing level (m), absolute (``d0 + zc_threshold_mm``).
    hysteresis_m : float
        Half-width of the band around the threshold (m), >= 0.
    gain : float
        Share g of the measured residual applied per crossing (0, 1].
    max_delay_s : float
        Largest time between paired crossings (s).
    limits : Limits, optional
    """

    name = "zero-crossing"
    rate = "sub"

    def __init__(
        self,
        n: int,
        delay_s,
        amplitude_factor,
        *,
        threshold_m=0.0,
        hysteresis_m: float = 5e-5,
        gain: float = 1.0,
        max_delay_s: float = 0.1,
        limits: Limits | None = None,
    ) -> None:
        super().__init__(n, delay_s, amplitude_factor, limits)
        self.threshold = np.broadcast_to(np.asarray(threshold_m, float), (self.n,)).copy()
        self.h, self.g, self.max_delay = float(hysteresis_m), float(gain), float(max_delay_s)
        shape = (2, self.n)  # row 0: desired, row 1: actual
        self._prev_x = np.full(shape, np.nan)
        self._prev_t = -np.inf
        self._side = np.zeros(shape)  # +1 above the band, -1 below, 0 not yet out
        self._t_raw = np.full(shape, np.nan)  # last raw crossing of the threshold
        self._peak = np.zeros(shape)  # largest |x - threshold| since last crossing
        self._pend_t = np.full(shape, np.nan)  # confirmed crossing awaiting its pair
        self._pend_dir = np.zeros(shape)
        self._pend_peak = np.zeros(shape)
        self.crossings = 0  # paired crossings used so far

    def update(self, time_s: float, d_des, d_act, d_des_next=None):
        """Feed one sub-step; returns the (possibly updated) estimates."""
        t = float(time_s)
        x = np.vstack([np.asarray(d_des, float), np.asarray(d_act, float)]) - self.threshold
        # raw crossing time, linear between sub-steps
        px = self._prev_x
        cross = np.isfinite(px) & (np.sign(x) != np.sign(px)) & (x != px)
        if np.any(cross):
            frac = np.where(cross, px / np.where(cross, px - x, 1.0), 0.0)
            self._t_raw = np.where(cross, self._prev_t + frac * (t - self._prev_t), self._t_raw)
        self._peak = np.maximum(self._peak, np.abs(x))
        new_side = np.where(x > self.h, 1.0, np.where(x < -self.h, -1.0, self._side))
        confirmed = (self._side != 0) & (new_side != self._side) & np.isfinite(self._t_raw)
        d_delay = np.zeros(self.n)
        d_amp = np.zeros(self.n)
        for s, j in zip(*np.nonzero(confirmed), strict=True):
            self._pend_t[s, j] = self._t_raw[s, j]
            self._pend_dir[s, j] = new_side[s, j]
            self._pend_peak[s, j] = self._peak[s, j]
            self._peak[s, j] = 0.0
            o = 1 - s
            tp = self._pend_t[o, j]
            if np.isfinite(tp) and self._pend_dir[o, j] == new_side[s, j]:
                lag = self._pend_t[1, j] - self._pend_t[0, j]
                if abs(lag) <= self.max_delay:
                    d_delay[j] += self.g * lag
                    pk_des, pk_act = self._pend_peak[0, j], self._pend_peak[1, j]
                    if pk_des > self.h and pk_act > self.h:
                        d_amp[j] += self._amp[j] * self.g * (pk_act / pk_des - 1.0)
                    self.crossings += 1
                self._pend_t[:, j] = np.nan
        # forget unpaired crossings older than the pairing window
        stale = np.isfinite(self._pend_t) & (t - self._pend_t > self.max_delay)
        self._pend_t[stale] = np.nan
        self._side = new_side
        self._prev_x, self._prev_t = x, t
        if np.any(d_delay) or np.any(d_amp):
            return self._apply(d_delay, d_amp)
        return self.delay_s, self.amplitude_factor


def zero_phase_filter(x: np.ndarray, fs_hz: float, cutoff_hz: float = 5.0, poles: int = 4):
    """Zero-phase-forward Butterworth low-pass along axis 0 (section 5.2.3.4).

    A ``poles``-pole Butterworth at ``cutoff_hz`` run forward and backward
    (:func:`scipy.signal.sosfiltfilt`, the second-order-section form of
    ``filtfilt``): no lag at any frequency, magnitude squared.
    """
    from scipy.signal import butter, sosfiltfilt  # on use: scipy.signal is slow to import

    sos = butter(poles, cutoff_hz, fs=fs_hz, output="sos")
    return sosfiltfilt(sos, np.asarray(x, float), axis=0)


class PreRecordedEstimator(_Estimator):
    """Pre-recorded delay and amplitude histories, section 5.2.3.4 (``pre-recorded``).

    Histories worked out from a previous run (actuator command against
    actual output, e.g. with the method of section 4.3) are resampled on a
    uniform grid, filtered with a zero-phase four-pole 5 Hz Butterworth
    (:func:`zero_phase_filter`) and played back as a look-up table in
    time; before and after the record the end values are held.  Call
    ``update(t, ...)`` at any rate (sub-step or main step).

    Parameters
    ----------
    n : int
        Number of actuators.
    time_s : ndarray, shape (m,)
        Record times (s), increasing.
    delay_s, amplitude_factor : ndarray, shape (m,) or (m, n)
        Recorded delay (s) and amplitude factor histories.
    cutoff_hz : float
        Filter cut-off (Hz), below half the record's sampling rate.
    poles : int
        Filter order.
    limits : Limits, optional
    """

    name = "pre-recorded"
    rate = "sub"

    def __init__(
        self,
        n: int,
        time_s,
        delay_s,
        amplitude_factor,
        *,
        cutoff_hz: float = 5.0,
        poles: int = 4,
        limits: Limits | None = None,
    ) -> None:
        t = np.asarray(time_s, float).ravel()
        if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ScenarioError(_params.key("record"), t.size, "record times must increase")
        hist = []
        for name, h in (("delay_s", delay_s), ("amplitude_factor", amplitude_factor)):
            h = np.asarray(h, float)
            h = h[:, None] if h.ndim == 1 else h
            if h.shape[0] != t.size or h.shape[1] not in (1, n) or not np.all(np.isfinite(h)):
                raise ScenarioError(
                    _params.key("record"), h.shape, f"{name} must be finite, {t.size} x 1 or {n}"
                )
            hist.append(np.broadcast_to(h, (t.size, n)))
        dt = float(np.median(np.diff(t)))
        if cutoff_hz >= 0.5 / dt:
            raise ScenarioError(
                _params.key("record_cutoff_hz"), cutoff_hz, f"must be below {0.5 / dt:g} Hz"
            )
        grid = np.arange(t[0], t[-1] + 0.5 * dt, dt)
        if grid.size <= 3 * (2 * poles + 1):
            raise ScenarioError(_params.key("record"), t.size, "record too short to filter")
        self.time_s = grid
        res = [np.column_stack([np.interp(grid, t, h[:, j]) for j in range(n)]) for h in hist]
        self.delay_record_s = zero_phase_filter(res[0], 1.0 / dt, cutoff_hz, poles)
        self.amplitude_record = zero_phase_filter(res[1], 1.0 / dt, cutoff_hz, poles)
        super().__init__(n, self.delay_record_s[0], self.amplitude_record[0], limits)

    @classmethod
    def from_file(cls, path, n: int, **kw) -> PreRecordedEstimator:
        """Load ``time_s``, ``delay_s``, ``amplitude_factor`` from a ``.npz`` file."""
        p = Path(str(path))
        try:
            with np.load(p) as z:
                arrays = z["time_s"], z["delay_s"], z["amplitude_factor"]
        except (OSError, KeyError, ValueError) as exc:
            raise ScenarioError(
                _params.key("record"), str(path),
                "needs an .npz with time_s, delay_s, amplitude_factor "
                f"({type(exc).__name__})",
            ) from None
        return cls(n, *arrays, **kw)

    def update(self, time_s: float, d_des=None, d_act=None, d_des_next=None):
        """Look up the filtered records at ``time_s`` (measurements unused)."""
        t = float(time_s)
        lim = self.limits
        d = [np.interp(t, self.time_s, self.delay_record_s[:, j]) for j in range(self.n)]
        a = [np.interp(t, self.time_s, self.amplitude_record[:, j]) for j in range(self.n)]
        self._delay = np.clip(np.array(d), lim.delay_min_s, lim.delay_max_s)
        self._amp = np.clip(np.array(a), lim.amplitude_min, lim.amplitude_max)
        return self.delay_s, self.amplitude_factor

