"""MJCF composition of the three-carriage rig (sections 3.2-3.3, Figure 3.4).

:func:`build_carriage_mjcf` turns a :class:`~vlab.rigs.params.CarriageRigConfig`
into MJCF text plus in-memory mesh assets and a :class:`RigLayout` that
records which MuJoCo names belong to which rig part.  The Python class
:class:`vlab.rigs.carriage.CarriageRig` is the only place that uses these
names; the rest of vlab talks to named interface points.

Modelling choices
-----------------
* Carriages and piston rods are bodies on ``slide`` joints along x.
  qpos0 = 0 is the rest position of every spring, so joint position is the
  LVDT displacement.
* Springs are ``fixed`` tendons (coef -1 on the left node, +1 on the right)
  with ``stiffness`` (spring rate) and ``damping`` (relative damping); an end
  on a fixed support simply drops that joint.
* Bearings: joint ``frictionloss`` (Coulomb) and joint ``damping``
  (absolute viscous damping), with a stiff friction constraint
  (``solreffriction``) so that stiction does not creep.
* Optional hidden effects for the model-discrepancy workflow: a hardening
  term (tendon stiffness polynomial), free play (dead-band
  ``springlength``), a parallel Jenkins element (``springyield`` tendon)
  per spring, and a gapped stop between a carriage and the frame (a
  dead-band spring on the carriage joint).  Absent by default.
* The gapped spring of test B (section 5.3.3) is a 2 kg spring end plate on
  its own slide joint (the anti-buckling slider, with ``frictionloss``),
  held by the spring to the stationary platform, and touched by the
  carriage through a one-sided tendon limit (``range="-10 gap"``, a stiff,
  critically damped soft constraint with a time constant of two physics
  steps) that pushes only once the gap has closed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vlab.rigs import geometry
from vlab.rigs.params import LOAD_CELL_REACTING_MASS_KG, CarriageRigConfig

__all__ = ["RigLayout", "build_carriage_mjcf", "GAP_PLATE_MASS_KG"]

#: Mass of the gapped-spring end plate and slider carriage, kg (assumed).
GAP_PLATE_MASS_KG = 2.0
_PITCH_M = 0.9  # carriage centre spacing along x, m
_HALF_PLATE_M = 0.25
_Z_M = 0.35  # height of the spring line, m


@dataclass
class RigLayout:
    """Names that the builder gave to each rig part.

    Attributes
    ----------
    nodes : list of str or None
        Joint name of each chain node (end 1, carriages, end 2); ``None`` for
        a fixed or free end.
    carriages, actuators : list of str
        Body names (``carriage1``..., ``act1``/``act2``).
    springs : list of (str, int, int) or None
        Tendon name and the node indices it links, per spring slot.
    gap : dict or None
        Gapped-spring names: plate joint, spring tendon, contact tendon,
        carriage node index and the sign of compression.
    meshes : dict
        Body name -> list of (mesh name, trimesh) drawn on that body.
    hysteresis : dict
        Spring name -> name of its parallel Jenkins (``springyield``) tendon.
    stops : dict
        Carriage name -> name of its gapped stop tendon (dead-band spring).
    """

    nodes: list = field(default_factory=list)
    carriages: list = field(default_factory=list)
    actuators: list = field(default_factory=list)
    springs: list = field(default_factory=list)
    gap: dict | None = None
    meshes: dict = field(default_factory=dict)
    hysteresis: dict = field(default_factory=dict)
    stops: dict = field(default_factory=dict)


def _geom(name: str, mesh: str | None, prim: str, mass: float | None = None,
          pos: str = "0 0 0", rgba: str = "0.6 0.6 0.65 1", quat: str = "1 0 0 0",
          use_mesh: bool = True) -> str:
    m = f' mass="{mass!r}"' if mass is not None else ""
    if use_mesh and mesh:
        shape = f'type="mesh" mesh="{mesh}" pos="{pos}" quat="{quat}"'
    else:
        shape = prim if "pos=" in prim else f'{prim} pos="{pos}"'
    return f'<geom name="{name}" {shape} rgba="{rgba}"{m} contype="0" conaffinity="0"/>'


@dataclass
class _Parts:
    """The MJCF fragments being composed, in document order, and the layout that names them."""

    cfg: CarriageRigConfig
    meshes: bool
    xs: list[float]
    lay: RigLayout = field(default_factory=RigLayout)
    world: list[str] = field(default_factory=list)
    bodies: list[str] = field(default_factory=list)
    tendons: list[str] = field(default_factory=list)
    lib: dict[str, object] = field(default_factory=dict)

    def add_mesh(self, body: str, name: str, mesh) -> str:
        """Register ``mesh`` as asset ``name`` drawn on ``body``."""
        self.lib[name] = mesh
        self.lay.meshes.setdefault(body, []).append((name, mesh))
        return name

    def geom(self, *args, **kw) -> str:
        """:func:`_geom` with this model's mesh switch."""
        return _geom(*args, use_mesh=self.meshes, **kw)


