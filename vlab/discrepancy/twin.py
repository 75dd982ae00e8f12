"""The digital twin of the discrepancy workflow and the replay of a lab record.

The twin is the nominal MuJoCo rig of the scenario
(:func:`vlab.rigs.configs.discrepancy_rig`, docs/discrepancy.md) plus the effects the
workflow has added.  Physical effects become keywords of the rig
configuration (bearing Coulomb friction as MuJoCo ``frictionloss`` -- the
term section 3.2.5 found the bearings needed --, the gapped stop of
section 5.3.3, spring hardening, backlash, a Jenkins hysteresis element,
mass, stiffness and bearing-damping changes); sensor effects (delay, gain,
offset) act on the simulated channel after the replay.

The replay prescribes the measured actuator 1 displacement (smoothed,
with its derivatives) to the twin's actuator and samples the compared
channels at the logging rate.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vlab.core.clocks import steps_per_period
from vlab.core.errors import ScenarioError
from vlab.discrepancy.data import INPUT, OUTPUTS, Measured, smooth_input
from vlab.rigs.carriage import CarriageRig
from vlab.rigs.configs import DISCREPANCY_RIG, discrepancy_rig

__all__ = [
    "CARRIAGES",
    "Effect",
    "PHYSICAL_EFFECTS",
    "READOUTS",
    "RIG_KEYS",
    "SENSOR_EFFECTS",
    "SPRINGS",
    "Twin",
    "replay",
    "sensor_corrected",
]

CARRIAGES = ("carriage1", "carriage2", "carriage3")
#: The lab-record spring names, counted from actuator 1 (rig readouts spring1..spring4).
SPRINGS = ("spring0", "spring1", "spring2", "spring3")
SENSOR_EFFECTS = ("sensor_delay", "sensor_gain", "sensor_offset")
#: Physical vocabulary of the carriage twin -> (first part, a small example's parameters).
PHYSICAL_EFFECTS = {
    "coulomb_friction": ("carriage1", {"fc_N": 20.0}),
    "viscous_damping": ("carriage1", {"dc_N_s_m": 200.0}),
    "mass_change": ("carriage1", {"dm_kg": 5.0}),
    "gap": ("carriage1", {"gap_m": 1e-3, "k_N_m": 2e5, "side": 1.0}),
    "stiffness_change": ("spring1", {"dk_N_m": 5e3}),
    "hardening_spring": ("spring1", {"k3_N_m3": 3e9}),
    "backlash": ("spring1", {"backlash_m": 4e-4}),
    "hysteresis": ("spring1", {"k_N_m": 2e4, "fy_N": 8.0}),
}
#: Sensor effect -> its parameter and a small example value.
SENSOR_PARAMETERS = {"sensor_delay": ("delay_s", 2e-3), "sensor_gain": ("gain", 1.05),
                     "sensor_offset": ("offset", 1e-4)}
#: CSV channel -> rig readout.
READOUTS = {
    "act1_force": "act1.force_N",
    "c1_disp": "carriage1.disp_m", "c2_disp": "carriage2.disp_m", "c3_disp": "carriage3.disp_m",
    "c1_acc": "carriage1.acc_m_s2", "c2_acc": "carriage2.acc_m_s2",
    "c3_acc": "carriage3.acc_m_s2",
}
#: The rig keywords a scenario may set (``rig.<keyword>``), nominal values.
RIG_KEYS = ("masses_kg", "springs_N_m", "spring_damping_N_s_m", "bearing_damping_N_s_m",
            "coulomb_N", "hardening_N_m3", "backlash_m", "hysteresis_k_N_m",
            "hysteresis_fy_N", "gap_m", "gap_k_N_m", "gap_side")


@dataclass(frozen=True)
class Effect:
    """One effect added to the twin.

    Attributes
    ----------
    effect : str
        Vocabulary name (``coulomb_friction``, ``gap``, ...).
    where : str
        Component: ``carriage1..3``, ``spring0..3`` or a channel name.
    parameters : dict
        Parameter name (with unit) -> value.
    """

    effect: str
    where: str
    parameters: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """JSON form ``{"effect", "where", "parameters"}``."""
        return {"effect": self.effect, "where": self.where,
                "parameters": {k: float(v) for k, v in self.parameters.items()}}


def _vector(value, n: int) -> list[float]:
    if isinstance(value, (int, float)):
        return [float(value)] * n
    return [float(v) for v in value]


@dataclass(frozen=True)
class Twin:
    """Nominal rig keywords plus added effects (immutable; satisfies
    :class:`vlab.core.protocols.Twin`).

    Parameters
    ----------
    base : dict
        ``discrepancy_rig`` keywords of the nominal twin (from the scenario's
        ``rig.*`` keys); missing ones take :data:`DISCREPANCY_RIG` values.
    effects : sequence of Effect
        Effects added by the workflow, in order (stored as a tuple).
    """

    base: dict = field(default_factory=dict)
    effects: tuple = ()
    #: compared channels (every logged channel but the replayed ``act1_disp``)
    compared = tuple(OUTPUTS)

    def __post_init__(self) -> None:
        object.__setattr__(self, "effects", tuple(self.effects))

    @classmethod
    def from_scenario(cls, sc) -> Twin:
        """The nominal twin of a scenario's ``rig.*`` keys and its
        ``discrepancy.sensor.<channel>.*`` corrections.

        Raises
        ------
        ScenarioError
            Naming ``rig.config`` (not ``discrepancy_rig``) or the bad ``rig.<key>``.
        """
        config = sc.get("rig.config", "discrepancy_rig")
        if config != "discrepancy_rig":
            raise ScenarioError("rig.config", config, "the carriage twin needs discrepancy_rig "
                                "(other rigs: set discrepancy.twin)")
        base = {k: sc.get(f"rig.{k}") for k in RIG_KEYS if sc.get(f"rig.{k}") is not None}
        discrepancy_rig(**base)  # validates, naming rig.<key>
        effects = []
        for key, val in sc.values.items():
            if key.startswith("discrepancy.sensor."):
                _, _, ch, p = key.split(".")
                name = {"delay_s": "sensor_delay", "gain": "sensor_gain", "offset": "sensor_offset"}
                effects.append(Effect(name[p], ch, {p: float(val)}))
        return cls(base, effects)

    def with_effect(self, eff: Effect) -> Twin:
        """A copy of this twin with ``eff`` added (this one unchanged)."""
        return Twin(dict(self.base), [*self.effects, eff])

    def vocabulary(self) -> tuple[str, ...]:
        """The effect names this twin can add (physical ones, then the sensor ones)."""
        return (*PHYSICAL_EFFECTS, *SENSOR_EFFECTS)

    def example_effect(self, name: str) -> Effect:
        """A small effect ``name`` at its first part (for contract checks)."""
        if name in SENSOR_PARAMETERS:
            key, value = SENSOR_PARAMETERS[name]
            return Effect(name, "c1_disp", {key: value})
        where, params = PHYSICAL_EFFECTS[name]
        return Effect(name, where, dict(params))

    def replay(self, measured: Measured, *, timestep_s: float = 1e-4, start: int = 0,
               stop: int | None = None, channels=tuple(OUTPUTS)) -> dict:
        """The twin's channels under the record's actuator displacement (:func:`replay`)."""
        return replay(self, measured, start, stop, timestep_s=timestep_s, channels=channels)

    def nominal(self, key: str) -> list[float]:
        """Nominal per-part values of a rig keyword (3 per carriage or 4 per spring)."""
        n = 3 if key in ("masses_kg", "bearing_damping_N_s_m", "coulomb_N") else 4
        defaults = {**DISCREPANCY_RIG, "hardening_N_m3": 0.0, "backlash_m": 0.0,
                    "hysteresis_k_N_m": 0.0, "hysteresis_fy_N": 0.0}
        return _vector(self.base.get(key, defaults[key]), n)

    def rig_kwargs(self) -> dict:
        """``discrepancy_rig`` keywords of the twin with every physical effect applied."""
        kw = {k: self.nominal(k) for k in ("masses_kg", "springs_N_m", "spring_damping_N_s_m",
                                           "bearing_damping_N_s_m", "coulomb_N",
                                           "hardening_N_m3", "backlash_m",
                                           "hysteresis_k_N_m", "hysteresis_fy_N")}
        gap = _vector(self.base.get("gap_m", -1.0) if self.base.get("gap_m") is not None
                      else -1.0, 3)
        gap_k = _vector(self.base.get("gap_k_N_m", 0.0), 3)
        side = _vector(self.base.get("gap_side", 1), 3)
        for e in self.effects:
            p = e.parameters
            if e.effect in SENSOR_EFFECTS:
                continue
            i = (CARRIAGES.index(e.where) if e.where in CARRIAGES
                 else SPRINGS.index(e.where) if e.where in SPRINGS else -1)
            if i < 0:
                raise ScenarioError("effect.where", e.where,
                                    f"not a part of the rig for {e.effect}")
            if e.effect == "coulomb_friction":
                kw["coulomb_N"][i] = kw["coulomb_N"][i] + p["fc_N"]
            elif e.effect == "viscous_damping":
                kw["bearing_damping_N_s_m"][i] += p["dc_N_s_m"]
            elif e.effect == "mass_change":
                kw["masses_kg"][i] += p["dm_kg"]
            elif e.effect == "stiffness_change":
                kw["springs_N_m"][i] += p["dk_N_m"]
            elif e.effect == "hardening_spring":
                kw["hardening_N_m3"][i] += p["k3_N_m3"]
            elif e.effect == "backlash":
                kw["backlash_m"][i] = p["backlash_m"]
            elif e.effect == "hysteresis":
                kw["hysteresis_k_N_m"][i] = p["k_N_m"]
                kw["hysteresis_fy_N"][i] = p["fy_N"]
            elif e.effect == "gap":
                gap[i], gap_k[i], side[i] = p["gap_m"], p["k_N_m"], p.get("side", 1.0)
            else:
                raise ScenarioError("effect", e.effect, "unknown effect")
        for key in ("masses_kg", "springs_N_m"):  # a fit may probe far: keep the rig buildable
            kw[key] = [max(v, 0.1 * v0) for v, v0 in zip(kw[key], self.nominal(key), strict=True)]
        for key in ("coulomb_N", "bearing_damping_N_s_m", "hardening_N_m3"):
            kw[key] = [max(v, 0.0) for v in kw[key]]
        if any(g >= 0 and k > 0 for g, k in zip(gap, gap_k, strict=True)):
            kw.update(gap_m=gap, gap_k_N_m=gap_k, gap_side=side)
        return {k: tuple(v) for k, v in kw.items()}

    def build(self, timestep_s: float) -> CarriageRig:
        """The MuJoCo rig of this twin (no meshes)."""
        return CarriageRig(discrepancy_rig(timestep_s, **self.rig_kwargs()), meshes=False)

    def apply_sensors(self, sim: dict, dt_s: float) -> dict:
        """Sensor effects on simulated channels: ``y = g x(t - tau) + o``."""
        out = dict(sim)
        for e in self.effects:
            if e.effect not in SENSOR_EFFECTS or e.where not in out:
                continue
            y = out[e.where]
            if e.effect == "sensor_gain":
                y = y * e.parameters["gain"]
            elif e.effect == "sensor_offset":
                y = y + e.parameters["offset"]
            else:
                n = np.arange(y.size, dtype=float)
                y = np.interp(n - e.parameters["delay_s"] / dt_s, n, y)
            out[e.where] = y
        return out


def sensor_corrected(meas: Measured, twin: Twin) -> Measured:
    """The record with the twin's sensor effects undone, ``x(t) = (y(t + tau) - o) / g``,
    so that the equation error sees the physical states."""
    sens = [e for e in twin.effects if e.effect.startswith("sensor_") and e.where in meas.channels]
    if not sens:
        return meas
    ch = dict(meas.channels)
    for e in reversed(sens):
        y = ch[e.where]
        if e.effect == "sensor_gain" and e.parameters["gain"] != 0:
            y = y / e.parameters["gain"]
        elif e.effect == "sensor_offset":
            y = y - e.parameters["offset"]
        elif e.effect == "sensor_delay":
            n = np.arange(y.size, dtype=float)
            y = np.interp(n + e.parameters["delay_s"] / meas.dt_s, n, y)
        ch[e.where] = y
    return Measured(meas.t_s, ch, meas.source)


def replay(twin: Twin, meas: Measured, start: int = 0, stop: int | None = None, *,
           timestep_s: float = 1e-4, channels=tuple(OUTPUTS)) -> dict:
    """Replay the measured actuator displacement through the twin.

    Parameters
    ----------
    twin : Twin
    meas : Measured
    start, stop : int
        Sample range.  For ``start > 0`` the carriages start from the
        measured (smoothed) displacement and velocity at ``start``.
    timestep_s : float
        MuJoCo physics step, s; must divide the logging period.
    channels : sequence of str
        Channels to return.

    Returns
    -------
    dict of str -> ndarray
        Simulated channels at the samples ``start..stop-1`` (sensor effects
        applied).
    """
    stop = meas.n if stop is None else stop
    dt = meas.dt_s
    sub = steps_per_period(dt, timestep_s, key="discrepancy.fit_timestep_ms",
                           value=timestep_s * 1e3,
                           reason=f"must divide the logging period {dt * 1e3:g} ms")
    xs, vs, acs = smooth_input(meas.channels[INPUT], dt)
    rig = twin.build(timestep_s)
    if start > 0:  # the physical state: the twin's sensor effects undone
        meas = sensor_corrected(meas, twin)
        for j, c in enumerate(CARRIAGES, start=1):
            xc, vc, _ = smooth_input(meas.channels[f"c{j}_disp"][max(0, start - 40):start + 41],
                                     dt)
            k = min(40, start)
            rig.set_state(c, float(xc[k]), float(vc[k]))
    readers = [(ch, rig._readers[READOUTS[ch]]) for ch in channels]
    n = stop - start
    sim = {ch: np.empty(n) for ch in channels}
    prescribe, step = rig.prescribe, rig.step
    for i in range(n):
        j = start + i
        prescribe("act1", float(xs[j]), float(vs[j]), float(acs[j]))
        for ch, f in readers:
            sim[ch][i] = f()
        step(sub)
    return twin.apply_sensors(sim, dt)
