"""A scenario's hybrid loop, linearised: the executive on a linear plant.

:func:`linear_loop` builds the scenario exactly as a run does
(:func:`vlab.scenarios.build.build_experiment`: integrator, predictor,
estimator, sub-step generator, task-cost latency, interlocks), then swaps
the plant for a :class:`~vlab.transfer.linear.LinearPlant`:

* physical substructure -- the ideal plant's numerical model
  (:func:`vlab.transfer.linear.physical_model`) or the MuJoCo rig
  linearised about rest (:func:`vlab.rigs.linearise.specimen_linear_model`:
  springs, masses, viscous damping; no dry friction, no contacts);
* transfer system -- ``"delay"``: a pure delay with an amplitude factor
  (section 2.3.1 of the reference; for an ideal plant 0 s and 1), or
  ``"identified"``: the low-order model fitted to vlab's own actuator
  (:mod:`vlab.margins.identify`), or any discrete ``LinearModel`` given.

The numerical model is taken linear (``numerical.nonlinear = false`` where
the model has that key): the margins are those of the initial stiffness.
:meth:`LinearLoop.closed` is the main-step map of
:func:`vlab.hybrid.linearise.main_step_map`; its spectral radius decides
stability (``rho <= 1``).
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from vlab.core.errors import ScenarioError
from vlab.core.protocols import LinearModel
from vlab.hybrid.linearise import main_step_map
from vlab.scenarios import load_scenario
from vlab.scenarios.build import Experiment, build_experiment
from vlab.transfer.linear import LinearPlant, delay_line, physical_model

__all__ = ["LinearLoop", "Mode", "linear_loop"]


@dataclass(frozen=True)
class Mode:
    """The dominant (largest-modulus) eigenvalue of the main-step map.

    Attributes
    ----------
    rho : float
        Spectral radius ``|lambda|``: > 1 unstable.
    frequency_hz : float
        ``|arg lambda| / (2 pi T)``: the mode's frequency, aliased into
        ``[0, 1 / (2T)]`` (the main-step Nyquist band).
    growth_per_s : float
        ``ln|lambda| / T`` (1/s): > 0 grows.
    """

    rho: float
    frequency_hz: float
    growth_per_s: float


def _numerical_overrides(scenario: str, overrides: Sequence[str]) -> list[str]:
    """The overrides with the numerical model made linear where it has the switch."""
    sc = load_scenario(scenario, list(overrides))
    if "numerical.nonlinear" in sc.values and sc.values["numerical.nonlinear"]:
        return [*overrides, "numerical.nonlinear=false"]
    return list(overrides)


def _physical(exp: Experiment) -> LinearModel:
    """The physical substructure of the scenario's plant, linear."""
    plant = exp.executive.plant
    if exp.plant_name == "ideal":
        return physical_model(plant.phys)
    if exp.plant_name == "mujoco":
        from vlab.rigs.linearise import specimen_linear_model

        held = plant.actuator_names[len(plant.interface):]  # the drives hold their rods
        return specimen_linear_model(plant.rig, plant.interface, force_scale=plant.force_scale,
                                     held=held)
    raise ScenarioError("plant", exp.plant_name, "no physical substructure to linearise")


@dataclass
class LinearLoop:
    """The linearised loop of one scenario.

    Attributes
    ----------
    scenario : str
        Scenario name or path.
    overrides : tuple of str
        ``--set`` overrides it was built with (including the linearising ones).
    experiment : Experiment
        The built scenario, its executive on the linear plant.
    transfer : LinearModel
        The transfer system used (discrete, at the sub-step).
    physical : LinearModel
        The physical substructure used (continuous).
    notes : dict
        What the linear model leaves out (for reports).
    """

    scenario: str
    overrides: tuple[str, ...]
    experiment: Experiment
    transfer: LinearModel
    physical: LinearModel
    notes: dict = field(default_factory=dict)

    @property
    def main_step_s(self) -> float:
        """Main step T (s)."""
        return self.experiment.clocks.main_step_s

    @cached_property
    def closed(self) -> LinearModel:
        """The closed loop's main-step map ``x[n+1] = A x[n]``."""
        return main_step_map(self.experiment.executive)[0]

    @cached_property
    def open(self) -> LinearModel:
        """The loop broken at the force into the integrator (see :func:`main_step_map`)."""
        return main_step_map(self.experiment.executive, open_loop=True)[0]

    def mode(self) -> Mode:
        """The dominant mode of :attr:`closed`."""
        lam = np.linalg.eigvals(self.closed.A)
        top = complex(lam[int(np.argmax(np.abs(lam)))])
        T = self.main_step_s
        r = abs(top)
        return Mode(rho=float(r), frequency_hz=abs(cmath.phase(top)) / (2 * math.pi * T),
                    growth_per_s=math.log(r) / T if r > 0 else -math.inf)


#: Small-signal identification (m, Hz): amplitude and band of the retry when the sweep at
#: the test's own amplitude trips the rig's interlocks
SMALL_SIGNAL_M, SMALL_SIGNAL_BAND_HZ = 1.0e-4, (0.5, 12.0)


