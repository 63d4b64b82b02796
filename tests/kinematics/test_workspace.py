"""Workspace sampling and metrics against Pinocchio, coal and independent computations."""

import json

import numpy as np
import pinocchio as pin
import pytest

import calfarm_kin as ck
from calfarm_kin import kinematics as ws
from calfarm_kin.cli import main
from calfarm_kin.kinematics import arm_chain
from calfarm_kin.model import CollisionChecker, geometry_vertices


def _pinocchio_pinch(robot, side, q_base, arm_q):
    idx = robot.arm_q_indices(side)
    fid = robot.frame_id(robot.pinch_frame_name(side))
    q = q_base.copy()
    out = np.empty((len(arm_q), 3))
    for k, a in enumerate(arm_q):
        q[idx] = a
        pin.forwardKinematics(robot.model, robot.data, q)
        out[k] = pin.updateFramePlacement(robot.model, robot.data, fid).translation
    return out


@pytest.mark.parametrize("side", ["left", "right"])
def test_pinch_points_match_pinocchio_on_10000_random_samples(robot, q_stand, side):
    lower, upper = robot.arm_limits(side)
    arm_q = ws.sample_arm_q(lower, upper, 10_000, "random", seed=11)
    got = ck.kinematics.pinch_points(robot, arm_q, side)  # default q: the stance
    assert got.shape == (10_000, 3)
    assert np.max(np.abs(got - _pinocchio_pinch(robot, side, q_stand, arm_q))) < 1e-9


def test_pinch_points_other_stance_and_out_of_range_angles(robot):
    """Legs and base elsewhere, and angles beyond +-3 rad (the np.cos/np.sin fallback)."""
    rng = np.random.default_rng(12)
    q = pin.randomConfiguration(robot.model)
    q[:3] = rng.uniform(-1, 1, 3)
    arm_q = np.column_stack(
        [rng.uniform(-0.1, 0.2, 2000), rng.uniform(-6, 6, 2000), rng.uniform(-6, 6, 2000)]
    )
    for side in ("left", "right"):
        got = ws.pinch_points(robot, arm_q, side, q)
        assert np.max(np.abs(got - _pinocchio_pinch(robot, side, q, arm_q))) < 1e-9


def test_fk_chunking_and_out_buffer(robot, q_stand):
    chain = arm_chain(robot, "left", q_stand)
    arm_q = ws.sample_arm_q(chain.lower, chain.upper, 1001, seed=3)
    whole = chain.fk(arm_q, chunk=10_000)
    out = np.full((1001, 3), np.nan)
    assert chain.fk(arm_q, out=out, chunk=7) is out
    assert np.array_equal(out, whole)
    with pytest.raises(ValueError, match="out must be"):
        chain.fk(arm_q, out=np.empty((1000, 3)))


def test_fk_points_and_lowest_z_match_pinocchio_geometry(robot, q_stand):
    """Gripper and finger vertices carried by the yaw joint, against Pinocchio's placements."""
    side = "right"
    chain = arm_chain(robot, side, q_stand)
    local = ws.workspace._distal_local_points(robot, side, q_stand)
    arm_q = ws.sample_arm_q(chain.lower, chain.upper, 50, seed=5)
    got = chain.fk_points(arm_q, local)
    yaw = robot.joint_id(robot.arm_joint_names(side)[2])
    carried = set(robot.model.subtrees[yaw])
    gos = [g for g in robot.collision_model.geometryObjects if g.parentJoint in carried]
    q = q_stand.copy()
    for k, a in enumerate(arm_q):
        q[robot.arm_q_indices(side)] = a
        pin.forwardKinematics(robot.model, robot.data, q)
        world = np.vstack(
            [
                geometry_vertices(g) @ (robot.data.oMi[g.parentJoint] * g.placement).rotation.T
                + (robot.data.oMi[g.parentJoint] * g.placement).translation
                for g in gos
            ]
        )
        assert np.max(np.abs(got[k] - world)) < 1e-9
    assert np.allclose(chain.lowest_z(arm_q, local), got[:, :, 2].min(axis=1), atol=1e-12)


