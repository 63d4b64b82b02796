"""The walking simulator: our robot or the stock Go2 on a floor, sphere feet, friction, payload.

Builds on `sim.build_spec`; adds only what walking needs: feet collided as spheres (an option;
the mesh feet cost more per contact and roll less predictably), one floor friction, and a free
payload box that the gripper grasps before walking (the 0.5 kg basket carry).

Two integration choices keep a friction grip held while trotting (issue 12, docs/walking.md):
the box's six free coordinates are relative to the pinch frame, and the walking world steps
with semi-implicit Euler.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from calfarm_kin.design import side_prefix
from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.legs import foot_radius_m, nominal_stance
from calfarm_kin.locomotion.params import loco_param
from calfarm_kin.model.robot import Robot, load_robot
from calfarm_kin.sim.config import DEFAULT_SIM
from calfarm_kin.sim.simulator import Simulator
from calfarm_kin.sim.spec import TIMESTEP_S, build_spec
from calfarm_kin.sim.terrain import parse_terrain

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
    "pad_forces",
    "drop_payload",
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
    terrain: str = "flat"  # `sim.terrain.parse_terrain`'s forms
    terrain_seed: int = 0  # the rough ground's random heights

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
    """A Simulator for walking: `build_spec` plus sphere feet, friction and the payload box.

    Semi-implicit Euler, not build_spec's implicitfast: implicitfast integrates the legs' PD
    damping implicitly after the constraint solver has found contact forces for the unmodified
    mass matrix, so at each touchdown the calf (and the arm on it) moves up to 0.3 rad/s
    differently from what the gripper's contacts were solved for: the held box slipped 0.2 mm per
    step. At 4 ms explicit damping is stable (h (kv + damping) / I < 2 for every joint).
    """
    opt = options or WorldOptions()
    opt.check()
    spec = build_spec(robot, timestep_s=opt.timestep_s)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP
    set_feet(spec, robot, opt)
    terrain = parse_terrain(opt.terrain, seed=opt.terrain_seed)
    terrain.add_to(spec, friction=DEFAULT_SIM.floor_friction)
    if opt.payload_kg > 0:
        if not robot.model.existJointName(f"{side_prefix(opt.payload_side)}_gripper_joint"):
            raise CalfarmError("a payload needs a gripper: use robot 'calfarm'")
        _add_payload(spec, opt)
    sim = Simulator(robot, spec.compile())
    sim.terrain = terrain
    return sim


def _add_payload(spec: mujoco.MjSpec, opt: WorldOptions) -> None:
    """The box, free in six coordinates taken relative to the pinch frame of the carrying arm.

    The same rigid body as one with a world free joint, held only by the pads' friction; but a
    world free joint moves the box on straight lines each step while the pads move on the
    calf's arcs, and MuJoCo's friction (a velocity constraint) never undoes that position
    error: the box crept out of the pads at h w^2 r / 2 (~1 mm/s at 4 ms, halving with the step).
    In pinch coordinates a held box's coordinates simply stay put.
    """
    h = loco_param("payload_box_half_m")
    sim = DEFAULT_SIM
    pinch = spec.body(f"{side_prefix(opt.payload_side)}_pinch")
    body = pinch.add_body(name=PAYLOAD_BODY)
    for axis, name in zip(np.eye(3), "xyz", strict=True):
        body.add_joint(name=f"{PAYLOAD_BODY}_{name}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    body.add_joint(name=f"{PAYLOAD_BODY}_rot", type=mujoco.mjtJoint.mjJNT_BALL)
    # a hard box: its contacts win (priority) and are as stiff as the time step allows;
    # MuJoCo's default soft contact lets a 20 N squeeze push the light finger pads 8 mm into it
    body.add_geom(
        name=f"{PAYLOAD_BODY}_box",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[h * 0.8, h, h],
        mass=opt.payload_kg,
        friction=list(sim.pad_friction),
        condim=4,
        rgba=[0.9, 0.5, 0.1, 1],
        priority=2,
        solref=[sim.payload_contact_timeconst_steps * opt.timestep_s, 1.0],
        solimp=[
            sim.payload_contact_dmin,
            sim.payload_contact_dmax,
            sim.payload_contact_width_m,
            0.5,
            2.0,
        ],
    )
    body.gravcomp = 1.0


def carry_configuration(robot: Robot, side: str, *, opening_m: float | None = None) -> np.ndarray:
    """Stance with one slider out to the carry pose (gripper at `opening_m`, default closed)."""
    q = nominal_stance(robot)
    q[robot.arm_q_indices(side)] = CARRY_ARM_Q
    if opening_m is not None:
        q = robot.with_gripper_opening(q, side, opening_m)
    return q


def grasp_payload(sim: Simulator, side: str, *, settle_s: float = 0.3) -> np.ndarray:
    """Reset into the carry pose (the box between the open pads), close the gripper, then weigh it.

    Returns the configuration the arms must hold (gripper closed: squeezing at its force limit).
    """
    m, d = sim.model, sim.data
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
    if body < 0:
        raise CalfarmError("this simulator has no payload; build it with payload_kg > 0")
    carrier = m.body(m.body_parentid[body]).name
    if carrier != f"{side_prefix(side)}_pinch":
        raise CalfarmError(f"the payload is in the {carrier!r} gripper, not the {side!r} one")
    robot = sim.robot
    q_open = carry_configuration(robot, side, opening_m=robot.design.gripper_opening_max_m)
    q_closed = carry_configuration(robot, side)
    q_open[2] += sim.terrain.start_height_m
    q_closed[2] += sim.terrain.start_height_m
    sim.reset(q_open)
    sim.command(q_open, sim.leg_feedforward(q_open))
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


def drop_payload(sim: Simulator) -> None:
    """Take a box that slid out of the gripper out of the physics (run_walk, once it is lost).

    In pinch coordinates a box lying metres away from the swinging calf integrates badly (the
    same h w^2 r error, now with r in metres) and eventually trips the divergence check. A lost
    box no longer matters to the carry, so it becomes a 1 g ghost without contacts or weight,
    damped onto its frame (the walker, not told, still compensates for the payload it lost).
    """
    m = sim.model
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
    geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{PAYLOAD_BODY}_box")
    if body < 0:
        raise CalfarmError("this simulator has no payload")
    scale = sim.sim_config.dropped_payload_mass_kg / float(m.body_mass[body])
    m.body_mass[body] *= scale
    m.body_inertia[body] *= scale
    m.body_gravcomp[body] = 1.0
    m.geom_contype[geom] = m.geom_conaffinity[geom] = 0
    d0 = m.body_dofadr[body]
    # explicit damping b = inertia / h (h b / I = 1, stable below 2): the ghost follows its frame
    # within about a step; three slides (mass) then the ball joint (principal inertias)
    m.dof_damping[d0 : d0 + 3] = m.body_mass[body] / m.opt.timestep
    m.dof_damping[d0 + 3 : d0 + 6] = m.body_inertia[body] / m.opt.timestep
    sim.data.qvel[d0 : d0 + 6] = 0.0


def pad_forces(sim: Simulator, side: str) -> tuple[float, float]:
    """(squeeze, friction) [N] the two pads put on the box: the sum of their normal forces, and
    the magnitude of the net tangential (friction) force they carry; (0, 0) without contact."""
    m, d = sim.model, sim.data
    box = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{PAYLOAD_BODY}_box")
    p = side_prefix(side)
    pads = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{p}_finger_{f}") for f in "ab"}
    normal, tangential, f6 = 0.0, np.zeros(3), np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if box not in (c.geom1, c.geom2):
            continue
        other = c.geom2 if c.geom1 == box else c.geom1
        if m.geom_bodyid[other] not in pads:
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        normal += f6[0]
        sign = 1.0 if c.geom2 == box else -1.0  # contact force acts on geom2
        tangential += sign * (c.frame.reshape(3, 3)[1:].T @ f6[1:3])
    return normal, float(np.linalg.norm(tangential))


def grip_squeeze(
    sim: Simulator, side: str, *, effort_n: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(MuJoCo dof indices, forces [N]) that make the closed gripper squeeze at its rated force.

    The gripper's position servo alone pushes finger a with kp x opening (~7.5 N on the 30 mm
    box); like a current-limited gripper closing on an object, the pinion drives both racks at
    `gripper_effort_n` (20 N; less with `effort_n`) each: finger a gets the rest above its
    servo, finger b (the mimic, which has no actuator) all of it. A force on finger a alone
    reaches the box as half a squeeze per pad through the mimic coupling (10 N), which a trot
    shook the box out of.
    """
    m = sim.model
    p = side_prefix(side)
    ja, jb = (
        mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{p}_{n}")
        for n in ("gripper_joint", "gripper_mimic_joint")
    )
    if ja < 0 or jb < 0:
        raise CalfarmError(f"the {side!r} arm has no gripper in this simulator")
    q4 = float(sim.data.qpos[m.jnt_qposadr[ja]])
    rated = sim.robot.design.gripper_effort_n
    effort = rated if effort_n is None else effort_n
    if not (np.isfinite(effort) and 0.0 <= effort <= rated):
        raise CalfarmError(f"grip effort must be within [0, {rated}] N, got {effort!r}")
    dofs = np.array([m.jnt_dofadr[ja], m.jnt_dofadr[jb]])
    return dofs, -np.array(
        [max(effort - sim.sim_config.gripper_kp_n_m * max(q4, 0.0), 0.0), effort]
    )
