"""The column rig's 3D in the recording: segments, floor beams, bars and rods move with the run."""

import numpy as np
import pytest
from conftest import column, entities
from scipy.spatial.transform import Rotation

from vlab.cli.run import run_scenario
from vlab.viz.motion import (
    column_shape_matrix,
    hinge_plastic_rotations,
    meshed_rig,
    replay_column,
)
from vlab.viz.scene import column_scene

SEGMENTS = [f"s{s}h{i}_seg" for s in (1, 2) for i in range(4)]


@pytest.fixture(scope="module")
def column_run(tmp_path_factory):
    """column-elcentro (the two-storey column under El Centro), 1.5 s."""
    out = tmp_path_factory.mktemp("rec") / "column"
    run_scenario("column-elcentro", ["duration_s=1.5"], out, record=True)
    return out


def _x(path, entity):
    t, v = column(path, entity, "Transform3D:translation")
    return t, np.array([p[0][0] for p in v], float)


def test_column_bodies_move_over_the_run(column_run):
    path = column_run / "recording.rrd"
    data = dict(np.load(column_run / "timeseries.npz"))
    ents = entities(path)
    bodies = [*SEGMENTS, "beam1", "beam2", "act1_rod", "act2_rod"]
    assert {f"/scene/rig/{b}" for b in bodies} <= ents
    assert {"/scene/rig/bars/bar1", "/scene/rig/bars/bar2", "/scene/rig/springs/act1_load_cell",
            "/scene/rig/world/act1_body", "/scene/column_shape/line"} <= ents
    assert "/scene/rig/springs/ball_bearing" not in ents  # a friction tendon, not a part
    t_end = float(data["time_s"][-1])
    for b in bodies:
        t, x = column(path, f"/scene/rig/{b}", "Transform3D:translation")
        assert t[0] == 0.0 and t[-1] == pytest.approx(t_end, abs=1e-9)
        assert np.all(np.diff(t) > 0)
    _, x2 = _x(path, "/scene/rig/beam2")
    assert np.ptp(x2) > 1e-3  # the earthquake moves the second floor by millimetres


def test_floor_beams_and_rods_follow_the_recorded_d_act(column_run):
    path = column_run / "recording.rrd"
    data = dict(np.load(column_run / "timeseries.npz"))
    for j, a in enumerate(("act1", "act2")):
        d_act = data["d_act"][:, j]
        t, beam = _x(path, f"/scene/rig/beam{j + 1}")
        _, rod = _x(path, f"/scene/rig/{a}_rod")
        rec = np.interp(t, np.concatenate([[0.0], data["time_s"]]), np.concatenate([[0.0], d_act]))
        peak = np.max(np.abs(d_act))
        assert peak > 5e-4
        assert np.max(np.abs(beam - rec)) < 0.01 * peak
        # the rods follow the LVDT record smoothed of its 2 um RMS noise and 2.3 um steps
        assert np.max(np.abs(rod - rec)) < 1e-5
        assert np.sqrt(np.mean((rod - rec) ** 2)) < 3e-6
        # the beam sits ahead of the rod by the load-cell extension F / (4 k_lc), to 0.5 um
        f = np.interp(t, data["time_s"], data["force_N"][:, j])
        k_lc = meshed_rig("column").config.load_cell_stiffness_N_m
        np.testing.assert_allclose(beam - rod, f / (4 * k_lc), atol=5e-7)
    # bar 2 is pinned on the first-floor beam (0.25 m from the column) and moves with it
    _, bar2 = _x(path, "/scene/rig/bars/bar2")
    np.testing.assert_allclose(bar2, _x(path, "/scene/rig/beam1")[1] + 0.25, atol=1e-6)


def test_bending_shape_double_curvature(column_run):
    """Storey 1 bends in double curvature: the mid-height point lies between base and floor 1.

    With both ends held against rotation (base connection, parallelogram at the
    beam) and equal end stiffness, the shape is antisymmetric about mid-height,
    so the mid-height point moves by half the storey drift.
    """
    path = column_run / "recording.rrd"
    _, u1 = _x(path, "/scene/rig/beam1")
    _, u2 = _x(path, "/scene/rig/beam2")
    _, mid1 = _x(path, "/scene/rig/s1h2_seg")  # segment starting at z = h/2
    _, mid2 = _x(path, "/scene/rig/s2h2_seg")
    _, base = _x(path, "/scene/rig/s1h0_seg")
    assert np.all(base == 0.0)
    big = np.abs(u1) > 0.2 * np.max(np.abs(u1))
    assert big.sum() > 10
    lo, hi = np.minimum(base, u1), np.maximum(base, u1)
    tol = 2e-3 * np.max(np.abs(u1))  # the segments' own inertia (dynamic replay): ~1 um
    assert np.all((mid1 >= lo - tol) & (mid1 <= hi + tol))
    assert np.all(np.abs(mid1[big]) < np.abs(u1[big]))
    np.testing.assert_allclose(mid1, u1 / 2, atol=0.02 * np.max(np.abs(u1)))
    np.testing.assert_allclose(mid2, (u1 + u2) / 2, atol=0.02 * np.max(np.abs(u2)))


