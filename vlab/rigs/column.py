"""The two-storey column rig of the 20-storey building test (chapter 7, Figure 7.1).

The specimen is the lower two storeys of one column, a UB 127x76x13 bent
about its minor axis (section 7.2), storey height 1.2 m (40 % scale), with
moment connections into two floor beams that a parallelogram of pinned bars
keeps parallel to the floor, and one actuator pinned to each floor beam.

MuJoCo model (x: actuator direction, z: along the column; the real rig lies
horizontally, so gravity is out of the bending plane and is switched off):

* The column is a chain of rigid segments joined by hinges about y.  Each
  storey has ``n_segments`` segments; hinges sit at both storey ends and
  between segments.  Interior hinges have ``EI / a`` (``a`` segment length);
  the two end hinges of a storey take half a segment plus the flexibility of
  the moment connection, calibrated in closed form so that the storey
  stiffness equals the measured 702 and 693 N/mm (section 7.4), against the
  801 N/mm of perfect connections (Eq. 7.1, ``12 EI / h^3 = 96 EI / l^3``).
* Elastic-plastic hinges: every hinge is the joint spring plus two fixed
  tendons on the same joint, each an ideal elasto-plastic spring (MuJoCo 4
  ``springyield``); together a three-element Iwan (Masing) model that starts
  yielding at the first-yield moment ``fy * Wel`` (~5.0 kN.m, section 7.4)
  and saturates near the plastic moment ``fy * Wpl`` (~7.7 kN.m), the
  gradual minor-axis yielding of an I section.
* The parallelogram of pinned bars is represented by its kinematic effect:
  a tendon equality per floor beam that holds the beam's absolute rotation
  at zero (the second bar of each parallelogram).  The flexible-web pins add
  about 1 N/mm and are neglected.
* The rolling ball bearing under the second-floor beam: a small Coulomb
  friction (``frictionloss``) on a spatial tendon along x.
* Actuators pinned to the beams: each piston rod (11 kg with its load
  cell, section 3.1.1) is a body on its own slide joint along x, driven by
  a force motor (the hydraulic force, :meth:`ColumnRig.apply_actuator_force`
  or :class:`~vlab.transfer.servo.ServoHydraulicPlant`), and joined to its
  floor-beam pin by the load cell: a stiff spatial tendon spring
  (2e8 N/m, pins and cell; 0.05 mm at the 10 kN rating) whose compression
  is the measured force.  A stiff position servo at each beam pin drives
  the beam kinematically for property measurements.  The factor 4 on the
  measured force (four columns) belongs to the interface, not to the rig.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from vlab.core import ScenarioError
from vlab.core.protocols import ActuatorHandle

__all__ = ["ColumnRigConfig", "ColumnRig"]


@dataclass(frozen=True)
class ColumnRigConfig:
    """Properties of the column rig (chapter 7).

    Parameters
    ----------
    E_Pa : float
        Young's modulus, 207 GPa (Figure 7.2).
    I_m4 : float
        Minor-axis second moment of area of UB 127x76x13, 55.7 cm^4 (section 7.2.4).
    Wel_m3, Wpl_m3 : float
        Minor-axis elastic (I / (b/2) = 14.7 cm^3) and plastic (22.6 cm^3,
        section 7.3.1) section moduli.
    fy_Pa : float
        Yield stress, 340 MPa (the stress at first yield, section 7.4).
    storey_height_m : float
        1.2 m (40 % scale, section 7.3.2).
    storey_stiffness_N_m : tuple of float
        Target linear storey stiffnesses, 702 and 693 N/mm (section 7.4).
    n_segments : int
        Column segments per storey.
    beam_mass_kg : float
        Floor beam with its connection plates and pins, kg (assumed).
    piston_mass_kg : float
        Actuator piston rod with its load cell, 11 kg (section 3.1.1).
    load_cell_stiffness_N_m, load_cell_damping_N_s_m : float
        The load-cell link between piston rod and beam pin (cell, clevis and
        pin; assumed 2e8 N/m, about 5 % of critical on the 690 Hz rod mode).
    column_mass_per_m_kg : float
        13 kg/m (UB 127x76x13).
    bearing_friction_N : float
        Rolling friction of the ball bearing under the second-floor beam (assumed).
    hinge_damping_s : float
        Stiffness-proportional damping time of the hinges, s (about 1 % of
        critical in the 26 Hz storey mode; assumed structural damping).
    timestep_s : float
        Physics step, s.
    ei_factor : tuple of float
        Per-storey factor on the column's flexural rigidity EI (the
        discrepancy workflow's ``stiffness_change``): the interior hinges and
        the half-segment column part of the end hinges of that storey are
        stiffened by it, the connection part is not; 1.0 = nominal.
    connection_stiffness_Nm_rad : tuple of float
        Per-storey rotational stiffness of an extra flexible connection, in
        series with each of the two end hinges of that storey (the
        discrepancy workflow's ``connection_flexibility``); ``inf`` = none.
    storey_fy_Pa : tuple of float or None
        Per-storey yield stress (first-yield moment ``fy Wel`` of that
        storey's hinges); ``None``: ``fy_Pa`` for both.
    """

    E_Pa: float = 207e9
    I_m4: float = 55.7e-8
    Wel_m3: float = 55.7e-8 / 0.038
    Wpl_m3: float = 22.6e-6
    fy_Pa: float = 340e6
    storey_height_m: float = 1.2
    storey_stiffness_N_m: tuple[float, float] = (702e3, 693e3)
    n_segments: int = 4
    beam_mass_kg: float = 14.0
    piston_mass_kg: float = 11.0
    load_cell_stiffness_N_m: float = 2e8
    load_cell_damping_N_s_m: float = 4.6e3
    column_mass_per_m_kg: float = 13.0
    bearing_friction_N: float = 2.0
    hinge_damping_s: float = 1.2e-4
    timestep_s: float = 1e-4
    ei_factor: tuple[float, float] = (1.0, 1.0)
    connection_stiffness_Nm_rad: tuple[float, float] = (math.inf, math.inf)
    storey_fy_Pa: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for key in ("E_Pa", "I_m4", "Wel_m3", "Wpl_m3", "fy_Pa", "storey_height_m",
                    "beam_mass_kg", "column_mass_per_m_kg", "timestep_s", "piston_mass_kg",
                    "load_cell_stiffness_N_m"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                raise ScenarioError(f"column.{key}", v, "must be a number > 0")
        c = self.load_cell_damping_N_s_m
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not c >= 0:
            raise ScenarioError("column.load_cell_damping_N_s_m", c, "must be a number >= 0")
        if not isinstance(self.n_segments, int) or not 2 <= self.n_segments <= 12:
            raise ScenarioError("column.n_segments", self.n_segments, "must be an int in 2..12")
        if self.Wpl_m3 <= self.Wel_m3:
            raise ScenarioError("column.Wpl_m3", self.Wpl_m3, "must exceed Wel_m3")
        for key in ("ei_factor", "connection_stiffness_Nm_rad", "storey_fy_Pa"):
            v = getattr(self, key)
            if v is None and key == "storey_fy_Pa":
                continue
            if (not isinstance(v, (tuple, list)) or len(v) != 2 or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and x > 0
                    and not math.isnan(x) for x in v)):
                raise ScenarioError(f"column.{key}", v, "must be two numbers > 0 (one per storey)")
            if key != "connection_stiffness_Nm_rad" and not all(math.isfinite(x) for x in v):
                raise ScenarioError(f"column.{key}", v, "must be finite")
        k_perfect = 12 * self.E_Pa * self.I_m4 / self.storey_height_m ** 3
        for k in self.storey_stiffness_N_m:
            if not 0 < k < k_perfect:
                raise ScenarioError("column.storey_stiffness_N_m", k,
                                    f"must be in (0, {k_perfect:.4g}) N/m (Eq. 7.1 limit)")

    def elastic_storey_stiffness_N_m(self, storey: int) -> float:
        """Linear stiffness of storey ``storey`` (0 or 1) of the hinge chain, N/m.

        ``1 / sum((h/2 - z)^2 / k)`` over its hinges: ``storey_stiffness_N_m``
        unless ``ei_factor`` or ``connection_stiffness_Nm_rad`` change it.
        """
        h = self.storey_height_m
        return 1.0 / sum((h / 2 - z) ** 2 / k for z, k in _hinges(self, storey))

    @property
    def perfect_storey_stiffness_N_m(self) -> float:
        """``12 EI / h^3``, the storey stiffness with perfect connections (Eq. 7.1)."""
        return 12 * self.E_Pa * self.I_m4 / self.storey_height_m ** 3

    def storey_first_yield_moment_Nm(self, storey: int) -> float:
        """``fy * Wel`` of storey ``storey`` (0 or 1), N.m (``storey_fy_Pa`` if set)."""
        fy = self.fy_Pa if self.storey_fy_Pa is None else self.storey_fy_Pa[storey]
        return fy * self.Wel_m3

    @property
    def first_yield_moment_Nm(self) -> float:
        """``fy * Wel``, N.m."""
        return self.fy_Pa * self.Wel_m3

    @property
    def plastic_moment_Nm(self) -> float:
        """``fy * Wpl``, N.m."""
        return self.fy_Pa * self.Wpl_m3


#: Load-cell link length (rod tip to beam pin), m; and x of the actuator body's rod end, m.
_LC_LENGTH_M = 0.1
_ACT_END_X = 0.455

# Iwan elements (stiffness fraction, yield rotation / first-yield rotation);
# the last one never yields (2 % strain hardening).
_IWAN = ((0.50, 1.0), (0.30, 1.6), (0.18, 3.0), (0.02, None))


def _hinges(cfg: ColumnRigConfig, storey: int) -> list[tuple[float, float]]:
    """(z within storey, stiffness N.m/rad) of each hinge of one storey, calibrated."""
    h, n = cfg.storey_height_m, cfg.n_segments
    a = h / n
    ei = cfg.E_Pa * cfg.I_m4
    zs = [i * a for i in range(n + 1)]
    interior = sum((h / 2 - z) ** 2 / (ei / a) for z in zs[1:-1])
    f_end = 1.0 / cfg.storey_stiffness_N_m[storey] - interior
    k_end = 2 * (h / 2) ** 2 / f_end
    k_int = ei / a
    f = cfg.ei_factor[storey]
    if f != 1.0:  # EI change: the column part of the end hinges and the interior hinges
        k_end = 1.0 / (1.0 / k_end - (a / 2) / ei + (a / 2) / (f * ei))
        k_int = f * ei / a
    kc = cfg.connection_stiffness_Nm_rad[storey]
    if math.isfinite(kc):  # an extra connection spring in series with each end hinge
        k_end = 1.0 / (1.0 / k_end + 1.0 / kc)
    return [(z, k_end if i in (0, n) else k_int) for i, z in enumerate(zs)]


def _xml(cfg: ColumnRigConfig) -> tuple[str, list[str]]:
    h, n = cfg.storey_height_m, cfg.n_segments
    a = h / n
    seg_mass = cfg.column_mass_per_m_kg * a
    body_open, tendons, hinge_names, beam_rot = [], [], [], [[], []]
    depth = 0
    for s in range(2):
        my = cfg.storey_first_yield_moment_Nm(s)
        for i, (_z, k) in enumerate(_hinges(cfg, s)):
            name = f"s{s + 1}h{i}"
            hinge_names.append(name)
            beam_rot[s].append(name)
            zb = 0.0 if (s == 0 and i == 0) else (a if i > 0 else 0.0)
            theta_y = my / k
            f0, c0 = _IWAN[0]
            joint = (f'<joint name="{name}" type="hinge" axis="0 1 0" stiffness="{f0 * k!r}" '
                     f'springyield="{c0 * theta_y!r}" damping="{cfg.hinge_damping_s * k!r}"/>')
            for e, (fe, ce) in enumerate(_IWAN[1:], start=1):
                y = f' springyield="{ce * theta_y!r}"' if ce is not None else ""
                tendons.append(f'<fixed name="{name}_iwan{e}" stiffness="{fe * k!r}"{y} '
                               f'springlength="0"><joint joint="{name}" coef="1"/></fixed>')
            if i < n:
                geom = (f'<geom type="box" size="0.038 0.0635 {a / 2!r}" pos="0 0 {a / 2!r}" '
                        f'mass="{seg_mass!r}" rgba="0.45 0.5 0.6 1"/>')
                body_open.append(f'<body name="{name}_seg" pos="0 0 {zb!r}">{joint}{geom}')
            else:
                beam = f"beam{s + 1}"
                geom = (f'<geom name="{beam}_geom" type="box" size="0.3 0.038 0.0635" '
                        f'mass="{cfg.beam_mass_kg!r}" rgba="0.7 0.45 0.2 1"/>')
                site = f'<site name="{beam}_pin" pos="0 0 0"/>'
                body_open.append(f'<body name="{beam}" pos="0 0 {zb!r}">{joint}{geom}{site}')
            depth += 1
        # parallelogram: absolute rotation of this floor beam held at zero
        terms = "".join(f'<joint joint="{j}" coef="1"/>' for j in beam_rot[0] + beam_rot[1][:])
        if s == 0:
            terms = "".join(f'<joint joint="{j}" coef="1"/>' for j in beam_rot[0])
        tendons.append(f'<fixed name="beam{s + 1}_rotation">{terms}</fixed>')
    chain = "".join(body_open) + "</body>" * depth
    ts = cfg.timestep_s
    acts = ""
    rods = links = ""
    for b in (1, 2):  # piston rod on a slide joint, its tip _LC_LENGTH_M short of the beam pin
        half = (_ACT_END_X + _LC_LENGTH_M) / 2
        rods += (f'<body name="act{b}_rod" pos="0 0 {b * h!r}">'
                 f'<joint name="act{b}_x" type="slide" axis="1 0 0"/>'
                 f'<geom name="act{b}_rod_geom" type="cylinder"'
                 f' size="0.025 {half - _LC_LENGTH_M!r}"'
                 f' pos="{-half!r} 0 0" euler="0 1.5708 0" mass="{cfg.piston_mass_kg!r}"'
                 f' rgba="0.75 0.75 0.78 1"/><site name="act{b}_tip" pos="{-_LC_LENGTH_M!r} 0 0"/>'
                 f'</body>')
        links += (f'<spatial name="act{b}_load_cell" stiffness="{cfg.load_cell_stiffness_N_m!r}" '
                  f'damping="{cfg.load_cell_damping_N_s_m!r}" springlength="{_LC_LENGTH_M!r}">'
                  f'<site site="act{b}_tip"/><site site="beam{b}_pin"/></spatial>')
        acts += (f'<motor name="act{b}_force" joint="act{b}_x" gear="1"/>'
                 f'<position name="act{b}_servo" site="beam{b}_pin" refsite="ref{b}" '
                 f'gear="1 0 0 0 0 0" kp="0" kv="0"/>')
    eq = "".join(f'<tendon tendon1="beam{b}_rotation" solref="{2 * ts!r} 1" '
                 f'solimp="0.99 0.9999 0.001"/>' for b in (1, 2))
    xml = f"""<mujoco model="column_rig">
  <compiler angle="radian"/>
  <option timestep="{ts!r}" gravity="0 0 0" integrator="Euler"><flag contact="disable"/></option>
  <default><geom contype="0" conaffinity="0"/></default>
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="1 -3 3" dir="-0.3 1 -0.5"/>
    <geom name="reaction_floor" type="box" size="0.4 0.3 0.05" pos="0 0 -0.05" rgba=".4 .4 .4 1"/>
    <site name="ref1" pos="0 0 {h!r}"/><site name="ref2" pos="0 0 {2 * h!r}"/>
    <site name="ball_anchor" pos="-5 0 {2 * h!r}"/>
    <geom name="act1_body" type="cylinder" size="0.06 0.345" pos="-0.8 0 {h!r}"
     euler="0 1.5708 0" rgba="0.2 0.35 0.7 1"/>
    <geom name="act2_body" type="cylinder" size="0.06 0.345" pos="-0.8 0 {2 * h!r}"
     euler="0 1.5708 0" rgba="0.2 0.35 0.7 1"/>
    {chain}
    {rods}
  </worldbody>
  <tendon>{"".join(tendons)}{links}
    <spatial name="ball_bearing" frictionloss="{cfg.bearing_friction_N!r}"
     solreffriction="{2 * ts!r} 1" solimpfriction="0.99 0.9999 0.001">
      <site site="ball_anchor"/><site site="beam2_pin"/></spatial>
  </tendon>
  <equality>{eq}</equality>
  <actuator>{acts}</actuator>
</mujoco>
"""
    return xml, hinge_names


class ColumnRig:
    """MuJoCo model of the two-storey column specimen (chapter 7, Figure 7.1).

    Interface points ``"act1"`` (first-floor beam) and ``"act2"``
    (second-floor beam).  Readouts: ``"actN.disp_m"`` (beam displacement
    along x), ``"actN.piston_m"`` (piston-rod displacement, the actuator
    LVDT), ``"actN.load_cell_N"`` (load-cell force on the beam, +x),
    ``"actN.force_N"`` (everything the actuator applies to the beam, +x:
    the load cell plus the kinematic servo when one is on),
    ``"storeyN.drift_m"``, ``"max_plastic_rotation_rad"``,
    ``"storeyN.plastic_rotation_rad"`` (largest plastic rotation of the
    hinges of storey N, joint springs and Iwan tendons; 0 while elastic).

    Parameters
    ----------
    config : ColumnRigConfig, optional
    """

    def __init__(self, config: ColumnRigConfig | None = None) -> None:
        self.config = config or ColumnRigConfig()
        if not isinstance(self.config, ColumnRigConfig):
            raise ScenarioError("column.config", config, "must be a ColumnRigConfig")
        self.xml, self._hinges = _xml(self.config)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._site = {a: m.site(f"beam{i}_pin").id for i, a in enumerate(self.interface_names, 1)}
        self._motor = {a: m.actuator(f"{a}_force").id for a in self.interface_names}
        self._servo = {a: m.actuator(f"{a}_servo").id for a in self.interface_names}
        self._joint = {a: m.joint(f"{a}_x") for a in self.interface_names}
        self._load_cells = {a: self._make_load_cell(a) for a in self.interface_names}
        self._moving: dict[str, tuple[float, float, float, float]] = {}
        self._kp = 2e8
        self._kv = 2 * math.sqrt(self._kp * self.config.beam_mass_kg)
        mujoco.mj_forward(m, self.data)
        self._x0 = {a: float(self.data.site_xpos[s][0]) for a, s in self._site.items()}

    interface_names = ("act1", "act2")

    def _make_load_cell(self, name: str):
        """``load_cell(data) -> N``: compression of the rod-to-beam link, +x on the beam.

        MuJoCo leaves ``ten_length``/``ten_J`` at the state before the last
        step; the semi-implicit Euler update ``q += dt * qvel`` brings the
        length to the current state to first order:
        ``L = ten_length + dt * J qvel``, ``F = -(k (L - L0) + c J qvel)``.
        """
        m, cfg = self.model, self.config
        t = m.tendon(f"{name}_load_cell").id
        adr, nnz = int(m.ten_J_rowadr[t]), int(m.ten_J_rownnz[t])
        cols = np.array(m.ten_J_colind[adr:adr + nnz], dtype=int)
        k, c = cfg.load_cell_stiffness_N_m, cfg.load_cell_damping_N_s_m
        dt = float(m.opt.timestep)

        def load_cell(data: mujoco.MjData) -> float:
            rate = float(data.ten_J[adr:adr + nnz] @ data.qvel[cols])
            ext = float(data.ten_length[t]) + dt * rate - _LC_LENGTH_M
            return -(k * ext + c * rate)

        return load_cell

    def actuator_handle(self, name: str) -> ActuatorHandle:
        """Resolved addresses of one actuator for the transfer layer's hot loop.

        Same contract as :meth:`vlab.rigs.carriage.CarriageRig.actuator_handle`,
        plus ``load_cell``.

        Returns
        -------
        ActuatorHandle
            ``qpos``/``dof`` addresses of the piston-rod slide joint, ``ctrl``
            index of its force motor, ``load_cell_mass_kg`` (0: the cell's
            reacting mass is lumped into the beam), ``wq``/``wv`` (length
            nq/nv) -- the link force linearised at rest, ``wq @ qpos + wv @
            qvel`` (N, +x on the beam; small-rotation only) -- and
            ``load_cell``, a callable ``load_cell(data) -> N`` giving the
            exact link force at the current state, which the plant uses
            instead of the linearisation.
        """
        self._check(name)
        m, d, cfg = self.model, self.data, self.config
        j = self._joint[name]
        t = m.tendon(f"{name}_load_cell").id
        q_save, v_save = d.qpos.copy(), d.qvel.copy()
        d.qpos[:] = m.qpos0
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        J = np.zeros(m.nv)
        adr, nnz = int(m.ten_J_rowadr[t]), int(m.ten_J_rownnz[t])
        J[m.ten_J_colind[adr:adr + nnz]] = d.ten_J[adr:adr + nnz]
        d.qpos[:], d.qvel[:] = q_save, v_save
        mujoco.mj_forward(m, d)
        # F = -(k (L - L0) + c Ldot), L - L0 ~ J q (hinge and slide joints: nq = nv)
        return ActuatorHandle(qpos=int(j.qposadr[0]), dof=int(j.dofadr[0]),
                              ctrl=self._motor[name], load_cell_mass_kg=0.0,
                              wq=-cfg.load_cell_stiffness_N_m * J,
                              wv=-cfg.load_cell_damping_N_s_m * J,
                              load_cell=self._load_cells[name])

    def interface_stiffness(self, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Linear stiffness (N/m) and damping (N s/m) of the specimen at the beams.

        The column over the two storeys with the beam rotations held
        (section 7.2.4): ``[[k1 + k2, -k2], [-k2, k2]]`` with the storey
        stiffnesses 702 / 693 N/mm (section 7.4); damping the hinges'
        stiffness-proportional ``hinge_damping_s * K``.  Rows/columns of
        ``names``, the other beam held.  This is what the integrators that
        need ``K_phys`` (Chang, OSM) use, not the load-cell link stiffness.
        """
        for n in names:
            self._check(n)
        cfg = self.config
        if cfg.ei_factor == (1.0, 1.0) and all(map(math.isinf, cfg.connection_stiffness_Nm_rad)):
            k1, k2 = cfg.storey_stiffness_N_m
        else:  # a changed column or connection (vlab.discrepancy.column)
            k1, k2 = (cfg.elastic_storey_stiffness_N_m(s) for s in (0, 1))
        K = np.array([[k1 + k2, -k2], [-k2, k2]])
        idx = [self.interface_names.index(n) for n in names]
        K = K[np.ix_(idx, idx)]
        return K, self.config.hinge_damping_s * K

    @property
    def timestep_s(self) -> float:
        """Physics step, s."""
        return float(self.model.opt.timestep)

    @property
    def time_s(self) -> float:
        """Simulated time, s."""
        return float(self.data.time)

    def _check(self, name: str) -> None:
        if name not in self._site:
            raise ScenarioError("column.interface", name, f"choose from {self.interface_names}")

    def apply_actuator_force(self, name: str, force_N: float) -> None:
        """Hydraulic force on a floor beam, N along +x (held until changed)."""
        self._check(name)
        self.data.ctrl[self._motor[name]] = force_N

    def prescribe(self, name: str, disp_m: float, vel_m_s: float = 0.0,
                  acc_m_s2: float = 0.0) -> None:
        """Drive a beam along a set point through a stiff position servo (2e8 N/m).

        Same kinematics as :meth:`vlab.rigs.carriage.CarriageRig.prescribe`:
        from now on the set point is ``x(t) = x0 + v0 dt + a0 dt^2 / 2`` with
        velocity ``v(t) = v0 + a0 dt`` (``dt`` from the time of this call);
        the velocity is fed forward (the servo's set point leads by
        :attr:`servo_lead_s` times it), so the beam follows a moving target
        without the servo's velocity lag.  Unlike the carriage's rod, the beam
        follows through the servo, not exactly: its tracking error is about
        ``m a / kp`` (0.7 um for a 14 kg beam at 10 m/s^2).

        Parameters
        ----------
        name : str
            Interface point (``"act1"``, ``"act2"``).
        disp_m, vel_m_s, acc_m_s2 : float
            Displacement (m), velocity (m/s) and acceleration (m/s^2) now.
        """
        self._check(name)
        for key, val in (("disp_m", disp_m), ("vel_m_s", vel_m_s), ("acc_m_s2", acc_m_s2)):
            if not math.isfinite(val):
                raise ScenarioError(f"prescribe.{key}", val, "must be finite")
        i = self._servo[name]
        self.model.actuator_gainprm[i, 0] = self._kp
        self.model.actuator_biasprm[i, 1:3] = (-self._kp, -self._kv)
        self.data.ctrl[i] = disp_m + self.servo_lead_s * vel_m_s if vel_m_s else disp_m
        if vel_m_s or acc_m_s2:  # a moving set point: updated every physics step
            self._moving[name] = (self.time_s, float(disp_m), float(vel_m_s), float(acc_m_s2))
        else:
            self._moving.pop(name, None)

    def _impose(self) -> None:
        """Set points of the moving prescriptions at the current time."""
        lead, d = self.servo_lead_s, self.data
        for a, (t0, x0, v0, a0) in self._moving.items():
            dt = d.time - t0
            v = v0 + a0 * dt
            x = x0 + v0 * dt + 0.5 * a0 * dt * dt
            d.ctrl[self._servo[a]] = x + lead * v if v else x

    @property
    def servo_lead_s(self) -> float:
        """Velocity feed-forward time of the beam position servos, ``kv / kp`` (s)."""
        return self._kv / self._kp

    def release(self, name: str) -> None:
        """Switch the servo of ``name`` off (force control only)."""
        self._check(name)
        self._moving.pop(name, None)
        i = self._servo[name]
        self.model.actuator_gainprm[i, 0] = 0.0
        self.model.actuator_biasprm[i, 1:3] = 0.0
        self.data.ctrl[i] = 0.0

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps (moving set points updated before each)."""
        if not self._moving:
            mujoco.mj_step(self.model, self.data, nstep=int(n))
            return
        for _ in range(int(n)):
            self._impose()
            mujoco.mj_step(self.model, self.data)

    def read(self, name: str) -> float:
        """One named readout, SI units (see class docstring)."""
        d = self.data
        if name.endswith(".disp_m") and name[:-7] in self._site:
            a = name[:-7]
            return float(d.site_xpos[self._site[a]][0]) - self._x0[a]
        if name.endswith(".force_N") and name[:-8] in self._site:
            a = name[:-8]
            return self._load_cells[a](d) + float(d.actuator_force[self._servo[a]])
        if name.endswith(".load_cell_N") and name[:-12] in self._site:
            return self._load_cells[name[:-12]](d)
        if name.endswith(".piston_m") and name[:-9] in self._site:
            return float(d.qpos[self._joint[name[:-9]].qposadr[0]])
        if name == "storey1.drift_m":
            return self.read("act1.disp_m")
        if name == "storey2.drift_m":
            return self.read("act2.disp_m") - self.read("act1.disp_m")
        if name == "max_plastic_rotation_rad":
            return float(np.max(np.abs(d.plastic))) if d.plastic.size else 0.0
        if name in ("storey1.plastic_rotation_rad", "storey2.plastic_rotation_rad"):
            adr = self._plastic_adr()[int(name[6]) - 1]
            return float(np.max(np.abs(d.plastic[adr]))) if adr.size else 0.0
        raise ScenarioError("column.readout", name, "unknown readout")

    def _plastic_adr(self) -> tuple[np.ndarray, np.ndarray]:
        """Addresses in ``data.plastic`` of each storey's hinges (joint springs, Iwan tendons)."""
        cached = getattr(self, "_plastic_adr_cache", None)
        if cached is not None:
            return cached
        m = self.model
        out = []
        for s in (1, 2):
            adr = [int(m.jnt_plasticadr[m.joint(h).id]) for h in self._hinges
                   if h.startswith(f"s{s}h")]
            adr += [int(m.tendon_plasticadr[t]) for t in range(m.ntendon)
                    if m.tendon(t).name.startswith(f"s{s}h")]
            out.append(np.array([a for a in adr if a >= 0], dtype=int))
        self._plastic_adr_cache = (out[0], out[1])
        return self._plastic_adr_cache

    def measure(self) -> dict[str, float]:
        """All readouts."""
        names = [f"{a}.{q}" for a in self.interface_names
                 for q in ("disp_m", "piston_m", "load_cell_N", "force_N")]
        names += ["storey1.drift_m", "storey2.drift_m", "max_plastic_rotation_rad"]
        return {k: self.read(k) for k in names}

    def reset(self) -> None:
        """Rest state, no plastic deformation, servos off, zero forces."""
        mujoco.mj_resetData(self.model, self.data)
        for a in self.interface_names:
            self.release(a)
        mujoco.mj_forward(self.model, self.data)
