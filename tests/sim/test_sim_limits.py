"""MuJoCo holds the URDF's joint limits (knee stop included) and agrees with Pinocchio on them.

The limits are read from the URDF file itself, not from either model, so a range lost or changed
on the way into MuJoCo fails here.
"""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin import sim
from calfarm_kin.model.urdf import shipped_urdf_path

URDF_TOL = 1e-8  # the URDF writes 9 significant digits


@pytest.fixture(scope="module")
def simulator(robot):
    return sim.Simulator(robot)


@pytest.fixture(scope="module")
def urdf_limits():
    root = ET.parse(shipped_urdf_path()).getroot()
    out = {}
    for j in root.iter("joint"):
        if j.get("type") in ("revolute", "prismatic"):
            lim = j.find("limit")
            out[j.get("name")] = (
                float(lim.get("lower")),
                float(lim.get("upper")),
                float(lim.get("effort")),
            )
    return out


def test_every_urdf_joint_is_limited_in_mujoco_with_the_urdf_range(simulator, urdf_limits):
    m = simulator.model
    assert {"FL_calf_joint", "FR_calf_joint", "FL_arm_pitch_joint"} <= set(urdf_limits)
    for name, (lo, hi, _) in urdf_limits.items():
        j = m.joint(name)
        assert m.jnt_limited[j.id] == 1, name
        assert m.jnt_range[j.id] == pytest.approx([lo, hi], abs=URDF_TOL), name


def test_knee_stop_reaches_mujoco(simulator, urdf_limits):
    m = simulator.model
    for front, rear in (("FL", "RL"), ("FR", "RR")):
        front_lo = m.jnt_range[m.joint(f"{front}_calf_joint").id][0]
        rear_lo = m.jnt_range[m.joint(f"{rear}_calf_joint").id][0]
        assert front_lo - rear_lo == pytest.approx(np.radians(8.0), abs=URDF_TOL)


def test_actuator_control_and_force_ranges_are_the_urdfs(simulator, urdf_limits):
    m = simulator.model
    driven = set()
    for a in range(m.nu):
        assert m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        name = m.joint(m.actuator_trnid[a, 0]).name
        lo, hi, effort = urdf_limits[name]
        assert m.actuator_ctrllimited[a] == 1 and m.actuator_forcelimited[a] == 1, name
        assert m.actuator_ctrlrange[a] == pytest.approx([lo, hi], abs=URDF_TOL), name
        assert m.actuator_forcerange[a] == pytest.approx([-effort, effort], abs=URDF_TOL), name
        driven.add(name)
    # every joint but the mimic finger (held by an equality) has an actuator
    assert set(urdf_limits) - driven == {"FL_gripper_mimic_joint", "FR_gripper_mimic_joint"}


def _full_range_q(robot, rng, corners: bool):
    """A configuration anywhere inside the full joint limits (or at a corner of them)."""
    m = robot.model
    lo, hi = m.lowerPositionLimit[7:], m.upperPositionLimit[7:]
    q = np.zeros(m.nq)
    q[7:] = np.where(rng.random(len(lo)) < 0.5, lo, hi) if corners else rng.uniform(lo, hi)
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    return q


def test_pinocchio_and_mujoco_agree_over_the_full_joint_ranges(robot, simulator):
    """Every body and both pinch points at 600 configurations spread over the whole ranges,
    200 of them at corners (full pitch-up, yaw at +-90 deg, full stroke, the knee stop)."""
    rng = np.random.default_rng(16)
    m, d = simulator.model, simulator.data
    pm, pd = robot.model, robot.model.createData()
    pairs = [(i, pm.getFrameId(m.body(i).name, pin.FrameType.BODY)) for i in range(1, m.nbody)]
    sites = [
        (simulator.pinch_sites[s], pm.getFrameId(robot.pinch_frame_name(s)))
        for s in ("left", "right")
    ]
    pitch = robot.idx_q("FL_arm_pitch_joint")
    visited_low_pitch = False
    worst = 0.0
    for k in range(600):
        q = _full_range_q(robot, rng, corners=k < 200)
        visited_low_pitch |= q[pitch] < -1.9
        d.qpos[:] = simulator.conv.q_to_qpos(q)
        mujoco.mj_kinematics(m, d)
        pin.framesForwardKinematics(pm, pd, q)
        for b, f in pairs:
            worst = max(
                worst,
                np.abs(d.xpos[b] - pd.oMf[f].translation).max(),
                np.abs(d.xmat[b].reshape(3, 3) - pd.oMf[f].rotation).max(),
            )
        for s, f in sites:
            worst = max(worst, np.abs(d.site_xpos[s] - pd.oMf[f].translation).max())
    assert visited_low_pitch
    assert worst < 1e-9, worst
