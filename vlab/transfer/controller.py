"""The Instron 8800 inner loop and the signal chain around it (sections 3.1.2-3.1.3).

* :class:`PIDLController`: proportional-integral-derivative-lag control at
  5 kHz (0.2 ms) on the LVDT (displacement control) or the load cell (force
  control), error normalised by the transducer full scale (+/-10 V), output
  the normalised servo-valve drive (-1..1), with conditional-integration
  anti-windup.
* :class:`CommandChain`: the command path from the DSP to the controller --
  16-bit DAC over +/-10 V, the 8800's analogue input low-pass filter (first
  order) and its conversion/processing latency.  The two figures the
  reference gives, about 1.5 ms with a 1000 Hz cut-off and about 10 ms with
  20 Hz (section 3.1.3), are explained by a first-order filter (group delay
  ``1 / (2 pi f_c)``: 0.16 ms and 8.0 ms) plus a fixed latency of 1.4 ms
  (1.56 ms and 9.4 ms).
* :class:`Transducer`: noisy, 16-bit quantised readings of LVDT and load cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vlab.core.checks import check_number
from vlab.core.errors import ScenarioError
from vlab.transfer.actuator import STROKE_M

__all__ = ["MAX_INPUT_LATENCY_S", "NOISE_BLOCK", "CommandChain", "ControllerParams",
           "PIDLController", "Transducer", "quantise"]


#: noise values a transducer draws from its generator at a time
NOISE_BLOCK = 8192


def quantise(value: float, full_scale: float, bits: int) -> float:
    """Round ``value`` to the nearest code of a ``bits`` converter over +/-``full_scale``.

    Values beyond full scale are *not* clipped silently: callers check
    ranges (interlocks) before this can matter.
    """
    lsb = 2.0 * full_scale / (1 << bits)
    return round(value / lsb) * lsb


#: the longest controller input latency accepted (s): far beyond any servo controller
MAX_INPUT_LATENCY_S = 1.0


@dataclass(frozen=True)
class ControllerParams:
    """Settings of one 8800 control channel and its signal chain.

    Attributes
    ----------
    mode : str
        ``"displacement"`` (LVDT feedback) or ``"force"`` (load cell).
    p_gain : float
        Proportional gain: valve drive (fraction of full) per unit error
        (fraction of transducer full scale).  Default 11.5, calibrated so the
        delay measured at the DSP on the bare actuator is about 5 ms
        (``docs/actuator-calibration.md``).
    i_gain_per_s : float
        Integral gain, valve drive per (full-scale error x s).
    d_gain_s : float
        Derivative gain, valve drive per (full-scale error / s).
    lag_s : float
        Time constant of the first-order lag on the controller output, s.
    period_s : float
        Control loop period, 0.2 ms (section 3.1.2).
    disp_full_scale_m, force_full_scale_N : float
        Transducer ranges mapped to +/-10 V (75 mm; 25 kN load cell).
    bits : int
        DAC/ADC resolution (16 bits, dSpace DS1104 and 8800).
    input_filter_hz : float
        Cut-off of the 8800's analogue input low-pass filter (1000 Hz).
    input_latency_s : float
        Fixed conversion/processing latency of the command input (1.4 ms).
    lvdt_noise_m, load_cell_noise_N : float
        RMS measurement noise (2 um, 2 N).
    dp_gain : float
        Delta-P stabilisation: valve drive subtracted per unit of high-passed
        load pressure ``(p1 - p2) / p_s``.  The oil column of these actuators
        is nearly undamped (seal leakage is tiny), so a position-only PIDL
        loop cannot reach the ~3 ms inner-loop lag the reference measured;
        servo controllers damp it with load-pressure feedback.  Default 0.45
        gives an oil-column damping ratio of about 0.3 on the bare piston
        (assumed; the reference does not describe the 8800's stabilisation).
    dp_highpass_hz : float
        Corner of the high-pass on the pressure feedback (40 Hz), so static
        loads cause no error; below it the feedback acts on the *rate* of
        load change, which is what makes the delay grow with specimen
        stiffness (section 4.4.4).
    """

    mode: str = "displacement"
    p_gain: float = 11.5
    i_gain_per_s: float = 0.0
    d_gain_s: float = 0.0
    lag_s: float = 0.0
    period_s: float = 2.0e-4
    disp_full_scale_m: float = STROKE_M
    force_full_scale_N: float = 25.0e3
    bits: int = 16
    input_filter_hz: float = 1000.0
    input_latency_s: float = 1.4e-3
    lvdt_noise_m: float = 2.0e-6
    load_cell_noise_N: float = 2.0
    dp_gain: float = 0.45
    dp_highpass_hz: float = 40.0

    def __post_init__(self) -> None:
        if self.mode not in ("displacement", "force"):
            raise ScenarioError("controller.mode", self.mode, "choose displacement or force")
        check_number("controller.p_gain", self.p_gain, strict=True)
        for k in ("i_gain_per_s", "d_gain_s", "lag_s", "input_latency_s", "dp_gain"):
            check_number(f"controller.{k}", getattr(self, k))
        for k in ("lvdt_noise_m", "load_cell_noise_N"):
            check_number(f"controller.{k}", getattr(self, k))
        for k in ("period_s", "disp_full_scale_m", "force_full_scale_N", "input_filter_hz",
                  "dp_highpass_hz"):
            check_number(f"controller.{k}", getattr(self, k), strict=True)
        if self.input_latency_s > MAX_INPUT_LATENCY_S:  # a buffer of latency / period samples
            raise ScenarioError("controller.input_latency_s", self.input_latency_s,
                                f"must be <= {MAX_INPUT_LATENCY_S:g} s (the 8800's is 1.4 ms)")
        if not isinstance(self.bits, int) or not 8 <= self.bits <= 24:
            raise ScenarioError("controller.bits", self.bits, "must be an integer in 8..24")


class PIDLController:
    """Discrete PID-lag law, one channel (section 3.1.1: "proportional-integral-
    derivative-lag controller").

    ``u_k = lag( P e_k + I_k + D (e_k - e_{k-1}) / T ) - K_dp HP(p_L / p_s)``, ``e``
    normalised by the full scale, ``|u| <= 1``; the integral only accumulates
    while the output is not saturated in the direction of the error
    (anti-windup); ``HP`` is a first-order high-pass (delta-P stabilisation).
    """

    __slots__ = ("P", "Ki", "Kd", "a_lag", "T", "scale", "integral", "e_prev", "u", "u_raw",
                 "Kdp", "a_hp", "hp", "dp_prev", "u_pid")

    def __init__(self, params: ControllerParams) -> None:
        self.P = params.p_gain
        self.Ki = params.i_gain_per_s
        self.Kd = params.d_gain_s
        self.T = params.period_s
        self.a_lag = 1.0 if params.lag_s == 0 else 1.0 - math.exp(-self.T / params.lag_s)
        displacement = params.mode == "displacement"
        fs = params.disp_full_scale_m if displacement else params.force_full_scale_N
        self.scale = 1.0 / fs
        self.Kdp = params.dp_gain
        self.a_hp = math.exp(-2 * math.pi * params.dp_highpass_hz * self.T)
        self.reset()

    def reset(self) -> None:
        """Zero integral, previous error and output."""
        self.integral = 0.0
        self.e_prev = 0.0
        self.u = 0.0
        self.u_raw = 0.0
        self.u_pid = 0.0
        self.hp = 0.0
        self.dp_prev = 0.0

    def update(self, reference: float, feedback: float, load_pressure: float = 0.0) -> float:
        """One control period: returns the valve drive (-1..1).

        ``load_pressure`` is ``(p1 - p2) / p_s`` (dimensionless).
        """
        e = (reference - feedback) * self.scale
        raw = self.P * e + self.integral + self.Kd * (e - self.e_prev) / self.T
        self.e_prev = e
        self.hp = self.a_hp * (self.hp + load_pressure - self.dp_prev)
        self.dp_prev = load_pressure
        self.u_pid = self.u_pid + self.a_lag * (raw - self.u_pid)
        u = self.u_pid - self.Kdp * self.hp
        if u > 1.0:
            u = 1.0
        elif u < -1.0:
            u = -1.0
        if self.Ki and not ((u >= 1.0 and e > 0) or (u <= -1.0 and e < 0)):
            self.integral += self.Ki * self.T * e
        self.u_raw = raw
        self.u = u
        return u


class CommandChain:
    """DSP DAC -> 8800 analogue input filter -> fixed latency -> reference (m or N).

    Parameters
    ----------
    params : ControllerParams
    initial : float
        Value the chain holds before the first command (m or N).
    """

    __slots__ = ("fs", "bits", "a", "y", "buf", "i")

    def __init__(self, params: ControllerParams, initial: float = 0.0) -> None:
        self.fs = (
            params.disp_full_scale_m if params.mode == "displacement" else params.force_full_scale_N
        )
        self.bits = params.bits
        # exact discretisation of the first-order filter at the control period
        self.a = math.exp(-2 * math.pi * params.input_filter_hz * params.period_s)
        n = max(int(round(params.input_latency_s / params.period_s)), 0)
        self.buf = [float(initial)] * max(n, 1)
        self.i = 0
        self.y = float(initial)
        if n == 0:
            self.buf = []

    def reset(self, initial: float = 0.0) -> None:
        """Hold ``initial`` everywhere in the chain."""
        self.buf = [float(initial)] * len(self.buf)
        self.i = 0
        self.y = float(initial)

    def update(self, dsp_output: float) -> float:
        """One control period with the DSP holding ``dsp_output``; returns the reference."""
        x = quantise(dsp_output, self.fs, self.bits)
        self.y = x + self.a * (self.y - x)
        if not self.buf:
            return self.y
        out = self.buf[self.i]
        self.buf[self.i] = self.y
        self.i = (self.i + 1) % len(self.buf)
        return out


class Transducer:
    """Noisy quantised reading of a transducer (seeded, pre-drawn noise)."""

    __slots__ = ("fs", "bits", "sigma", "_noise", "_k", "_rng", "_seed")

    def __init__(self, full_scale: float, bits: int, noise_rms: float, seed: int) -> None:
        self.fs = float(full_scale)
        self.bits = int(bits)
        self.sigma = float(noise_rms)
        self._seed = seed
        self.reset()

    def reset(self) -> None:
        """Rewind the noise generator: the next readings repeat those after construction."""
        self._rng = np.random.default_rng(self._seed)
        self._noise: list[float] = []
        self._k = 0

    def draw_block(self) -> np.ndarray:
        """The next :data:`NOISE_BLOCK` noise values of its stream (the unit of its readings)."""
        return self.sigma * self._rng.standard_normal(NOISE_BLOCK)

    def read(self, true_value: float) -> float:
        """Measured value (same unit as ``true_value``)."""
        if self.sigma:
            if self._k >= len(self._noise):
                self._noise = self.draw_block().tolist()
                self._k = 0
            true_value += self._noise[self._k]
            self._k += 1
        return quantise(true_value, self.fs, self.bits)
