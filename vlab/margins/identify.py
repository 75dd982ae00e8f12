"""The transfer system identified from vlab's own plant by a command sweep.

For the stability-margin analysis the transfer system -- actuator,
servo-valve, oil column, PIDL inner loop and friction, with the scenario's
specimen attached (so including control-structure interaction) -- is needed
as a low-order linear model.  :func:`identify_transfer` builds the
scenario's plant exactly as a run does (rig configuration, interface
actuators, ``actuator.*`` / ``controller.*`` keys and overrides; any other
rig actuator holds zero), drives one interface actuator at a time with a
constant-amplitude linear chirp over the band at the DSP sub-step (the
section 4.4 sweeps of the reference thesis (Oxford, multi-axis real-time
substructure testing), 0-15 Hz at 5 mm for the bare actuator), and records
the DSP command, the LVDT reading (``plant.measure().disp_m``) and the
interface force.  The sweep ends with a raised-cosine fade and a quiet tail,
so each frequency response is the ratio of the records' Fourier transforms
(:func:`vlab.margins.frf.frf_ratio`).

Each diagonal channel (command of actuator j -> displacement of actuator j)
is fitted by a pure delay times a low-order rational part
(:func:`vlab.margins.frf.fit_rational`); ``order="auto"`` takes the lowest
order, from a pure delay and gain up, whose fit stays within ``tolerance``
(3 % by default) over the fit band (0.5-10 Hz by default).  The off-diagonal
responses (the coupling between actuators through the specimen) are kept
and summarised by their peak magnitude.  The delay and amplitude factor of
section 4.3 (Eq. 4.1) are the least-squares pure delay and gain over the
fit band (:meth:`ChannelFit.delay_amplitude`).

The plant's noise is seeded (``seed``), so identification is deterministic.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import block_diag
from scipy.signal import chirp

from vlab.core.errors import ParameterError, ScenarioError
from vlab.core.protocols import LinearModel
from vlab.hybrid.openloop import run_open_loop
from vlab.margins.frf import (
    FitError,
    RationalFit,
    discrete_delay_model,
    fit_delay_gain,
    fit_error,
    fit_rational,
    frf_ratio,
)
from vlab.scenarios.loader import load_scenario

__all__ = ["AUTO_ORDERS", "ChannelFit", "TransferFit", "identify_transfer", "sweep_command"]

#: ``order="auto"``: the (zeros, poles) tried, simplest first
AUTO_ORDERS = ((0, 0), (0, 1), (0, 2), (1, 2), (0, 3), (1, 3), (2, 3), (2, 4), (3, 4))

#: default sweep amplitude (m) when the scenario has no sine-sweep amplitude
DEFAULT_AMPLITUDE_M = 2e-3

#: raised-cosine fade at the end of the sweep (s)
FADE_S = 0.1


@dataclass(frozen=True)
class ChannelFit:
    """One identified channel: command of an interface actuator -> its LVDT displacement.

    Attributes
    ----------
    actuator : str
        Rig actuator name.
    fit : RationalFit
        ``exp(-s tau) B(s/w0) / A(s/w0)`` fitted over ``fit_error.band_hz``.
    frequencies_hz : ndarray
        Frequencies of the measured response (Hz, the DFT bins of the band).
    measured, fitted : ndarray
        Complex response (m/m) measured and of the fit at ``frequencies_hz``.
    fit_error : FitError
        Max and rms of ``|fitted - measured| / |measured|`` over the fit band.
    band_error : FitError
        The same over the whole swept band.
    force_measured : ndarray
        Command -> interface force (N/m) at ``frequencies_hz``: the DSP's
        force reading (``-force_scale`` times the load cell), the physical
        substructure seen through the actuator.
    """

    actuator: str
    fit: RationalFit
    frequencies_hz: np.ndarray
    measured: np.ndarray
    fitted: np.ndarray
    fit_error: FitError
    band_error: FitError
    force_measured: np.ndarray

    @property
    def delay_s(self) -> float:
        """The fitted model's pure delay tau (s)."""
        return self.fit.delay_s

    @property
    def amplitude(self) -> float:
        """Low-frequency gain of the fitted model (m/m)."""
        return self.fit.gain

    @property
    def parameters(self) -> dict:
        """The fitted parameters: delay, gain, order, coefficients, poles (Hz, damping)."""
        poles = self.fit.poles_rad_s()
        return {
            "delay_s": self.fit.delay_s,
            "gain": self.fit.gain,
            "order": list(self.fit.order),
            "w0_rad_s": self.fit.w0_rad_s,
            "numerator": [float(v) for v in self.fit.numerator],
            "denominator": [float(v) for v in self.fit.denominator],
            "poles_hz": [float(abs(p) / (2 * math.pi)) for p in poles],
            "poles_damping": [float(-p.real / abs(p)) if abs(p) else 0.0 for p in poles],
            "stable": self.fit.stable,
        }

    def delay_amplitude(self) -> tuple[float, float]:
        """Least-squares pure delay (s) and gain over the fit band ("option (a)", Eq. 4.1)."""
        return fit_delay_gain(self.frequencies_hz, self.measured, self.fit_error.band_hz)

    def specimen_stiffness(self) -> np.ndarray:
        """Force over measured displacement (N/m): the dynamic stiffness the actuator sees."""
        return self.force_measured / self.measured

    def to_linear_model(self, sub_step_s: float) -> LinearModel:
        """The fit, discrete at ``sub_step_s`` (:func:`~vlab.margins.frf.discrete_delay_model`)."""
        A, B, C, D = discrete_delay_model(self.fit, sub_step_s)
        return LinearModel(A, B, C, D, float(sub_step_s), (f"{self.actuator}_com_m",),
                           (f"{self.actuator}_disp_m",))

    def to_dict(self) -> dict:
        """JSON-ready summary (the responses as ``[re, im]`` pairs)."""
        tau, amp = self.delay_amplitude()
        return {
            "actuator": self.actuator,
            "delay_s": self.delay_s,
            "amplitude": self.amplitude,
            "parameters": self.parameters,
            "delay_amplitude": {"delay_s": tau, "amplitude": amp},
            "fit_error": self.fit_error.to_dict(),
            "band_error": self.band_error.to_dict(),
            "frequencies_hz": self.frequencies_hz.tolist(),
            "measured": _pairs(self.measured),
            "fitted": _pairs(self.fitted),
            "force_measured": _pairs(self.force_measured),
        }