_GREY, _STEEL, _BLUE = "0.55 0.57 0.6 1", "0.75 0.76 0.78 1", "0.2 0.35 0.7 1"


def _actuator_end(p: _Parts, e: int, end, x: float) -> None:
    """Actuator ``e`` at chain end x: body (world), piston rod on a slide joint, load cell."""
    sgn = -1.0 if e == 1 else 1.0  # direction pointing away from the rig
    flip = "1 0 0 0" if e == 1 else "0 0 0 1"
    name = f"act{e}"
    tip = x - sgn * 0.0
    p.lay.nodes.append(f"{name}_x")
    p.lay.actuators.append(name)
    p.add_mesh("world", "actuator_body", geometry.actuator_body())
    p.world.append(p.geom(f"{name}_body", "actuator_body",
                          'type="cylinder" size="0.06 0.345" euler="0 90 0"',
                          pos=f"{tip + sgn * 0.645:.4f} 0 {_Z_M}", rgba=_BLUE))
    p.add_mesh(name, "piston_rod", geometry.piston_rod())
    rod = p.geom(f"{name}_rod", "piston_rod",
                 f'type="capsule" fromto="0 0 0 {sgn * 0.3} 0 0" size="0.022"',
                 mass=end.rod_mass_kg, rgba=_STEEL, quat=flip)
    lc = ""
    if end.load_cell:  # the 0.23 kg reacting mass of section 3.2.5
        p.add_mesh(f"{name}_loadcell", "load_cell", geometry.load_cell())
        lc = (f'<body name="{name}_loadcell">'
              + p.geom(f"{name}_lc", "load_cell",
                       'type="cylinder" size="0.045 0.02" '
                       f'pos="{-sgn * 0.02} 0 0" euler="0 90 0"',
                       mass=LOAD_CELL_REACTING_MASS_KG, rgba="0.8 0.6 0.2 1", quat=flip)
              + f'<site name="{name}_lc_site"/></body>')
    tip_x = -sgn * (0.04 if end.load_cell else 0.0)
    tip_site = f'<site name="{name}_tip" pos="{tip_x} 0 0"/>'
    p.bodies.append(
        f'<body name="{name}" pos="{tip:.4f} 0 {_Z_M}">'
        f'<joint name="{name}_x" type="slide" axis="1 0 0"/>{rod}{lc}{tip_site}</body>')
    p.lay.meshes.setdefault("_sites", {})[e] = f"{name}_tip"


def _support_end(p: _Parts, e: int, end, x: float) -> None:
    """A fixed support (a block and the spring's anchor site) or a free end (nothing)."""
    sgn = -1.0 if e == 1 else 1.0
    p.lay.nodes.append(None)
    if end.kind == "fixed":
        p.add_mesh("world", "support_block", geometry.support_block())
        p.world.append(p.geom(f"support{e}", "support_block", 'type="box" size="0.04 0.15 0.125"',
                              pos=f"{x:.4f} 0 {_Z_M}", rgba=_GREY))
        p.world.append(f'<site name="support{e}_site" pos="{x + sgn * 0.04:.4f} 0 {_Z_M}"/>')
        p.lay.meshes.setdefault("_sites", {})[e] = f"support{e}_site"


