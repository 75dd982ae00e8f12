"""The MuJoCo plant: rig + servo-hydraulic actuators + 8800 inner loops (``plant = "mujoco"``).

Per sub-step (the DSP rate) :meth:`ServoHydraulicPlant.advance` runs, for
every actuator: the DSP output held for the sub-step through the command
chain, the PIDL controller on the measured LVDT/load cell at the 0.2 ms
control period, and -- at the physics rate inside each control period --
the spool, the chamber pressures and the hydraulic force on the piston
body, followed by ``mj_step``.  Delay, amplitude error, their dependence
on specimen stiffness, load, friction and opposing actuators are not
parameters: they emerge from this physics (chapter 4 of the reference).

Interlocks (stroke, force, velocity) trip the test as on the real
machine: the hydraulics go off and :class:`~vlab.core.errors.TestAborted`
carries the reason and time.

Two implementations of the sub-step give the same numbers to the last bit:
the plain-Python reference (the channel objects, :meth:`_advance_reference`)
and the compiled kernel of :mod:`vlab.transfer.kernel` over the packed
channels of :mod:`vlab.transfer.packed`, which steps MuJoCo from compiled
code (``kernels = "compiled"``, the default; the reference runs where numba
is missing or a rig's load cell is a Python function, the column rig's).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from vlab.core.clocks import steps_per_period
from vlab.core.errors import ParameterError, ScenarioError, TestAborted
from vlab.core.protocols import ActuatorHandle
from vlab.core.types import InterfaceState
from vlab.transfer.actuator import STROKE_M, ActuatorParams, HydraulicActuator
from vlab.transfer.controller import CommandChain, ControllerParams, PIDLController, Transducer
from vlab.transfer.layout import COMPILED, KERNELS, REFERENCE, S_FLC, S_U

__all__ = ["InterlockLimits", "ServoHydraulicPlant"]

#: a driven actuator's command: ``t (s) -> m`` (or N), or a constant held throughout
Drive = Callable[[float], float] | float


@dataclass(frozen=True)
class InterlockLimits:
    """Limits that trip the hydraulics (8800 limit detectors).

    Attributes
    ----------
    stroke_m : float
        Piston displacement limit (default: the +/-75 mm stroke,
        :data:`~vlab.transfer.actuator.STROKE_M`).
    force_N : float
        Load-cell force limit (12.5 kN, just below the 13 kN stall).
    velocity_m_s : float
        Piston velocity limit (the 1.67 m/s manufacturer maximum).
    """

    stroke_m: float = STROKE_M
    force_N: float = 12.5e3
    velocity_m_s: float = 1.67

    def __post_init__(self) -> None:
        for k in ("stroke_m", "force_N", "velocity_m_s"):
            v = getattr(self, k)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(k, v, "must be > 0")  # the scenario layer names its key


def _pick(obj, name: str, default):
    """Per-actuator parameters: ``obj[name]`` of a dict, else ``obj`` shared, else ``default``."""
    if isinstance(obj, dict):
        return obj.get(name, default)
    return obj if obj is not None else default


def _transducers(cp: ControllerParams, seed: int, k: int) -> tuple[Transducer, ...]:
    """The acquisition of actuator ``k``: 8800 LVDT and load cell, DSP LVDT and load cell ADCs.

    16-bit quantised, noisy (section 3.1.3); each has its own seeded noise
    stream ``seed * 1000 + 4 k + i`` so that runs are reproducible.
    """
    base = seed * 1000 + 4 * k
    disp = (cp.disp_full_scale_m, cp.bits, cp.lvdt_noise_m)
    force = (cp.force_full_scale_N, cp.bits, cp.load_cell_noise_N)
    return (Transducer(*disp, base), Transducer(*force, base + 1),
            Transducer(*disp, base + 2), Transducer(*force, base + 3))


class _Channel:
    """One actuator: the control chain (hydraulics, PIDL, command chain) and its transducers.

    The hot loop reads the flat attributes: ``qa``/``da``/``ci`` (rig
    addresses), ``lvdt``/``lc`` (the 8800's feedback transducers),
    ``dsp_adc``/``dsp_force_adc`` (the DSP's acquisition).
    """

    __slots__ = (
        "name", "qa", "da", "ci", "mlc", "wq", "wv", "hyd", "ctrl", "chain", "lvdt", "lc",
        "dsp_adc", "dsp_force_adc", "cmd", "u", "drive", "hold", "force_mode", "dof_fric",
        "f_lc", "lc_fn",
    )

    def __init__(self, name: str, handle: ActuatorHandle, hyd: HydraulicActuator,
                 ctrl: PIDLController, chain: CommandChain, sensors: tuple[Transducer, ...],
                 drive: Drive | None, mode: str) -> None:
        self.name = name
        self.qa, self.da, self.ci = handle.qpos, handle.dof, handle.ctrl
        self.mlc = handle.load_cell_mass_kg
        # optional exact load cell ``f(data) -> N`` for rigs whose force is not
        # linear in qpos (the column rig); None: the wq/wv linear form below
        self.lc_fn = handle.load_cell
        self.wq = [(int(i), float(handle.wq[i])) for i in np.flatnonzero(handle.wq)]
        self.wv = [(int(i), float(handle.wv[i])) for i in np.flatnonzero(handle.wv)]
        self.hyd, self.ctrl, self.chain = hyd, ctrl, chain
        self.lvdt, self.lc, self.dsp_adc, self.dsp_force_adc = sensors
        self.cmd = 0.0
        self.u = 0.0
        self.f_lc = 0.0  # load-cell force at the end of the last sub-step (N)
        # a constant drive is a held command, not a function called every control period
        self.hold = float(drive) if isinstance(drive, int | float) else 0.0
        self.drive = None if isinstance(drive, int | float) else drive
        self.force_mode = mode == "force"

    def reset(self) -> None:
        """Hydraulics, controller and command chain at rest; transducer noise rewound."""
        self.hyd.reset(0.0)
        self.ctrl.reset()
        self.chain.reset(0.0)
        for t in (self.lvdt, self.lc, self.dsp_adc, self.dsp_force_adc):
            t.reset()
        self.cmd = self.hold
        self.u = 0.0


class ServoHydraulicPlant:
    """Hydraulic actuators on a MuJoCo rig, behind the plant protocol.

    Built in OpenFresco's order: the *setup* maps the interface DOFs to rig
    actuators (:meth:`_setup`), the *control* clocks are checked
    (:meth:`_clocks`), then each actuator gets its control chain and its
    acquisition (:meth:`_channel`).

    Parameters
    ----------
    rig : Rig
        The physical substructure (:class:`~vlab.core.protocols.Rig`, with
        ``interface_names``): a carriage or the column rig.
    interface : sequence of str
        Rig actuators driven by the hybrid executive (in the order of the
        numerical interface DOFs), e.g. ``("act1",)``.
    drives : dict, optional
        Other rig actuators driven by their own command ``t -> disp (m)``
        (the excitation actuator on the physical side, section 6.5, or the
        opposing actuator of section 4.4.9), or held at a constant command.
    sub_step_s : float
        DSP sub-step t (s); a whole multiple of the physics step.
    actuator, controller : ActuatorParams, ControllerParams or dict of them
        Shared, or per actuator name.
    limits : InterlockLimits
    force_scale : float
        Interface force multiplier (e.g. 4 columns, chapter 7): belongs to the
        interface, the rig sees the real force.
    seed : int
        Noise seed.
    kernels : {"compiled", "reference"}
        The sub-step's implementation (module docstring); both give the same
        results.

    Notes
    -----
    ``measure()`` returns what the DSP acquires: the LVDT displacement and
    the force on the numerical substructure ``-force_scale * F_lc`` (the
    load cell reads the force pushing the specimen along +x), both 16-bit
    quantised and noisy; velocity and acceleration are the rig's true
    values.  ``reset()`` rewinds the noise too: a second run is
    bit-identical to the first.
    """

    def __init__(
        self,
        rig,
        interface: Sequence[str],
        *,
        sub_step_s: float,
        drives: dict[str, Drive] | None = None,
        actuator: ActuatorParams | dict | None = None,
        controller: ControllerParams | dict | None = None,
        limits: InterlockLimits | None = None,
        force_scale: float = 1.0,
        seed: int = 0,
        kernels: str = COMPILED,
    ) -> None:
        self.rig = rig
        self.model, self.data = rig.model, rig.data
        # MuJoCo's own divergence counters (it resets the state and warns "Nan, Inf or huge
        # value in QACC/QVEL/QPOS ... simulation is unstable"): held once, read per check
        self._mj_warnings = [(name, self.data.warning[int(kind)]) for name, kind in (
            ("QPOS", mujoco.mjtWarning.mjWARN_BADQPOS), ("QVEL", mujoco.mjtWarning.mjWARN_BADQVEL),
            ("QACC", mujoco.mjtWarning.mjWARN_BADQACC))]
        # nothing of the plant or its readouts reads MuJoCo's sensors: not evaluating them
        # every physics step changes no state and saves about a tenth of mj_step
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        drives = dict(drives or {})
        names = self._setup(interface, drives)
        self.limits = limits or InterlockLimits()
        self.force_scale = float(force_scale)
        self.dt = float(self.model.opt.timestep)
        cparams = [_pick(controller, n, ControllerParams()) for n in names]
        self._clocks(cparams, sub_step_s)
        self.channels: list[_Channel] = [
            self._channel(k, name, cp, _pick(actuator, name, ActuatorParams()),
                          drives.get(name), seed)
            for k, (name, cp) in enumerate(zip(names, cparams, strict=True))]
        self._n_if = len(self.interface)
        self._iface = self.channels[: self._n_if]
        self._disp = np.zeros(self._n_if)
        self._force = np.zeros(self._n_if)
        self.tripped: str | None = None
        self._packed = self._compiled(kernels)

    # ------------------------------------------------------------- construction
    def _setup(self, interface: Sequence[str], drives: dict[str, Drive]) -> tuple[str, ...]:
        """Interface DOFs -> rig actuators (OpenFresco's setup); the driven names, interface first.

        Raises
        ------
        ScenarioError
            ``plant.actuator``: not a rig actuator; ``plant.drives``: an
            actuator both on the interface and driven.
        """
        self.interface = tuple(interface)
        known = tuple(self.rig.interface_names)
        for name in (*self.interface, *drives):
            if name not in known:
                raise ScenarioError("plant.actuator", name, f"rig actuators are {list(known)}")
        if set(self.interface) & set(drives):
            raise ScenarioError("plant.drives", sorted(drives), "an actuator cannot be both")
        return (*self.interface, *drives)

    def _clocks(self, cparams: Sequence[ControllerParams], sub_step_s: float) -> None:
        """One integer clock, physics steps (section 3.1.3: the 8800 loop and the DSP).

        The controller ticks every ``period / dt`` of them, the DSP sub-step
        lasts ``sub_step / dt``; the two need not be multiples of each other
        (a 0.5 ms DSP step against the 0.2 ms 8800 loop runs 2 or 3 control
        periods per sub-step).
        """
        period = cparams[0].period_s
        if any(abs(c.period_s - period) > 1e-15 for c in cparams):
            raise ScenarioError("controller.period_s", period, "all channels share one clock")
        dt = self.dt
        self._phys = steps_per_period(  # physics steps per control period
            period, dt, key="rig.timestep_ms", value=dt * 1e3,
            reason=f"must divide the {period * 1e3:g} ms controller period")
        self._per_sub = steps_per_period(  # physics steps per DSP sub-step
            sub_step_s, dt, key="sub_step_ms", value=sub_step_s * 1e3,
            reason=f"must be a whole multiple of the {dt * 1e3:g} ms physics step")
        self.sub_step_s = float(sub_step_s)
        self._j = 0  # physics steps since reset

    def _channel(self, k: int, name: str, cp: ControllerParams, ap: ActuatorParams,
                 drive: Drive | None, seed: int) -> _Channel:
        """Actuator ``k``: its rig handle, control chain (chapter 4) and acquisition."""
        handle = self.rig.actuator_handle(name)
        ch = _Channel(name, handle, HydraulicActuator(ap, self.dt), PIDLController(cp),
                      CommandChain(cp), _transducers(cp, seed, k), drive, cp.mode)
        self.model.dof_frictionloss[ch.da] = ap.seal_coulomb_N
        return ch

    def _compiled(self, kernels: str):
        """The packed channels and kernel of the compiled sub-step, or None (reference)."""
        if kernels not in KERNELS:
            raise ScenarioError("kernels", kernels, f"choose one of {list(KERNELS)}")
        if kernels != COMPILED or any(ch.lc_fn is not None for ch in self.channels):
            return None
        from vlab.transfer.kernel import compiled_sub_step
        from vlab.transfer.packed import PackedChannels

        kernel, step = compiled_sub_step()
        if kernel is None:
            return None
        self._kernel = kernel
        d = self.data
        self._c_args = (step, self.model._address, d._address, d.qpos, d.qvel, d.qacc, d.ctrl,
                        self._per_sub)
        lim = self.limits
        self._limits = np.array([lim.stroke_m, lim.force_N, lim.velocity_m_s])
        self._one = np.zeros((1, self._n_if))  # the command of the next advance()
        self._out_one = np.zeros((1, self._n_if, 4))
        return PackedChannels(self.channels, self._per_sub, self._phys)

    @property
    def kernels(self) -> str:
        """The sub-step running: ``"compiled"`` or ``"reference"``."""
        return REFERENCE if self._packed is None else COMPILED

    # ------------------------------------------------------------- protocol
    @property
    def actuator_names(self) -> tuple[str, ...]:
        """Every driven actuator: interface first, then the drives."""
        return tuple(c.name for c in self.channels)

    @property
    def time_s(self) -> float:
        """Rig time, s."""
        return float(self.data.time)

    def _load_cell(self, ch: _Channel) -> float:
        d = self.data
        if ch.lc_fn is not None:
            return ch.lc_fn(d)
        qpos, qvel = d.qpos, d.qvel
        f = ch.mlc * float(d.qacc[ch.da])
        for i, w in ch.wq:
            f += w * float(qpos[i])
        for i, w in ch.wv:
            f += w * float(qvel[i])
        return f

    def reset(self, d0: np.ndarray | None = None) -> None:
        """Rig at rest, actuators holding their start position, controllers reset, noise rewound."""
        self.rig.reset()
        mujoco.mj_forward(self.model, self.data)
        for ch in self.channels:
            ch.reset()
            ch.f_lc = self._load_cell(ch)
        if d0 is not None and np.any(np.asarray(d0) != 0):
            raise ScenarioError("plant.d0", list(np.asarray(d0)), "tests start from rest (zero)")
        self.tripped = None
        self._j = 0
        if self._packed is not None:
            self._packed.pack()
            self._one[:] = 0.0
        self._acquire()

    def command(self, c: np.ndarray) -> None:
        """DSP output for the next sub-step (m, or N in force control), per interface actuator."""
        if self._packed is not None:
            self._one[0] = c
            return
        for ch, v in zip(self._iface, c, strict=True):
            ch.cmd = float(v)

    def advance(self) -> None:
        """One DSP sub-step: control periods, physics steps, interlocks, acquisition."""
        if self._packed is None:
            self._advance_reference()
            return
        _, trip = self._advance_packed(self._one, self._out_one)
        if trip is not None:
            raise trip

    def advance_many(self, commands: np.ndarray, out: np.ndarray
                     ) -> tuple[int, TestAborted | None]:
        """Sub-steps with the DSP output of each row of ``commands``, measured into ``out``.

        Parameters
        ----------
        commands : ndarray
            ``(n, interface actuators)``: one sub-step's command per row (m, or N).
        out : ndarray
            ``(>= n, interface actuators, 4)``, filled per completed sub-step with
            the measured displacement (m), velocity (m/s), acceleration (m/s^2)
            and interface force (N) -- what :meth:`measure` returns.

        Returns
        -------
        n_done : int
            Sub-steps completed (``n`` unless an interlock tripped).
        trip : TestAborted or None
            The interlock that tripped in sub-step ``n_done`` (not raised).
        """
        if self._packed is None:
            return self._advance_many_reference(commands, out)
        return self._advance_packed(commands, out)

    def _advance_packed(self, commands, out) -> tuple[int, TestAborted | None]:
        """:meth:`advance_many` by the compiled kernel (also :meth:`advance`, one row)."""
        n = commands.shape[0]
        done = self._run_kernel(commands, out)
        if done:
            self._disp[:] = out[done - 1, :, 0]
            self._force[:] = out[done - 1, :, 3]
        if done == n:
            try:
                self._check_physics()
            except TestAborted as exc:
                return n - 1, exc
            return n, None
        try:
            self._check_interlocks()
        except TestAborted as exc:
            return done, exc
        raise RuntimeError("compiled sub-step stopped without a tripped interlock")

    def _advance_many_reference(self, commands, out) -> tuple[int, TestAborted | None]:
        for k, row in enumerate(commands):
            self.command(row)
            try:
                self.advance()
            except TestAborted as exc:
                return k, exc
            y = self.measure()
            out[k, :, 0], out[k, :, 1], out[k, :, 2], out[k, :, 3] = (
                y.disp_m, y.vel_m_s, y.acc_m_s2, y.force_N)
        return commands.shape[0], None

    def _run_kernel(self, commands: np.ndarray, out: np.ndarray) -> int:
        """The compiled sub-steps of ``commands``; returns the rows completed."""
        pk, n = self._packed, commands.shape[0]
        pk.ensure(n)
        if pk.driven:
            pk.evaluate_drives(float(self.data.time), self.dt, self._j, n)
        done = self._kernel(*self._c_args, self._j, self._phys, pk.ints, pk.const, pk.state,
                            pk.buf, pk.wq_i, pk.wq_w, pk.wv_i, pk.wv_w, pk.noise, pk.nk,
                            pk.drive, commands, self._limits, self.force_scale, out)
        self._j += self._per_sub * (done + (done < n))
        return done

    def _advance_reference(self) -> None:
        """:meth:`advance` on the channel objects, in plain Python (the reference)."""
        d, m = self.data, self.model
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        chans = self.channels
        tick = self._phys
        j = self._j
        for _ in range(self._per_sub):
            if j % tick == 0:  # a control period of the 8800 starts
                t = float(d.time)
                for ch in chans:
                    if ch.drive is not None:
                        ch.cmd = ch.drive(t)
                    ref = ch.chain.update(ch.cmd)
                    if ch.force_mode:
                        fb = ch.lc.read(self._load_cell(ch))
                    else:
                        fb = ch.lvdt.read(float(qpos[ch.qa]))
                    h = ch.hyd
                    ch.u = ch.ctrl.update(ref, fb, (h.p1 - h.p2) / h.ps)
            for ch in chans:
                ctrl[ch.ci] = ch.hyd.step(ch.u, float(qpos[ch.qa]), float(qvel[ch.da]))
            mujoco.mj_step(m, d)
            j += 1
        self._j = j
        self._check_interlocks()
        self._acquire()

    def _check_physics(self) -> None:
        """Abort when MuJoCo found the rig's physics diverging (it resets the state and goes on:
        a test would carry on from rest and pass as stable)."""
        for name, warning in self._mj_warnings:
            if warning.number:
                self._hydraulics_off()
                self.tripped = (f"rig physics diverged: MuJoCo found a NaN, Inf or huge value "
                                f"in {name} (the rig's parameters are beyond what it can simulate)")
                raise TestAborted(self.tripped, float(self.data.time))

    def _check_interlocks(self) -> None:
        """Trip on stroke, force or velocity (and on a non-finite state: divergence)."""
        self._check_physics()
        lim = self.limits
        qpos, qvel = self.data.qpos, self.data.qvel
        x_lim, f_lim, v_lim = lim.stroke_m, lim.force_N, lim.velocity_m_s
        packed = None if self._packed is None else self._packed.state[:, S_FLC]
        for c, ch in enumerate(self.channels):
            x = float(qpos[ch.qa])
            v = float(qvel[ch.da])
            f = self._load_cell(ch) if packed is None else float(packed[c])
            ch.f_lc = f
            # one comparison each in the normal case; NaN fails every "<="
            if abs(x) <= x_lim and abs(f) <= f_lim and abs(v) <= v_lim:
                continue
            if not (math.isfinite(x) and math.isfinite(v) and math.isfinite(f)):
                reason = f"actuator {ch.name} non-finite state"
            elif abs(x) > x_lim:
                reason = (f"actuator {ch.name} stroke limit +/-{x_lim * 1e3:g} mm "
                          f"reached ({x * 1e3:+.1f} mm)")
            elif abs(f) > f_lim:
                reason = (f"actuator {ch.name} force limit +/-{f_lim / 1e3:g} kN "
                          f"reached ({f / 1e3:+.2f} kN)")
            else:
                reason = (f"actuator {ch.name} velocity limit {v_lim:g} m/s "
                          f"reached ({v:+.2f} m/s)")
            self._hydraulics_off()
            self.tripped = reason
            raise TestAborted(reason, float(self.data.time))

    def _hydraulics_off(self) -> None:
        for ch in self.channels:
            self.data.ctrl[ch.ci] = 0.0
            ch.u = 0.0
        if self._packed is not None:
            self._packed.state[:, S_U] = 0.0

    def _acquire(self) -> None:
        """The DSP's readings now (after a reset; :meth:`advance` acquires on its own)."""
        pk = self._packed
        for j, ch in enumerate(self._iface):
            x = float(self.data.qpos[ch.qa])
            if pk is None:
                disp, force = ch.dsp_adc.read(x), ch.dsp_force_adc.read(ch.f_lc)
            else:
                disp, force = pk.read_dsp(j, x, ch.f_lc)
            self._disp[j] = disp
            self._force[j] = -self.force_scale * force

    def measure(self) -> InterfaceState:
        """What the DSP acquired at the end of the last sub-step."""
        d = self.data
        qvel, qacc = d.qvel, d.qacc
        iface = self._iface
        return InterfaceState.trusted(
            float(d.time),
            self._disp.copy(),
            np.array([qvel[c.da] for c in iface]),
            np.array([qacc[c.da] for c in iface]),
            self._force.copy(),
        )

    # ------------------------------------------------------------- readouts
    def controller_gains(self) -> dict[str, np.ndarray]:
        """``{"inner_p": P per interface actuator}``: the 8800 proportional gains now."""
        gains = {ch.name: ch.ctrl.P for ch in self.channels}
        return {"inner_p": np.array([gains[a] for a in self.interface], float)}

    def linear_model(self):
        """Not yet: identified from a frequency sweep by the stability-margin analysis."""
        raise NotImplementedError("no linear model of the servo-hydraulic plant yet")

    def channel_state(self, name: str) -> dict[str, float]:
        """Internals of one actuator: valve drive, spool, pressures (Pa), hydraulic force (N)."""
        if self._packed is not None:
            self._packed.unpack()
        for ch in self.channels:
            if ch.name == name:
                h = ch.hyd
                return {
                    "valve_drive": ch.u,
                    "spool": h.xv,
                    "p1_Pa": h.p1,
                    "p2_Pa": h.p2,
                    "hydraulic_force_N": h.hydraulic_force_N,
                    "load_cell_N": self._load_cell(ch),
                    "disp_m": float(self.data.qpos[ch.qa]),
                    "p_gain": ch.ctrl.P,
                }
        raise ScenarioError("plant.actuator", name, f"driven actuators are {self.actuator_names}")