def _pairs(z: np.ndarray) -> list[list[float]]:
    return np.column_stack([np.real(z), np.imag(z)]).tolist()


@dataclass(frozen=True)
class TransferFit:
    """The identified transfer system of a scenario.

    With one interface actuator, ``delay_s``, ``amplitude``, ``parameters``,
    ``frequencies_hz``, ``measured``, ``fitted``, ``fit_error`` and
    :meth:`delay_amplitude` are that channel's (:class:`ChannelFit`); with
    several, read ``channels[i]`` (those properties raise ``ParameterError``).

    Attributes
    ----------
    scenario : str
    actuators : tuple of str
        Interface actuators, in the numerical interface order.
    channels : tuple of ChannelFit
        The diagonal (SISO) fits, one per actuator.
    frequencies_hz : ndarray
        Frequencies (Hz) of ``disp_frf`` and ``force_frf``.
    disp_frf, force_frf : ndarray
        ``(outputs, inputs, frequencies)``: command of actuator j -> LVDT of
        actuator i (m/m) and -> interface force i (N/m), the others held at
        zero command.
    coupling : ndarray
        ``(n, n)`` peak ``|disp_frf[i, j]|`` over the fit band (m/m): the
        off-diagonal entries are the coupling between actuators.
    amplitude_m, band_hz, duration_s, sub_step_s : float, tuple, float, float
        The sweep: amplitude (m), band (Hz), length (s) and DSP sub-step (s).
    wall_s : float
        Wall time of the identification (s).
    """

    scenario: str
    actuators: tuple[str, ...]
    channels: tuple[ChannelFit, ...]
    frequencies_hz: np.ndarray
    disp_frf: np.ndarray
    force_frf: np.ndarray
    coupling: np.ndarray
    amplitude_m: float
    band_hz: tuple[float, float]
    duration_s: float
    sub_step_s: float
    wall_s: float

    def _single(self) -> ChannelFit:
        if len(self.channels) != 1:
            raise ParameterError("channel", list(self.actuators),
                                 "several interface actuators: read TransferFit.channels[i]")
        return self.channels[0]

    @property
    def delay_s(self) -> float:
        """Fitted pure delay (s) of the single channel."""
        return self._single().delay_s

    @property
    def amplitude(self) -> float:
        """Low-frequency gain (m/m) of the single channel."""
        return self._single().amplitude

    @property
    def parameters(self) -> dict:
        """Fitted parameters of the single channel (:attr:`ChannelFit.parameters`)."""
        return self._single().parameters

    @property
    def measured(self) -> np.ndarray:
        """Measured complex response (m/m) of the single channel."""
        return self._single().measured

    @property
    def fitted(self) -> np.ndarray:
        """Fitted complex response (m/m) of the single channel."""
        return self._single().fitted

    @property
    def fit_error(self) -> FitError:
        """Relative complex fit error of the single channel over the fit band."""
        return self._single().fit_error

    def delay_amplitude(self) -> tuple[float, float]:
        """Least-squares pure delay (s) and gain of the single channel ("option (a)")."""
        return self._single().delay_amplitude()

    def to_linear_model(self, sub_step_s: float | None = None) -> LinearModel:
        """Block-diagonal discrete model at ``sub_step_s`` (default: the identification's).

        Inputs ``<actuator>_com_m`` (command, m), outputs ``<actuator>_disp_m``
        (actual displacement, m); the coupling is left out (see ``coupling``).
        """
        dt = self.sub_step_s if sub_step_s is None else sub_step_s
        parts = [ch.to_linear_model(dt) for ch in self.channels]
        A, B, C, D = (block_diag(*(getattr(p, m) for p in parts)) for m in "ABCD")
        return LinearModel(A, B, C, D, float(dt), tuple(p.inputs[0] for p in parts),
                           tuple(p.outputs[0] for p in parts))

    def to_dict(self) -> dict:
        """JSON-ready summary (per-channel fits, coupling, sweep, timing)."""
        return {
            "scenario": self.scenario,
            "actuators": list(self.actuators),
            "channels": [ch.to_dict() for ch in self.channels],
            "coupling": self.coupling.tolist(),
            "amplitude_m": self.amplitude_m,
            "band_hz": list(self.band_hz),
            "duration_s": self.duration_s,
            "sub_step_s": self.sub_step_s,
            "wall_s": self.wall_s,
        }


