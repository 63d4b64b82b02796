"""The same robot in MuJoCo: model built from the shipped URDF, stance holding, reach tracking.

`build_model(robot)` compiles `urdf_for_mujoco()` through `mujoco.MjSpec` and adds what a URDF
cannot say: a free base, a floor, contact settings, actuators, finger-pad friction, sites at the
pinch points and the head RGB-D camera. `Simulator` steps it with Pinocchio-ordered targets (all
conventions go through `calfarm_kin.mjconv`). `hold_configuration`, `run_stand` and `run_reach`
are the validation rollouts of `calfarm simulate`.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Callable

import mujoco
import numpy as np

from .design import SIDES, param, side_prefix
from .mjconv import ConventionMap
from .kinematics import ArmChain, arm_chain
from .model import LEG_PREFIXES, Robot
from .urdf import ARM_LINK_SUFFIXES, urdf_for_mujoco

__all__ = [
    "TIMESTEP_S", "CONTROL_HZ", "HEAD_CAMERA", "OVERVIEW_CAMERA", "FLOOR",
    "build_spec", "build_model", "export_mjcf", "Simulator", "HoldReport", "hold_configuration",
    "StanceMonitor", "sync_viewer", "TrackFn", "ReachTarget", "reach_targets", "ScenarioResult",
    "run_stand", "run_reach", "run_hold_load", "hold_load_simulator", "HoldLoadResult",
    "VideoRecorder",
    "render_head_rgbd",
]

TIMESTEP_S = 0.004  # stand, reach and hold metrics agree with 2 ms to 0.2 mm at twice the speed
CONTROL_HZ = 50.0
HEAD_CAMERA = "head_camera"
OVERVIEW_CAMERA = "overview"
FLOOR = "floor"

# Go2 legs. Joint damping, armature, friction loss, foot friction and impratio are MuJoCo
# Menagerie's unitree_go2 values; kp 50 N m/rad, kd 3.5 N m s/rad are the standing gains of
# unitree_mujoco's stand_go2 example; torque limits are the URDF efforts (23.7 / 45.43 N m).
# Feet keep condim 3 (Menagerie's condim 6 is for sphere feet; on the mesh feet its rolling friction makes
# the stance creep ~7 mm in 10 s).
LEG_KP, LEG_KV = 50.0, 3.5
LEG_DAMPING, LEG_ARMATURE, LEG_FRICTIONLOSS = 2.0, 0.01, 0.2
FOOT_FRICTION = (0.8, 0.02, 0.01)
IMPRATIO = 100.0
# XL430 servos (q2, q3): stall torque from the URDF effort (1.5 N m); armature = rotor inertia
# (~1e-7 kg m^2) x gear ratio 258.5^2; kp chosen so the arm's own weight sags it < 2 mrad.
SERVO_KP, SERVO_KV, SERVO_ARMATURE = 30.0, 0.5, 0.007
# Gripper rack (q4): 20 N pinch force from the URDF effort; kp keeps omega * dt < 1 at 4 ms.
GRIPPER_KP, GRIPPER_KV, GRIPPER_ARMATURE = 500.0, 5.0, 0.01
# Slider q1: NEMA 8 lead screw, 2 mm lead. Reflected rotor inertia 2.5e-7 kg m^2 x (2 pi / 2 mm)^2
# = 2.5 kg; the screw does not backdrive (modelled by a friction loss of 15 N, three times the
# weight of the 0.3 kg payload plus the arm);
# thrust limited to the URDF effort 60 N; the stiff position loop stands for the stepper.
SLIDER_KP, SLIDER_KV, SLIDER_ARMATURE, SLIDER_FRICTIONLOSS = 2.0e4, 450.0, 2.5, 15.0
PAD_FRICTION = (1.2, 0.02, 0.001)   # rubber finger pads
# Go2's front camera (official Go2 URDF, front_camera_joint in the base frame); looks along +x.
HEAD_CAMERA_POS_M = (0.32715, -0.00003, 0.04297)
HEAD_CAMERA_FOVY_DEG = 58.0  # assumption: a RealSense-D435-like depth field of view


# ---------------------------------------------------------------------------------------------
# the model


def _arm_bodies(prefix: str) -> list[str]:
    return [f"{prefix}_{s}" for s in ARM_LINK_SUFFIXES]


def _camera_quat(pitch_down_rad: float) -> np.ndarray:
    """MuJoCo camera orientation (wxyz) looking along the body +x, tilted down by `pitch`."""
    c, s = math.cos(pitch_down_rad), math.sin(pitch_down_rad)
    forward = np.array([c, 0.0, -s])
    up = np.array([s, 0.0, c])
    right = np.cross(forward, up)
    mat = np.column_stack([right, up, -forward])  # camera x right, y up, looks along -z
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.reshape(-1))
    return quat


def build_spec(robot: Robot, *, timestep_s: float = TIMESTEP_S,
               head_camera_pitch_rad: float = 0.0) -> mujoco.MjSpec:
    """The MjSpec of the robot on a floor, ready to compile (see `build_model`)."""
    spec = mujoco.MjSpec.from_string(urdf_for_mujoco(robot.urdf_path, robot.package_dir))
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = False
    spec.modelname = "go2_calfarm"
    spec.option.timestep = timestep_s
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = IMPRATIO
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # one no-slip pass removes the soft-contact creep of the planted feet (~2 mm in 50 s without)
    spec.option.noslip_iterations = 1

    base = spec.body("base")
    base.add_freejoint(name="root_joint")

    world = spec.worldbody
    tex = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=256, height=256,
                           rgb1=[0.75, 0.75, 0.78], rgb2=[0.55, 0.55, 0.6])
    grid = spec.add_material(name="grid", texrepeat=[8, 8])
    grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    world.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                   material="grid", friction=[1.0, 0.02, 0.01])
    # no shadows, no multisampling: offscreen frames on a CPU (llvmpipe) cost 14 ms instead of 120
    world.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1], castshadow=False,
                    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    spec.visual.quality.offsamples = 0
    world.add_camera(name=OVERVIEW_CAMERA, pos=[0.9, -0.9, 0.55],
                     mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM, targetbody="base")
    base.add_camera(name=HEAD_CAMERA, pos=list(HEAD_CAMERA_POS_M),
                    quat=list(_camera_quat(head_camera_pitch_rad)), fovy=HEAD_CAMERA_FOVY_DEG)

    for name in robot.leg_joint_names():
        j = spec.joint(name)
        j.damping = [LEG_DAMPING, 0.0, 0.0]  # MuJoCo 4: polynomial, linear term first
        j.armature = LEG_ARMATURE
        j.frictionloss = LEG_FRICTIONLOSS
    for geom in spec.geoms:
        body = geom.parent.name
        if body.endswith("_foot"):
            geom.friction = list(FOOT_FRICTION)
            geom.condim = 3
            geom.priority = 1
        elif body.endswith(("_finger_a", "_finger_b")):
            geom.friction = list(PAD_FRICTION)
            geom.condim = 4
            geom.priority = 1

    for name in robot.leg_joint_names():
        lo, hi = spec.joint(name).actfrcrange
        _position_actuator(spec, name, LEG_KP, LEG_KV, (lo, hi))
    for side in _arm_sides(spec):
        p = side_prefix(side)
        slide, pitch, yaw = (spec.joint(f"{p}_{s}") for s in
                             ("arm_slide_joint", "arm_pitch_joint", "arm_yaw_joint"))
        slide.armature, slide.frictionloss = SLIDER_ARMATURE, SLIDER_FRICTIONLOSS
        for j in (pitch, yaw):
            j.armature = SERVO_ARMATURE
        for j in (spec.joint(f"{p}_gripper_joint"), spec.joint(f"{p}_gripper_mimic_joint")):
            j.armature = GRIPPER_ARMATURE
        _position_actuator(spec, slide.name, SLIDER_KP, SLIDER_KV, tuple(slide.actfrcrange))
        _position_actuator(spec, pitch.name, SERVO_KP, SERVO_KV, tuple(pitch.actfrcrange))
        _position_actuator(spec, yaw.name, SERVO_KP, SERVO_KV, tuple(yaw.actfrcrange))
        grip = spec.joint(f"{p}_gripper_joint")
        _position_actuator(spec, grip.name, GRIPPER_KP, GRIPPER_KV, tuple(grip.actfrcrange))
        spec.body(f"{p}_pinch").add_site(name=f"{p}_pinch_site", size=[0.004, 0, 0],
                                         rgba=[1, 1, 0, 1])

    # contacts that only exist because coarse meshes overlap at rest, as in collision.py: the
    # trunk with each thigh, and each arm's parts with their own calf and with each other
    for leg in LEG_PREFIXES:
        spec.add_exclude(bodyname1="base", bodyname2=f"{leg}_thigh")
    for side in _arm_sides(spec):
        p = side_prefix(side)
        chain = [f"{p}_calf"] + [b for b in _arm_bodies(p) if b != f"{p}_pinch"]
        for i, a in enumerate(chain):
            for b in chain[i + 1:]:
                spec.add_exclude(bodyname1=a, bodyname2=b)
    return spec


def _arm_sides(spec: mujoco.MjSpec) -> list[str]:
    """The sides whose arm exists in the model (none for the stock Go2 of example-robot-data)."""
    return [s for s in SIDES if spec.joint(f"{side_prefix(s)}_arm_slide_joint") is not None]


def _position_actuator(spec: mujoco.MjSpec, joint: str, kp: float, kv: float,
                       force_range: tuple[float, float]) -> None:
    act = spec.add_actuator(name=joint.removesuffix("_joint"), target=joint,
                            trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=kp, kv=kv)
    lo, hi = spec.joint(joint).range
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.ctrlrange = [lo, hi]
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.forcerange = list(force_range)


def build_model(robot: Robot, **kwargs) -> mujoco.MjModel:
    """Compiled MuJoCo model of the robot on a floor; bodies keep the URDF link names."""
    return build_spec(robot, **kwargs).compile()


def export_mjcf(robot: Robot, path, **kwargs) -> None:
    """Write the compiled model as MJCF (absolute mesh paths), loadable by MuJoCo on its own."""
    spec = build_spec(robot, **kwargs)
    spec.compile()
    with open(path, "w") as fh:
        fh.write(spec.to_xml())


# ---------------------------------------------------------------------------------------------
# stepping with Pinocchio-ordered targets


class Simulator:
    """MuJoCo model + data of one robot, read and commanded in Pinocchio conventions."""

    def __init__(self, robot: Robot, model: mujoco.MjModel | None = None):
        self.robot = robot
        self.model = model if model is not None else build_model(robot)
        self.data = mujoco.MjData(self.model)
        self.conv = ConventionMap.build(robot.model, self.model)
        self.floor_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
        self.foot_bodies = np.array([self._body(f"{leg}_foot") for leg in LEG_PREFIXES])
        self._foot_index = np.full(self.model.nbody, -1)
        self._foot_index[self.foot_bodies] = np.arange(len(self.foot_bodies))
        self.base_body = self._body("base")
        self.pinch_sites = {s: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE,
                                                 f"{side_prefix(s)}_pinch_site") for s in SIDES}

    def _body(self, name: str) -> int:
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise ValueError(f"no body named {name!r} in the MuJoCo model")
        return bid

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def reset(self, q, v=None) -> None:
        """Place the robot at Pinocchio q (and v), targets = q, and compute derived quantities."""
        q = self.robot.check_q(q)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.conv.q_to_qpos(q, self.model.qpos0)
        if v is not None:
            self.data.qvel[:] = self.conv.v_to_qvel(q, v, self.data.qvel)
        self.data.ctrl[:] = self.conv.q_to_ctrl(q)
        mujoco.mj_forward(self.model, self.data)

    def q(self) -> np.ndarray:
        """Measured configuration, Pinocchio order (quaternion normalised)."""
        q = self.conv.qpos_to_q(self.data.qpos)
        q[3:7] /= np.linalg.norm(q[3:7])
        return q

    def v(self) -> np.ndarray:
        return self.conv.qvel_to_v(self.data.qpos, self.data.qvel)

    def command(self, q_target, tau_ff=None) -> None:
        """Position-actuator targets from a Pinocchio q, plus optional feed-forward joint torques.

        `tau_ff` (nv,) in Pinocchio order, e.g. `statics.stance_statics(robot, q).tau` restricted
        to the legs, is added to the joints as Go2's low-level command adds its torque term
        (clipped to the URDF effort limits); None leaves the previous feed-forward in place.
        """
        self.data.ctrl[:] = self.conv.q_to_ctrl(q_target)
        if tau_ff is not None:
            tau = np.clip(tau_ff, -self.robot.model.effortLimit, self.robot.model.effortLimit)
            self.data.qfrc_applied[:] = self.conv.joint_torque_to_qfrc(tau)

    def place(self, q_start, q_hold=None, feedforward: bool = True) -> None:
        """Reset to q_start and hold q_hold (default q_start), legs with the stance feed-forward."""
        q_hold = q_start if q_hold is None else q_hold
        self.reset(q_start)
        self.command(q_hold, self.leg_feedforward(q_hold) if feedforward else None)

    def leg_feedforward(self, q) -> np.ndarray:
        """Static stance torques of the 12 leg joints at q (zero elsewhere), Pinocchio order."""
        from .statics import stance_statics

        tau = np.zeros(self.robot.model.nv)
        legs = [self.robot.idx_v(n) for n in self.robot.leg_joint_names()]
        tau[legs] = stance_statics(self.robot, q).tau[legs]
        return tau

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)

    def pinch_point(self, side: str) -> np.ndarray:
        return self.data.site_xpos[self.pinch_sites[side]].copy()

    def base_position(self) -> np.ndarray:
        return self.data.xpos[self.base_body].copy()

    def foot_positions(self) -> np.ndarray:
        """(4, 3) world positions of the FL, FR, RL, RR foot frames."""
        return self.data.xpos[self.foot_bodies].copy()

    def feet_in_contact(self) -> np.ndarray:
        """(4,) bools: does each foot (FL, FR, RL, RR) touch the floor now."""
        return self.contacts()[0]

    def non_foot_contacts(self) -> list[tuple[str, str]]:
        """Body-name pairs of every contact that is not a foot on the floor."""
        return self.contacts()[1]

    def contacts(self) -> tuple[np.ndarray, list[tuple[str, str]]]:
        """(feet touching the floor (4,), body-name pairs of every other contact), one pass."""
        touching = np.zeros(len(self.foot_bodies), dtype=bool)
        n = self.data.ncon
        if n == 0:
            return touching, []
        b1 = self.model.geom_bodyid[self.data.contact.geom1[:n]]
        b2 = self.model.geom_bodyid[self.data.contact.geom2[:n]]
        f1, f2 = self._foot_index[b1], self._foot_index[b2]
        on1 = (b2 == 0) & (f1 >= 0)   # body 0 is the world, which holds the floor
        on2 = (b1 == 0) & (f2 >= 0)
        touching[f1[on1]] = True
        touching[f2[on2]] = True
        rest = ~(on1 | on2)
        others = [(self.model.body(a).name, self.model.body(b).name)
                  for a, b in zip(b1[rest], b2[rest])] if rest.any() else []
        return touching, others


# ---------------------------------------------------------------------------------------------
# holding a configuration (reusable: "does this pose stand on its four feet?")


@dataclass
class HoldReport:
    """Result of holding one configuration with the position actuators."""

    duration_s: float
    all_feet_in_contact: bool
    foot_contact_fraction: list[float]   # FL, FR, RL, RR, over the measured window
    base_drift_m: float                  # max base displacement from its post-settle position
    max_foot_slip_m: float               # max horizontal foot displacement from post-settle
    base_tilt_rad: float                 # final angle between base z and world z
    final_q: np.ndarray = field(repr=False)
    other_contacts: list = field(default_factory=list)  # body pairs touching besides feet-floor


class StanceMonitor:
    """Records feet contact, base drift and foot slip from a reference instant on."""

    def __init__(self, sim: Simulator):
        self.sim = sim
        self.ref_base = sim.base_position()
        self.ref_feet = sim.foot_positions()
        self.samples = 0
        self.contact_counts = np.zeros(4)
        self.base_drift = 0.0
        self.foot_slip = 0.0
        self.other_contacts: set[tuple[str, str]] = set()

    def sample(self) -> None:
        s = self.sim
        self.samples += 1
        touching, others = s.contacts()
        self.other_contacts.update(others)
        self.contact_counts += touching
        self.base_drift = max(self.base_drift,
                              float(np.linalg.norm(s.base_position() - self.ref_base)))
        slip = np.linalg.norm((s.foot_positions() - self.ref_feet)[:, :2], axis=1)
        self.foot_slip = max(self.foot_slip, float(slip.max()))

    def report(self, duration_s: float) -> HoldReport:
        frac = (self.contact_counts / max(self.samples, 1)).tolist()
        rot = self.sim.data.xmat[self.sim.base_body].reshape(3, 3)
        tilt = float(math.acos(max(-1.0, min(1.0, rot[2, 2]))))
        return HoldReport(duration_s=duration_s, all_feet_in_contact=bool(min(frac) == 1.0),
                          foot_contact_fraction=frac, base_drift_m=self.base_drift,
                          max_foot_slip_m=self.foot_slip, base_tilt_rad=tilt,
                          final_q=self.sim.q(), other_contacts=sorted(self.other_contacts))


def hold_configuration(robot: Robot, q, duration_s: float = 3.0, *, settle_s: float = 0.5,
                       lift_m: float = 0.0, sim: Simulator | None = None,
                       feedforward: bool = True) -> HoldReport:
    """Place q (optionally `lift_m` above it), hold it with the position actuators, and report.

    The first `settle_s` seconds let the robot land and the gains sag; contact, drift and slip are
    measured over the `duration_s` that follow, sampled every physics step. With `feedforward`
    the legs also get the static stance torques of q (`Simulator.leg_feedforward`), so the PD
    loops do not have to sag to carry the weight.
    """
    if duration_s <= 0 or settle_s < 0:
        raise ValueError(f"duration_s must be > 0 and settle_s >= 0, got {duration_s}, {settle_s}")
    sim = sim if sim is not None else Simulator(robot)
    q0 = robot.check_q(q).copy()
    q0[2] += lift_m
    sim.place(q0, q, feedforward)
    sim.step(int(round(settle_s / sim.model.opt.timestep)))
    mon = StanceMonitor(sim)
    for _ in range(int(round(duration_s / sim.model.opt.timestep))):
        sim.step()
        mon.sample()
    return mon.report(duration_s)


# ---------------------------------------------------------------------------------------------
# arm tracking


TrackFn = Callable[[Robot, np.ndarray, np.ndarray, str], np.ndarray]


@dataclass(frozen=True)
class ReachTarget:
    """A pinch-point target in the world, with the name of what it exercises."""

    name: str
    side: str
    point_m: np.ndarray


def _yaw_onto_centreline(chain: ArmChain, q1: float, q2: float) -> float:
    """The inboard yaw q3 that puts the pinch point on y = 0 (bisection; y is monotonic)."""
    a, b = 0.0, chain.lower[2] if chain.side == "left" else chain.upper[2]
    y = lambda q3: float(chain.fk((q1, q2, q3))[0, 1])  # noqa: E731
    ya, yb = y(a), y(b)
    if ya * yb > 0:
        raise ValueError(f"the {chain.side} arm cannot reach y = 0 at q1={q1}, q2={q2}")
    for _ in range(60):
        c = 0.5 * (a + b)
        yc = y(c)
        if yc * ya > 0:
            a, ya = c, yc
        else:
            b = c
    return 0.5 * (a + b)


def reach_targets(robot: Robot, q_stand, side: str) -> list[ReachTarget]:
    """The reach set of one arm, in the world frame of the stance `q_stand`.

    Floor-level points (0.02 and 0.04 m high: at 0.01 m the 45 mm finger pads would already touch
    the floor), the body centreline y = 0, and the edges of the workspace (top, outward, forward
    at full stroke); all taken from joint-space points so they are reachable by construction,
    then moved in Cartesian space where a height or y is prescribed.
    """
    p = side_prefix(side)
    sgn = 1.0 if side == "left" else -1.0   # +q3 swings the left arm outward (y > 0)
    down = param("pitch_down_limit_rad")
    stroke = param("slide_stroke_m")
    out = []
    chain = arm_chain(robot, side, q_stand)

    def add(name, arm_q, z=None, y=None):
        pt = chain.fk(arm_q)[0]
        if z is not None:
            pt[2] = z
        if y is not None:
            pt[1] = y
        out.append(ReachTarget(f"{p}_{name}", side, pt))

    add("floor_front", (stroke, down, 0.0), z=0.02)
    add("floor_inboard", (stroke, down, -sgn * 0.6), z=0.04)
    add("centreline", (0.05, -0.2, _yaw_onto_centreline(chain, 0.05, -0.2)))
    add("forward_mid", (0.05, -0.2, 0.0))
    # the URDF's pitch range reaches 0.34 m at q3 = 0, but there the gripper is inside the thigh
    # and trunk; with MuJoCo's convex hulls and the knees sagging under the leg gains, the gripper
    # stays clear of the thigh with some margin only up to about 0.19 m (slider retracted, pitch
    # up 29 deg, yaw 34 deg outward)
    add("top", (0.0, -0.50, sgn * 0.60))
    add("outward_edge", (0.03, 0.0, sgn * param("yaw_limit_rad")))
    return out


# ---------------------------------------------------------------------------------------------
# scenarios


@dataclass
class ScenarioResult:
    """Metrics of one `calfarm simulate` run (what `--json` writes)."""

    scenario: str
    sim_time_s: float
    wall_time_s: float
    realtime_factor: float
    all_feet_in_contact: bool
    base_drift_m: float
    max_foot_slip_m: float
    foot_contact_fraction: list[float]
    max_pinch_error_m: float | None = None
    pinch_errors_m: dict | None = None
    time_physics_s: float = 0.0
    time_ik_s: float = 0.0
    time_render_s: float = 0.0
    other_contacts: list = field(default_factory=list)

    def to_json(self) -> dict:
        return asdict(self)


class VideoRecorder:
    """Offscreen frames from one camera, written as H.264 mp4 through imageio-ffmpeg's ffmpeg."""

    def __init__(self, sim: Simulator, path, fps: int = 30, width: int = 640, height: int = 480,
                 camera: str = OVERVIEW_CAMERA):
        import imageio_ffmpeg

        self.sim, self.camera, self.fps = sim, camera, fps
        self.renderer = mujoco.Renderer(sim.model, height=height, width=width)
        self.writer = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps,
                                                  macro_block_size=8, quality=6)
        self.writer.send(None)
        self.next_t = 0.0
        self.frames = 0

    def maybe_capture(self) -> None:
        if self.sim.time_s + 1e-9 < self.next_t:
            return
        self.renderer.update_scene(self.sim.data, camera=self.camera)
        self.writer.send(np.ascontiguousarray(self.renderer.render()))
        self.frames += 1
        self.next_t += 1.0 / self.fps

    def close(self) -> None:
        self.writer.close()
        self.renderer.close()