def _identify(scenario: str, overrides: list[str], notes: dict):
    """The identified transfer system; at small signal if the test's amplitude trips the rig.

    A lab identifies its actuators at small amplitude when the test's own
    amplitude is unsafe.  Test C of section 5.3.4 needs it: held against the
    1.02 kN/mm coupling, the second actuator's loop and the carriage form a
    lightly damped in-phase mode near 25 Hz that a 3 mm sweep to 20 Hz
    drives into the force interlock.  The small-signal fit sees less seal
    and bearing friction than the test (its delay is shorter), which the
    notes record.
    """
    from vlab.margins.identify import identify_transfer

    try:
        return identify_transfer(scenario, overrides)
    except ScenarioError as exc:  # the sweep tripped an interlock of the rig
        first = str(exc)
    try:
        fit = identify_transfer(scenario, overrides, amplitude_m=SMALL_SIGNAL_M,
                                band_hz=SMALL_SIGNAL_BAND_HZ)
    except ScenarioError as exc:
        raise NotImplementedError(f"the transfer system could not be identified ({first}; "
                                  f"at small signal: {exc}); give delay_s and amplitude") from exc
    notes["small_signal"] = {"amplitude_m": SMALL_SIGNAL_M, "band_hz": list(SMALL_SIGNAL_BAND_HZ),
                             "why": first}
    return fit


def _benchmark_loop(scenario: str, overrides: list[str], exp: Experiment) -> LinearLoop:
    """The RTHS benchmark's loop: its published plant is linear, so it is used as it is.

    The plant (Silva et al. 2020) runs without its converters, noise and force
    limit (:class:`~vlab.transfer.benchmark.BenchmarkPlant` ``linear=True``); the
    transfer system reported is its command -> measured displacement, discrete at
    the sub-step, the physical part the specimen's spring and dashpot.
    """
    from scipy.signal import cont2discrete

    from vlab.transfer.benchmark import BenchmarkPlant, continuous_state_space

    t = exp.clocks.sub_step_s
    params = exp.executive.plant.params
    exp.executive.plant = BenchmarkPlant(params, t, linear=True)
    A, B, C, D = continuous_state_space(params)
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C[:1], D[:1]), t, method="zoh")
    tr = LinearModel(Ad, Bd, Cd, Dd, t, ("act1_com_m",), ("act1_disp_m",))
    phys = LinearModel(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)),
                       -np.array([[params.k_e_N_m, params.c_e_N_s_m]]),
                       inputs=("u_m", "u_dot_m_s"), outputs=("force_N",))
    notes = {"left_out": ["the D/A and A/D converters (3.8 um steps)", "sensor noise",
                          "the 8900 N actuator force limit"]}
    return LinearLoop(scenario, tuple(overrides), exp, tr, phys, notes)


def linear_loop(scenario: str, overrides: Sequence[str] = (), *,
                transfer: str | LinearModel = "delay", delay_s: float | None = None,
                amplitude: float | None = None) -> LinearLoop:
    """Build the linearised loop of ``scenario`` with ``--set`` ``overrides``.

    Parameters
    ----------
    scenario : str
        Scenario name or path (a hybrid test, ``plant`` ideal or mujoco).
    overrides : sequence of str
        ``key=value`` overrides.
    transfer : {"delay", "identified"} or LinearModel
        Transfer-system model (see the module docstring); a ``LinearModel``
        is used as given (discrete at the sub-step, command -> actual).
    delay_s, amplitude : float, optional
        The pure delay (s) and amplitude factor of ``"delay"``.  Default:
        0 s and 1 for an ideal plant; for a MuJoCo plant the delay and
        amplitude identified from the plant (:mod:`vlab.margins.identify`).

    Raises
    ------
    ScenarioError
        Not a hybrid test, or ``plant = "none"``.
    NotImplementedError
        A part with no linear form (MCSmd outer loop).
    """
    ov = _numerical_overrides(scenario, overrides)
    exp = build_experiment(load_scenario(scenario, ov))
    if exp.scenario.get("experiment") != "hybrid":
        raise ScenarioError("experiment", exp.scenario.get("experiment"),
                            "stability margins need a hybrid test")
    if exp.plant_name == "benchmark":
        return _benchmark_loop(scenario, ov, exp)
    phys = _physical(exp)
    t, n = exp.clocks.sub_step_s, exp.executive.model.n_interface
    notes: dict = {}
    if isinstance(transfer, LinearModel):
        tr = transfer
    elif transfer == "identified" or (transfer == "delay" and exp.plant_name == "mujoco"
                                      and (delay_s is None or amplitude is None)):

        fit = _identify(scenario, ov, notes)
        pairs = np.array([c.delay_amplitude() for c in fit.channels])  # option (a), per channel
        notes["identified"] = {**fit.to_dict(), "delay_s": pairs[:, 0].tolist(),
                               "amplitude": pairs[:, 1].tolist()}
        if transfer == "identified":
            tr = fit.to_linear_model(t)
        else:
            tr = delay_line(pairs[:, 0] if delay_s is None else delay_s,
                            pairs[:, 1] if amplitude is None else amplitude, t, n)
    elif transfer == "delay":
        tr = delay_line(0.0 if delay_s is None else delay_s,
                        1.0 if amplitude is None else amplitude, t, n)
    else:
        raise ScenarioError("margins.transfer", transfer, "choose delay or identified")
    if exp.plant_name == "mujoco":
        notes["left_out"] = ["dry friction (bearings, seals)", "contacts and gaps",
                             "non-linear springs and hydraulics (linearised at rest)"]
    exp.executive.plant = LinearPlant(tr, phys, t)
    return LinearLoop(scenario, tuple(ov), exp, tr, phys, notes)
