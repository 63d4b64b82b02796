"""The modified Go2 model: URDF structure, design numbers, stance, and error paths."""

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import calfarm_kin as ck
from calfarm_kin.model import (
    CollisionChecker,
    generate_urdf,
    shipped_urdf_path,
    stock_go2_urdf_path,
    urdf_for_mujoco,
)

SIDES = {"left": "FL", "right": "FR"}


def _joint(root, name):
    el = root.find(f"joint[@name='{name}']")
    assert el is not None, name
    return el


def test_generator_output_equals_shipped_file():
    assert generate_urdf() == shipped_urdf_path().read_text()


def test_loads_in_pinocchio_with_free_flyer_and_mimic(robot):
    m = robot.model
    assert m.joints[1].shortname() == "JointModelFreeFlyer"
    # 7 base + 12 legs + 2 x (3 arm + 1 gripper); the mimic finger adds no coordinate
    assert (m.nq, m.nv) == (27, 26)
    for p in SIDES.values():
        mimic = m.joints[m.getJointId(f"{p}_gripper_mimic_joint")]
        assert mimic.shortname() == "JointModelMimic"
        assert mimic.idx_q == m.joints[m.getJointId(f"{p}_gripper_joint")].idx_q


def test_compiles_in_mujoco_with_same_joints_and_mimic():
    spec = mujoco.MjSpec.from_string(urdf_for_mujoco())
    spec.compiler.fusestatic = False
    mj = spec.compile()
    names = {mj.joint(i).name for i in range(mj.njnt)}
    for p in SIDES.values():
        for j in (
            "arm_slide_joint",
            "arm_pitch_joint",
            "arm_yaw_joint",
            "gripper_joint",
            "gripper_mimic_joint",
        ):
            assert f"{p}_{j}" in names
    # MuJoCo turns each URDF mimic into a joint equality: finger b follows finger a
    eq_pairs = {
        (mj.joint(mj.eq_obj1id[k]).name, mj.joint(mj.eq_obj2id[k]).name) for k in range(mj.neq)
    }
    assert eq_pairs == {(f"{p}_gripper_mimic_joint", f"{p}_gripper_joint") for p in SIDES.values()}
    data = mujoco.MjData(mj)
    a = mj.joint("FL_gripper_joint").qposadr[0]
    b = mj.joint("FL_gripper_mimic_joint").qposadr[0]
    data.qpos[a] = 0.015
    mujoco.mj_forward(mj, data)
    assert abs(data.efc_pos[: mj.neq].min()) > 0.01  # violated until the follower moves
    data.qpos[b] = 0.015
    mujoco.mj_forward(mj, data)
    assert np.allclose(data.efc_pos[:2], 0.0, atol=1e-12)


def test_joint_names_types_and_limits(robot):
    root = ET.parse(shipped_urdf_path()).getroot()
    for side, p in SIDES.items():
        assert robot.arm_joint_names(side) == [
            f"{p}_arm_slide_joint",
            f"{p}_arm_pitch_joint",
            f"{p}_arm_yaw_joint",
        ]
        slide = _joint(root, f"{p}_arm_slide_joint")
        assert slide.get("type") == "prismatic"
        lim = slide.find("limit")
        assert float(lim.get("upper")) - float(lim.get("lower")) == pytest.approx(0.105, abs=1e-12)
        for name in ("arm_pitch_joint", "arm_yaw_joint"):
            assert _joint(root, f"{p}_{name}").get("type") == "revolute"
        assert _joint(root, f"{p}_gripper_joint").get("type") == "prismatic"
        mimic = _joint(root, f"{p}_gripper_mimic_joint").find("mimic")
        assert mimic.get("joint") == f"{p}_gripper_joint"
        lo, hi = robot.arm_limits(side)
        assert hi[0] - lo[0] == pytest.approx(0.105, abs=1e-12)


def test_slider_moves_down_toward_the_ground(robot, q_stand):
    for side in SIDES:
        q = q_stand.copy()
        z0 = robot.pinch_point(q, side)[2]
        q[robot.arm_q_indices(side)[0]] = 0.105
        assert robot.pinch_point(q, side)[2] < z0 - 0.08  # 0.105 along a 37 deg calf


