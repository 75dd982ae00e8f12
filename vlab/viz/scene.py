"""3D scene of a run: rig geometry, rig motion and the numerical stick model.

Pure numpy/scipy/trimesh (no Rerun): :mod:`vlab.viz.recording` logs what
this module computes.

* :func:`rig_scene` reads the geometry of a MuJoCo rig (the carriage rig,
  the column rig, or any object with a compiled ``model``): every geom of
  the compiled model -- the rig's trimesh meshes exactly as MuJoCo placed
  them (``mesh_vert``/``mesh_face`` with ``geom_pos``/``geom_quat``, since
  MuJoCo re-centres meshes at compile time), primitive geoms turned into
  trimesh solids -- grouped by body, and the springs (two-site spatial
  tendons, drawn with the rig's unit-length ``"spring"`` mesh of
  :meth:`meshes` when it has one).
* :class:`RigTrajectory` holds body poses and spring forces over time and
  converts to/from the ``rig_*`` keys of ``timeseries.npz``;
  :func:`sample_rig` takes one frame from a rig (``body_poses()`` and the
  ``"<spring>.force_N"`` readouts).
* :func:`column_scene` is :func:`rig_scene` of the column rig with its
  load-cell links as the springs and the two pinned bars of the
  parallelogram (Figure 7.1, not in the MJCF: there they are a rotation
  constraint) added as :class:`SpringPart` ends on the floor beams.
* :func:`stick_model` draws the numerical substructure as a vertical stick:
  one level per DOF (storey or mass), lateral displacement magnified.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

__all__ = [
    "MeshPart",
    "SpringPart",
    "RigScene",
    "RigTrajectory",
    "rig_scene",
    "column_scene",
    "body_poses",
    "sample_rig",
    "spring_frames",
    "stick_model",
    "magnification_for",
    "quat_x_to",
]

# mjtGeom values (MuJoCo 2.x-4.x): plane, hfield, sphere, capsule, ellipsoid, cylinder, box, mesh
_PLANE, _HFIELD, _SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH = range(8)
_WRAP_SITE = 3  # mjtWrap.mjWRAP_SITE


@dataclass(frozen=True)
class MeshPart:
    """One geom: a triangle mesh fixed to a body.

    Attributes
    ----------
    name, body : str
        Geom name and body name (``"world"`` for the static parts).
    vertices : ndarray, (V, 3)
        Vertex positions in the geom frame (m).
    faces : ndarray, (F, 3)
        Triangle vertex indices.
    pos : ndarray, (3,)
        Geom position in the body frame (m).
    quat : ndarray, (4,)
        Geom orientation in the body frame, (w, x, y, z).
    rgba : ndarray, (4,)
        Colour, 0..1.
    """

    name: str
    body: str
    vertices: np.ndarray
    faces: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    rgba: np.ndarray


@dataclass(frozen=True)
class SpringPart:
    """A spring between two points fixed to bodies (local positions in m)."""

    name: str
    body_a: str
    local_a: np.ndarray
    body_b: str
    local_b: np.ndarray


@dataclass
class RigScene:
    """Static description of a rig for drawing.

    Attributes
    ----------
    parts : list of MeshPart
    springs : list of SpringPart
    spring_mesh : tuple (vertices, faces) or None
        Unit-length spring along +x, stretched between the two ends.
    rest_poses : dict
        Body -> (position (3,), quaternion wxyz (4,)) at rest.
    bars : list of SpringPart
        Rigid pinned bars between two bodies (the column rig's parallelogram).
    bar_mesh : tuple (vertices, faces) or None
        Unit-length bar along +x, stretched between the two pins.
    """

    parts: list[MeshPart]
    springs: list[SpringPart]
    spring_mesh: tuple[np.ndarray, np.ndarray] | None
    rest_poses: dict[str, tuple[np.ndarray, np.ndarray]]
    bars: list[SpringPart] = field(default_factory=list)
    bar_mesh: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def bodies(self) -> list[str]:
        """Moving bodies that carry geometry or spring ends."""
        ends = self.springs + self.bars
        names = {p.body for p in self.parts} | {s.body_a for s in ends} | {
            s.body_b for s in ends}
        return sorted(names - {"world"})

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box of the rig at rest (m)."""
        pts = []
        for p in self.parts:
            wpos, wq = self.rest_poses.get(p.body, (np.zeros(3), np.array([1.0, 0, 0, 0])))
            r_body = Rotation.from_quat(wq, scalar_first=True)
            r_geom = Rotation.from_quat(p.quat, scalar_first=True)
            pts.append(wpos + r_body.apply(p.pos + r_geom.apply(p.vertices)))
        if not pts:
            return np.zeros(3), np.zeros(3)
        allp = np.concatenate(pts)
        return allp.min(axis=0), allp.max(axis=0)


def _primitive(kind: int, size: np.ndarray) -> trimesh.Trimesh | None:
    if kind == _BOX:
        return trimesh.creation.box(extents=2 * size[:3])
    if kind == _SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if kind == _ELLIPSOID:
        m = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        m.apply_scale(size[:3])
        return m
    if kind == _CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[16, 8])
    if kind == _CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
    return None


