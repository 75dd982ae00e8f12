"""The actuator twin of the discrepancy workflow (``discrepancy.twin = "actuator"``).

The twin is the scenario's :class:`~vlab.transfer.servo.ServoHydraulicPlant`
(servo-valve, oil column, seal friction, the 8800 PIDL loop and command
chain of chapter 4 of the reference) on its MuJoCo specimen, built by
:func:`vlab.scenarios.mujoco_plant.build_mujoco_plant` from the scenario's
``rig.*``, ``actuator.*`` and ``controller.*`` keys, plus the effects the
workflow adds:

* ``command_delay`` at ``act1`` -- extra latency of the command path (the
  section 4.3 delay of the actuator is larger than the twin's): the logged
  command is replayed ``delay_s`` later;
* ``command_gain`` at ``act1`` -- an amplitude factor of the command path
  (a span error of the controller's command: the actuator executes
  ``gain`` times the logged command; Eq. (4.1)'s amplitude factor when it is
  constant); unlike a ``sensor_gain`` on ``act1_disp`` the piston really moves
  less, so the load-cell force scales too;
* ``coulomb_friction`` at ``act1`` -- extra seal Coulomb friction
  ``fc_N`` (``ActuatorParams.seal_coulomb_N`` and ``seal_static_N`` both
  raised by ``fc_N``, so the Stribeck excess is unchanged);
* ``valve_saturation`` at ``act1`` -- the valve's flow limit: a no-load
  piston velocity ``v_max_m_s`` below the twin's.  Expressed by the
  constructor parameters only (``vlab.transfer`` is not edited): the rated
  flow is divided by ``s = v_nl / v_max`` and the loop gains (``p_gain``,
  ``i_gain_per_s``, ``d_gain_s``, ``dp_gain``) multiplied by ``s``, so the
  small-signal loop (valve flow per error) is exactly the twin's while the
  spool, at its stop ``|x_v| = 1``, passes ``1/s`` of the nominal flow
  (Merritt's valve law ``Q = K_v x_v sqrt(dp)``, section 3.1.1);
* sensor effects ``sensor_delay`` / ``sensor_gain`` / ``sensor_offset`` on
  the logged ``act1_disp`` or ``act1_force`` (``y = g x(t - tau) + o``).

The replay drives the twin with the logged command ``act1_com``
(cubic-spline interpolated to the DSP sub-step, the command for the end of
each sub-step, as :func:`vlab.hybrid.openloop.run_open_loop` does) from
rest, and samples the true piston displacement and load-cell force at the
log times.  The twin's transducers are noise-free (a deterministic twin);
:func:`synthetic_record` runs the same plant with its in-loop transducer
noise and adds white logging noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from vlab.core.clocks import steps_per_period
from vlab.core.errors import ScenarioError, TestAborted
from vlab.discrepancy.data import Measured
from vlab.discrepancy.twin import SENSOR_EFFECTS, SENSOR_PARAMETERS, Effect, Twin

__all__ = [
    "ACT_COMMAND",
    "ACT_MATRIX",
    "ACT_OUTPUTS",
    "NOISE",
    "PHYSICAL",
    "PHYSICAL_KEYS",
    "SENSOR_KEYS",
    "ActuatorTwin",
    "actuator_command",
    "replay_actuator",
    "synthetic_record",
    "write_csv",
]

#: The replayed input: the DSP command to actuator 1 (m).
ACT_COMMAND = "act1_com"
#: Compared channels and their units.
ACT_OUTPUTS: dict[str, str] = {"act1_disp": "m", "act1_force": "N"}
#: Physical effects of the actuator vocabulary -> (part, parameter).
PHYSICAL = {"command_delay": ("act1", "delay_s"), "command_gain": ("act1", "gain"),
            "coulomb_friction": ("act1", "fc_N"), "valve_saturation": ("act1", "v_max_m_s")}
#: Sensor effect -> its parameter (the ``discrepancy.sensor.<channel>.<parameter>`` key).
SENSOR_KEYS = {"sensor_delay": "delay_s", "sensor_gain": "gain", "sensor_offset": "offset"}
#: Scenario keys (``discrepancy.actuator.*``) of the physical effects kept out of
#: the plant keys; ``coulomb_friction`` is written into ``actuator.seal_*``.
PHYSICAL_KEYS = {"command_delay": "discrepancy.actuator.command_delay_s",
                 "command_gain": "discrepancy.actuator.command_gain",
                 "valve_saturation": "discrepancy.actuator.valve_v_max_m_s"}
#: A small example of each physical effect (contract checks).
_EXAMPLES = {"command_delay": 1e-3, "command_gain": 0.97, "coulomb_friction": 50.0,
             "valve_saturation": 0.1}
#: Scenario prefixes that build the plant.
_PLANT_PREFIXES = ("rig.", "actuator.", "controller.", "interlock.")
_GAIN_KEYS = ("p_gain", "i_gain_per_s", "d_gain_s", "dp_gain")


@dataclass(frozen=True)
class ActuatorTwin:
    """Nominal plant keys of a scenario plus added effects (immutable; satisfies
    :class:`vlab.core.protocols.Twin`).

    Parameters
    ----------
    values : dict
        The scenario's plant keys (``rig.*``, ``actuator.*``, ``controller.*``,
        ``interlock.*``, ``sub_step_ms``).
    effects : sequence of Effect
        Stored as a tuple.
    """

    values: dict = field(default_factory=dict)
    effects: tuple = ()
    #: compared channels (the piston LVDT and the load cell)
    compared = tuple(ACT_OUTPUTS)

    def __post_init__(self) -> None:
        object.__setattr__(self, "effects", tuple(self.effects))

    @classmethod
    def from_scenario(cls, sc) -> ActuatorTwin:
        """The nominal twin of a scenario: plant keys, ``discrepancy.sensor.*`` and
        ``discrepancy.actuator.*`` effects (validated, naming the key)."""
        values = {k: v for k, v in sc.values.items() if k.startswith(_PLANT_PREFIXES)}
        values["sub_step_ms"] = float(sc.get("sub_step_ms", 0.2))
        if values.get("rig.config") is None:
            raise ScenarioError("rig.config", None, "the actuator twin needs a rig (e.g. sdof)")
        effects = []
        for key, val in sc.values.items():
            if key.startswith("discrepancy.sensor.") and key.split(".")[2] in ACT_OUTPUTS:
                _, _, ch, p = key.split(".")
                name = {v: k for k, v in SENSOR_KEYS.items()}[p]
                effects.append(Effect(name, ch, {p: float(val)}))
        for eff, key in PHYSICAL_KEYS.items():
            if sc.get(key) is not None:
                val = float(sc.get(key))
                if eff == "valve_saturation" and not val > 0:
                    raise ScenarioError(key, val, "must be > 0 m/s")
                if eff == "command_gain" and not 0.2 < val < 5.0:
                    raise ScenarioError(key, val, "must be in (0.2, 5) (a factor on the command)")
                effects.append(Effect(eff, "act1", {PHYSICAL[eff][1]: val}))
        twin = cls(values, effects)
        twin.plant(timestep_s=1e-4)  # validates the plant keys, naming them
        return twin

    def with_effect(self, eff: Effect) -> ActuatorTwin:
        """A copy with ``eff`` added (this one unchanged)."""
        return ActuatorTwin(dict(self.values), [*self.effects, eff])

    def vocabulary(self) -> tuple[str, ...]:
        """The effect names this twin can add (physical ones, then the sensor ones)."""
        return (*PHYSICAL, *SENSOR_EFFECTS)

    def example_effect(self, name: str) -> Effect:
        """A small effect ``name`` (for contract checks)."""
        if name in SENSOR_PARAMETERS:
            key, value = SENSOR_PARAMETERS[name]
            return Effect(name, "act1_disp", {key: value})
        part, key = PHYSICAL[name]
        return Effect(name, part, {key: _EXAMPLES[name]})

    def replay(self, measured: Measured, *, timestep_s: float = 1e-4, stop: int | None = None,
               sensors: bool = True) -> dict:
        """Replay the logged command from rest (:func:`replay_actuator`).

        Raises
        ------
        TestAborted
            The twin trips an interlock.
        """
        return _replay(self, measured, stop, timestep_s=timestep_s, sensors=sensors)

    def replaced(self, effects: list) -> ActuatorTwin:
        """A copy with ``effects`` instead of this twin's."""
        return ActuatorTwin(dict(self.values), list(effects))

    def _params(self):
        from vlab.scenarios.loader import Scenario
        from vlab.scenarios.mujoco_plant import section_params
        from vlab.transfer.actuator import ActuatorParams
        from vlab.transfer.controller import ControllerParams

        sc = Scenario("twin", dict(self.values), "twin")
        return (section_params(sc, "actuator", ActuatorParams),
                section_params(sc, "controller", ControllerParams))

    @property
    def no_load_velocity_m_s(self) -> float:
        """No-load piston velocity of the nominal valve, m/s."""
        return float(self._params()[0].no_load_velocity_m_s)

    def plant_values(self, *, timestep_s: float, noise: bool = False) -> dict:
        """Scenario keys of the plant with the physical effects applied."""
        ap, cp = self._params()
        v = dict(self.values)
        v["rig.timestep_ms"] = timestep_s * 1e3
        if not noise:
            v["controller.lvdt_noise_m"] = 0.0
            v["controller.load_cell_noise_N"] = 0.0
        for e in self.effects:
            if e.effect == "coulomb_friction":
                fc = max(ap.seal_coulomb_N + e.parameters["fc_N"], 0.0)
                v["actuator.seal_coulomb_N"] = fc
                v["actuator.seal_static_N"] = max(ap.seal_static_N + e.parameters["fc_N"], fc)
            elif e.effect == "valve_saturation":
                s = max(1.0, ap.no_load_velocity_m_s / max(e.parameters["v_max_m_s"], 1e-6))
                v["actuator.valve_rated_flow_m3_s"] = ap.valve_rated_flow_m3_s / s
                for k in _GAIN_KEYS:
                    v[f"controller.{k}"] = float(getattr(cp, k)) * s
        return v

    def plant(self, *, timestep_s: float, noise: bool = False, seed: int = 0):
        """The servo-hydraulic plant of the twin and its DSP sub-step (s)."""
        from vlab.scenarios.loader import Scenario
        from vlab.scenarios.mujoco_plant import build_mujoco_plant

        v = self.plant_values(timestep_s=timestep_s, noise=noise)
        v["seed"] = int(seed)
        sub = float(v.get("sub_step_ms", 0.2)) * 1e-3
        plant, _ = build_mujoco_plant(Scenario("twin", v, "twin"), sub, 1, None)
        return plant, sub

    def command_delay_s(self) -> float:
        """Total ``command_delay`` of the twin, s."""
        return float(sum(e.parameters["delay_s"] for e in self.effects
                         if e.effect == "command_delay"))

    def command_gain(self) -> float:
        """Product of the twin's ``command_gain`` factors (1 without one)."""
        return float(np.prod([e.parameters["gain"] for e in self.effects
                              if e.effect == "command_gain"]))

    def apply_sensors(self, sim: dict, dt_s: float) -> dict:
        """Sensor effects on simulated channels (``y = g x(t - tau) + o``)."""
        return Twin({}, [e for e in self.effects if e.effect in SENSOR_EFFECTS]).apply_sensors(
            sim, dt_s)