def _still(t: float) -> tuple[np.ndarray, np.ndarray]:
    """A support motion at rest: ``t -> (disp, vel)`` (m, m/s)."""
    return np.zeros(1), np.zeros(1)


def _build_plant(sc) -> tuple[object, list[str]]:
    """The scenario's plant (``mujoco`` or ``ideal``) and its interface actuator names."""
    from vlab.scenarios.build import build_numerical, build_physical
    from vlab.scenarios.mujoco_plant import build_mujoco_plant
    from vlab.transfer.plants import IdealPlant
    from vlab.transfer.registry import PLANTS

    name = PLANTS.entry(sc.require("plant")).name
    dt = float(sc.require("sub_step_ms")) * 1e-3
    if name == "mujoco":
        interface = sc.get("rig.interface")
        n_if = len(interface) if isinstance(interface, list) else 0
        # a physical-side excitation actuator holds zero (its sweep is the test's, not ours)
        hold = None if sc.get("rig.excitation_actuator") is None else _still
        plant, info = build_mujoco_plant(sc, dt, n_if, hold,
                                         force_scale=float(sc.get("physical.force_scale")))
        return plant, list(info["interface"])
    if name == "ideal":
        _, emulated = build_numerical(sc)
        physical = build_physical(sc, emulated)
        return IdealPlant(physical, dt), [f"act{i + 1}" for i in range(physical.n_u)]
    raise ScenarioError("plant", sc.require("plant"), "no transfer system to identify")


def _amplitude(sc, amplitude_m: float | None) -> float:
    """The sweep amplitude (m): given, else the scenario's sine-sweep amplitude, else 2 mm."""
    if amplitude_m is None:
        mm = sc.get("excitation.amplitude_mm", None)
        if sc.get("excitation.kind", None) in ("sine-sweep", "triangle") and mm:
            return float(mm) * 1e-3
        return DEFAULT_AMPLITUDE_M
    if not (isinstance(amplitude_m, int | float) and math.isfinite(amplitude_m)
            and amplitude_m > 0):
        raise ScenarioError("amplitude_m", amplitude_m, "must be a finite number > 0 m")
    return float(amplitude_m)