def _carriage(p: _Parts, i: int, c) -> None:
    """Carriage ``i``: plate and ballast on a slide joint with bearing friction and damping."""
    name, x = f"carriage{i}", p.xs[i]
    p.lay.nodes.append(f"{name}_x")
    p.lay.carriages.append(name)
    p.add_mesh(name, "carriage_plate", geometry.carriage_plate())
    geoms = [p.geom(f"{name}_plate", "carriage_plate", 'type="box" size="0.25 0.225 0.015"',
                    mass=c.body_mass_kg, rgba=_GREY)]
    for j, mb in enumerate(c.ballast_kg):
        mname = f"ballast{j}"
        p.add_mesh(name, mname, geometry.ballast_plate(j))
        geoms.append(p.geom(f"{name}_ballast{j + 1}", mname,
                            'type="box" size="0.18 0.15 0.011" '
                            f'pos="0 0 {0.026 + 0.024 * j:.3f}"', mass=mb,
                            rgba="0.35 0.36 0.4 1"))
    p.bodies.append(
        f'<body name="{name}" pos="{x:.4f} 0 {_Z_M}">'
        f'<joint name="{name}_x" type="slide" axis="1 0 0" '
        f'frictionloss="{c.friction_N!r}" damping="{c.damping_N_s_m!r}"/>'
        + "".join(geoms)
        + f'<site name="{name}_acc_site"/>'
        f'<site name="{name}_sL" pos="{-_HALF_PLATE_M} 0 0"/>'
        f'<site name="{name}_sR" pos="{_HALF_PLATE_M} 0 0"/></body>')
    p.add_mesh("world", "plinth", geometry.support_block(0.3))
    p.world.append(p.geom(f"{name}_plinth", "plinth", 'type="box" size="0.04 0.15 0.15"',
                          pos=f"{x:.4f} 0 {_Z_M - 0.1:.3f}", rgba=_GREY,
                          quat="0.7071068 0 0 0.7071068"))
    p.add_mesh("world", "shaft", geometry.shaft())
    for sy in (-0.16, 0.16):
        p.world.append(p.geom(f"{name}_shaft{'L' if sy < 0 else 'R'}", "shaft",
                              'type="cylinder" size="0.02 0.3" euler="0 90 0"',
                              pos=f"{x:.4f} {sy} {_Z_M - 0.075:.3f}", rgba=_STEEL))


def _gapped_spring(p: _Parts, s_i: int, spec) -> None:
    """The gapped spring of test B (section 5.3.3): end plate on a slider, one-sided contact."""
    p.lay.springs.append(None)
    a, b = s_i, s_i + 1
    cnode = b if a == 0 else a  # carriage node
    comp = -1.0 if a == 0 else 1.0  # carriage motion that closes the gap
    xp = p.xs[cnode] + comp * (_HALF_PLATE_M + 0.1)
    p.add_mesh("gap_plate", "gap_plate", geometry.support_block(0.12))
    p.bodies.append(
        f'<body name="gap_plate" pos="{xp:.4f} 0 {_Z_M}">'
        f'<joint name="gap_plate_x" type="slide" axis="1 0 0" '
        f'frictionloss="{spec.slider_friction_N!r}"/>'
        + p.geom("gap_plate_geom", "gap_plate", 'type="box" size="0.04 0.15 0.06"',
                 mass=GAP_PLATE_MASS_KG, rgba="0.7 0.3 0.3 1")
        + '<site name="gap_plate_site"/></body>')
    p.tendons.append(
        f'<fixed name="gap_spring" stiffness="{spec.stiffness_N_m!r}" '
        f'damping="{spec.damping_N_s_m!r}" springlength="0">'
        f'<joint joint="gap_plate_x" coef="1"/></fixed>')
    p.tendons.append(
        f'<fixed name="gap_contact" limited="true" range="-10 {spec.gap_m!r}" '
        f'solreflimit="{2 * p.cfg.timestep_s!r} 1" solimplimit="0.99 0.9999 0.001">'
        f'<joint joint="{p.lay.nodes[cnode]}" coef="{comp!r}"/>'
        f'<joint joint="gap_plate_x" coef="{-comp!r}"/></fixed>')
    p.lay.gap = {"plate": "gap_plate_x", "spring": "gap_spring", "contact": "gap_contact",
                 "node": cnode, "compression_sign": comp, "spec": spec}


