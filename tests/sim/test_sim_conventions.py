"""The MuJoCo model is the same robot as the Pinocchio one: structure, kinematics, velocities."""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin import sim
from calfarm_kin.sim import ConventionMap, wxyz_to_xyzw, xyzw_to_wxyz


@pytest.fixture(scope="module")
def simulator(robot):
    return sim.Simulator(robot)


def _random_q(robot, rng):
    m = robot.model
    q = pin.randomConfiguration(
        m, m.lowerPositionLimit.clip(-1, None), m.upperPositionLimit.clip(None, 1)
    )
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    return q


def test_package_exposes_sim_lazily(robot):
    import calfarm_kin as ck

    assert ck.sim.build_model(robot).nbody == 46  # world + the 45 URDF links


def test_quaternion_order_is_swapped_explicitly():
    xyzw = np.array([0.1, 0.2, 0.3, 0.9])
    assert np.array_equal(xyzw_to_wxyz(xyzw), [0.9, 0.1, 0.2, 0.3])
    assert np.array_equal(wxyz_to_xyzw(xyzw_to_wxyz(xyzw)), xyzw)


def test_bodies_keep_every_urdf_link_name(robot, simulator):
    links = {ln.get("name") for ln in ET.parse(robot.urdf_path).getroot().iter("link")}
    m = simulator.model
    bodies = {m.body(i).name for i in range(1, m.nbody)}
    assert links == bodies
    assert m.jnt_type[m.body_jntadr[simulator.base_body]] == mujoco.mjtJoint.mjJNT_FREE
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, sim.FLOOR) >= 0


def test_actuators_have_the_urdf_torque_limits_and_the_arms_are_all_driven(robot, simulator):
    m = simulator.model
    efforts = {
        j.get("name"): float(j.find("limit").get("effort"))
        for j in ET.parse(robot.urdf_path).getroot().iter("joint")
        if j.find("limit") is not None and j.find("mimic") is None
    }
    driven = {}
    for a in range(m.nu):
        name = m.joint(m.actuator_trnid[a, 0]).name
        driven[name] = m.actuator_forcerange[a]
        kp = m.actuator_gainprm[a, 0]
        assert kp > 0 and m.actuator_biasprm[a, 1] == -kp  # a position servo
    assert set(driven) == set(efforts)  # 12 legs + 2 x (q1, q2, q3, gripper)
    for name, (lo, hi) in driven.items():
        assert (lo, hi) == (-efforts[name], efforts[name])


def test_head_camera_sits_at_the_go2_front_camera(simulator):
    m = simulator.model
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, sim.HEAD_CAMERA)
    assert cam >= 0 and m.cam_bodyid[cam] == simulator.base_body
    assert np.allclose(m.cam_pos[cam], sim.HEAD_CAMERA_POS_M)
    simulator.reset(simulator.robot.standing_configuration())
    view_dir = -simulator.data.cam_xmat[cam].reshape(3, 3)[:, 2]  # MuJoCo cameras look along -z
    assert np.allclose(view_dir, [1, 0, 0], atol=1e-6)


def test_positions_round_trip_and_mimic_fingers_follow(robot, simulator):
    rng = np.random.default_rng(1)
    conv = simulator.conv
    m = simulator.model
    for _ in range(50):
        q = _random_q(robot, rng)
        qpos = conv.q_to_qpos(q)
        assert np.allclose(conv.qpos_to_q(qpos), q, atol=0, rtol=0)
        for side in ("left", "right"):
            p = "FL" if side == "left" else "FR"
            a = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{p}_gripper_joint")]
            b = m.jnt_qposadr[
                mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{p}_gripper_mimic_joint")
            ]
            assert qpos[a] == qpos[b] == q[robot.idx_q(f"{p}_gripper_joint")]


def test_kinematics_agree_on_1000_random_configurations(robot, simulator):
    """Every body and both pinch points, with a random base pose, to 1e-9."""
    rng = np.random.default_rng(0)
    m, d = simulator.model, simulator.data
    pm, pd = robot.model, robot.model.createData()
    pairs = [(i, pm.getFrameId(m.body(i).name, pin.FrameType.BODY)) for i in range(1, m.nbody)]
    sites = [
        (simulator.pinch_sites[s], pm.getFrameId(robot.pinch_frame_name(s)))
        for s in ("left", "right")
    ]
    worst_p = worst_r = 0.0
    for _ in range(1000):
        q = _random_q(robot, rng)
        d.qpos[:] = simulator.conv.q_to_qpos(q)
        mujoco.mj_kinematics(m, d)
        pin.framesForwardKinematics(pm, pd, q)
        for b, f in pairs:
            worst_p = max(worst_p, np.abs(d.xpos[b] - pd.oMf[f].translation).max())
            worst_r = max(worst_r, np.abs(d.xmat[b].reshape(3, 3) - pd.oMf[f].rotation).max())
        for s, f in sites:
            worst_p = max(worst_p, np.abs(d.site_xpos[s] - pd.oMf[f].translation).max())
            worst_r = max(worst_r, np.abs(d.site_xmat[s].reshape(3, 3) - pd.oMf[f].rotation).max())
    assert worst_p < 1e-9 and worst_r < 1e-9, (worst_p, worst_r)


