"""Excitation signals: sine sweeps for the actuator at the physical end, ground motions.

Ground motions load the numerical substructure as ``F = -M iota a_g``;
support motions (e.g. the 3 mm sine sweep of section 6.6 applied by a second
actuator at the physical end) move the supports of the physical substructure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import ClassVar

import numpy as np

from vlab.core.errors import ParameterError
from vlab.core.params import param
from vlab.core.registry import Registry

__all__ = [
    "EXCITATIONS",
    "GroundChirp",
    "GroundChirpParams",
    "GroundMotion",
    "GroundMotionParams",
    "NoExcitationParams",
    "SineSweep",
    "SineSweepParams",
    "TriangleParams",
    "TriangleWave",
    "load_ground_motion",
]


@dataclass(frozen=True)
class SineSweep:
    """Constant-amplitude linear sine sweep ``A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 D)))``.

    Parameters
    ----------
    amplitude_m : float
        Displacement amplitude (m), e.g. 3 mm in section 6.6.
    f_start_hz, f_end_hz : float
        Instantaneous frequency at t = 0 and t = D (Hz).
    duration_s : float
        Sweep duration D (s); the signal is zero afterwards.
    """

    amplitude_m: float
    f_start_hz: float
    f_end_hz: float
    duration_s: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.amplitude_m) or self.amplitude_m < 0:
            raise ParameterError("amplitude_m", self.amplitude_m, "must be >= 0")
        for key, val in (("f_start_hz", self.f_start_hz), ("f_end_hz", self.f_end_hz)):
            if not math.isfinite(val) or val < 0:
                raise ParameterError(key, val, "frequency must be >= 0 Hz")
        if not math.isfinite(self.duration_s) or self.duration_s <= 0:
            raise ParameterError("duration_s", self.duration_s, "must be > 0 s")

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Displacement (m) and velocity (m/s) at time ``t`` (s)."""
        if t < 0 or t > self.duration_s:
            return np.zeros(1), np.zeros(1)
        rate = (self.f_end_hz - self.f_start_hz) / self.duration_s
        phase = 2 * math.pi * (self.f_start_hz * t + 0.5 * rate * t * t)
        freq = self.f_start_hz + rate * t
        a = self.amplitude_m
        return np.array([a * math.sin(phase)]), np.array([a * 2 * math.pi * freq * math.cos(phase)])