def _drive(plant, sub_s: float, n_sub: int, cmd: np.ndarray, every: int) -> dict:
    """Run ``n_sub`` sub-steps holding ``cmd[i]``; sample every ``every``-th (with rest first)."""
    n_log = n_sub // every + 1
    out = {"act1_disp": np.zeros(n_log), "act1_force": np.zeros(n_log)}
    plant.reset(np.zeros(1))
    c = np.zeros(1)
    st = plant.channel_state
    s0 = st("act1")
    out["act1_disp"][0], out["act1_force"][0] = s0["disp_m"], s0["load_cell_N"]
    for i in range(n_sub):
        c[0] = cmd[i]
        plant.command(c)
        plant.advance()
        if (i + 1) % every == 0:
            s = st("act1")
            j = (i + 1) // every
            out["act1_disp"][j], out["act1_force"][j] = s["disp_m"], s["load_cell_N"]
    return out


def replay_actuator(twin: ActuatorTwin, meas: Measured, stop: int | None = None, *,
                    timestep_s: float = 1e-4, sensors: bool = True) -> dict | None:
    """Replay the logged command through the twin from rest.

    Parameters
    ----------
    twin : ActuatorTwin
    meas : Measured
        Record starting at rest (its first sample is the initial state).
    stop : int, optional
        Replay samples ``0..stop-1`` (default all).
    timestep_s : float
        MuJoCo physics step, s (divides the 0.2 ms controller period).
    sensors : bool
        Apply the twin's sensor effects.

    Returns
    -------
    dict
        ``act1_disp`` (m) and ``act1_force`` (N) at the log samples; ``None``
        when the twin trips an interlock (a fit probing too far).
    """
    try:
        return _replay(twin, meas, stop, timestep_s=timestep_s, sensors=sensors)
    except TestAborted:
        return None