def _check_band(name: str, band, dt: float) -> tuple[float, float]:
    try:
        lo, hi = (float(band[0]), float(band[1]))
    except (TypeError, ValueError, IndexError):
        raise ScenarioError(name, band, "must be (low_hz, high_hz)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi < 0.5 / dt):
        raise ScenarioError(name, band, f"need 0 < low < high < Nyquist {0.5 / dt:g} Hz")
    return lo, hi


def sweep_command(amplitude_m: float, band_hz: tuple[float, float], duration_s: float,
                  dt_s: float, settle_s: float = 1.0) -> np.ndarray:
    """The identification command (m) per sub-step: linear chirp, end fade, quiet tail.

    ``A sin(phase)`` from ``band_hz[0]`` to ``band_hz[1]`` over
    ``duration_s`` (:func:`scipy.signal.chirp`), starting at zero, faded out
    by a raised cosine over the last :data:`FADE_S`, then ``settle_s`` of
    zero so the plant is at rest at the end of the record.
    """
    n = int(round(duration_s / dt_s))
    t = np.arange(1, n + 1) * dt_s
    u = amplitude_m * chirp(t, band_hz[0], duration_s, band_hz[1], method="linear", phi=-90.0)
    m = min(int(round(FADE_S / dt_s)), n)
    u[n - m:] *= 0.5 * (1.0 + np.cos(np.pi * np.arange(m) / max(m, 1)))
    return np.concatenate([u, np.zeros(int(round(settle_s / dt_s)))])


def _drive(plant, u: np.ndarray, j: int, n_if: int, dt: float, actuator: str):
    """Run the sweep on interface actuator ``j`` (others at zero): records d_com, d_act, force."""
    n = len(u)

    def on(t: float) -> float:
        return float(u[min(int(round(t / dt)) - 1, n - 1)])

    def off(t: float) -> float:
        return 0.0

    cmds = [on if k == j else off for k in range(n_if)]
    res = run_open_loop(plant, cmds, n * dt, dt)
    if res.status != "completed":
        raise ScenarioError("amplitude_m", float(np.max(np.abs(u))),
                            f"the sweep on {actuator} tripped the plant at t = "
                            f"{res.abort_time_s:.3f} s ({res.abort_reason}); lower the "
                            "amplitude or the band")
    return res


def _measure(plant, u: np.ndarray, actuators: list[str], dt: float, band: tuple[float, float]):
    """The sweep on each actuator in turn: frequencies and the ``(out, in, f)`` responses.

    Returns
    -------
    frequencies_hz, disp_frf, force_frf : ndarray
        Command j -> LVDT i (m/m) and -> interface force i (N/m).
    """
    n_if = len(actuators)
    disp = np.zeros((n_if, n_if), dtype=object)
    force = np.zeros((n_if, n_if), dtype=object)
    f = None
    for j, name in enumerate(actuators):
        res = _drive(plant, u, j, n_if, dt, name)
        for i in range(n_if):
            f, disp[i, j] = frf_ratio(u, res.d_act[:, i], dt, band)
            force[i, j] = frf_ratio(u, res.force_N[:, i], dt, band)[1]
    return (f, np.array(disp.tolist(), complex), np.array(force.tolist(), complex))


def _check_order(order) -> tuple[int, int] | str:
    """``order``: ``"auto"`` or ``(zeros, poles)`` with ``0 <= zeros <= poles``."""
    if order == "auto":
        return order
    if not (isinstance(order, Sequence) and not isinstance(order, str) and len(order) == 2
            and all(isinstance(v, int) for v in order) and 0 <= order[0] <= order[1]):
        raise ScenarioError("order", order, 'must be "auto" or (zeros, poles), '
                            "0 <= zeros <= poles")
    return int(order[0]), int(order[1])


def _fit(f, H, order, fit_band, tolerance, dt) -> RationalFit:
    """The rational fit of ``order``; ``"auto"``: the lowest acceptable one within tolerance.

    Without one, the pure delay and gain: a non-linear specimen or an
    undamped mode gives no good low-order fit, and a best-of-the-rest fit
    would be a spurious lightly damped pole.

    Acceptable: proper, every pole in the left half plane; poles and zeros beyond
    the Nyquist frequency (not identified by the sampled record) are pruned
    (:meth:`RationalFit.pruned`).
    """
    if order != "auto":
        return fit_rational(f, H, _check_order(order), fit_band)
    simplest = None
    for o in AUTO_ORDERS:
        r = fit_rational(f, H, o, fit_band).pruned(np.pi / dt)
        simplest = simplest or r
        if not r.stable or r.order[0] > r.order[1]:  # unstable, or improper once pruned
            continue
        if fit_error(H, r.response(f), f, fit_band).max <= tolerance:
            return r
    return simplest


def identify_transfer(
    scenario: str,
    overrides: Sequence[str] = (),
    *,
    amplitude_m: float | None = None,
    band_hz: tuple[float, float] = (0.5, 20.0),
    duration_s: float = 10.0,
    order: str | tuple[int, int] = "auto",
    fit_band_hz: tuple[float, float] = (0.5, 10.0),
    tolerance: float = 0.03,
    settle_s: float = 1.0,
) -> TransferFit:
    """Identify a scenario's transfer system from its own plant by a chirp per actuator.

    Parameters
    ----------
    scenario : str
        Scenario name or path (``plant = "mujoco"`` or ``"ideal"``).
    overrides : sequence of str
        ``"key=value"`` overrides (as ``--set``).
    amplitude_m : float, optional
        Sweep amplitude (m); default the scenario's sine-sweep
        ``excitation.amplitude_mm``, else 2 mm.
    band_hz : tuple of float
        Swept band (Hz), measured at every DFT bin (resolution
        ``1 / (duration_s + settle_s)``).
    duration_s : float
        Sweep length (s) per interface actuator (plus ``settle_s``).
    order : "auto" or tuple of int
        ``(zeros, poles)`` of the rational part, or ``"auto"``: the first of
        :data:`AUTO_ORDERS` that, with its roots beyond the Nyquist frequency
        pruned, is stable with a max relative error within ``tolerance`` over
        ``fit_band_hz``; if none is, the pure delay and gain (order (0, 0)).
    fit_band_hz : tuple of float
        Band of the fit and of its error (Hz); inside ``band_hz``.
    tolerance : float
        Max relative complex error accepted by ``order="auto"`` (0.03 = 3 %).
    settle_s : float
        Quiet tail after the sweep (s).  The Fourier ratio is exact only if
        the plant is at rest at the end of the record: a lightly damped
        specimen mode rings for ``~1 / (zeta w_n)``, which leaks into the
        force response above all (the 10-DOF tests' 151 kg mass: 1.7 s).

    Returns
    -------
    TransferFit

    Raises
    ------
    ScenarioError
        A bad key or argument, a ``none`` plant, or a sweep that trips the
        plant's interlocks (key ``amplitude_m``).
    """
    wall0 = time.perf_counter()
    sc = load_scenario(scenario, list(overrides))
    plant, actuators = _build_plant(sc)
    dt = float(sc.require("sub_step_ms")) * 1e-3
    band = _check_band("band_hz", band_hz, dt)
    fit_band = _check_band("fit_band_hz", fit_band_hz, dt)
    if not (band[0] <= fit_band[0] and fit_band[1] <= band[1]):
        raise ScenarioError("fit_band_hz", fit_band_hz, f"must lie inside band_hz {band}")
    if not (isinstance(duration_s, int | float) and math.isfinite(duration_s)
            and duration_s * band[0] >= 2.0):
        raise ScenarioError("duration_s", duration_s, "need at least 2 cycles of the lowest "
                            f"frequency ({2.0 / band[0]:g} s)")
    _check_order(order)
    if not (isinstance(tolerance, int | float) and tolerance > 0):
        raise ScenarioError("tolerance", tolerance, "must be > 0")
    amp = _amplitude(sc, amplitude_m)
    if not (isinstance(settle_s, int | float) and 0 <= settle_s < 600):
        raise ScenarioError("settle_s", settle_s, "must be in [0, 600) s")
    u = sweep_command(amp, band, float(duration_s), dt, float(settle_s))
    f, disp_frf, force_frf = _measure(plant, u, actuators, dt, band)
    sel = (f >= fit_band[0]) & (f <= fit_band[1])
    coupling = np.max(np.abs(disp_frf[:, :, sel]), axis=2)
    channels = []
    for j, name in enumerate(actuators):
        H = disp_frf[j, j]
        r = _fit(f, H, order, fit_band, tolerance, dt)
        fitted = r.response(f)
        channels.append(ChannelFit(name, r, f, H, fitted, fit_error(H, fitted, f, fit_band),
                                   fit_error(H, fitted, f, band), force_frf[j, j]))
    return TransferFit(str(scenario), tuple(actuators), tuple(channels), f, disp_frf,
                       force_frf, coupling, amp, band, float(duration_s), dt,
                       time.perf_counter() - wall0)