def test_static_shape_has_the_measured_storey_stiffness():
    """The hinge energy of the static shape gives the 702 / 693 N/mm storeys (section 7.4)."""
    rig = meshed_rig("column")
    dofs, G = column_shape_matrix(rig)
    m = rig.model
    names = [m.joint(int(m.dof_jntid[i])).name for i in dofs]
    k_hinge = np.array([m.joint(h).stiffness[0] + sum(  # joint spring + its Iwan tendons
        m.tendon_stiffness[t] for t in range(m.ntendon)
        if m.tendon(t).name.startswith(f"{h}_iwan")) for h in names])
    K = G.T @ np.diag(k_hinge) @ G  # beam stiffness matrix, energy-consistent
    k1, k2 = rig.config.storey_stiffness_N_m
    np.testing.assert_allclose(K, [[k1 + k2, -k2], [-k2, k2]], rtol=1e-3)
    scene = column_scene(rig)
    assert [s.name for s in scene.springs] == ["act1_load_cell", "act2_load_cell"]
    assert [b.name for b in scene.bars] == ["bar1", "bar2"]


# ---------------------------------------------------------------- the inelastic shape (section 7.4)

END_HINGES = ("s1h0", "s1h4", "s2h0", "s2h4")


def _run(scale: float) -> dict:
    """column-elcentro at ``scale``, 6.5 s (past the 5.3 s pulse): data and the rig's end state."""
    from vlab.scenarios import load_scenario
    from vlab.scenarios.build import build_experiment

    exp = build_experiment(load_scenario("column-elcentro",
                                         [f"excitation.scale={scale}", "duration_s=6.5"]))
    res = exp.executive.run(exp.duration_s)
    assert res.status == "completed"
    rig = exp.executive.plant.rig
    names, residual = hinge_plastic_rotations(rig)
    hinge_q = {h: float(rig.data.qpos[rig.model.joint(h).qposadr[0]]) for h in names}
    return {"data": {"time_s": res.time_s, "d_act": res.d_act, "force_N": res.force_N},
            "residual": dict(zip(names, residual(rig.data.plastic), strict=True)),
            "hinge_q": hinge_q,
            "storey_plastic": [rig.read(f"storey{s}.plastic_rotation_rad") for s in (1, 2)]}


@pytest.fixture(scope="module")
def replays():
    out = {}
    for scale in (0.4, 0.6):
        run = _run(scale)
        rig = meshed_rig("column")
        run["traj"] = replay_column(rig, run["data"], ["act1", "act2"], frame_rate_hz=100.0,
                                    force_scale=4.0)
        run["rig"] = rig
        out[scale] = run
    return out


def _hinge_angles(traj, rig):
    """Hinge rotations (n, 10) from the replayed poses: relative rotation of consecutive bodies."""
    m = rig.model
    names, _ = hinge_plastic_rotations(rig)
    out = []
    for h in names:
        child = m.body(int(m.jnt_bodyid[m.joint(h).id]))
        parent = m.body(int(child.parentid[0])).name
        rc = Rotation.from_quat(traj.poses[child.name][:, 3:], scalar_first=True)
        if parent == "world":
            rel = rc
        else:
            rel = Rotation.from_quat(traj.poses[parent][:, 3:], scalar_first=True).inv() * rc
        out.append(rel.as_rotvec()[:, 1])
    return names, np.array(out).T


def test_replay_keeps_the_plastic_rotation_of_the_run(replays):
    """60 %: the replayed hinges end with the rig's residual rotations; 40 %: none anywhere."""
    r40, r60 = replays[0.4], replays[0.6]
    for r in (r40, r60):  # the last frame is the end of the record
        assert r["traj"].time_s[-1] == pytest.approx(r["data"]["time_s"][-1])
    assert all(v == 0.0 for v in r40["residual"].values())
    assert all(np.all(v == 0.0) for v in r40["traj"].plastic_rad.values())
    peak = max(abs(v) for v in r60["residual"].values())
    assert peak > 5e-4  # yielded (first yield at 5.3 s)
    for h, v in r60["residual"].items():
        assert r60["traj"].plastic_rad[h][-1] == pytest.approx(v, abs=0.02 * peak)
        if h not in END_HINGES:  # double curvature: the moment peaks at the storey ends
            assert v == 0.0
    for s in ("s1", "s2"):  # antisymmetric kinks at the two ends of each storey
        assert r60["residual"][f"{s}h0"] == pytest.approx(-r60["residual"][f"{s}h4"], rel=0.05)
    # the rig readout (largest element slip) is reproduced too
    rig = r60["rig"]
    for s in (1, 2):
        assert rig.read(f"storey{s}.plastic_rotation_rad") == pytest.approx(
            r60["storey_plastic"][s - 1], rel=0.02)
    # no plastic rotation before the first yield (the first frames)
    early = r60["traj"].time_s < 5.0
    assert all(np.all(v[early] == 0.0) for v in r60["traj"].plastic_rad.values())


def test_replayed_shape_is_inelastic_at_60pc_only(replays):
    """The poses carry the kinks: hinge angles = the run's, off the elastic shape at 60 % only."""
    for scale, r in replays.items():
        traj, rig = r["traj"], r["rig"]
        names, ang = _hinge_angles(traj, rig)
        q_end = np.array([r["hinge_q"][h] for h in names])
        np.testing.assert_allclose(ang[-1], q_end, atol=0.01 * np.max(np.abs(q_end)))
        dofs, G = column_shape_matrix(rig)
        u = np.column_stack([traj.poses["beam1"][:, 0], traj.poses["beam2"][:, 0]])
        dev = ang - u @ G.T  # departure from the elastic shape with the same beam positions
        peak_res = max(abs(v) for v in r["residual"].values())
        if scale == 0.4:
            assert np.max(np.abs(dev)) < 0.01 * np.max(np.abs(ang))
        else:
            assert np.max(np.abs(dev[-1])) > 0.5 * peak_res
            assert np.max(np.abs(dev[traj.time_s < 5.0])) < 0.01 * np.max(np.abs(ang))
