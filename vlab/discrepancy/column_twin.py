"""The column-rig twin of the discrepancy workflow: vocabulary, effects, replay.

The twin is the MuJoCo column rig of chapter 7 (:class:`vlab.rigs.column.ColumnRig`,
section 7.2-7.4 of the reference thesis) built from the scenario's ``rig.*``
keys, plus the effects the workflow has added.  Every physical effect is a
field of :class:`~vlab.rigs.column.ColumnRigConfig`; sensor effects act on
the simulated load-cell channel after the replay.

Vocabulary (effect, where, parameters; the fitted one first):

* ``stiffness_change`` at ``storey1``/``storey2`` -- the column's flexural
  rigidity EI in that storey times ``factor`` (``ei_factor``); also reported
  as ``dk_N_m``, the change of the linear storey stiffness (702 / 693 N/mm
  nominal, section 7.4);
* ``connection_flexibility`` at ``storey1``/``storey2`` -- an extra
  rotational spring ``kc_Nm_rad`` in series with both end (moment-connection)
  hinges of that storey (``connection_stiffness_Nm_rad``); also ``dk_N_m``.
  In the linear range it is the same pattern as ``stiffness_change`` (both
  only lower the storey stiffness); only past first yield do they differ
  (the connection softens the end hinges only, the EI the whole storey);
* ``yield`` at ``storey1``/``storey2`` -- the yield stress ``fy_MPa`` of that
  storey's Iwan hinges (``storey_fy_Pa``; first yield at ``fy Wel``, about
  5.0 kN.m / 8 kN at 340 MPa, section 7.4);
* ``coulomb_friction`` at ``beam2`` -- the rolling-bearing friction under the
  second-floor beam, ``fc_N`` (``bearing_friction_N``, 2 N nominal);
* ``sensor_gain`` / ``sensor_offset`` / ``sensor_delay`` at ``act1_force`` /
  ``act2_force`` -- ``y = g y^(t - tau) + o`` on the load cell.

The replay prescribes the two measured floor-beam displacements (zero-phase
low-passed, interpolated cubically to every physics step, velocity fed
forward to the beam servos) and samples both load cells at the log rate.
Prescribed displacements make the column quasi-static, so the forces are
the stiffness / yield map of the specimen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from scipy.signal import butter, sosfiltfilt

from vlab.core.clocks import steps_per_period
from vlab.core.errors import ScenarioError
from vlab.discrepancy.data import Measured
from vlab.discrepancy.twin import SENSOR_EFFECTS, SENSOR_PARAMETERS, Effect
from vlab.discrepancy.twin import Twin as _SensorTwin
from vlab.rigs.column import ColumnRig, ColumnRigConfig

__all__ = ["INPUTS", "COMPARED", "PHYSICAL", "RIG_KEYS", "ColumnTwin", "replay"]

#: The prescribed beam displacements (m) and the compared load cells (N).
INPUTS = ("act1_disp", "act2_disp")
COMPARED = ("act1_force", "act2_force")
#: Physical vocabulary: effect -> (parts, fitted parameter, bounds).
PHYSICAL = {
    "stiffness_change": (("storey1", "storey2"), "factor", (0.3, 2.0)),
    "connection_flexibility": (("storey1", "storey2"), "kc_Nm_rad", (2e5, 1e9)),
    "yield": (("storey1", "storey2"), "fy_MPa", (80.0, 800.0)),
    "coulomb_friction": (("beam2",), "fc_N", (0.0, 2000.0)),
}
#: Scenario keys ``rig.<key>`` of the column twin -> ColumnRigConfig field.
RIG_KEYS = {
    "storey_stiffness_N_m": "storey_stiffness_N_m", "ei_factor": "ei_factor",
    "connection_stiffness_Nm_rad": "connection_stiffness_Nm_rad",
    "storey_fy_MPa": "storey_fy_Pa", "fy_MPa": "fy_Pa",
    "bearing_friction_N": "bearing_friction_N", "beam_mass_kg": "beam_mass_kg",
    "hinge_damping_s": "hinge_damping_s",
}
_MPA = {"storey_fy_MPa", "fy_MPa"}


@dataclass(frozen=True)
class ColumnTwin:
    """The nominal column rig of a scenario plus the effects added (immutable;
    satisfies :class:`vlab.core.protocols.Twin`).

    Attributes
    ----------
    base : dict
        :class:`ColumnRigConfig` keyword arguments of the nominal twin (SI).
    effects : sequence of Effect
        Stored as a tuple.
    """

    base: dict = field(default_factory=dict)
    effects: tuple = ()
    #: compared channels (the two load cells)
    compared = COMPARED

    def __post_init__(self) -> None:
        object.__setattr__(self, "effects", tuple(self.effects))

    @classmethod
    def from_scenario(cls, sc) -> ColumnTwin:
        """Nominal twin from ``rig.*`` keys (validated, naming ``rig.<key>``) and the
        ``discrepancy.sensor.<channel>.*`` corrections."""
        base = {}
        for key, fld in RIG_KEYS.items():
            v = sc.get(f"rig.{key}")
            if v is None:
                continue
            if isinstance(v, list):
                v = tuple(float(x) * (1e6 if key in _MPA else 1.0) for x in v)
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                v = float(v) * (1e6 if key in _MPA else 1.0)
            base[fld] = v
        try:
            ColumnRigConfig(**base)
        except ScenarioError as exc:
            inv = {f: k for k, f in RIG_KEYS.items()}
            name = inv.get(exc.key.split(".", 1)[-1], exc.key.split(".", 1)[-1])
            value = sc.get(f"rig.{name}", exc.value)
            raise ScenarioError(f"rig.{name}", value, exc.reason) from None
        except TypeError as exc:
            raise ScenarioError("rig", None, f"bad column-rig value ({exc})") from None
        effects = []
        units = {"delay_s": "sensor_delay", "gain": "sensor_gain", "offset": "sensor_offset"}
        for key, val in sc.values.items():
            if key.startswith("discrepancy.sensor."):
                _, _, ch, p = key.split(".")
                if ch not in COMPARED:
                    raise ScenarioError(key, val, f"the column twin compares {list(COMPARED)}")
                effects.append(Effect(units[p], ch, {p: float(val)}))
        return cls(base, effects)

    def with_effect(self, eff: Effect) -> ColumnTwin:
        """A copy with ``eff`` added (replacing an effect of the same name and part)."""
        rest = [e for e in self.effects if (e.effect, e.where) != (eff.effect, eff.where)]
        return ColumnTwin(dict(self.base), [*rest, eff])

    def vocabulary(self) -> tuple[str, ...]:
        """The effect names this twin can add (physical ones, then the sensor ones)."""
        return (*PHYSICAL, *SENSOR_EFFECTS)

    def example_effect(self, name: str) -> Effect:
        """A small effect ``name`` at its first part (for contract checks)."""
        if name in SENSOR_PARAMETERS:
            key, value = SENSOR_PARAMETERS[name]
            return Effect(name, COMPARED[0], {key: value})
        value = {"stiffness_change": 0.9, "connection_flexibility": 5e6, "yield": 300.0,
                 "coulomb_friction": 20.0}[name]
        return self.effect(name, PHYSICAL[name][0][0], value)

    def replay(self, measured: Measured, *, timestep_s: float = 1e-4, sensors: bool = True,
               input_cut_hz: float = 15.0) -> dict[str, np.ndarray]:
        """Both load cells under the record's beam displacements (:func:`replay`)."""
        return replay(self, measured, timestep_s=timestep_s, sensors=sensors,
                      input_cut_hz=input_cut_hz)

    def config(self, timestep_s: float = 1e-4) -> ColumnRigConfig:
        """:class:`ColumnRigConfig` of the twin with every physical effect applied."""
        cfg = ColumnRigConfig(**{**self.base, "timestep_s": timestep_s})
        for e in self.effects:
            if e.effect in SENSOR_EFFECTS:
                continue
            s = 0 if e.where == "storey1" else 1
            if e.effect == "stiffness_change":
                cfg = replace(cfg, ei_factor=_set(cfg.ei_factor, s, e.parameters["factor"]))
            elif e.effect == "connection_flexibility":
                cfg = replace(cfg, connection_stiffness_Nm_rad=_set(
                    cfg.connection_stiffness_Nm_rad, s, e.parameters["kc_Nm_rad"]))
            elif e.effect == "yield":
                fy = cfg.storey_fy_Pa or (cfg.fy_Pa, cfg.fy_Pa)
                cfg = replace(cfg, storey_fy_Pa=_set(fy, s, e.parameters["fy_MPa"] * 1e6))
            elif e.effect == "coulomb_friction":
                cfg = replace(cfg, bearing_friction_N=e.parameters["fc_N"])
        return cfg

    def effect(self, name: str, where: str, value: float) -> Effect:
        """The :class:`Effect` ``name`` at ``where`` with fitted parameter ``value``,
        with the derived storey-stiffness change ``dk_N_m`` where it applies."""
        pname = PHYSICAL[name][1]
        eff = Effect(name, where, {pname: float(value)})
        if name in ("stiffness_change", "connection_flexibility"):
            s = 0 if where == "storey1" else 1
            k0 = self.config().elastic_storey_stiffness_N_m(s)
            k1 = self.with_effect(eff).config().elastic_storey_stiffness_N_m(s)
            eff = Effect(name, where, {pname: float(value), "dk_N_m": float(k1 - k0)})
        return eff

    def nominal_value(self, name: str, where: str) -> float:
        """Fitted parameter of ``name`` at ``where`` in the current twin (no effect: nominal)."""
        for e in self.effects:
            if (e.effect, e.where) == (name, where):
                return float(e.parameters[PHYSICAL[name][1]])
        cfg = self.config()
        s = 0 if where == "storey1" else 1
        return {"stiffness_change": lambda: cfg.ei_factor[s],
                "connection_flexibility": lambda: cfg.connection_stiffness_Nm_rad[s],
                "yield": lambda: cfg.storey_first_yield_moment_Nm(s) / cfg.Wel_m3 / 1e6,
                "coulomb_friction": lambda: cfg.bearing_friction_N}[name]()

    def apply_sensors(self, sim: dict, dt_s: float) -> dict:
        """Sensor effects on the simulated channels (``y = g y^(t - tau) + o``)."""
        sens = [e for e in self.effects if e.effect in SENSOR_EFFECTS]
        return _SensorTwin({}, sens).apply_sensors(sim, dt_s) if sens else dict(sim)

    def rig_values(self) -> dict:
        """``rig.<key>`` scenario values of the updated twin (for ``model.toml``)."""
        cfg = self.config()
        out = {"storey_stiffness_N_m": list(cfg.storey_stiffness_N_m),
               "ei_factor": list(cfg.ei_factor),
               "bearing_friction_N": cfg.bearing_friction_N,
               "fy_MPa": cfg.fy_Pa / 1e6}
        if cfg.storey_fy_Pa is not None:
            out["storey_fy_MPa"] = [v / 1e6 for v in cfg.storey_fy_Pa]
        kc = cfg.connection_stiffness_Nm_rad
        if any(math.isfinite(v) for v in kc):  # TOML has inf; 1e30 reads the same in the rig
            out["connection_stiffness_Nm_rad"] = [v if math.isfinite(v) else 1e30 for v in kc]
        for k in ("beam_mass_kg", "hinge_damping_s"):
            if RIG_KEYS[k] in self.base:
                out[k] = self.base[RIG_KEYS[k]]
        return out