def _spring_tendon(p: _Parts, s_i: int, spec) -> None:
    """Spring slot ``s_i``: a fixed tendon (hardening, free play) and its Jenkins element."""
    a, b = s_i, s_i + 1
    name = f"spring{s_i + 1}"
    joints = ""
    for node, coef in ((a, -1), (b, 1)):
        if p.lay.nodes[node] is not None:
            joints += f'<joint joint="{p.lay.nodes[node]}" coef="{coef}"/>'
    stiff = f"{spec.stiffness_N_m!r}"
    if spec.cubic_N_m3 > 0:  # tension k e + k3 e^3 (stiffness polynomial)
        stiff += f" 0 {spec.cubic_N_m3!r}"
    rest = "0"
    if spec.backlash_m > 0:  # dead band: no elastic force inside the free play
        rest = f"{-0.5 * spec.backlash_m!r} {0.5 * spec.backlash_m!r}"
    p.tendons.append(f'<fixed name="{name}" stiffness="{stiff}" '
                     f'damping="{spec.damping_N_s_m!r}" springlength="{rest}">{joints}</fixed>')
    if spec.hysteresis_slip_N > 0:  # parallel Jenkins element, yield in length units
        kh = spec.hysteresis_stiffness_N_m
        p.tendons.append(f'<fixed name="{name}_hyst" stiffness="{kh!r}" '
                         f'springyield="{spec.hysteresis_slip_N / kh!r}" '
                         f'springlength="0">{joints}</fixed>')
        p.lay.hysteresis[name] = f"{name}_hyst"
    p.lay.springs.append((name, a, b))


def _carriage_stops(p: _Parts) -> None:
    """Gapped stops between a carriage and the frame (dead-band springs on its joint)."""
    for i, c in enumerate(p.cfg.carriages, start=1):
        if c.stop_gap_m is None:
            continue
        g = c.stop_gap_m
        band = {1: f"-10 {g!r}", -1: f"{-g!r} 10", 0: f"{-g!r} {g!r}"}[c.stop_side]
        p.tendons.append(f'<fixed name="carriage{i}_stop" stiffness="{c.stop_stiffness_N_m!r}" '
                         f'springlength="{band}"><joint joint="carriage{i}_x" coef="1"/></fixed>')
        p.lay.stops[f"carriage{i}"] = f"carriage{i}_stop"


def _spring_envelopes(p: _Parts) -> None:
    """Spring envelopes drawn as spatial tendons (visual only, no force); meshes only."""
    sites = p.lay.meshes.pop("_sites", {})
    if not p.meshes:
        return
    n = len(p.cfg.carriages)

    def site_of(node: int, side: str) -> str | None:
        if node == 0:
            return sites.get(1)
        if node == n + 1:
            return sites.get(2)
        return f"carriage{node}_s{side}"

    for s_i, spec in enumerate(p.cfg.springs):
        if spec is None:
            continue
        a_site, b_site = site_of(s_i, "R"), site_of(s_i + 1, "L")
        if spec.gap_m is not None:
            if s_i == 0:
                a_site, b_site = sites.get(1), None
            else:
                b_site, a_site = sites.get(2), None
            # visual spring between plate and platform
            a_site = a_site or "gap_plate_site"
            b_site = b_site or "gap_plate_site"
        if a_site and b_site:
            p.tendons.append(f'<spatial name="viz_spring{s_i + 1}" width="0.028" '
                             f'rgba="0.85 0.75 0.2 1"><site site="{a_site}"/>'
                             f'<site site="{b_site}"/></spatial>')


