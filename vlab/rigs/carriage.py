"""The three-carriage development rig as a MuJoCo physical substructure.

:class:`CarriageRig` wraps the model built by
:func:`vlab.rigs.builder.build_carriage_mjcf` (sections 3.2-3.3 of the
reference thesis, Figures 3.4 and 3.9) and exposes it by name only:

* interface points ``"act1"``/``"act2"`` (the actuator piston rods);
* readouts such as ``"carriage1.disp_m"`` (LVDT), ``"carriage1.acc_m_s2"``
  (accelerometer), ``"act1.force_N"`` (load cell), ``"act1.disp_m"``
  (actuator LVDT), ``"spring2.force_N"`` (tension positive),
  ``"gap.force_N"`` (force of the gapped spring assembly on the carriage,
  compression positive, slider friction included) and
  ``"gap.spring_force_N"`` (the gapped spring alone), and with a carriage
  stop ``"carriageN.stop_force_N"`` (the stop spring's force, positive
  when the carriage presses a stop on its +x side; the force on the
  carriage is its negative).

Sign convention: every displacement, velocity, acceleration and force is
along the rig axis +x (from end 1 to end 2), measured from the rest
position.  ``"actN.force_N"`` is the force the actuator exerts on the
specimen through its load cell, including the 0.23 kg reacting mass
(section 3.2.5): ``F = m_lc * a_rod - f_spring_on_rod``.

Readouts are evaluated at the current state (``qpos``/``qvel``);
accelerations and the gap contact force are those of the last physics step
(first order in the step).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from vlab.core import InterfaceState, ScenarioError
from vlab.core.protocols import ActuatorHandle
from vlab.rigs.builder import build_carriage_mjcf
from vlab.rigs.params import LOAD_CELL_REACTING_MASS_KG, CarriageRigConfig

__all__ = ["CarriageRig", "mj_step_cost_us"]


class CarriageRig:
    """MuJoCo model of one configuration of the in-line carriage rig.

    Parameters
    ----------
    config : CarriageRigConfig
        The configuration (see :mod:`vlab.rigs.configs` for the named ones).
    meshes : bool
        Use the trimesh geometry (``True``) or primitive geoms only.

    Attributes
    ----------
    config : CarriageRigConfig
    model, data : mujoco.MjModel, mujoco.MjData
        For rendering and inspection; use names, not indices, elsewhere.
    xml : str
        The composed MJCF text.
    """

    def __init__(self, config: CarriageRigConfig, *, meshes: bool = True) -> None:
        if not isinstance(config, CarriageRigConfig):
            raise ScenarioError("rig.config", config, "must be a CarriageRigConfig")
        self.config = config
        self.xml, self._assets, self._layout = build_carriage_mjcf(config, meshes=meshes)
        self.model = mujoco.MjModel.from_xml_string(self.xml, assets=self._assets)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._qadr: dict[str, int] = {}
        self._dadr: dict[str, int] = {}
        for node in self._layout.nodes:
            if node is not None:
                j = m.joint(node)
                self._qadr[node] = int(j.qposadr[0])
                self._dadr[node] = int(j.dofadr[0])
        self._ctrl = {a: m.actuator(f"{a}_force").id for a in self._layout.actuators}
        self._prescribed: dict[str, tuple[float, float, float, float]] = {}
        self._springs = self._spring_table()
        self._nonlinear = self._nonlinear_table()
        self._gap = self._gap_table()
        self._readers = self._make_readers()
        mujoco.mj_forward(self.model, self.data)

    # ---------------------------------------------------------------- structure
    def _spring_table(self) -> dict[str, tuple[int, float, float, list[tuple[int, int, int]]]]:
        table = {}
        for entry in self._layout.springs:
            if entry is None:
                continue
            name, a, b = entry
            t = self.model.tendon(name)
            terms = []
            for node, coef in ((a, -1), (b, 1)):
                jn = self._layout.nodes[node]
                if jn is not None:
                    terms.append((self._qadr[jn], self._dadr[jn], coef))
            table[name] = (t.id, float(self.model.tendon_stiffness[t.id]),
                          float(self.model.tendon_damping[t.id]), terms)
        return table

    def _nonlinear_table(self) -> dict[str, tuple[float, float, float, int]]:
        """Spring name -> (half free play m, k3 N/m^3, Jenkins k N/m, plastic address)."""
        table = {}
        for slot, entry in enumerate(self._layout.springs):
            spec = self.config.springs[slot]
            if entry is None or spec is None or not spec.nonlinear:
                continue
            adr = -1
            if entry[0] in self._layout.hysteresis:
                tid = self.model.tendon(self._layout.hysteresis[entry[0]]).id
                adr = int(self.model.tendon_plasticadr[tid])
            table[entry[0]] = (0.5 * spec.backlash_m, spec.cubic_N_m3,
                               spec.hysteresis_stiffness_N_m, adr)
        return table

    def _gap_table(self) -> dict | None:
        g = self._layout.gap
        if g is None:
            return None
        j = self.model.joint(g["plate"])
        return {"q": int(j.qposadr[0]), "v": int(j.dofadr[0]),
                "k": float(g["spec"].stiffness_N_m), "c": float(g["spec"].damping_N_s_m)}

    def _spring_force(self, name: str) -> float:
        _, k, c, terms = self._springs[name]
        qpos, qvel = self.data.qpos, self.data.qvel
        ext = sum(coef * qpos[qa] for qa, _, coef in terms)
        rate = sum(coef * qvel[da] for _, da, coef in terms)
        if name not in self._nonlinear:
            return k * ext + c * rate
        half, k3, kh, adr = self._nonlinear[name]
        e = ext - half if ext > half else (ext + half if ext < -half else 0.0)
        force = k * e + k3 * e ** 3 + c * rate
        if adr >= 0:  # Jenkins element: k_h (e - e_plastic)
            force += kh * (ext - float(self.data.plastic[adr]))
        return force

    def _acc(self, node: str) -> float:
        act = node[:-2]
        if act in self._prescribed:
            return self._prescribed[act][3]
        return float(self.data.qacc[self._dadr[node]])

    def _load_cell(self, act: str) -> float:
        node = f"{act}_x"
        m_lc = LOAD_CELL_REACTING_MASS_KG if self.config.ends[int(act[-1]) - 1].load_cell else 0.0
        f_rod = 0.0
        for name, (_, _, _, terms) in self._springs.items():
            for qa, _, coef in terms:
                if qa == self._qadr[node]:
                    f_rod += -coef * self._spring_force(name)
        return m_lc * self._acc(node) - f_rod

    def _make_readers(self) -> dict[str, Callable[[], float]]:
        d = self.data
        r: dict[str, Callable[[], float]] = {}
        for part in self._layout.carriages + self._layout.actuators:
            node = f"{part}_x"
            qa, da = self._qadr[node], self._dadr[node]
            r[f"{part}.disp_m"] = lambda qa=qa: float(d.qpos[qa])
            r[f"{part}.vel_m_s"] = lambda da=da: float(d.qvel[da])
            r[f"{part}.acc_m_s2"] = lambda node=node: self._acc(node)
        for a in self._layout.actuators:
            r[f"{a}.force_N"] = lambda a=a: self._load_cell(a)
        for name in self._springs:
            r[f"{name}.force_N"] = lambda name=name: self._spring_force(name)
            r[f"{name}.extension_m"] = lambda name=name: float(
                sum(c * d.qpos[qa] for qa, _, c in self._springs[name][3]))
        for part, tname in self._layout.stops.items():  # dead band [lo, hi] of the stop tendon
            tid = self.model.tendon(tname).id
            lo, hi = (float(v) for v in self.model.tendon_lengthspring[tid])
            qa = self._qadr[f"{part}_x"]
            r[f"{part}.stop_force_N"] = lambda qa=qa, lo=lo, hi=hi, ks=float(
                    self.model.tendon_stiffness[tid]): (
                ks * (max(float(d.qpos[qa]) - hi, 0.0) + min(float(d.qpos[qa]) - lo, 0.0)))
        if self._gap is not None:
            g, sign = self._gap, self._layout.gap["compression_sign"]
            tid = self.model.tendon(self._layout.gap["contact"]).id
            limit_type = int(mujoco.mjtConstraint.mjCNSTR_LIMIT_TENDON)

            def contact() -> float:
                n = d.nefc
                rows = np.flatnonzero((d.efc_type[:n] == limit_type) & (d.efc_id[:n] == tid))
                return float(d.efc_force[rows[0]]) if rows.size else 0.0

            r["gap.force_N"] = contact
            r["gap.spring_force_N"] = lambda: sign * (
                g["k"] * float(d.qpos[g["q"]]) + g["c"] * float(d.qvel[g["v"]]))
            r["gap.plate_disp_m"] = lambda: float(d.qpos[g["q"]])
        return r

    # ---------------------------------------------------------------- public API
    @property
    def timestep_s(self) -> float:
        """MuJoCo physics step, s."""
        return float(self.model.opt.timestep)

    @property
    def time_s(self) -> float:
        """Simulated time since the last reset, s."""
        return float(self.data.time)

    @property
    def interface_names(self) -> tuple[str, ...]:
        """Names of the actuator interface points (``"act1"``, ``"act2"``)."""
        return tuple(self._layout.actuators)

    @property
    def carriage_names(self) -> tuple[str, ...]:
        """Names of the carriages (``"carriage1"``...)."""
        return tuple(self._layout.carriages)

    @property
    def spring_names(self) -> tuple[str, ...]:
        """Names of the linear springs (``"spring1"``... by slot; gapped spring excluded)."""
        return tuple(self._springs)

    @property
    def readout_names(self) -> tuple[str, ...]:
        """All names accepted by :meth:`read`."""
        return tuple(self._readers)

    def _check_interface(self, name: str) -> None:
        if name not in self._ctrl:
            raise ScenarioError("rig.interface", name,
                                f"no actuator there; interface points are {list(self._ctrl)}")

    def apply_actuator_force(self, name: str, force_N: float) -> None:
        """Set the hydraulic force on a piston rod, N along +x (held until changed).

        Parameters
        ----------
        name : str
            Interface point, e.g. ``"act1"``.
        force_N : float
            Net hydraulic force on the piston, N.
        """
        self._check_interface(name)
        self.data.ctrl[self._ctrl[name]] = force_N

    def interface_stiffness(self, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Direct stiffness (N/m) and damping (N s/m) the interface actuators see.

        ``K[i, j]`` is the load-cell force of actuator ``i`` per metre of
        actuator ``j``'s rod with everything else held: the springs joined
        to the rods (what governs the high-frequency coupling the
        integrators of the sub-step-feedback family need).  Read from
        :meth:`actuator_handle`.
        """
        handles = [self.actuator_handle(n) for n in names]
        K = np.array([[h.wq[g.qpos] for g in handles] for h in handles], dtype=float)
        C = np.array([[h.wv[g.dof] for g in handles] for h in handles], dtype=float)
        return K, C

    def actuator_handle(self, name: str) -> ActuatorHandle:
        """Resolved addresses of one interface for a compiled hot loop.

        The transfer layer calls this once, then reads and writes MuJoCo
        arrays directly at the physics rate (no name look-ups per step).

        Returns
        -------
        ActuatorHandle
            ``qpos`` and ``dof`` addresses of the piston-rod joint, ``ctrl``
            index of its force actuator, ``load_cell_mass_kg`` (reacting
            mass), and ``wq``/``wv`` (ndarrays, length nq/nv) such that the
            load-cell force (N, positive pushing the specimen along +x) is
            ``m_lc * qacc[dof] + wq @ qpos + wv @ qvel`` (exact here: the
            springs on the rod are linear; ``load_cell`` is ``None``).
        """
        self._check_interface(name)
        node = f"{name}_x"
        qa, da = self._qadr[node], self._dadr[node]
        wq = np.zeros(self.model.nq)
        wv = np.zeros(self.model.nv)
        for _, k, c, terms in self._springs.values():
            if not any(t[0] == qa for t in terms):
                continue
            coef_rod = next(cf for q, _, cf in terms if q == qa)
            for q, dv, cf in terms:  # load cell = -f_rod = coef_rod * (k ext + c rate)
                wq[q] += coef_rod * k * cf
                wv[dv] += coef_rod * c * cf
        m_lc = LOAD_CELL_REACTING_MASS_KG if self.config.ends[int(name[-1]) - 1].load_cell else 0.0
        return ActuatorHandle(qpos=qa, dof=da, ctrl=self._ctrl[name], load_cell_mass_kg=m_lc,
                              wq=wq, wv=wv)

    def prescribe(self, name: str, disp_m: float, vel_m_s: float = 0.0,
                  acc_m_s2: float = 0.0) -> None:
        """Drive an interface kinematically ("ideal actuator").

        From now on the piston rod follows ``x(t) = x0 + v0 dt + a0 dt^2 / 2``
        (``dt`` from the time of this call) exactly, overriding its
        dynamics; call again every step for an arbitrary trajectory.  The
        load cell then reads the force needed to impose that motion.

        Parameters
        ----------
        name : str
            Interface point.
        disp_m, vel_m_s, acc_m_s2 : float
            Displacement (m), velocity (m/s) and acceleration (m/s^2) now.
        """
        self._check_interface(name)
        for key, val in (("disp_m", disp_m), ("vel_m_s", vel_m_s), ("acc_m_s2", acc_m_s2)):
            if not math.isfinite(val):
                raise ScenarioError(f"prescribe.{key}", val, "must be finite")
        self._prescribed[name] = (self.time_s, float(disp_m), float(vel_m_s), float(acc_m_s2))
        self._impose()

    def release(self, name: str) -> None:
        """Return an interface to force control (see :meth:`apply_actuator_force`)."""
        self._check_interface(name)
        self._prescribed.pop(name, None)

    def _impose(self) -> None:
        d = self.data
        for act, (t0, x0, v0, a0) in self._prescribed.items():
            dt = d.time - t0
            node = f"{act}_x"
            d.qpos[self._qadr[node]] = x0 + v0 * dt + 0.5 * a0 * dt * dt
            d.qvel[self._dadr[node]] = v0 + a0 * dt

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps (``n * timestep_s`` seconds)."""
        if n < 1:
            raise ScenarioError("rig.step.n", n, "must be >= 1")
        if not self._prescribed:
            mujoco.mj_step(self.model, self.data, nstep=int(n))
            return
        for _ in range(int(n)):
            mujoco.mj_step(self.model, self.data)
            self._impose()

    def read(self, name: str) -> float:
        """One named readout (see :attr:`readout_names`), SI units."""
        try:
            return self._readers[name]()
        except KeyError:
            raise ScenarioError("rig.readout", name,
                                f"unknown readout; choose from {list(self._readers)}") from None

    def measure(self) -> dict[str, float]:
        """All named readouts at the current time, SI units."""
        return {k: f() for k, f in self._readers.items()}

    def interface_state(self) -> InterfaceState:
        """Displacement, velocity, acceleration and load-cell force of :attr:`interface_names`."""
        names = self.interface_names
        return InterfaceState(
            time_s=self.time_s,
            disp_m=[self.read(f"{a}.disp_m") for a in names],
            vel_m_s=[self.read(f"{a}.vel_m_s") for a in names],
            acc_m_s2=[self.read(f"{a}.acc_m_s2") for a in names],
            force_N=[self.read(f"{a}.force_N") for a in names])

    def set_state(self, name: str, disp_m: float, vel_m_s: float = 0.0) -> None:
        """Set a carriage or rod displacement (m) and velocity (m/s), e.g. for a free decay."""
        node = f"{name}_x"
        if node not in self._qadr:
            raise ScenarioError("rig.set_state.name", name,
                                f"choose from {self.carriage_names + self.interface_names}")
        self.data.qpos[self._qadr[node]] = disp_m
        self.data.qvel[self._dadr[node]] = vel_m_s
        mujoco.mj_forward(self.model, self.data)

    def reset(self) -> None:
        """Back to rest: zero state, zero time, zero actuator forces, no prescribed motion."""
        mujoco.mj_resetData(self.model, self.data)
        self._prescribed.clear()
        mujoco.mj_forward(self.model, self.data)

    def moving_mass_kg(self, name: str) -> float:
        """Mass of a moving assembly (carriage or rod with its load cell), kg."""
        node = f"{name}_x"
        if node not in self._qadr:
            raise ScenarioError("rig.moving_mass.name", name,
                                f"choose from {self.carriage_names + self.interface_names}")
        body = self.model.body(name)
        return float(self.model.body_subtreemass[body.id])

    # ---------------------------------------------------------------- visualisation
    def meshes(self) -> dict[str, list[tuple[str, np.ndarray, np.ndarray]]]:
        """Geometry per body for the visualisation layer.

        Returns
        -------
        dict
            Body name (``"world"`` for static parts) -> list of
            ``(mesh name, vertices (V, 3) m in the mesh frame, faces (F, 3))``.
            Moving bodies' meshes sit at the body origin (poses from
            :meth:`body_poses`); ``"world"`` lists each static mesh once, in
            its own frame (placements are the model geoms using that mesh,
            ``model.geom_pos``).  Springs are a unit-length ``"die_spring"``
            mesh to be stretched along x between its two nodes.
        """
        from vlab.rigs.geometry import die_spring

        out = {b: [(n, np.asarray(mm.vertices), np.asarray(mm.faces)) for n, mm in lst]
               for b, lst in self._layout.meshes.items()}
        sp = die_spring()
        out["spring"] = [("die_spring", np.asarray(sp.vertices), np.asarray(sp.faces))]
        return out

    def body_poses(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """World position (m) and quaternion (w, x, y, z) of every named body."""
        m, d = self.model, self.data
        return {m.body(i).name: (d.xpos[i].copy(), d.xquat[i].copy())
                for i in range(1, m.nbody)}


def mj_step_cost_us(model: mujoco.MjModel, data: mujoco.MjData, n: int = 20000) -> float:
    """Mean wall-clock cost of one ``mj_step`` in microseconds (``n`` steps in C)."""
    mujoco.mj_step(model, data, nstep=100)
    t0 = time.perf_counter()
    mujoco.mj_step(model, data, nstep=n)
    return (time.perf_counter() - t0) / n * 1e6