def test_free_joint_velocity_frames(robot, simulator):
    """Body twists from MuJoCo's qvel equal Pinocchio's from v (base linear: world vs local)."""
    rng = np.random.default_rng(2)
    m, d = simulator.model, simulator.data
    pm, pd = robot.model, robot.model.createData()
    conv = simulator.conv
    res = np.zeros(6)
    for _ in range(30):
        q = _random_q(robot, rng)
        v = rng.normal(size=pm.nv)
        d.qpos[:] = conv.q_to_qpos(q)
        d.qvel[:] = conv.v_to_qvel(q, v)
        mujoco.mj_forward(m, d)
        pin.forwardKinematics(pm, pd, q, v)
        pin.updateFramePlacements(pm, pd)
        for b in range(1, m.nbody):
            f = pm.getFrameId(m.body(b).name, pin.FrameType.BODY)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, b, res, 0)  # body frame
            tw = pin.getFrameVelocity(pm, pd, f, pin.LOCAL_WORLD_ALIGNED)
            assert np.allclose(res[3:], tw.linear, atol=1e-9)
            assert np.allclose(res[:3], tw.angular, atol=1e-9)
        assert np.allclose(conv.qvel_to_v(d.qpos, d.qvel), v, atol=1e-12)


def test_actuator_order_matches_the_transmissions(robot, simulator):
    """ctrl from q equals each actuator's own joint coordinate as MuJoCo computes it."""
    rng = np.random.default_rng(3)
    m, d = simulator.model, simulator.data
    q = _random_q(robot, rng)
    d.qpos[:] = simulator.conv.q_to_qpos(q)
    mujoco.mj_forward(m, d)
    assert np.allclose(simulator.conv.q_to_ctrl(q), d.actuator_length, atol=1e-12)
    assert len(simulator.conv.act_names) == m.nu


def test_bad_sizes_are_named(simulator):
    with pytest.raises(ValueError, match=r"q must have shape \(27,\)"):
        simulator.conv.q_to_qpos(np.zeros(5))
    with pytest.raises(ValueError, match="qpos must have shape"):
        simulator.conv.qpos_to_q(np.zeros(3))


def test_a_model_of_another_robot_is_refused(robot):
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="base")
    body.add_freejoint()
    body.add_geom(size=[0.1, 0, 0])
    with pytest.raises(ValueError, match="no MuJoCo joint"):
        ConventionMap.build(robot.model, spec.compile())


def test_no_contact_besides_the_feet_at_rest(robot, simulator):
    """The excludes cover every overlap of the coarse meshes in the stance, over the stroke."""
    q = robot.standing_configuration()
    for q1 in np.linspace(0.0, 0.105, 6):
        qq = q.copy()
        qq[2] += 0.001
        for side in ("left", "right"):
            qq[robot.arm_q_indices(side)] = (q1, 0.0, 0.0)
        simulator.reset(qq)
        assert simulator.non_foot_contacts() == []


def test_without_the_excludes_the_meshes_touch_at_rest(robot):
    spec = sim.build_spec(robot)
    for e in list(spec.excludes):
        spec.delete(e)
    s = sim.Simulator(robot, spec.compile())
    q = robot.standing_configuration()
    q[2] += 0.001
    s.reset(q)
    touching = {frozenset(p) for p in s.non_foot_contacts()}
    assert frozenset(("base", "FL_thigh")) in touching


def test_inertia_and_gravity_agree(robot, simulator):
    """Same robot dynamically: M and g of Pinocchio equal MuJoCo's mapped through v -> qvel.

    MuJoCo's mimic finger is its own dof tied by an equality, so its qvel is the image of the
    gripper's v; G = d qvel / d v maps both (and the free joint's world/base frames).
    """
    rng = np.random.default_rng(5)
    m, d = simulator.model, simulator.data
    pm, pd = robot.model, robot.model.createData()
    assert sum(m.body_mass) == pytest.approx(robot.total_mass_kg(), abs=1e-12)
    for _ in range(20):
        q = _random_q(robot, rng)
        G = np.column_stack([simulator.conv.v_to_qvel(q, e) for e in np.eye(pm.nv)])
        d.qpos[:] = simulator.conv.q_to_qpos(q)
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        M -= np.diag(m.dof_armature)  # rotor inertia exists only in the simulator
        Mp = pin.crba(pm, pd, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.allclose(G.T @ M @ G, Mp, atol=1e-10)
        assert np.allclose(G.T @ d.qfrc_bias, pin.computeGeneralizedGravity(pm, pd, q), atol=1e-10)