@dataclass(frozen=True)
class TriangleWave:
    """Triangle wave of amplitude ``A`` and frequency ``f``, starting at 0 going up.

    The command of the active-opposition test of section 4.4.9 (6 mm, 2 Hz).

    Parameters
    ----------
    amplitude_m : float
        Peak displacement (m).
    frequency_hz : float
        Repetition frequency (Hz).
    duration_s : float
        Length (s); zero afterwards.
    """

    amplitude_m: float
    frequency_hz: float
    duration_s: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.amplitude_m) or self.amplitude_m < 0:
            raise ParameterError("amplitude_m", self.amplitude_m, "must be >= 0")
        if not math.isfinite(self.frequency_hz) or self.frequency_hz <= 0:
            raise ParameterError("frequency_hz", self.frequency_hz, "must be > 0 Hz")

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Displacement (m) and velocity (m/s) at time ``t`` (s)."""
        if t < 0 or t > self.duration_s:
            return np.zeros(1), np.zeros(1)
        ph = (t * self.frequency_hz + 0.25) % 1.0  # 0.25: start at zero, rising
        a, slope = self.amplitude_m, 4.0 * self.amplitude_m * self.frequency_hz
        if ph < 0.5:
            return np.array([a * (4.0 * ph - 1.0)]), np.array([slope])
        return np.array([a * (3.0 - 4.0 * ph)]), np.array([-slope])


@dataclass(frozen=True)
class GroundMotion:
    """A ground-acceleration record, linearly interpolated, zero outside it.

    Parameters
    ----------
    time_s, accel_m_s2 : ndarray
        Samples of the record (s, m/s^2), already scaled.
    name : str
        Record name.
    """

    time_s: np.ndarray
    accel_m_s2: np.ndarray
    name: str = "record"

    def __call__(self, t: float) -> float:
        """Ground acceleration (m/s^2) at time ``t`` (s)."""
        if t < self.time_s[0] or t > self.time_s[-1]:
            return 0.0
        return float(np.interp(t, self.time_s, self.accel_m_s2))

    @property
    def duration_s(self) -> float:
        """Length of the record (s)."""
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def peak_m_s2(self) -> float:
        """Peak absolute acceleration (m/s^2)."""
        return float(np.max(np.abs(self.accel_m_s2)))


_BUILTIN = {
    "elcentro_1940_ns_peer": "elcentro_1940_ns_peer.csv",
    "elcentro_1940_ns": "elcentro_1940_ns.csv",
}


def load_ground_motion(record: str, scale: float = 1.0) -> GroundMotion:
    """Load a ground-acceleration CSV (``time_s, accel_m_s2``; ``#`` comments).

    Parameters
    ----------
    record : str
        A built-in name (``elcentro_1940_ns_peer``: El Centro 1940 N-S, PEER,
        0.01 s, 40 s; ``elcentro_1940_ns``: classic 0.02 s digitisation) or a
        path to a CSV file.
    scale : float
        Amplitude scaling (e.g. 0.4 for the 40% model of chapter 7).
    """
    if not isinstance(scale, (int, float)) or not math.isfinite(scale) or scale < 0:
        raise ParameterError("scale", scale, "must be a number >= 0")
    if record in _BUILTIN:
        text = resources.files("vlab.data").joinpath(_BUILTIN[record]).read_text()
    else:
        path = Path(record)
        if not path.is_file():
            raise ParameterError(
                "record", record, f"no such file or built-in record ({sorted(_BUILTIN)})"
            )
        text = path.read_text()
    rows = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    try:
        data = np.array([[float(x) for x in ln.split(",")[:2]] for ln in rows[1:]])
    except ValueError as exc:
        raise ParameterError("record", record, f"unreadable CSV ({exc})") from None
    if data.ndim != 2 or data.shape[0] < 2 or not np.all(np.isfinite(data)):
        raise ParameterError(
            "record", record, "needs >= 2 finite rows of time_s, accel_m_s2"
        )
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ParameterError("record", record, "time_s is not increasing")
    return GroundMotion(data[:, 0], data[:, 1] * float(scale), name=Path(record).stem)


# ------------------------------------------------------ registry of excitations
#: excitations a scenario selects by ``excitation.kind``; each factory takes its
#: parameters (``excitation.<field>``) and the waveform length (s) and returns the
#: waveform.  The parameters class says how it drives the test: ``applies`` is
#: ``"support"`` (a displacement ``t -> (d, v)`` of a support or actuator),
#: ``"ground"`` (a ground acceleration ``t -> a``) or ``"none"``; ``hybrid`` /
#: ``open_loop`` say which experiments take it.
EXCITATIONS = Registry("excitation", key="excitation.kind", prefix="excitation.")


@dataclass(frozen=True)
class NoExcitationParams:
    """``kind = "none"``: free response from rest."""

    applies: ClassVar[str] = "none"
    hybrid: ClassVar[bool] = True
    open_loop: ClassVar[bool] = False


@dataclass(frozen=True)
class SineSweepParams:
    """Linear sine sweep over the run (section 6.6; chapter 4 characterisation).

    ``applied_to``: the physical side (the rig's excitation actuator) or the
    numerical model's moving supports (chapter 5), each with its own end
    frequency when ``support_f_end_hz`` is given.
    """

    applies: ClassVar[str] = "support"
    hybrid: ClassVar[bool] = True
    open_loop: ClassVar[bool] = True

    amplitude_mm: float = param(unit="mm", lo=0.0, doc="displacement amplitude")
    f_end_hz: float = param(unit="Hz", lo=0.0, doc="sine-sweep end frequency")
    f_start_hz: float = param(0.0, unit="Hz", lo=0.0, doc="sine-sweep start frequency")
    applied_to: str = param("physical", choices=("physical", "numerical"),
                            doc="support actuator of the physical side, or numerical supports")
    support_f_end_hz: list[float] | None = param(
        None, unit="Hz", doc="sweep end frequency per moving support (applied_to = numerical)")


@EXCITATIONS.register("none", params=NoExcitationParams, doc="no excitation")
def _no_excitation(p: NoExcitationParams, length_s: float) -> None:
    return None


@EXCITATIONS.register("sine-sweep", params=SineSweepParams, doc="linear sine sweep")
def _sine_sweep(p: SineSweepParams, length_s: float) -> SineSweep:
    return SineSweep(float(p.amplitude_mm) * 1e-3, float(p.f_start_hz), float(p.f_end_hz),
                     length_s)


@dataclass(frozen=True)
class GroundMotionParams:
    """A ground-acceleration record (chapter 7: El Centro 1940 N-S)."""

    applies: ClassVar[str] = "ground"
    hybrid: ClassVar[bool] = True
    open_loop: ClassVar[bool] = False

    record: str = param("elcentro_1940_ns_peer",
                        doc="ground-motion record name (elcentro_1940_ns_peer, "
                            "elcentro_1940_ns) or CSV path")
    scale: float = param(1.0, lo=0.0, doc="ground-motion amplitude scale")


@EXCITATIONS.register("ground-motion", params=GroundMotionParams,
                      doc="ground acceleration record")
def _ground_motion(p: GroundMotionParams, length_s: float) -> GroundMotion:
    return load_ground_motion(p.record, float(p.scale))


@dataclass(frozen=True)
class GroundChirp:
    """A linear chirp of ground acceleration, zero outside ``[0, length_s]``.

    ``a(t) = A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T)))``: the frequency rises
    linearly from ``f0`` at ``t = 0`` to ``f1`` at ``t = T`` (the Simulink
    Chirp Signal block the RTHS benchmark uses, Silva et al. 2020, with its
    amplitude ``A``).

    Parameters
    ----------
    amplitude_m_s2 : float
        ``A`` (m/s^2).
    f_start_hz, f_end_hz : float
        ``f0``, ``f1`` (Hz).
    length_s : float
        ``T`` (s).
    """

    amplitude_m_s2: float
    f_start_hz: float
    f_end_hz: float
    length_s: float

    def __call__(self, t: float) -> float:
        """Ground acceleration (m/s^2) at time ``t`` (s)."""
        if t < 0.0 or t > self.length_s:
            return 0.0
        f0, T = self.f_start_hz, self.length_s
        phase = 2.0 * math.pi * (f0 * t + (self.f_end_hz - f0) * t * t / (2.0 * T))
        return self.amplitude_m_s2 * math.sin(phase)


@dataclass(frozen=True)
class GroundChirpParams:
    """``kind = "ground-chirp"``: a chirp of ground acceleration (the RTHS benchmark's option)."""

    applies: ClassVar[str] = "ground"
    hybrid: ClassVar[bool] = True
    open_loop: ClassVar[bool] = False

    chirp_amplitude_m_s2: float = param(1.0, unit="m/s^2", lo=0.0,
                                        doc="amplitude of the ground-acceleration chirp")
    chirp_f_start_hz: float = param(0.0, unit="Hz", lo=0.0, doc="chirp start frequency")
    chirp_f_end_hz: float = param(10.0, unit="Hz", lo=0.0, doc="chirp end frequency")
    chirp_length_s: float | None = param(None, unit="s", lo=0.0, lo_open=True,
                                         doc="chirp length (default: the whole run)")


@EXCITATIONS.register("ground-chirp", params=GroundChirpParams,
                      doc="linear chirp of ground acceleration (RTHS benchmark option)")
def _ground_chirp(p: GroundChirpParams, length_s: float) -> GroundChirp:
    T = float(length_s if p.chirp_length_s is None else p.chirp_length_s)
    return GroundChirp(float(p.chirp_amplitude_m_s2), float(p.chirp_f_start_hz),
                       float(p.chirp_f_end_hz), T)


@dataclass(frozen=True)
class TriangleParams:
    """Triangle wave, open loop only (the opposition test of section 4.4.9)."""

    applies: ClassVar[str] = "support"
    hybrid: ClassVar[bool] = False
    open_loop: ClassVar[bool] = True

    amplitude_mm: float = param(unit="mm", lo=0.0, doc="displacement amplitude")
    frequency_hz: float = param(unit="Hz", lo=0.0, lo_open=True, doc="triangle-wave frequency")


@EXCITATIONS.register("triangle", params=TriangleParams, doc="triangle wave (open loop)")
def _triangle(p: TriangleParams, length_s: float) -> TriangleWave:
    return TriangleWave(float(p.amplitude_mm) * 1e-3, float(p.frequency_hz), length_s)