def _replay(twin: ActuatorTwin, meas: Measured, stop: int | None, *, timestep_s: float,
            sensors: bool) -> dict:
    """:func:`replay_actuator`, raising :class:`TestAborted` on an interlock trip."""
    stop = meas.n if stop is None else stop
    plant, sub = twin.plant(timestep_s=timestep_s)
    every = steps_per_period(meas.dt_s, sub, key="sub_step_ms", value=sub * 1e3,
                             reason=f"must divide the logging period {meas.dt_s * 1e3:g} ms")
    t0 = float(meas.t_s[0])
    n_sub = (stop - 1) * every
    t_sub = t0 + (np.arange(n_sub) + 1) * sub - twin.command_delay_s()
    spline = CubicSpline(meas.t_s, meas.channels[ACT_COMMAND])
    t_end = float(meas.t_s[stop - 1])
    cmd = twin.command_gain() * np.where(t_sub < t0, meas.channels[ACT_COMMAND][0],
                                         spline(np.clip(t_sub, t0, t_end)))
    sim = _drive(plant, sub, n_sub, cmd, every)
    return twin.apply_sensors(sim, meas.dt_s) if sensors else sim


def actuator_command(t_s: np.ndarray, *, amplitude_m: float = 0.002, f_start_hz: float = 0.5,
                     f_end_hz: float = 10.0, duration_s: float | None = None) -> np.ndarray:
    """Linear sine sweep command ``A w(t) sin(2 pi (f0 t + (f1 - f0) t^2 / 2T))``, m.

    ``w`` is a 0.5 s raised-cosine ramp-in, so the test starts at rest.
    """
    dur = float(t_s[-1]) if duration_s is None else duration_s
    env = np.where(t_s < 0.5, 0.5 - 0.5 * np.cos(np.pi * np.minimum(t_s, 0.5) / 0.5), 1.0)
    phase = 2 * np.pi * (f_start_hz * t_s + (f_end_hz - f_start_hz) * t_s ** 2 / (2 * dur))
    return amplitude_m * env * np.sin(phase)


