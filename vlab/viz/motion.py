"""Rig motion of a run, replayed from the recorded interface displacements.

The executive records the interface signals, not the rig's body poses.
:func:`replay_rig` rebuilds the rig with its trimesh meshes and drives it
kinematically: every actuator piston rod follows its recorded actual
output ``d_act`` (linear between sub-step samples, the
``CarriageRig.prescribe`` law ``x = x0 + v0 dt``), the other rig actuators
follow their own command (excitation sweep, or held at the centre), and
MuJoCo integrates the carriages, springs and friction in between (one
MuJoCo step per replay step of at most 0.5 ms), so the specimen moves as
it did in the run (sections 3.2-3.3 of the reference: the rig is the
physical substructure, the actuators only impose the rod motion).  Body
poses and spring forces are sampled at ``frame_rate_hz``.

The replay uses ``mujoco.mj_step`` on the rig's own ``model``/``data`` with
the rod joints written directly once per sub-step (the same law as
``prescribe``), which keeps it cheap enough to run after every
``vlab run`` (see ``docs/visualisation.md`` for the cost).

The column rig of chapter 7 (:class:`~vlab.rigs.column.ColumnRig`) is
replayed the same way by :func:`replay_column` (rods on the recorded
``d_act``, MuJoCo integrating beams and hinges at the rig's step), so its
elastic-plastic hinges yield as in the run and the frames show the
inelastic shape; :func:`hinge_plastic_rotations` reads each hinge's
residual rotation from MuJoCo's plastic state, and
:func:`column_shape_matrix` is the elastic shape for comparison.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from vlab.core import ScenarioError
from vlab.viz.scene import RigTrajectory

__all__ = [
    "column_shape_matrix",
    "hinge_plastic_rotations",
    "meshed_rig",
    "plant_drives",
    "replay_column",
    "replay_rig",
]

#: Largest MuJoCo step of the replay (s): the carriage modes (< 50 Hz) and the
#: stiffest rig parts (the 300 N/mm gapped spring on its 2 kg plate, 62 Hz) stay at
#: omega dt < 0.2, far inside the semi-implicit Euler stability limit of 2.
_MAX_REPLAY_STEP_S = 5e-4
#: Corner of the zero-phase low-pass on the recorded column-rig LVDT positions (Hz)
_ROD_FILTER_HZ = 200.0


def meshed_rig(source):
    """A :class:`~vlab.rigs.carriage.CarriageRig` with trimesh meshes for ``source``.

    A column-rig plant, rig or configuration (or ``"column"``) gives a fresh
    :class:`~vlab.rigs.column.ColumnRig` of the same configuration.

    Parameters
    ----------
    source : CarriageRig, ServoHydraulicPlant, CarriageRigConfig or str
        A plant or rig (its ``config`` is reused, so specimen parameters
        are kept), a configuration, or a name of
        :data:`vlab.rigs.configs.CONFIGS` / :data:`vlab.rigs.specimens.SPECIMENS`
        (built with its default parameters, e.g. ``summary["rig"]["rig_config"]``).
    """
    from vlab.rigs.carriage import CarriageRig
    from vlab.rigs.column import ColumnRig, ColumnRigConfig
    from vlab.rigs.configs import CONFIGS
    from vlab.rigs.params import CarriageRigConfig
    from vlab.rigs.specimens import SPECIMENS

    cfg = getattr(getattr(source, "rig", source), "config", source)
    if cfg == "column":
        cfg = ColumnRigConfig()
    if isinstance(cfg, ColumnRigConfig):  # primitive geoms only: drawn as trimesh solids
        return ColumnRig(cfg)
    if isinstance(cfg, str):
        if cfg in CONFIGS:
            cfg = CONFIGS[cfg]()
        elif cfg in SPECIMENS:
            cfg = SPECIMENS[cfg][0]()
        else:
            raise ScenarioError("rig.rig_config", cfg,
                                f"choose one of {sorted({*CONFIGS, *SPECIMENS})}")
    if not isinstance(cfg, CarriageRigConfig):
        raise ScenarioError("rig", type(source).__name__, "not a carriage rig or its config")
    return CarriageRig(cfg, meshes=True)


def plant_drives(plant) -> dict[str, Callable[[float], float]]:
    """Commands ``t -> m`` of the plant's actuators that are not on the interface."""
    out = {}
    for ch in getattr(plant, "channels", ()):
        drive = getattr(ch, "drive", None)
        if callable(drive) and ch.name not in getattr(plant, "interface", ()):
            out[ch.name] = drive
    return out