def test_yaw_axis_vertical_in_stance_and_sweeps_toward_centreline(robot, q_stand):
    for side in SIDES:
        jid = robot.joint_id(robot.arm_joint_names(side)[2])
        pin.forwardKinematics(robot.model, robot.data, q_stand)
        axis = robot.data.oMi[jid].rotation[:, 2]
        assert np.allclose(axis, [0, 0, 1], atol=1e-9)
        q = q_stand.copy()
        q[robot.arm_q_indices(side)] = [0.0, 0.0, -math.pi / 2 if side == "left" else math.pi / 2]
        y = robot.pinch_point(q, side)[1]
        assert (y < 0) if side == "left" else (y > 0)  # crosses the centreline


def test_gripper_opening_is_4cm(robot, q_stand):
    for side, p in SIDES.items():
        assert robot.gripper_opening_m(q_stand, side) == pytest.approx(0.0, abs=1e-12)
        q = q_stand.copy()
        q[robot.idx_q(f"{p}_gripper_joint")] = robot.model.upperPositionLimit[
            robot.idx_q(f"{p}_gripper_joint")
        ]
        assert robot.gripper_opening_m(q, side) == pytest.approx(0.04, abs=1e-12)
        assert robot.gripper_opening_m(
            robot.with_gripper_opening(q_stand, side, 0.025), side
        ) == pytest.approx(0.025, abs=1e-12)


def test_knee_stop_is_exactly_8_degrees(robot):
    stock = pin.buildModelFromUrdf(str(stock_go2_urdf_path()), pin.JointModelFreeFlyer())
    for leg in ("FL", "FR", "RL", "RR"):
        i = stock.joints[stock.getJointId(f"{leg}_calf_joint")].idx_q
        j = robot.idx_q(f"{leg}_calf_joint")
        delta = robot.model.lowerPositionLimit[j] - stock.lowerPositionLimit[i]
        expected = math.radians(8.0) if leg in ("FL", "FR") else 0.0
        assert delta == pytest.approx(expected, abs=1e-9)
        assert robot.model.upperPositionLimit[j] == stock.upperPositionLimit[i]


def test_rear_legs_and_trunk_unchanged():
    stock = ET.parse(stock_go2_urdf_path()).getroot()
    ours = ET.parse(shipped_urdf_path()).getroot()

    def dump(root, name, tag):
        el = root.find(f"{tag}[@name='{name}']")
        return ET.tostring(el, encoding="unicode").split()

    for name in [
        "base",
        "RL_hip",
        "RL_thigh",
        "RL_calf",
        "RL_foot",
        "RR_calf",
        "FL_calf",
        "FL_thigh",
    ]:
        assert dump(stock, name, "link") == dump(ours, name, "link"), name
    for name in [
        "RL_hip_joint",
        "RL_thigh_joint",
        "RL_calf_joint",
        "RR_calf_joint",
        "FL_hip_joint",
    ]:
        assert dump(stock, name, "joint") == dump(ours, name, "joint"), name


def test_new_parts_are_heavier_and_have_valid_inertia(robot):
    stock = pin.buildModelFromUrdf(str(stock_go2_urdf_path()), pin.JointModelFreeFlyer())
    added = robot.total_mass_kg() - sum(i.mass for i in stock.inertias)
    assert 0.4 < added < 1.5  # two arms of stepper, two servos, gripper each
    for jid in range(1, robot.model.njoints):
        inertia = robot.model.inertias[jid]
        if inertia.mass > 0:
            assert np.all(np.linalg.eigvalsh(inertia.inertia) > 0), robot.model.names[jid]


def test_arm_base_height_in_stance(robot, q_stand):
    for side in SIDES:
        assert robot.arm_base_point(q_stand, side)[2] == pytest.approx(0.18, abs=0.01)