def rig_scene(rig) -> RigScene:
    """Geometry of a MuJoCo rig (any object with ``model`` and ``body_poses()``).

    Parameters
    ----------
    rig : CarriageRig, ColumnRig or similar
        Its ``model`` is the compiled ``mujoco.MjModel``; ``meshes()``, when
        present, supplies the unit-length ``"spring"`` mesh.
    """
    m = rig.model
    parts: list[MeshPart] = []
    for g in range(m.ngeom):
        kind = int(m.geom_type[g])
        if kind in (_PLANE, _HFIELD) or m.geom_rgba[g][3] == 0:
            continue
        if kind == _MESH:
            mid = int(m.geom_dataid[g])
            va, vn = int(m.mesh_vertadr[mid]), int(m.mesh_vertnum[mid])
            fa, fn = int(m.mesh_faceadr[mid]), int(m.mesh_facenum[mid])
            verts = np.array(m.mesh_vert[va : va + vn], float)
            faces = np.array(m.mesh_face[fa : fa + fn], np.int64)
        else:
            mesh = _primitive(kind, np.asarray(m.geom_size[g], float))
            if mesh is None:
                continue
            verts, faces = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
        bid = int(m.geom_bodyid[g])
        body = "world" if bid == 0 else m.body(bid).name
        parts.append(MeshPart(m.geom(g).name or f"geom{g}", body, verts, faces,
                              np.array(m.geom_pos[g], float), np.array(m.geom_quat[g], float),
                              np.array(m.geom_rgba[g], float)))
    springs: list[SpringPart] = []
    for t in range(m.ntendon):
        adr, num = int(m.tendon_adr[t]), int(m.tendon_num[t])
        if num != 2 or any(int(m.wrap_type[adr + k]) != _WRAP_SITE for k in range(2)):
            continue
        ends = []
        for k in range(2):
            sid = int(m.wrap_objid[adr + k])
            bid = int(m.site_bodyid[sid])
            ends.append(("world" if bid == 0 else m.body(bid).name,
                         np.array(m.site_pos[sid], float)))
        name = m.tendon(t).name.removeprefix("viz_")
        springs.append(SpringPart(name, ends[0][0], ends[0][1], ends[1][0], ends[1][1]))
    spring_mesh = None
    if hasattr(rig, "meshes"):
        entry = rig.meshes().get("spring")
        if entry:
            spring_mesh = (np.asarray(entry[0][1], float), np.asarray(entry[0][2], np.int64))
    poses = rig.body_poses() if hasattr(rig, "body_poses") else body_poses(m, rig.data)
    rest = {k: (np.asarray(p, float), np.asarray(q, float)) for k, (p, q) in poses.items()}
    return RigScene(parts, springs, spring_mesh, rest)