def replay_rig(rig, data: dict[str, np.ndarray], actuator_names: list[str], *,
               frame_rate_hz: float = 100.0,
               drives: dict[str, Callable[[float], float]] | None = None) -> RigTrajectory:
    """Replay a run on ``rig`` and sample its body poses and spring forces.

    Parameters
    ----------
    rig : CarriageRig
        Usually :func:`meshed_rig`; it is reset first.
    data : dict
        ``timeseries.npz`` content (``time_s``, ``d_act``).
    actuator_names : list of str
        Rig actuator of each ``d_act`` column.
    frame_rate_hz : float
        Frames per second of experiment time (>= one per sub-step is capped
        at every sub-step).
    drives : dict, optional
        Other rig actuators -> command ``t -> m`` (default: every other
        actuator held at its centre, as ``build_mujoco_plant`` does).

    Returns
    -------
    RigTrajectory
        Frames at the sub-step times nearest ``frame_rate_hz`` (t >= 0).
    """
    t = np.asarray(data["time_s"], float)
    d_act = np.asarray(data["d_act"], float).reshape(t.size, -1)
    if not frame_rate_hz > 0:
        raise ScenarioError("frame_rate_hz", frame_rate_hz, "must be > 0 Hz")
    from vlab.rigs.column import ColumnRig

    if isinstance(rig, ColumnRig):
        return replay_column(rig, data, actuator_names, frame_rate_hz=frame_rate_hz)
    rig.reset()
    m, d = rig.model, rig.data
    dt_sub = float(t[1] - t[0]) if t.size > 1 else float(m.opt.timestep)
    # replay step: the largest multiple of the sub-step <= _MAX_REPLAY_STEP_S, one MuJoCo
    # step each, the rods imposed at the start of every step (exact at the samples kept)
    # that divides the frame interval (frames fall on recorded samples)
    frame_sub = max(1, int(round(1.0 / (frame_rate_hz * dt_sub))))
    q = max(1, int(_MAX_REPLAY_STEP_S / dt_sub + 1e-9))
    while frame_sub % q:
        q -= 1
    m.opt.timestep = q * dt_sub
    grid = np.concatenate([[0.0], t])  # recorded samples end each sub-step
    rods: list[tuple[int, int, np.ndarray]] = []
    for j, name in enumerate(actuator_names):
        h = rig.actuator_handle(name)
        rods.append((h.qpos, h.dof, np.concatenate([[0.0], d_act[:, j]])))
    for name in rig.interface_names:
        if name in actuator_names:
            continue
        fn = (drives or {}).get(name)
        x = np.array([fn(float(s)) for s in grid[::q]]) if fn else np.zeros(grid[::q].size)
        h = rig.actuator_handle(name)
        rods.append((h.qpos, h.dof, np.repeat(x, q)[: grid.size]))
    grid = grid[::q]
    qa = np.array([r[0] for r in rods])
    da = np.array([r[1] for r in rods])
    x_all = np.column_stack([r[2][::q] for r in rods])
    v_all = np.vstack([np.diff(x_all, axis=0) / (q * dt_sub), np.zeros((1, len(rods)))])
    stride = frame_sub // q
    times, frames = [], []
    qpos, qvel = d.qpos, d.qvel
    springs = list(rig.spring_names)
    for k in range(grid.size):
        qpos[qa] = x_all[k]
        qvel[da] = v_all[k]
        if k % stride == 0:
            mujoco.mj_forward(m, d)
            times.append(grid[k])
            frames.append((rig.body_poses(), {s: rig.read(f"{s}.force_N") for s in springs}))
        if k < grid.size - 1:
            mujoco.mj_step(m, d)
    return RigTrajectory.from_frames(np.array(times), frames)