def test_standing_feet_on_floor_and_base_level(robot, q_stand):
    assert np.allclose(q_stand[3:7], [0, 0, 0, 1])
    pin.forwardKinematics(robot.model, robot.data, q_stand)
    from calfarm_kin.model import geometry_vertices as _vertices

    for leg in ("FL", "FR", "RL", "RR"):
        go = next(
            g for g in robot.collision_model.geometryObjects if g.name.startswith(f"{leg}_foot")
        )
        M = robot.data.oMi[go.parentJoint] * go.placement
        z = (M.rotation @ _vertices(go).T)[2] + M.translation[2]
        assert abs(z.min()) < 1e-3, leg


def test_arms_clear_in_stance(robot, q_stand):
    checker = CollisionChecker(robot)
    assert checker.colliding_pairs(q_stand) == []
    for side in SIDES:
        assert checker.colliding_pairs(robot.with_gripper_opening(q_stand, side, 0.04)) == []
    d, pair = checker.min_distance_m(q_stand)
    assert d > 0.0, pair


def test_collision_checker_can_fail(robot, q_stand):
    checker = CollisionChecker(robot)
    q = q_stand.copy()
    q[robot.arm_q_indices("left")] = [0.105, 0.2269, 0.0]  # full stroke, pitched down
    q[2] -= 0.03  # base lowered: gripper in the floor
    assert ("FL_finger_a_0", "floor") in checker.colliding_pairs(q)


def test_pinch_point_matches_frame(robot, q_stand):
    for side, p in SIDES.items():
        pin.framesForwardKinematics(robot.model, robot.data, q_stand)
        expected = robot.data.oMf[robot.model.getFrameId(f"{p}_pinch")].translation
        assert np.allclose(robot.pinch_point(q_stand, side), expected)
        assert robot.pinch_point(q_stand, side).shape == (3,)


def test_bad_side_names_valid_sides(robot, q_stand):
    with pytest.raises(ValueError, match=r"left.*right"):
        robot.arm_joint_names("front")
    with pytest.raises(ValueError, match=r"left.*right"):
        robot.pinch_point(q_stand, "FL")


def test_bad_q(robot, q_stand):
    with pytest.raises(ValueError, match="27"):
        robot.pinch_point(q_stand[:10], "left")
    bad = q_stand.copy()
    bad[8] = np.nan
    with pytest.raises(ValueError, match="finite"):
        robot.pinch_point(bad, "left")


def test_missing_urdf_names_path(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        ck.load_robot(missing)


def test_missing_mesh_names_path(tmp_path):
    text = shipped_urdf_path().read_text().replace("foot_convex.stl", "foot_gone.stl")
    path = tmp_path / "broken.urdf"
    path.write_text(text)
    with pytest.raises(FileNotFoundError, match="foot_gone.stl"):
        ck.load_robot(path)


def test_broken_urdf_names_path(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text(shipped_urdf_path().read_text()[:5000])
    with pytest.raises(ValueError, match="broken.urdf"):
        ck.load_robot(path)


def test_missing_package_dir_names_path(tmp_path):
    with pytest.raises(FileNotFoundError, match="not_here"):
        ck.load_robot(package_dir=tmp_path / "not_here")


def test_every_design_number_has_unit_and_source():
    for p in ck.PARAMETERS:
        assert p.unit and len(p.source) > 10, p.name
    with pytest.raises(KeyError, match="known"):
        ck.param("no_such_thing")


def test_one_sided_checker_keeps_pairs_with_the_other_arm(robot):
    right = CollisionChecker(robot, sides=("right",))
    assert any(
        a.startswith("FL_gripper") or b.startswith("FL_gripper") for a, b in right.pair_names
    )
    assert len(set(right.pair_names)) == len(right.pair_names)


def test_collision_checker_takes_one_side_or_several(robot):
    one = CollisionChecker(robot, "left")
    assert one.sides == ("left",)
    assert CollisionChecker(robot, ("left", "right")).sides == ("left", "right")
    for bad in ("centre", ("left", "l"), ()):
        with pytest.raises(ck.CalfarmError, match="sides must be one of"):
            CollisionChecker(robot, bad)