#: Logging noise RMS of the synthetic records (a few um, about 2 N; docs/discrepancy.md).
NOISE = {"act1_disp": 3e-6, "act1_force": 2.0}


def synthetic_record(twin: ActuatorTwin, duration_s: float = 6.0, *, seed: int = 0,
                     dt_s: float = 1e-3, timestep_s: float = 1e-4, amplitude_m: float = 0.002,
                     f_start_hz: float = 0.5, f_end_hz: float = 10.0) -> Measured:
    """A lab record from the twin with hidden effects (``twin.effects``).

    The plant runs with its in-loop transducer noise (seeded), the command
    a sine sweep (:func:`actuator_command`) evaluated at every DSP sub-step;
    the true displacement and load-cell force are logged every ``dt_s``,
    the hidden sensor effects applied, then white noise of :data:`NOISE`.
    """
    plant, sub = twin.plant(timestep_s=timestep_s, noise=True, seed=seed)
    every = steps_per_period(dt_s, sub, key="dt_s", value=dt_s,
                             reason=f"must be a whole number of {sub * 1e3:g} ms sub-steps")
    n_log = int(round(duration_s / dt_s)) + 1
    n_sub = (n_log - 1) * every
    t_sub = (np.arange(n_sub) + 1) * sub
    cmd = actuator_command(t_sub, amplitude_m=amplitude_m, f_start_hz=f_start_hz,
                           f_end_hz=f_end_hz, duration_s=duration_s)
    shift = twin.command_delay_s()
    if shift:
        cmd = np.interp(t_sub - shift, t_sub, cmd, left=0.0)
    cmd = twin.command_gain() * cmd  # the executed command; the log keeps the sent one
    sim = twin.apply_sensors(_drive(plant, sub, n_sub, cmd, every), dt_s)
    t = np.arange(n_log) * dt_s
    rng = np.random.default_rng(seed + 7919)
    chans = {ACT_COMMAND: actuator_command(t, amplitude_m=amplitude_m, f_start_hz=f_start_hz,
                                           f_end_hz=f_end_hz, duration_s=duration_s)}
    for ch, sigma in NOISE.items():
        chans[ch] = sim[ch] + rng.normal(0.0, sigma, n_log)
    return Measured(t_s=t, channels=chans, source=f"synthetic actuator {twin.effects}")