def render_head_rgbd(sim: Simulator, width: int = 320, height: int = 240
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) uint8 colour and (H, W) depth in metres from the head camera, now."""
    with mujoco.Renderer(sim.model, height=height, width=width) as r:
        r.update_scene(sim.data, camera=HEAD_CAMERA)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(sim.data, camera=HEAD_CAMERA)
        depth = r.render().copy()
    return rgb, depth


def sync_viewer(viewer, sim_time_s: float, wall0_s: float) -> None:
    """Draw the passive viewer and hold the simulation to real time (wall clock from wall0_s)."""
    viewer.sync()
    lag = sim_time_s - (time.perf_counter() - wall0_s)
    if lag > 0:
        time.sleep(lag)


class _Loop:
    """Steps the simulator at the control rate with optional video / viewer and time accounting."""

    def __init__(self, sim: Simulator, video=None, viewer: bool = False):
        self.sim = sim
        self.steps_per_tick = int(round(1.0 / (CONTROL_HZ * sim.model.opt.timestep)))
        self.video = VideoRecorder(sim, video) if video else None
        self.viewer = None
        if viewer:
            import mujoco.viewer

            self.viewer = mujoco.viewer.launch_passive(sim.model, sim.data)
        self.t_physics = self.t_render = 0.0
        self.monitor: StanceMonitor | None = None

    def tick(self) -> None:
        t0 = time.perf_counter()
        self.sim.step(self.steps_per_tick)
        self.t_physics += time.perf_counter() - t0
        if self.monitor is not None:
            self.monitor.sample()
        t1 = time.perf_counter()
        if self.video is not None:
            self.video.maybe_capture()
        if self.viewer is not None:
            sync_viewer(self.viewer, self.sim.time_s, self._wall0)
        self.t_render += time.perf_counter() - t1

    def alive(self) -> bool:
        """False once the user closed the viewer window."""
        return self.viewer is None or self.viewer.is_running()

    def settle(self, seconds: float) -> None:
        """Let the robot land for `seconds`, then measure the stance from here on."""
        self.run(seconds)
        self.monitor = StanceMonitor(self.sim)

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds * CONTROL_HZ))):
            if not self.alive():
                return
            self.tick()

    def __enter__(self):
        self._wall0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        if self.video is not None:
            self.video.close()
        if self.viewer is not None:
            self.viewer.close()


def _result(name: str, loop: _Loop, wall_s: float, sim_s: float, t_ik: float = 0.0,
            errors: dict | None = None) -> ScenarioResult:
    rep = loop.monitor.report(sim_s)
    return ScenarioResult(
        scenario=name, sim_time_s=sim_s, wall_time_s=wall_s,
        realtime_factor=sim_s / wall_s if wall_s > 0 else float("inf"),
        all_feet_in_contact=rep.all_feet_in_contact, base_drift_m=rep.base_drift_m,
        max_foot_slip_m=rep.max_foot_slip_m, foot_contact_fraction=rep.foot_contact_fraction,
        max_pinch_error_m=max((e for e in errors.values() if e == e), default=None)
        if errors else None, pinch_errors_m=errors,
        time_physics_s=loop.t_physics, time_ik_s=t_ik, time_render_s=loop.t_render,
        other_contacts=[list(p) for p in rep.other_contacts])


def run_stand(robot: Robot, *, duration_s: float = 10.0, settle_s: float = 1.0,
              lift_m: float = 0.01, video=None, viewer: bool = False,
              sim: Simulator | None = None) -> ScenarioResult:
    """Drop the stance from `lift_m` above the floor, settle, then hold it for `duration_s`."""
    sim = sim if sim is not None else Simulator(robot)
    q = robot.standing_configuration()
    q0 = q.copy()
    q0[2] += lift_m
    wall0 = time.perf_counter()
    with _Loop(sim, video, viewer) as loop:
        sim.place(q0, q)
        loop.settle(settle_s)
        loop.run(duration_s)
    return _result("stand", loop, time.perf_counter() - wall0, sim.time_s)


def _rate_limit(prev: np.ndarray, new: np.ndarray, max_delta: np.ndarray) -> np.ndarray:
    return prev + np.clip(new - prev, -max_delta, max_delta)


def run_reach(robot: Robot, *, track: TrackFn | None = None, hold_s: float = 3.0,
              settle_s: float = 1.0, average_s: float = 0.2, phases=("left", "right", "both"),
              targets_per_side: int | None = None, targets: dict | None = None, video=None,
              viewer: bool = False, sim: Simulator | None = None) -> ScenarioResult:
    """Each arm, then both, tracks the reach set at 50 Hz with the IK in the loop.

    Every control tick the tracker gets the MEASURED base and legs from MuJoCo with the arm joints
    it last commanded, and returns new arm joints; they go to the position actuators rate-limited
    to the URDF velocities. The steady-state pinch error of a target is the distance from the
    MuJoCo pinch site to the target averaged over the last `average_s` of its `hold_s` window.
    `targets` ({side: [ReachTarget]}) replaces the default `reach_targets` set.
    """
    if track is None:
        from .ik import track_step as track
    sim = sim if sim is not None else Simulator(robot)
    q_stand = robot.standing_configuration()
    if targets is None:
        targets = {s: reach_targets(robot, q_stand, s) for s in SIDES}
    per_side = {s: list(targets.get(s, []))[:targets_per_side] for s in SIDES}
    schedule = []
    for phase in phases:
        if phase in SIDES:
            schedule += [{phase: t} for t in per_side[phase]]
        elif phase == "both":
            # mirror pairs except the centreline, where the two grippers would meet
            schedule += [{"left": a, "right": b}
                         for a, b in zip(per_side["left"], per_side["right"])
                         if not a.name.endswith("centreline")]
        else:
            raise ValueError(f"phase must be one of {list(SIDES) + ['both']}, got {phase!r}")

    arm_qi = np.concatenate([robot.arm_q_indices(s) for s in SIDES])
    arm_vi = np.concatenate([robot.arm_v_indices(s) for s in SIDES])
    max_delta = robot.model.velocityLimit[arm_vi] / CONTROL_HZ  # per control tick
    n_ticks = int(round(hold_s * CONTROL_HZ))
    n_avg = max(1, int(round(average_s * CONTROL_HZ)))
    q_cmd = q_stand.copy()
    errors: dict[str, float] = {}
    t_ik = 0.0
    wall0 = time.perf_counter()
    with _Loop(sim, video, viewer) as loop:
        sim.place(q_stand)
        loop.settle(settle_s)
        for goal in schedule:
            samples = {t.name: [] for t in goal.values()}
            for k in range(n_ticks):
                if not loop.alive():
                    break
                t0 = time.perf_counter()
                q_ik = sim.q()
                q_ik[arm_qi] = q_cmd[arm_qi]     # measured base and legs, commanded arms
                for side, tgt in goal.items():
                    q_ik = track(robot, q_ik, tgt.point_m, side)
                q_cmd[arm_qi] = _rate_limit(q_cmd[arm_qi], q_ik[arm_qi], max_delta)
                t_ik += time.perf_counter() - t0
                sim.command(q_cmd)
                loop.tick()
                if k >= n_ticks - n_avg:
                    for side, tgt in goal.items():
                        err = sim.pinch_point(side) - tgt.point_m
                        samples[tgt.name].append(float(np.linalg.norm(err)))
            for name, vals in samples.items():
                key = name if name not in errors else f"{name}_both"
                errors[key] = float(np.mean(vals)) if vals else float("nan")
    return _result("reach", loop, time.perf_counter() - wall0, sim.time_s, t_ik, errors)


# ---------------------------------------------------------------------------------------------
# the slider holding a load


@dataclass
class HoldLoadResult:
    """Slider q1 extended with a load in the closed gripper."""

    load_kg: float
    duration_s: float
    slider_target_m: float
    slider_sag_m: float          # max drop of q1 (toward the floor) after the load was applied
    slider_offset_m: float       # final q1 minus its target
    load_held: bool              # the object is still between the pads at the end
    load_slip_m: float           # movement of the object relative to the pinch point


LOAD_BOX_HALF_M = (0.012, 0.015, 0.015)   # 24 x 30 x 30 mm, fits the 40 mm open gripper


def hold_load_simulator(robot: Robot, load_kg: float = 0.3) -> Simulator:
    """The robot plus a free `load` box of `load_kg` (gravity compensated until released)."""
    if not load_kg > 0:
        raise ValueError(f"load_kg must be > 0, got {load_kg!r}")
    spec = build_spec(robot)
    body = spec.worldbody.add_body(name="load", pos=[0.5, 0.0, 0.1])
    body.add_freejoint(name="load_joint")
    body.add_geom(name="load_box", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(LOAD_BOX_HALF_M),
                  mass=load_kg, friction=list(PAD_FRICTION), condim=4, rgba=[0.2, 0.8, 0.3, 1])
    body.gravcomp = 1.0
    return Simulator(robot, spec.compile())


def run_hold_load(robot: Robot, *, side: str = "left", load_kg: float = 0.3,
                  duration_s: float = 5.0, slider_m: float | None = None, grasp: bool = True,
                  sim: Simulator | None = None) -> HoldLoadResult:
    """Extend the slider, grasp a `load_kg` box, release it to gravity and watch q1 for 5 s.

    After the stance settles the box is put, floating (gravity compensated), between the open
    fingers at the pinch point; the gripper closes on it with its 20 N force limit, then gravity is
    switched on for the box: from that instant the slider and the pads carry the load.
    `grasp=False` leaves the gripper open (the control case: the box must fall). `sim` must come
    from `hold_load_simulator` (its load mass wins over `load_kg`).
    """
    p = side_prefix(side)
    # 5 mm short of full stroke by default, so the joint limit cannot be what carries the load
    slider_m = param("slide_stroke_m") - 0.005 if slider_m is None else slider_m
    lo, hi = robot.arm_limits(side)
    if not lo[0] <= slider_m <= hi[0]:
        raise ValueError(f"slider_m must be within [{lo[0]}, {hi[0]}] m, got {slider_m!r}")
    q = robot.standing_configuration()
    q[robot.arm_q_indices(side)] = (slider_m, 0.0, 0.0)
    q_open = robot.with_gripper_opening(q, side, param("gripper_opening_max_m"))
    box_half = np.asarray(LOAD_BOX_HALF_M)
    sim = sim if sim is not None else hold_load_simulator(robot, load_kg)
    m, d = sim.model, sim.data
    load = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "load")
    if load < 0:
        raise ValueError("the simulator has no 'load' body; build it with hold_load_simulator()")
    load_joint = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "load_joint")
    load_qadr, load_dadr = m.jnt_qposadr[load_joint], m.jnt_dofadr[load_joint]
    slide_qadr = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT,
                                                 f"{p}_arm_slide_joint")]
    site = sim.pinch_sites[side]

    m.body_gravcomp[load] = 1.0
    sim.reset(q_open)
    sim.step(int(round(0.5 / m.opt.timestep)))   # the stance settles with the gripper open
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, d.site_xmat[site])
    d.qpos[load_qadr:load_qadr + 3] = d.site_xpos[site]
    d.qpos[load_qadr + 3:load_qadr + 7] = quat
    d.qvel[load_dadr:load_dadr + 6] = 0.0
    mujoco.mj_forward(m, d)
    sim.command(q if grasp else q_open)          # close (target 0: squeeze at the force limit)
    sim.step(int(round(0.5 / m.opt.timestep)))
    m.body_gravcomp[load] = 0.0                  # the load now hangs on the pads and the slider
    q1_start = float(d.qpos[slide_qadr])

    def rel_load():
        rot = d.site_xmat[site].reshape(3, 3)
        return rot.T @ (d.xpos[load] - d.site_xpos[site])

    rel0 = rel_load()
    sag = slip = 0.0
    for _ in range(int(round(duration_s / m.opt.timestep))):
        sim.step()
        sag = max(sag, float(d.qpos[slide_qadr]) - q1_start)  # q1 grows toward the floor
        slip = max(slip, float(np.linalg.norm(rel_load() - rel0)))
    held = bool(np.all(np.abs(rel_load()) < box_half + 0.005))
    m.body_gravcomp[load] = 1.0
    return HoldLoadResult(load_kg=float(m.body_mass[load]), duration_s=duration_s,
                          slider_target_m=slider_m,
                          slider_sag_m=sag, slider_offset_m=float(d.qpos[slide_qadr]) - slider_m,
                          load_held=held, load_slip_m=slip)