def _actuators(lay: RigLayout) -> str:
    """One force motor per piston rod (the hydraulic force)."""
    return "".join(f'<motor name="{a}_force" joint="{a}_x" gear="1"/>' for a in lay.actuators)


def _sensors(lay: RigLayout) -> str:
    """LVDT and accelerometer per carriage, LVDT per actuator (section 3.2.4)."""
    sens = "".join(f'<jointpos name="{c}_lvdt" joint="{c}_x"/>'
                   f'<accelerometer name="{c}_accelerometer" site="{c}_acc_site"/>'
                   for c in lay.carriages)
    return sens + "".join(f'<jointpos name="{a}_lvdt" joint="{a}_x"/>' for a in lay.actuators)


def _document(p: _Parts) -> str:
    """The MJCF document around the composed fragments."""
    asset = "".join(f'<mesh name="{k}" file="{k}.stl"/>' for k in p.lib) if p.meshes else ""
    ts = p.cfg.timestep_s
    return f"""<mujoco model="{p.cfg.name}">
  <compiler angle="degree"/>
  <option timestep="{ts!r}" integrator="Euler">
    <flag contact="disable"/>
  </option>
  <default>
    <joint solreffriction="{2 * ts!r} 1" solimpfriction="0.99 0.9999 0.001"/>
  </default>
  <visual><global offwidth="640" offheight="480"/></visual>
  <asset>{asset}
    <texture name="grid" type="2d" builtin="checker" rgb1=".25 .26 .28" rgb2=".3 .31 .33"
     width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0.9 -1.5 3" dir="0 0.4 -1" diffuse="0.9 0.9 0.9"/>
    <geom name="floor" type="plane" size="4 2 0.1" material="floor" contype="0" conaffinity="0"/>
    {"".join(p.world)}
    {"".join(p.bodies)}
  </worldbody>
  <tendon>{"".join(p.tendons)}</tendon>
  <actuator>{_actuators(p.lay)}</actuator>
  <sensor>{_sensors(p.lay)}</sensor>
</mujoco>
"""


def build_carriage_mjcf(cfg: CarriageRigConfig, *, meshes: bool = True
                        ) -> tuple[str, dict[str, bytes], RigLayout]:
    """Compose the MJCF model of one rig configuration (Figure 3.4).

    The chain in x order: end 1 (actuator or support), the carriages, end 2;
    then the springs (tendons, or the gapped spring of test B), the
    carriage stops, the visual spring envelopes, the motors and sensors.

    Parameters
    ----------
    cfg : CarriageRigConfig
        Validated configuration.
    meshes : bool
        Draw the trimesh geometry (assets returned in the dict); ``False``
        gives a primitive-only model that loads without assets.

    Returns
    -------
    xml : str
        MJCF text.
    assets : dict of str to bytes
        Binary STL meshes referenced by ``xml``.
    layout : RigLayout
        Names of the parts, for :class:`~vlab.rigs.carriage.CarriageRig`.
    """
    p = _Parts(cfg, meshes, [_PITCH_M * k for k in range(len(cfg.carriages) + 2)])
    for e, (end, x) in enumerate(((cfg.ends[0], p.xs[0]), (cfg.ends[1], p.xs[-1])), start=1):
        (_actuator_end if end.kind == "actuator" else _support_end)(p, e, end, x)
        if e == 1:  # the carriages sit between the two ends
            for i, c in enumerate(cfg.carriages, start=1):
                _carriage(p, i, c)
    for s_i, spec in enumerate(cfg.springs):
        if spec is None:
            p.lay.springs.append(None)
        elif spec.gap_m is not None:
            _gapped_spring(p, s_i, spec)
        else:
            _spring_tendon(p, s_i, spec)
    _carriage_stops(p)
    _spring_envelopes(p)
    assets = {f"{k}.stl": geometry.stl_bytes(v) for k, v in p.lib.items()} if meshes else {}
    return _document(p), assets, p.lay
