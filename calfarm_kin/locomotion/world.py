"""The walking simulator: our robot or the stock Go2 on a floor, sphere feet, friction, payload.

Builds on `sim.build_spec`; adds only what walking needs: feet collided as spheres (an option;
the mesh feet cost more per contact and roll less predictably), one floor friction, and a free
payload box that the gripper grasps before walking (the 0.5 kg basket carry).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from calfarm_kin.design import param, side_prefix
from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.legs import foot_radius_m, nominal_stance
from calfarm_kin.locomotion.params import loco_param
from calfarm_kin.model.robot import Robot, load_robot
from calfarm_kin.sim.mjcf import TIMESTEP_S, build_spec
from calfarm_kin.sim.simulator import Simulator

__all__ = [
    "ROBOT_KINDS",
    "WorldOptions",
    "load_walking_robot",
    "set_feet",
    "walking_simulator",
    "grasp_payload",
    "payload_offset",
    "PAYLOAD_BODY",
    "carry_configuration",
    "grip_squeeze",
    "restitution_solref",
]

ROBOT_KINDS = ("calfarm", "stock")
PAYLOAD_BODY = "payload"
# carry pose (q1, q2, q3): slider 4 cm out (pinch ~9 cm above the floor), level, forward
CARRY_ARM_Q = (0.04, 0.0, 0.0)


@dataclass(frozen=True)
class WorldOptions:
    """How to build the walking world."""

    sphere_feet: bool = True
    friction: float = 0.8
    payload_kg: float = 0.0
    payload_side: str = "left"
    restitution: float = 0.0
    timestep_s: float = TIMESTEP_S

    def check(self) -> None:
        if not (np.isfinite(self.friction) and 0.05 <= self.friction <= 3.0):
            raise CalfarmError(f"friction must be within [0.05, 3.0], got {self.friction!r}")
        if not (np.isfinite(self.payload_kg) and 0.0 <= self.payload_kg <= 2.0):
            raise CalfarmError(f"payload_kg must be within [0, 2] kg, got {self.payload_kg!r}")
        if self.payload_side not in ("left", "right"):
            raise CalfarmError(f"payload_side must be 'left' or 'right', got {self.payload_side!r}")
        if not 0.0 <= self.restitution < 1.0:
            raise CalfarmError(f"restitution must be within [0, 1), got {self.restitution!r}")


def load_walking_robot(kind: str = "calfarm") -> Robot:
    """Our modified Go2 (shipped URDF) or the stock Go2 of example-robot-data."""
    if kind == "calfarm":
        return load_robot(visual=False)
    if kind == "stock":
        from calfarm_kin.model.urdf import stock_go2_urdf_path

        return load_robot(stock_go2_urdf_path(), visual=False, require_arms=False)
    raise CalfarmError(f"robot must be one of {list(ROBOT_KINDS)}, got {kind!r}")


def restitution_solref(e: float) -> list[float]:
    """MuJoCo (timeconst, dampratio) whose mass-spring contact rebounds with restitution e."""
    if e <= 0.0:
        return [0.02, 1.0]
    ln = np.log(e)
    return [0.02, float(-ln / np.sqrt(np.pi**2 + ln**2))]


def set_feet(spec: mujoco.MjSpec, robot: Robot, opt: WorldOptions) -> None:
    """The feet of a `build_spec` spec as the walker expects them: spheres (with
    `opt.sphere_feet`), the floor friction and restitution of `opt`."""
    radius = foot_radius_m(robot)
    for geom in spec.geoms:
        if (
            geom.parent.name.endswith("_foot")
            and geom.classname.name != "visual"
            and geom.contype != 0
        ):
            if opt.sphere_feet:
                geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
                geom.meshname = ""
                geom.size = [radius, 0.0, 0.0]
                geom.pos = [0.0, 0.0, 0.0]
            geom.friction = [opt.friction, 0.02, 0.01]
            geom.solref = restitution_solref(opt.restitution)


def walking_simulator(robot: Robot, *, options: WorldOptions | None = None) -> Simulator:
    """A Simulator for walking: `build_spec` plus sphere feet, friction and the payload box."""
    opt = options or WorldOptions()
    opt.check()
    spec = build_spec(robot, timestep_s=opt.timestep_s)
    set_feet(spec, robot, opt)
    if opt.payload_kg > 0:
        if not robot.model.existJointName(f"{side_prefix(opt.payload_side)}_gripper_joint"):
            raise CalfarmError("a payload needs a gripper: use robot 'calfarm'")
        h = loco_param("payload_box_half_m")
        body = spec.worldbody.add_body(name=PAYLOAD_BODY, pos=[0.5, 0.0, 0.1])
        body.add_freejoint(name=f"{PAYLOAD_BODY}_joint")
        # a hard box: its contacts win (priority) and are as stiff as the time step allows
        # (timeconst 2 dt); MuJoCo's default soft contact lets a 20 N squeeze push the light
        # finger pads 8 mm into it
        body.add_geom(
            name=f"{PAYLOAD_BODY}_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[h * 0.8, h, h],
            mass=opt.payload_kg,
            friction=[1.2, 0.02, 0.001],
            condim=4,
            rgba=[0.9, 0.5, 0.1, 1],
            priority=2,
            solref=[2.0 * opt.timestep_s, 1.0],
            solimp=[0.99, 0.999, 0.001, 0.5, 2.0],
        )
        body.gravcomp = 1.0
    return Simulator(robot, spec.compile())


def carry_configuration(robot: Robot, side: str, *, opening_m: float | None = None) -> np.ndarray:
    """Stance with one slider out to the carry pose (gripper at `opening_m`, default closed)."""
    q = nominal_stance(robot)
    q[robot.arm_q_indices(side)] = CARRY_ARM_Q
    if opening_m is not None:
        q = robot.with_gripper_opening(q, side, opening_m)
    return q


def grasp_payload(sim: Simulator, side: str, *, settle_s: float = 0.3) -> np.ndarray:
    """Reset into the carry pose, close the gripper on the floating box, then give it weight.

    Returns the configuration the arms must hold (gripper closed: squeezing at its force limit).
    """
    m, d = sim.model, sim.data
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
    if body < 0:
        raise CalfarmError("this simulator has no payload; build it with payload_kg > 0")
    robot = sim.robot
    q_open = carry_configuration(robot, side, opening_m=param("gripper_opening_max_m"))
    q_closed = carry_configuration(robot, side)
    sim.reset(q_open)
    sim.command(q_open, sim.leg_feedforward(q_open))
    site = sim.pinch_sites[side]
    jnt = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{PAYLOAD_BODY}_joint")
    qa, da = m.jnt_qposadr[jnt], m.jnt_dofadr[jnt]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, d.site_xmat[site])
    d.qpos[qa : qa + 3] = d.site_xpos[site]
    d.qpos[qa + 3 : qa + 7] = quat
    d.qvel[da : da + 6] = 0.0
    m.body_gravcomp[body] = 1.0
    mujoco.mj_forward(m, d)
    sim.command(q_closed, sim.leg_feedforward(q_closed))
    sim.step(int(round(settle_s / m.opt.timestep)))
    m.body_gravcomp[body] = 0.0
    return q_closed


def payload_offset(sim: Simulator, side: str) -> float:
    """Distance from the payload box centre to the pinch point [m] (held: ~0)."""
    body = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
    return float(np.linalg.norm(sim.data.xpos[body] - sim.pinch_point(side)))


def grip_squeeze(sim: Simulator, side: str) -> tuple[int, float]:
    """(v index, feed-forward torque) making the closed gripper squeeze at its rated force.

    The gripper's position servo alone pushes with kp x opening (~6 N on the 24 mm box); a trot
    shakes the box sideways at 10-30 m/s^2, which unloads one pad, and the box slides out. With
    this feed-forward the pads squeeze at `gripper_effort_n` (20 N), like a current-limited
    gripper closing on an object.
    """
    from calfarm_kin.sim.mjcf import GRIPPER_KP

    robot = sim.robot
    name = robot.gripper_joint_name(side)
    q4 = float(sim.q()[robot.idx_q(name)])
    servo = GRIPPER_KP * max(q4, 0.0)
    return robot.idx_v(name), -max(param("gripper_effort_n") - servo, 0.0)