def test_samplers_seeded_within_limits_and_regular(robot):
    lower, upper = robot.arm_limits("left")
    a = ws.sample_arm_q(lower, upper, 500, "random", seed=1)
    assert a.shape == (500, 3) and np.all(a >= lower) and np.all(a <= upper)
    assert np.array_equal(a, ws.sample_arm_q(lower, upper, 500, "random", seed=1))
    assert not np.array_equal(a, ws.sample_arm_q(lower, upper, 500, "random", seed=2))
    g = ws.sample_arm_q(lower, upper, 1000, "grid")
    assert g.shape == (1000, 3)
    for j in range(3):
        values = np.unique(g[:, j])
        assert len(values) == 10 and np.isclose(values[0], lower[j])
        assert np.isclose(values[-1], upper[j]) and np.allclose(np.diff(values), np.diff(values)[0])
    assert ws.sample_arm_q(lower, upper, 1001, "grid").shape == (11**3, 3)
    assert ws.sample_arm_q(lower, upper, 1, "grid").shape == (1, 3)


@pytest.mark.parametrize("method,n", [("random", 50_000), ("grid", 64_000)])
def test_heights_match_the_paper(robot, method, n):
    for side in ("left", "right"):
        m = ws.sample(robot, side, n, method, seed=0).raw
        assert abs(m.pinch_height_min_m - 0.01) <= 0.01, m
        assert abs(m.pinch_height_max_m - 0.34) <= 0.01, m
        assert abs(m.arm_base_height_m - 0.18) <= 0.01, m
        assert m.z_min_m == m.pinch_height_min_m and m.x_max_m > m.x_min_m


def test_overlap_nonempty_and_crosses_centreline(robot):
    report = ws.analyse(robot, 30_000)
    o = report.raw.overlap
    assert o.overlap_voxels > 0 and o.overlap_volume_m3 > 0
    assert o.crosses_centreline and o.overlap_y_min_m < 0 < o.overlap_y_max_m
    assert report.raw.left.y_min_m < 0 < report.raw.right.y_max_m