def _set(pair, i: int, value: float) -> tuple[float, float]:
    out = list(pair)
    out[i] = float(value)
    return (out[0], out[1])


def replay(twin: ColumnTwin, meas: Measured, *, timestep_s: float = 1e-4,
           sensors: bool = True, input_cut_hz: float = 15.0) -> dict[str, np.ndarray]:
    """Replay the measured beam displacements through the twin; load cells at the log rate.

    The displacements, low-passed (zero-phase 4th-order Butterworth at
    ``input_cut_hz``: the record is quasi-static, and the displacement noise
    must not reach the column's 26 Hz storey mode), and their velocities
    are interpolated (cubic Hermite) to every physics step and prescribed to both
    floor beams, the velocity fed forward (:meth:`ColumnRig.prescribe`) and
    the servo's compliance added (the measured force over its 2e8 N/m: 0.7 %
    of the displacement otherwise), so the beams sit where the record says;
    the rig starts at rest.  Returns ``{"act1_force", "act2_force"}`` (N) on the
    samples of ``meas`` (``actN.force_N``: everything the actuator applies to
    the beam), with the twin's sensor effects applied when ``sensors``.
    """
    dt = meas.dt_s
    nsub = steps_per_period(dt, timestep_s, key="rig.timestep_ms", value=timestep_s * 1e3,
                            reason=f"must divide the log period {dt * 1e3:g} ms")
    rig = ColumnRig(twin.config(dt / nsub))
    for a in ("act1", "act2"):
        rig.prescribe(a, 0.0)
    m, d = rig.model, rig.data
    ids = [m.actuator(f"{a}_servo").id for a in ("act1", "act2")]
    frac = np.arange(1, nsub + 1) / nsub
    s2, s3 = frac ** 2, frac ** 3
    ctrl = []
    kp = float(m.actuator_gainprm[ids[0], 0])
    sos = butter(4, min(input_cut_hz, 0.4 / dt), fs=1.0 / dt, output="sos")
    pad = min(meas.n - 1, int(round(0.3 / dt)))  # odd extension over the filter's memory
    for ch, force in zip(INPUTS, COMPARED, strict=True):
        x = sosfiltfilt(sos, meas.channels[ch], padlen=pad)
        v = np.gradient(x, dt)
        c = x + rig.servo_lead_s * v + sosfiltfilt(sos, meas.channels[force], padlen=pad) / kp
        # cubic Hermite between samples (value and slope continuous): a linear
        # ramp would put the beam's inertia into impulses at the samples
        dc = np.gradient(c, dt) * dt
        prev = np.concatenate([[c[0]], c[:-1]])
        dprev = np.concatenate([[0.0], dc[:-1]])
        h00, h10 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + frac
        h01, h11 = -2 * s3 + 3 * s2, s3 - s2
        ctrl.append(prev[:, None] * h00 + dprev[:, None] * h10
                    + c[:, None] * h01 + dc[:, None] * h11)
    n = meas.n
    out = np.empty((n, 2))
    lc = [rig.read, "act1.force_N", "act2.force_N"]
    c1, c2 = ctrl
    i1, i2 = ids
    for i in range(n):
        r1, r2 = c1[i], c2[i]
        for k in range(nsub):
            d.ctrl[i1] = r1[k]
            d.ctrl[i2] = r2[k]
            mujoco.mj_step(m, d)
        out[i, 0] = lc[0](lc[1])
        out[i, 1] = lc[0](lc[2])
    if not np.all(np.isfinite(out)):
        raise ScenarioError("rig.timestep_ms", timestep_s * 1e3,
                            "the column twin went unstable (use 0.1 ms or less)")
    sim = {"act1_force": out[:, 0], "act2_force": out[:, 1]}
    return twin.apply_sensors(sim, dt) if sensors else sim