def body_poses(model, data) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World pose of every body but the world: name -> (position (m), quaternion wxyz)."""
    return {model.body(b).name: (np.array(data.xpos[b], float), np.array(data.xquat[b], float))
            for b in range(1, model.nbody)}


#: Column-rig bars: x of the bar pins on the floor beams (m, the side away from the
#: actuators) and the 80 x 80 mm box section (section 7.3.2 of the reference)
_BAR_PIN_X_M = 0.25
_BAR_SECTION_M = 0.08


def column_scene(rig) -> RigScene:
    """Scene of a :class:`~vlab.rigs.column.ColumnRig`.

    :func:`rig_scene` of its compiled model (column segments, floor beams,
    piston rods, actuator bodies, reaction floor: the MJCF's box and
    cylinder geoms as trimesh solids) with the load-cell links
    (``actN_load_cell``, rod tip to beam pin) as its springs, and the two
    pinned bars of the parallelogram (section 7.1, Figure 7.1): reaction
    floor to first-floor beam, first- to second-floor beam, pinned on the
    beams ``_BAR_PIN_X_M`` from the column.  The bars keep the beams level;
    the MJCF represents them by the beam-rotation constraint, so they are
    drawn between the beam poses, not simulated.
    """
    scene = rig_scene(rig)
    scene.springs = [s for s in scene.springs if s.name.endswith("_load_cell")]
    pin = np.array([_BAR_PIN_X_M, 0.0, 0.0])
    base, _ = scene.rest_poses["beam1"]
    floor = np.array([_BAR_PIN_X_M, 0.0, 0.0]) + base * [1.0, 1.0, 0.0]
    scene.bars = [SpringPart("bar1", "world", floor, "beam1", pin),
                  SpringPart("bar2", "beam1", pin, "beam2", pin)]
    bar = trimesh.creation.box(extents=[1.0, _BAR_SECTION_M, _BAR_SECTION_M])
    bar.apply_translation([0.5, 0.0, 0.0])
    scene.bar_mesh = (np.asarray(bar.vertices, float), np.asarray(bar.faces, np.int64))
    return scene


@dataclass
class RigTrajectory:
    """Rig motion over time.

    Attributes
    ----------
    time_s : ndarray, (n,)
        Experiment time of each frame (s).
    poses : dict
        Body -> (n, 7) array: position (m) then quaternion (w, x, y, z).
    spring_force_N : dict
        Spring -> (n,) force (N, tension positive).
    plastic_rad : dict
        Hinge -> (n,) residual (plastic) rotation, rad: the rotation at which
        the hinge moment vanishes (column rig, :func:`vlab.viz.motion.replay_column`);
        empty for rigs without plastic hinges.
    """

    time_s: np.ndarray
    poses: dict[str, np.ndarray]
    spring_force_N: dict[str, np.ndarray] = field(default_factory=dict)
    plastic_rad: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def from_data(cls, data: dict[str, np.ndarray]) -> RigTrajectory | None:
        """From the ``rig_*`` keys of ``timeseries.npz`` (``None`` when there are none)."""
        if "rig_time_s" not in data:
            return None
        t = np.asarray(data["rig_time_s"], float)
        poses = {k.split("/", 1)[1]: np.asarray(v, float).reshape(t.size, 7)
                 for k, v in data.items() if k.startswith("rig_pose/")}
        forces = {k.split("/", 1)[1]: np.asarray(v, float).reshape(t.size)
                  for k, v in data.items() if k.startswith("rig_spring_force/")}
        plastic = {k.split("/", 1)[1]: np.asarray(v, float).reshape(t.size)
                   for k, v in data.items() if k.startswith("rig_plastic/")}
        return cls(t, poses, forces, plastic) if poses or forces else None

    @classmethod
    def from_frames(cls, time_s, frames: list[tuple[dict, dict]]) -> RigTrajectory:
        """From :func:`sample_rig` frames ``[(poses, forces), ...]`` taken at ``time_s``."""
        t = np.asarray(time_s, float)
        poses = {b: np.array([np.concatenate(f[0][b]) for f in frames]) for b in frames[0][0]}
        forces = {s: np.array([f[1][s] for f in frames]) for s in frames[0][1]}
        return cls(t, poses, forces)

    def to_data(self) -> dict[str, np.ndarray]:
        """The ``rig_*`` keys for ``timeseries.npz``."""
        out = {"rig_time_s": np.asarray(self.time_s, float)}
        out.update({f"rig_pose/{b}": np.asarray(p, float) for b, p in self.poses.items()})
        out.update({f"rig_spring_force/{s}": np.asarray(f, float)
                    for s, f in self.spring_force_N.items()})
        out.update({f"rig_plastic/{h}": np.asarray(r, float) for h, r in self.plastic_rad.items()})
        return out

    def decimated(self, rate_hz: float | None) -> RigTrajectory:
        """Every k-th frame so that about ``rate_hz`` frames per second remain."""
        from vlab.viz.channels import decimation_stride

        k = decimation_stride(self.time_s, rate_hz)
        return RigTrajectory(self.time_s[::k], {b: p[::k] for b, p in self.poses.items()},
                             {s: f[::k] for s, f in self.spring_force_N.items()},
                             {h: r[::k] for h, r in self.plastic_rad.items()})


def sample_rig(rig) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], dict[str, float]]:
    """One frame of a rig: ``body_poses()`` and the spring forces (N) it can read."""
    poses = {k: (np.array(p, float), np.array(q, float)) for k, (p, q) in
             rig.body_poses().items()}
    forces = {}
    for name in getattr(rig, "spring_names", ()):
        forces[name] = float(rig.read(f"{name}.force_N"))
    return poses, forces


def quat_x_to(u: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) turning +x onto the directions ``u`` (n, 3)."""
    u = np.asarray(u, float)
    n = np.linalg.norm(u, axis=1, keepdims=True)
    u = np.divide(u, n, out=np.tile([1.0, 0.0, 0.0], (u.shape[0], 1)), where=n > 0)
    x = np.array([1.0, 0.0, 0.0])
    q = np.column_stack([np.cross(x, u), 1.0 + u @ x])
    anti = q[:, 3] < 1e-9
    q[anti] = [0.0, 0.0, 1.0, 0.0]  # half turn about z
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _world_points(scene: RigScene, traj: RigTrajectory | None, body: str, local: np.ndarray,
                  n: int) -> np.ndarray:
    if traj is not None and body in traj.poses:
        pq = traj.poses[body]
        return pq[:, :3] + Rotation.from_quat(pq[:, 3:], scalar_first=True).apply(local)
    pos, q = scene.rest_poses.get(body, (np.zeros(3), np.array([1.0, 0, 0, 0])))
    p = pos + Rotation.from_quat(q, scalar_first=True).apply(local)
    return np.tile(p, (n, 1))