def _hinge_dofs(m: mujoco.MjModel) -> np.ndarray:
    return np.array([int(m.jnt_dofadr[j]) for j in range(m.njnt)
                     if int(m.jnt_type[j]) == mujoco.mjtJoint.mjJNT_HINGE], int)


def column_shape_matrix(rig) -> tuple[np.ndarray, np.ndarray]:
    """Linear map from the two beam displacements to the column's hinge rotations.

    The static configuration of the column rig with the beams at ``u``
    minimises the elastic hinge energy ``1/2 theta' K theta`` subject to the
    beam-pin displacements ``A_x theta = u`` and the parallelogram
    constraints ``A_r theta = 0`` (beam rotations held, section 7.2.1 of the
    reference, Figure 7.1): ``theta = K^-1 A' (A K^-1 A')^-1 [u; 0]``.
    ``K`` is the hinge stiffness (joint springs plus the Iwan tendons on the
    same joint, their elastic sum) and ``A`` the site and tendon Jacobians
    at rest, both read from the compiled model.  Elastic: after yielding the
    beams still sit at ``u`` but the curvature is the elastic distribution.

    Returns
    -------
    dofs : ndarray, (nh,)
        Hinge dof addresses (``qpos`` address = dof address on this model).
    G : ndarray, (nh, 2)
        ``theta = G @ [u1, u2]`` (rad per m).
    """
    m = rig.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    dofs = _hinge_dofs(m)
    other = np.setdiff1d(np.arange(m.nv), dofs)
    K = np.diag(np.asarray(m.jnt_stiffness, float)[[int(m.dof_jntid[i]) for i in dofs]])
    J = np.zeros((m.ntendon, m.nv))
    for t in range(m.ntendon):  # ten_J is sparse (row address, count, column indices)
        adr, nnz = int(m.ten_J_rowadr[t]), int(m.ten_J_rownnz[t])
        J[t, m.ten_J_colind[adr:adr + nnz]] = d.ten_J[adr:adr + nnz]
    for t in range(m.ntendon):
        if m.tendon_stiffness[t] > 0 and not np.any(J[t, other]):
            K += float(m.tendon_stiffness[t]) * np.outer(J[t, dofs], J[t, dofs])
    rows = []
    for b in (1, 2):
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jac, None, m.site(f"beam{b}_pin").id)
        rows.append(jac[0, dofs])
    for b in (1, 2):
        rows.append(J[m.tendon(f"beam{b}_rotation").id, dofs])
    A = np.array(rows)
    KiAt = np.linalg.solve(K, A.T)
    G = KiAt @ np.linalg.inv(A @ KiAt)
    return dofs, G[:, :2]


def hinge_plastic_rotations(rig) -> tuple[list[str], Callable[[np.ndarray], np.ndarray]]:
    """Residual (plastic) rotation of every column hinge from MuJoCo's plastic state.

    A column hinge is the joint spring plus the fixed tendons on that joint
    alone (the Iwan elements of :class:`~vlab.rigs.column.ColumnRig`).  Each
    yielding element ``e`` keeps a plastic offset ``p_e`` in ``data.plastic``
    and pulls with ``k_e c_e (c_e q - p_e)`` (``c_e`` the tendon coefficient,
    1 for the joint), so the hinge moment vanishes at

        q_res = sum(k_e c_e p_e) / sum(k_e c_e^2),

    the permanent kink the hinge keeps when unloaded (0 while elastic).  The
    rig's ``storeyN.plastic_rotation_rad`` readout is the largest single
    ``|p_e|`` instead (the first element's slip, larger than ``q_res``).

    Returns
    -------
    names : list of str
        Hinge joint names (``"s1h0"`` ... ``"s2h4"``), base to floor 2.
    residual : callable
        ``residual(plastic) -> ndarray (n_hinges,)``, rad, for a
        ``data.plastic`` vector of this model.
    """
    m = rig.model
    hinges = [j for j in range(m.njnt) if int(m.jnt_type[j]) == mujoco.mjtJoint.mjJNT_HINGE]
    names = [m.joint(j).name for j in hinges]
    rows, cols, vals = [], [], []
    den = np.zeros(len(hinges))
    for r, j in enumerate(hinges):
        k = float(m.jnt_stiffness[j])
        den[r] += k
        if int(m.jnt_plasticadr[j]) >= 0:
            rows.append(r)
            cols.append(int(m.jnt_plasticadr[j]))
            vals.append(k)
    for t in range(m.ntendon):
        adr, num = int(m.tendon_adr[t]), int(m.tendon_num[t])
        if num != 1 or int(m.wrap_type[adr]) != mujoco.mjtWrap.mjWRAP_JOINT:
            continue
        j = int(m.wrap_objid[adr])
        if j not in hinges:
            continue
        r, c, k = hinges.index(j), float(m.wrap_prm[adr]), float(m.tendon_stiffness[t])
        den[r] += k * c * c
        if int(m.tendon_plasticadr[t]) >= 0:
            rows.append(r)
            cols.append(int(m.tendon_plasticadr[t]))
            vals.append(k * c)
    W = np.zeros((len(hinges), int(m.nplastic)))
    W[rows, cols] = vals
    W /= np.where(den > 0, den, 1.0)[:, None]

    def residual(plastic: np.ndarray) -> np.ndarray:
        return W @ np.asarray(plastic, float)

    return names, residual