def write_csv(meas: Measured, path) -> Path:
    """Write an actuator record as ``t, act1_com, act1_disp, act1_force`` (SI)."""
    path = Path(path)
    names = [ACT_COMMAND, *ACT_OUTPUTS]
    data = np.column_stack([meas.t_s] + [meas.channels[c] for c in names])
    header = ("# synthetic actuator record from the MuJoCo servo-hydraulic plant; SI (s, m, N)\n"
              "t," + ",".join(names))
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.9e")
    return path


def _e(effect: str, where: str, **parameters) -> Effect:
    return Effect(effect, where, parameters)


#: Synthetic test matrix of the actuator workflow: name -> (hidden effects, noise
#: seed).  The workflow must name exactly the hidden effects (``[]``: nothing).
ACT_MATRIX = {
    "none": ([], 6),
    "none_s11": ([], 11),
    "command_delay_2ms": ([_e("command_delay", "act1", delay_s=0.002)], 3),
    "command_delay_1ms": ([_e("command_delay", "act1", delay_s=0.001)], 4),
    "command_gain_0p95": ([_e("command_gain", "act1", gain=0.95)], 5),
    "command_gain_1p04": ([_e("command_gain", "act1", gain=1.04)], 7),
    "sensor_delay_disp_3ms": ([_e("sensor_delay", "act1_disp", delay_s=0.003)], 3),
    "sensor_gain_disp": ([_e("sensor_gain", "act1_disp", gain=1.05)], 3),
    "sensor_gain_force": ([_e("sensor_gain", "act1_force", gain=0.95)], 5),
    "sensor_offset_disp": ([_e("sensor_offset", "act1_disp", offset=5e-5)], 3),
    "friction_150N": ([_e("coulomb_friction", "act1", fc_N=150.0)], 3),
    "friction_60N": ([_e("coulomb_friction", "act1", fc_N=60.0)], 8),
    "saturation_0p07": ([_e("valve_saturation", "act1", v_max_m_s=0.07)], 3),
    "saturation_0p09": ([_e("valve_saturation", "act1", v_max_m_s=0.09)], 9),
    "friction_and_force_gain": ([_e("coulomb_friction", "act1", fc_N=150.0),
                                 _e("sensor_gain", "act1_force", gain=0.95)], 2),
    "saturation_and_delay": ([_e("valve_saturation", "act1", v_max_m_s=0.08),
                              _e("command_delay", "act1", delay_s=0.0015)], 2),
}