def spring_frames(scene: RigScene, traj: RigTrajectory | None, n: int, *, bars: bool = False
                  ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World end points of every spring (or bar) over ``n`` frames: name -> (a, b), (n, 3) each."""
    return {s.name: (_world_points(scene, traj, s.body_a, s.local_a, n),
                     _world_points(scene, traj, s.body_b, s.local_b, n))
            for s in (scene.bars if bars else scene.springs)}


def magnification_for(peak_m: float, level_height_m: float) -> float:
    """Display magnification (1, 2, 5 x 10^k) that shows ``peak_m`` as about one level height."""
    if not peak_m > 0 or not np.isfinite(peak_m):
        return 1.0
    raw = level_height_m / peak_m
    k = np.floor(np.log10(raw))
    base = raw / 10**k
    step = 5.0 if base >= 5 else 2.0 if base >= 2 else 1.0
    return float(step * 10**k)


def stick_model(disp_m: np.ndarray, *, origin=(0.0, 0.0, 0.0), height_m: float = 2.4,
                magnification: float | None = None) -> tuple[np.ndarray, float, float]:
    """Vertical stick model of the numerical substructure.

    Level ``k`` (DOF ``k``, storey or mass, ``k = 1..n``) stands at
    ``z = k h`` above ``origin`` and is moved along x by ``magnification *
    disp``; the base (level 0) does not move.

    Parameters
    ----------
    disp_m : ndarray, (T, n)
        DOF displacements (m) per frame.
    origin : 3 floats
        Base position (m).
    height_m : float
        Total stick height (m); ``h = height_m / n``.
    magnification : float, optional
        Default :func:`magnification_for` the peak displacement.

    Returns
    -------
    points : ndarray, (T, n + 1, 3)
        Stick points per frame (m).
    magnification : float
    level_height_m : float
    """
    disp = np.asarray(disp_m, float)
    T, n = disp.shape
    h = height_m / max(n, 1)
    peak = float(np.nanmax(np.abs(disp))) if disp.size else 0.0
    mag = magnification if magnification is not None else magnification_for(peak, h)
    pts = np.zeros((T, n + 1, 3))
    pts[:, :, :] = np.asarray(origin, float)
    pts[:, 1:, 0] += mag * np.nan_to_num(disp)
    pts[:, :, 2] += h * np.arange(n + 1)
    return pts, mag, h