def _smoothed(dt_s: float, x: np.ndarray) -> np.ndarray:
    """Zero-phase low-pass of recorded LVDT positions (``_ROD_FILTER_HZ``, 2nd order).

    ``x[0]`` is the rest state at ``t = 0``: the start is padded with rest
    and stays exactly at rest; the end is padded with the least-squares line
    through its last 5 ms (not reflected about the last, noisy, sample).
    """
    from scipy.signal import butter, sosfiltfilt

    f_c = min(_ROD_FILTER_HZ, 0.4 / dt_s)
    n_fit = max(2, int(round(5e-3 / dt_s)))
    if x.shape[0] < 4 * n_fit:
        return x
    n_pad = 10 * n_fit
    s = np.arange(n_fit)

    def line(seg: np.ndarray, at: np.ndarray) -> np.ndarray:
        c = np.polynomial.polynomial.polyfit(s, seg, 1)
        return c[0] + np.outer(at, c[1])

    head = np.repeat(x[:1], n_pad, axis=0)
    tail = line(x[-n_fit:], np.arange(n_fit, n_fit + n_pad))
    sos = butter(2, f_c, fs=1.0 / dt_s, output="sos")
    y = sosfiltfilt(sos, np.vstack([head, x, tail]), axis=0, padtype=None)[n_pad:n_pad + x.shape[0]]
    y[0] = x[0]
    return y