def _box_cloud(lo, hi, voxel):
    """Points at the centre of every voxel of the box [lo, hi] (multiples of voxel)."""
    axes = [np.arange(a, b - 1e-12, voxel) + voxel / 2 for a, b in zip(lo, hi, strict=False)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def test_voxel_overlap_of_known_boxes():
    v = 0.01
    left = _box_cloud((0, -0.02, 0), (0.1, 0.1, 0.1), v)
    right = _box_cloud((0, -0.1, 0), (0.1, 0.02, 0.1), v)
    o = ws.voxel_overlap(left, right, v)
    assert o.left_voxels == 10 * 12 * 10 and o.overlap_voxels == 10 * 4 * 10
    assert np.isclose(o.overlap_volume_m3, 0.1 * 0.04 * 0.1)
    assert np.isclose(o.overlap_y_min_m, -0.02) and np.isclose(o.overlap_y_max_m, 0.02)
    assert o.crosses_centreline
    right2 = _box_cloud((0, -0.1, 0), (0.1, -0.01, 0.1), v)
    o2 = ws.voxel_overlap(left, right2, v)
    assert o2.overlap_voxels == 10 * 1 * 10 and not o2.crosses_centreline
    o3 = ws.voxel_overlap(left + [0, 0, 1.0], right, v)
    assert o3.overlap_voxels == 0 and o3.overlap_y_min_m is None and not o3.crosses_centreline


def test_hull_volume_extents_and_trunk_comparison_by_hand():
    rng = np.random.default_rng(0)
    corners = np.array([[x, y, z] for x in (0, 0.2) for y in (-0.1, 0.1) for z in (0.01, 0.31)])
    pts = np.vstack([corners, rng.uniform([0, -0.1, 0.01], [0.2, 0.1, 0.31], (500, 3))])
    arm_q = rng.uniform(size=(len(pts), 3))
    base = np.array([0.05, 0.1, 0.18])
    m = ws.side_metrics("left", arm_q, pts, base)
    assert np.isclose(m.convex_hull_volume_m3, 0.2 * 0.2 * 0.3)
    assert np.isclose(ws.workspace._hull_volume_m3(pts[::-1], chunk=37), 0.2 * 0.2 * 0.3)
    assert (m.pinch_height_min_m, m.pinch_height_max_m) == (0.01, 0.31)
    assert m.lowest_point_arm_q == arm_q[np.argmin(pts[:, 2])].tolist()
    t = ws.trunk_mount_comparison("left", pts, base)
    p = pts[np.argmin(pts[:, 2])]
    calf = np.sqrt(np.sum((p - base) ** 2))
    assert np.isclose(t.calf_reach_m, calf) and np.isclose(t.trunk_reach_m, 0.36 - 0.01)
    assert np.isclose(t.reach_ratio, 0.35 / calf)
    assert np.isclose(t.vertical_drop_ratio, 0.35 / 0.17) and np.isclose(t.base_height_ratio, 2.0)
    same = np.sqrt((p[0] - 0.05) ** 2 + (p[1] - 0.1) ** 2 + 0.35**2)
    assert np.isclose(t.trunk_reach_same_offset_m, same)
    empty = ws.side_metrics("left", arm_q[:0], pts[:0], base)
    assert empty.n_samples == 0 and empty.pinch_height_min_m is None
    assert ws.trunk_mount_comparison("left", pts[:0], base) is None


def _own_calf_pairs(robot, side):
    """coal objects of the gripper/finger/yaw-servo boxes and the own calf, built by hand."""
    p = robot.arm_joint_names(side)[0][:2]
    parts = [f"{p}_arm_pitch_link", f"{p}_gripper_base", f"{p}_finger_a", f"{p}_finger_b"]
    gos = robot.collision_model.geometryObjects
    movers = [g for g in gos if g.name.rsplit("_", 1)[0] in parts]
    calf = [g for g in gos if g.name.startswith(f"{p}_calf")]
    assert len(movers) == 5 and len(calf) == 2
    return [(a, b) for a in movers for b in calf]


def _any_contact(robot, q, pairs):
    import coal

    pin.forwardKinematics(robot.model, robot.data, q)
    for a, b in pairs:
        ma = robot.data.oMi[a.parentJoint] * a.placement
        mb = robot.data.oMi[b.parentJoint] * b.placement
        res = coal.CollisionResult()
        coal.collide(
            a.geometry,
            coal.Transform3s(ma.rotation, ma.translation),
            b.geometry,
            coal.Transform3s(mb.rotation, mb.translation),
            coal.CollisionRequest(),
            res,
        )
        if res.isCollision():
            return True
    return False


def test_checker_holds_the_gripper_against_its_own_calf(robot, q_stand):
    for side in ("left", "right"):
        c = CollisionChecker(robot, sides=(side,))
        p = robot.arm_joint_names(side)[0][:2]
        own = [pn for pn in c.pair_names if any(n.startswith(f"{p}_calf") for n in pn)]
        assert len(own) == 10 and not c.in_collision(q_stand)


@pytest.mark.parametrize("side", ["left", "right"])
def test_collision_free_mask_equals_plain_coal_check(robot, q_stand, side):
    """The vectorised floor shortcut changes nothing: same mask as coal on every sample, with
    the own-calf pairs checked by hand with coal.collide."""
    s = ws.sample(robot, side, 400, seed=21, collision_free=True)
    checker = CollisionChecker(robot, sides=(side,))
    own = _own_calf_pairs(robot, side)
    q = q_stand.copy()
    expected = np.empty(400, dtype=bool)
    own_hits = 0
    for k, a in enumerate(s.arm_q):
        q[robot.arm_q_indices(side)] = a
        hit_own = _any_contact(robot, q, own)
        own_hits += hit_own
        expected[k] = s.points[k, 2] >= 0 and not checker.in_collision(q)
        assert not hit_own or checker.in_collision(q)
    assert np.array_equal(s.collision_free, expected)
    assert own_hits > 0  # the gripper does swing into its own calf
    assert 0 < expected.sum() < 400
    assert s.filtered.n_samples == expected.sum()
    assert s.filtered.pinch_height_min_m >= s.raw.pinch_height_min_m


def test_distal_floor_contact_is_a_certain_coal_collision(robot, q_stand):
    """Near the bottom of the workspace: every vectorised floor hit is a coal contact with the
    floor, and coal finds no floor contact of the gripper/fingers that the shortcut missed
    beyond a hair's breadth."""
    side = "left"
    rng = np.random.default_rng(8)
    chain = arm_chain(robot, side, q_stand)
    arm_q = np.column_stack(
        [
            rng.uniform(0.095, chain.upper[0], 300),
            rng.uniform(0.18, chain.upper[1], 300),
            rng.uniform(-0.7, 0.7, 300),
        ]
    )
    local = ws.workspace._distal_local_points(robot, side, q_stand)
    floor = ws.distal_floor_contact(chain, local, arm_q)
    lowest = chain.lowest_z(arm_q, local)
    assert 10 < floor.sum() < 290
    checker = CollisionChecker(robot, sides=(side,))
    q = q_stand.copy()
    for k, a in enumerate(arm_q):
        q[robot.arm_q_indices(side)] = a
        hits_floor = any("floor" in pair for pair in checker.colliding_pairs(q))
        if floor[k]:
            assert hits_floor
        elif hits_floor:  # only curved parts (the tube) can touch between sampled rim points
            assert lowest[k] < 1e-3


_TOP_KEYS = {
    "schema",
    "method",
    "seed",
    "samples_requested_per_side",
    "samples_per_side",
    "voxel_size_m",
    "trunk_mount_height_m",
    "floor_z_m",
    "base_configuration_q",
    "timings_s",
    "raw",
    "collision_free",
}
_SIDE_KEYS = {
    "side",
    "n_samples",
    "pinch_height_min_m",
    "pinch_height_max_m",
    "arm_base_height_m",
    "arm_base_m",
    "x_min_m",
    "x_max_m",
    "y_min_m",
    "y_max_m",
    "z_min_m",
    "z_max_m",
    "convex_hull_volume_m3",
    "lowest_point_m",
    "lowest_point_arm_q",
    "highest_point_arm_q",
}
_OVERLAP_KEYS = {
    "voxel_size_m",
    "left_voxels",
    "right_voxels",
    "overlap_voxels",
    "overlap_volume_m3",
    "overlap_y_min_m",
    "overlap_y_max_m",
    "overlap_z_min_m",
    "overlap_z_max_m",
    "crosses_centreline",
}
_TRUNK_KEYS = {
    "side",
    "floor_point_m",
    "calf_base_height_m",
    "trunk_base_height_m",
    "calf_reach_m",
    "trunk_reach_m",
    "reach_ratio",
    "trunk_reach_same_offset_m",
    "reach_ratio_same_offset",
    "calf_vertical_drop_m",
    "trunk_vertical_drop_m",
    "vertical_drop_ratio",
    "base_height_ratio",
}


def test_json_schema_and_figures(robot, tmp_path):
    report = ws.analyse(robot, 600, collision_free=True, voxel_size_m=0.02)
    paths = ws.write_report(report, robot, tmp_path)
    data = json.loads(paths["json"].read_text())
    assert set(data) == _TOP_KEYS and data["schema"] == ws.SCHEMA
    assert data["voxel_size_m"] == 0.02
    for which in ("raw", "collision_free"):
        s = data[which]
        assert set(s) == {"left", "right", "overlap", "trunk_mount"}
        assert set(s["left"]) == _SIDE_KEYS and set(s["right"]) == _SIDE_KEYS
        assert set(s["overlap"]) == _OVERLAP_KEYS
        assert set(s["trunk_mount"]) == {"left", "right"}
        assert set(s["trunk_mount"]["right"]) == _TRUNK_KEYS
    assert data["collision_free"]["left"]["n_samples"] < data["raw"]["left"]["n_samples"] == 600
    import matplotlib.image as mpimg

    for view in ("side", "front"):
        png = paths[view]
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
        img = mpimg.imread(png)[..., :3]
        blue = (img[..., 2] > 0.6) & (img[..., 0] < 0.4)
        red = (img[..., 0] > 0.6) & (img[..., 2] < 0.4)
        assert blue.sum() > 50 and red.sum() > 50  # both arms drawn


def test_bad_arguments(robot):
    lower, upper = robot.arm_limits("left")
    for n in (0, -5, 2.5, True, "10"):
        with pytest.raises(ValueError, match="positive integer"):
            ws.sample(robot, "left", n)
    with pytest.raises(ValueError, match="left"):
        ws.sample(robot, "middle", 10)
    with pytest.raises(ValueError, match="left"):
        ws.pinch_points(robot, np.zeros((2, 3)), "centre")
    with pytest.raises(ValueError, match="random"):
        ws.sample_arm_q(lower, upper, 10, "sobol")
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        ws.pinch_points(robot, np.zeros((5, 4)), "left")
    with pytest.raises(ValueError, match="voxel"):
        ws.analyse(robot, 10, voxel_size_m=0.0)
    with pytest.raises(ValueError, match="shape"):
        ws.sample(robot, "left", 10, q=np.zeros(5))
    with pytest.raises(ValueError, match="collision_free"):
        ws.sample(robot, "left", 10).points_of("collision_free")


def test_cli_workspace(tmp_path, capsys):
    assert main(["workspace", "--out", str(tmp_path), "--samples", "3000", "--collision-free"]) == 0
    out = capsys.readouterr().out
    assert "pinch z" in out and "crosses y = 0: True" in out and "collision-free" in out
    for name in ("workspace.json", "workspace_side.png", "workspace_front.png"):
        assert (tmp_path / name).stat().st_size > 0
    data = json.loads((tmp_path / "workspace.json").read_text())
    assert data["samples_per_side"] == {"left": 3000, "right": 3000}
    assert main(["workspace", "--out", str(tmp_path), "--samples", "0"]) == 2
    assert "--samples must be a positive integer" in capsys.readouterr().err