def replay_column(rig, data: dict[str, np.ndarray], actuator_names: list[str], *,
                  frame_rate_hz: float = 100.0, force_scale: float = 1.0) -> RigTrajectory:
    """Replay a column-rig run in MuJoCo: the elastic-plastic column at every frame.

    The column rig is replayed like :func:`replay_rig`: each piston rod
    follows its recorded ``d_act`` (the actuator LVDT, linear within each
    sub-step, rod joint position and velocity written before every MuJoCo
    step), and MuJoCo integrates the load-cell links, floor beams and
    column hinges at the rig's own step.  The hinges are the rig's Iwan
    elements (``springyield``), so they yield where and when they yielded in
    the run and keep their plastic rotation: the frames show the inelastic
    shape (plastic kinks at the storey ends, the interior hinges unloading
    elastically), not only the elastic bending of :func:`column_shape_matrix`
    (section 7.4 of the reference: slight yielding at 60 % of El Centro).
    The recorded positions carry the LVDT noise (2 um RMS) and 16-bit steps
    (2.3 um on 75 mm); they are smoothed first by a zero-phase 200 Hz
    low-pass (the rod motion has no content there; unsmoothed, the noise
    shakes the beams through the 2e8 N/m links).  A 40 s record costs
    about 400 000 MuJoCo steps (a few seconds).

    Parameters
    ----------
    rig : ColumnRig
        Fresh or reset (it is reset first); its ``data`` is overwritten.
    data : dict
        ``timeseries.npz`` content (``time_s``, ``d_act``, optional ``force_N``).
    actuator_names : list of str
        Column-rig actuator (``"act1"``, ``"act2"``) of each ``d_act`` column;
        a column-rig actuator not listed keeps its rod at zero.
    frame_rate_hz : float
        Frames per second of experiment time (at most one per sample).
    force_scale : float
        Interface force multiplier of the run (4: four columns, section 7.2.1).

    Returns
    -------
    RigTrajectory
        Poses of every column segment, floor beam and piston rod, the
        measured load-cell tension ``"actN_load_cell"`` (recorded force /
        ``force_scale``, N) and ``plastic_rad`` (hinge -> residual rotation,
        :func:`hinge_plastic_rotations`), at ``t = 0`` and every ``k``-th
        recorded sample.
    """
    t = np.asarray(data["time_s"], float)
    d_act = np.asarray(data["d_act"], float).reshape(t.size, -1)
    if not frame_rate_hz > 0:
        raise ScenarioError("frame_rate_hz", frame_rate_hz, "must be > 0 Hz")
    if not force_scale > 0:
        raise ScenarioError("physical.force_scale", force_scale, "must be > 0")
    force = np.asarray(data.get("force_N", np.zeros_like(d_act)), float).reshape(d_act.shape)
    ok = np.all(np.isfinite(d_act), axis=1)
    n_ok = int(np.argmin(ok)) if not ok.all() else t.size  # an aborted run may end in NaN
    t, d_act, force = t[:n_ok], d_act[:n_ok], np.nan_to_num(force[:n_ok])
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    k = max(1, int(round(1.0 / (frame_rate_hz * dt))))
    rods = np.zeros((t.size + 1, 2))  # sample 0 = rest at t = 0
    tension = np.zeros((t.size, 2))
    for j, name in enumerate(actuator_names):
        i = list(rig.interface_names).index(name) if name in rig.interface_names else None
        if i is None:
            raise ScenarioError("rig.interface", name, f"column rig has {rig.interface_names}")
        rods[1:, i] = d_act[:, j]
        tension[:, i] = force[:, j] / force_scale
    rods = _smoothed(dt, rods)  # from the rest sample on
    rig.reset()
    m, d = rig.model, rig.data
    n_phys = max(1, int(round(dt / float(m.opt.timestep)))) if t.size > 1 else 1
    h = dt / n_phys
    m.opt.timestep = h
    qa = np.array([int(m.joint(f"{a}_x").qposadr[0]) for a in rig.interface_names])
    da = np.array([int(m.joint(f"{a}_x").dofadr[0]) for a in rig.interface_names])
    vel = np.diff(rods, axis=0) / dt
    names, residual = hinge_plastic_rotations(rig)
    bodies = [(b, m.body(b).name) for b in range(1, m.nbody)]
    frames = [0, *range(k, t.size + 1, k)]  # sample indices (0: rest)
    poses = {name: np.zeros((len(frames), 7)) for _, name in bodies}
    plastic = np.zeros((len(frames), len(names)))
    qpos, qvel = d.qpos, d.qvel
    f = 0
    for n in range(t.size + 1):
        if n == frames[f]:
            qpos[qa] = rods[n]
            mujoco.mj_kinematics(m, d)
            for b, name in bodies:
                poses[name][f, :3] = d.xpos[b]
                poses[name][f, 3:] = d.xquat[b]
            plastic[f] = residual(d.plastic)
            f += 1
            if f == len(frames):
                break
        if n == t.size:
            break
        for s in range(n_phys):  # the rod moves linearly to the next sample
            qpos[qa] = rods[n] + vel[n] * (s * h)
            qvel[da] = vel[n]
            mujoco.mj_step(m, d)
    times = np.concatenate([[0.0], t[k - 1::k]])
    ten = np.vstack([np.zeros((1, 2)), tension[k - 1::k]])
    forces = {f"{a}_load_cell": ten[:, i] for i, a in enumerate(rig.interface_names)}
    return RigTrajectory(times, poses, forces,
                         plastic_rad={nm: plastic[:, i] for i, nm in enumerate(names)})
