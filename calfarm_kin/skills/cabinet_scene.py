"""The cabinet task's scene (paper Sec. V, Fig. 3 top): a low cabinet whose front door swings
on a vertical hinge, a basket with a red knob, random layouts 1.5-3 m apart.

Cabinet frame: origin on the floor at the door's outer face, in the middle of the opening; x
into the cabinet, y to the left as the robot faces it, z up. The door is hinged on the right
edge (seen from the robot) at (0, -door_width/2): it swings out towards the robot and to its
right, clearing the opening for the left arm that carries the basket. Its handle is a red
vertical capsule on a bracket near the free edge (the right gripper closes on it as on the
basket's knob; a capsule turns freely between the pads as the door swings). Two red spheres on
the roof's front corners give the cabinet's position and yaw from up to 3 m (`CabinetPose`).
All dimensions are `CabinetConfig` fields (`skills/tasks/cabinet_config.py`: `cabinet_*`,
`door_*`, `basket_*`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from calfarm_kin.errors import CalfarmError
from calfarm_kin.model.robot import Robot
from calfarm_kin.skills.config import TaskConfig
from calfarm_kin.skills.scene import SceneObject
from calfarm_kin.skills.tasks.cabinet_config import cabinet_config

__all__ = [
    "CabinetLayout",
    "CabinetPose",
    "CabinetScene",
    "random_layout",
    "handle_local",
    "door_angle_from_handle",
    "CABINET_MARKERS",
    "HANDLE_MARKER",
    "INNER_MARKER",
    "inner_marker_local",
    "door_angle_from_inner",
    "BASKET_MARKER",
]

CABINET_MARKERS = ("cab_marker_left", "cab_marker_right")
HANDLE_MARKER = "door_handle"
INNER_MARKER = "door_inner_marker"
BASKET_MARKER = "basket_knob"
_RED = (1.0, 0.05, 0.05, 1.0)
_WOOD = (0.6, 0.45, 0.3, 1.0)
_FRICTION = (1.2, 0.02, 0.001)
_SOLREF, _SOLIMP = (0.008, 1.0), (0.95, 0.99, 0.001, 0.5, 2.0)  # as the task objects'


def _dims() -> dict[str, float]:
    names = (
        "cabinet_inner_width_m",
        "cabinet_inner_depth_m",
        "cabinet_inner_height_m",
        "cabinet_wall_m",
        "cabinet_marker_radius_m",
        "door_handle_along_m",
        "door_handle_out_m",
        "door_handle_z_m",
        "basket_half_m",
        "basket_height_m",
        "basket_knob_z_m",
    )
    return {n: getattr(cabinet_config(), n) for n in names}


def door_width_m() -> float:
    return cabinet_config().cabinet_inner_width_m + 2 * cabinet_config().cabinet_wall_m


def hinge_local() -> np.ndarray:
    """The hinge axis (x, y) in the cabinet frame."""
    return np.array([0.0, -door_width_m() / 2])


def handle_local(angle_rad: float) -> np.ndarray:
    """The handle's centre (x, y, z) in the cabinet frame with the door open `angle_rad`."""
    v = np.array([-cabinet_config().door_handle_out_m, cabinet_config().door_handle_along_m])
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    xy = hinge_local() + np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
    return np.array([xy[0], xy[1], cabinet_config().door_handle_z_m])


def door_angle_from_handle(p_local: ArrayLike) -> float:
    """The door angle [rad] that puts the handle at cabinet-frame point `p_local` (x, y)."""
    v0 = handle_local(0.0)[:2] - hinge_local()
    v = np.asarray(p_local, float)[:2] - hinge_local()
    return float(math.atan2(v0[0] * v[1] - v0[1] * v[0], float(v0 @ v)))


def inner_marker_local(angle_rad: float) -> np.ndarray:
    """The door's inner-face marker (x, y, z) in the cabinet frame, door open `angle_rad`."""
    v = np.array([0.01, cabinet_config().door_inner_marker_along_m])  # half sunk in the inner face
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    xy = hinge_local() + np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
    return np.array([xy[0], xy[1], cabinet_config().door_inner_marker_z_m])


def door_angle_from_inner(p_local: ArrayLike) -> float:
    """The door angle [rad] that puts the inner-face marker at cabinet-frame point (x, y)."""
    v0 = inner_marker_local(0.0)[:2] - hinge_local()
    v = np.asarray(p_local, float)[:2] - hinge_local()
    return float(math.atan2(v0[0] * v[1] - v0[1] * v[0], float(v0 @ v)))


@dataclass(frozen=True)
class CabinetPose:
    """The cabinet frame in the world: origin (x, y) [m] and yaw [rad]."""

    x_m: float
    y_m: float
    yaw_rad: float

    def to_local(self, p: ArrayLike) -> np.ndarray:
        p = np.asarray(p, float)
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        d = p[:2] - (self.x_m, self.y_m)
        xy = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        out: np.ndarray = np.r_[xy, p[2:]]
        return out

    def to_world(self, p_local: ArrayLike) -> np.ndarray:
        p = np.asarray(p_local, float)
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        xy = np.array([self.x_m + c * p[0] - s * p[1], self.y_m + s * p[0] + c * p[1]])
        out: np.ndarray = np.r_[xy, p[2:]]
        return out

    @classmethod
    def from_markers(cls, left: ArrayLike, right: ArrayLike) -> CabinetPose:
        """From the two roof markers' centres (world): their midpoint sits `cabinet_marker_x_m`
        behind the front, their line (right to left) is the cabinet's +y."""
        left, right = np.asarray(left, float), np.asarray(right, float)
        d = left[:2] - right[:2]
        yaw = math.atan2(d[1], d[0]) - math.pi / 2
        mid = (left[:2] + right[:2]) / 2
        mx = cabinet_config().cabinet_marker_x_m
        return cls(
            float(mid[0] - mx * math.cos(yaw)), float(mid[1] - mx * math.sin(yaw)), float(yaw)
        )

    def as_dict(self) -> dict[str, Any]:
        return {"x_m": self.x_m, "y_m": self.y_m, "yaw_rad": self.yaw_rad}


@dataclass(frozen=True)
class CabinetLayout:
    """Where the basket starts (x, y, yaw) and where the cabinet stands (origin x, y, yaw),
    in the world frame of the robot's starting stance [m, rad]."""

    x_m: float  # basket (the `Placement` fields TaskScene.reset reads)
    y_m: float
    yaw_rad: float
    cabinet_x_m: float
    cabinet_y_m: float
    cabinet_yaw_rad: float

    def as_dict(self) -> dict[str, Any]:
        return {k: float(v) for k, v in self.__dict__.items()}

    @property
    def cabinet(self) -> CabinetPose:
        return CabinetPose(self.cabinet_x_m, self.cabinet_y_m, self.cabinet_yaw_rad)

    @property
    def cabinet_distance_m(self) -> float:
        return float(math.hypot(self.cabinet_x_m, self.cabinet_y_m))


def random_layout(rng: np.random.Generator, robot: Robot | None = None) -> CabinetLayout:
    """The basket within the left arm's reach of the start stance (its knob and pre-grasp
    point, +-6 mm, by closed-form IK when `robot` is given), the cabinet front 1.5-3 m away at
    a bearing within +-0.5 rad, facing the robot within +-0.3 rad."""
    from calfarm_kin.ik.analytic import solve_analytic

    q = robot.standing_configuration() if robot is not None else None
    kz = cabinet_config().basket_knob_z_m
    lo, hi = cabinet_config().cabinet_distance_min_m, cabinet_config().cabinet_distance_max_m
    for _ in range(500):
        bx, by = float(rng.uniform(0.225, 0.255)), float(rng.uniform(0.07, 0.13))
        dist = float(rng.uniform(lo, hi))
        bearing = float(rng.uniform(-0.5, 0.5))
        yaw_off = float(rng.uniform(-0.3, 0.3))
        byaw = float(rng.uniform(-math.pi, math.pi))
        if robot is not None:
            d = 0.006
            probes = [(0, 0, 0), (d, 0, 0), (-d, 0, 0), (0, d, 0), (0, -d, 0), (0, 0, 0.04)]
            if not all(
                solve_analytic(robot, np.array([bx + o[0], by + o[1], kz + o[2]]), "left", q=q)
                for o in probes
            ):
                continue
        return CabinetLayout(
            bx,
            by,
            byaw,
            dist * math.cos(bearing),
            dist * math.sin(bearing),
            bearing + yaw_off,
        )
    raise CalfarmError("no reachable basket placement in 500 draws")


def _geom(
    body: Any,  # a mujoco.MjsBody (mujoco ships no types)
    name: str,
    kind: Any,
    size: Sequence[float],
    pos: Sequence[float],
    *,
    mass: float | None = None,
    rgba: Sequence[float] = _WOOD,
    material: str | None = None,
    quat: Sequence[float] | None = None,
) -> Any:
    g = body.add_geom(name=name, type=kind, size=list(size), pos=list(pos))
    if mass is not None:
        g.mass = mass
    if quat is not None:
        g.quat = list(quat)
    if material:
        g.material = material
    else:
        g.rgba = list(rgba)
    g.friction = list(_FRICTION)
    g.condim = 4
    g.priority = 2
    g.solref, g.solimp = list(_SOLREF), list(_SOLIMP)
    return g


def _add_cabinet(spec: mujoco.MjSpec, pose: CabinetPose, mat: str) -> None:
    box, sph = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_SPHERE
    d = _dims()
    w, dep, h, t = (
        d["cabinet_inner_width_m"] / 2,
        d["cabinet_inner_depth_m"],
        d["cabinet_inner_height_m"],
        d["cabinet_wall_m"],
    )
    x0 = 0.01  # the carcass starts behind the closed door's 10 mm panel
    cab = spec.worldbody.add_body(
        name="cabinet",
        pos=[pose.x_m, pose.y_m, 0.0],
        quat=[math.cos(pose.yaw_rad / 2), 0, 0, math.sin(pose.yaw_rad / 2)],
    )
    cx = x0 + dep / 2 + t / 2
    _geom(cab, "cab_floor", box, (dep / 2 + t / 2, w + t, t / 2), (cx, 0, t / 2))
    roof = cabinet_config().cabinet_roof_half_width_m
    _geom(cab, "cab_roof", box, (dep / 2 + t / 2, roof, t / 2), (cx, 0, t + h + t / 2))
    _geom(cab, "cab_back", box, (t / 2, w + t, h / 2), (x0 + dep + t / 2, 0, t + h / 2))
    for tag, s in (("left", 1), ("right", -1)):
        _geom(
            cab,
            f"cab_{tag}_wall",
            box,
            (dep / 2, t / 2, h / 2),
            (x0 + dep / 2, s * (w + t / 2), t + h / 2),
        )
    r = d["cabinet_marker_radius_m"]
    for tag, s in (("left", 1), ("right", -1)):
        g = _geom(
            cab,
            f"cab_marker_{tag}",
            sph,
            (r, 0, 0),
            (cabinet_config().cabinet_marker_x_m, s * (roof - r), 2 * t + h + r),
            material=mat,
        )
        # navigation beacons, seen only: the sphere renders what a red decal or lamp on the
        # roof shows the camera from any side, but as a solid it stood 4 cm into the trunk's
        # path (the trunk reaches 0.35 m ahead of the base, down to 0.23 m) and stopped the
        # walk-in 8.5 cm short of the place stance, knocking the basket out
        g.contype = g.conaffinity = 0
    hinge = hinge_local()
    door = cab.add_body(name="cab_door", pos=[hinge[0], hinge[1], 0.0])
    door.add_joint(
        name="cab_door_hinge",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0, 0, 1],
        range=[0.0, math.radians(cabinet_config().door_range_deg)],
        damping=cabinet_config().door_damping_nms_rad,
        frictionloss=cabinet_config().door_frictionloss_nm,
        armature=1e-4,
    )
    dw = door_width_m()
    _geom(
        door,
        "cab_door_panel",
        box,
        (0.005, dw / 2 - 0.001, (h + t) / 2),
        (0.005, dw / 2, t + (h + t) / 2 - t / 2),
        mass=cabinet_config().door_mass_kg,
        rgba=(0.5, 0.35, 0.2, 1.0),
    )
    out, along, hz = d["door_handle_out_m"], d["door_handle_along_m"], d["door_handle_z_m"]
    _geom(
        door, "door_bracket", box, (out / 2, 0.006, 0.004), (-out / 2, along, hz - 0.03), mass=0.01
    )
    # the red handle is a sleeve on a vertical pin (a roller pull): it turns freely as the door
    # swings between the pads that hold it, which would otherwise twist against their grip
    sleeve = door.add_body(name="door_handle_sleeve", pos=[-out, along, hz])
    sleeve.add_joint(
        name="door_handle_pin", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], damping=1e-4
    )
    _geom(
        sleeve,
        HANDLE_MARKER,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        (0.009, 0.015, 0),
        (0, 0, 0),
        mass=0.01,
        material=mat,
    )
    # a red dot on the door's inner face near its free edge: hidden inside while the door is
    # shut, facing the robot once it is open (the handle then faces away, behind the door)
    iz = cabinet_config().door_inner_marker_z_m
    _geom(
        door,
        INNER_MARKER,
        sph,
        (0.008, 0, 0),
        (0.01, cabinet_config().door_inner_marker_along_m, iz),
        mass=0.001,
        material=mat,
    )
    # the carcass is welded to the world and its door hangs on it: no contacts between them
    spec.add_exclude(bodyname1="cabinet", bodyname2="cab_door")
    spec.add_exclude(bodyname1="cabinet", bodyname2="door_handle_sleeve")


def _add_basket(spec: mujoco.MjSpec, mat: str) -> SceneObject:
    box = mujoco.mjtGeom.mjGEOM_BOX
    d = _dims()
    hx = hy = d["basket_half_m"]
    hz = d["basket_height_m"] / 2
    kz = d["basket_knob_z_m"]
    # the basket's six free coordinates are taken relative to the left pinch frame (as the
    # carry's payload, `locomotion.walk_world`): the same rigid body, held only by friction, but a
    # world free joint moves it on straight lines while the pads move on the calf's arcs and
    # MuJoCo's friction never undoes that: a held knob crept out of the pads at ~1 mm/s
    b = spec.body("FL_pinch").add_body(name="basket")
    for axis, n in zip(np.eye(3), "xyz", strict=True):
        b.add_joint(name=f"basket_{n}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(axis))
    b.add_joint(name="basket_rot", type=mujoco.mjtJoint.mjJNT_BALL)
    th = 0.003
    blue = (0.2, 0.5, 0.8, 1.0)
    k = cabinet_config().basket_mass_kg / 0.2  # part masses of a 0.2 kg basket, scaled
    _geom(b, "basket_bottom", box, (hx, hy, th), (0, 0, th), mass=0.06 * k, rgba=blue)
    for tag, (sx, sy) in {"n": (0, 1), "s": (0, -1), "e": (1, 0), "w": (-1, 0)}.items():
        size = (hx, th, hz) if sx == 0 else (th, hy, hz)
        pos = (sx * (hx - th), sy * (hy - th), hz)
        _geom(b, f"basket_wall_{tag}", box, size, pos, mass=0.025 * k, rgba=blue)
    bar_z = 2 * hz + 0.004
    _geom(b, "basket_bar", box, (hx, 0.006, 0.004), (0, 0, bar_z), mass=0.02 * k, rgba=blue)
    # the knob stands on a stem that pivots on the cross bar, as a basket's bail does: held
    # rigidly, the basket took the gripper's tilt (22-44 deg: the 3-joint arm sets the pinch's
    # position, not its orientation), dragged a corner on the floor as it went in and was set
    # down on its edge; on the pivot it hangs level under the pads. A weak spring keeps the
    # knob upright while the basket stands on the floor.
    pivot_z = bar_z + 0.004
    bail = b.add_body(name="basket_bail", pos=[0.0, 0.0, pivot_z])
    bail.add_joint(
        name="basket_bail_pivot",
        type=mujoco.mjtJoint.mjJNT_BALL,
        stiffness=cabinet_config().basket_bail_stiffness_nm_rad,
        damping=cabinet_config().basket_bail_damping_nms_rad,
        armature=1e-4,  # the 10 g knob alone: explicit damping stable with 10x margin
        range=[0.0, math.radians(30.0)],
        limited=mujoco.mjtLimited.mjLIMITED_TRUE,
    )
    half = 0.015
    _geom(
        bail,
        BASKET_MARKER,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        (0.009, half, 0),
        (0, 0, kz - pivot_z),
        mass=0.02 * k,
        material=mat,
    )
    top = kz - half - pivot_z
    _geom(
        bail,
        "basket_stem",
        mujoco.mjtGeom.mjGEOM_CYLINDER,
        (0.005, top / 2, 0),
        (0, 0, top / 2),
        mass=0.0001,
        rgba=blue,
    )
    spec.add_exclude(bodyname1="basket", bodyname2="basket_bail")
    return SceneObject("cabinet", "basket", (BASKET_MARKER,), ((0.0, 0.0, kz),), 0.2 * k)


class CabinetScene:
    """The compiled cabinet scene for one layout (the cabinet is static: built per layout),
    with the head camera, its tilt, and two walkers (the stance trot and the carry trot).
    It stands in for `TaskScene` under `TaskWorld`."""

    task = "cabinet"

    def __init__(
        self, robot: Robot, layout: CabinetLayout, config: TaskConfig | None = None
    ) -> None:
        from calfarm_kin.locomotion.controller import ModelBasedWalker, WalkerOptions
        from calfarm_kin.locomotion.gait import carry_trot
        from calfarm_kin.locomotion.interface import CommandLimits
        from calfarm_kin.locomotion.params import loco_param
        from calfarm_kin.locomotion.walk_world import WorldOptions, set_feet
        from calfarm_kin.sim.rgbd import RGBDSensor
        from calfarm_kin.sim.simulator import Simulator
        from calfarm_kin.sim.spec import HEAD_CAMERA, build_spec
        from calfarm_kin.skills.body import HeadTilt

        cfg = config if config is not None else TaskConfig()
        self.robot, self.layout = robot, layout
        self.camera_pitch_rad, self.size = cfg.camera_pitch_rad, (cfg.width, cfg.height)
        spec = build_spec(
            robot,
            head_camera_pitch_rad=cfg.camera_pitch_rad,
            timestep_s=cabinet_config().cabinet_timestep_s,
        )
        set_feet(spec, robot, WorldOptions())
        spec.visual.quality.offsamples = 0
        # as the walking world (`locomotion.walking_simulator`, the carry's grip): semi-implicit
        # Euler, else the legs' implicit damping moves the calf away from what the pad
        # contacts were solved for at each touchdown and a held knob slips
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP
        if not any(m.name == "marker_red" for m in spec.materials):
            spec.add_material(
                name="marker_red", rgba=list(_RED), emission=0.6, specular=0.0, shininess=0.0
            )
        self.obj = _add_basket(spec, "marker_red")
        _add_cabinet(spec, layout.cabinet, "marker_red")
        self.sim = Simulator(robot, spec.compile())
        self.sensor = RGBDSensor(self.sim.model, HEAD_CAMERA, cfg.width, cfg.height)
        self.head = HeadTilt(self.sim, HEAD_CAMERA, cfg.camera_pitch_rad, cfg.phases)
        self.walker = ModelBasedWalker(robot, options=WalkerOptions.flat_floor())
        self.carry_walker = ModelBasedWalker(
            robot,
            options=WalkerOptions.flat_floor(
                gait=carry_trot(),
                clearance_m=loco_param("carry_clearance_m"),
                limits=CommandLimits.carry(),
                payload_kg=cabinet_config().basket_mass_kg,
                payload_side="left",
                # the carrying trunk runs 4-6 cm ahead of its reference: at the default 5 cm
                # cap a slow walk backwards stood still (seed 2: 27 s on the spot)
                max_pos_error_m=0.10,
            ),
        )
        m = self.sim.model

        def oid(kind: Any, name: str) -> int:
            i = mujoco.mj_name2id(m, kind, name)
            if i < 0:
                raise CalfarmError(f"the cabinet scene has no {name!r}")
            out: int = i
            return out

        B, G, J = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_JOINT
        self.obj_body = oid(B, "basket")
        self.cabinet_body = oid(B, "cabinet")
        self.obj_qpos = int(m.jnt_qposadr[oid(J, "basket_x")])  # x y z, then the ball's quat
        self.bail_qpos = int(m.jnt_qposadr[oid(J, "basket_bail_pivot")])
        self.pinch_body = oid(B, "FL_pinch")
        hinge = oid(J, "cab_door_hinge")
        self.hinge_qpos, self.hinge_dof = int(m.jnt_qposadr[hinge]), int(m.jnt_dofadr[hinge])
        names = (*CABINET_MARKERS, HANDLE_MARKER, INNER_MARKER, BASKET_MARKER)
        self.marker_geoms = {n: oid(G, n) for n in names}

    def reset(self, q: np.ndarray, layout: CabinetLayout) -> None:
        if layout != self.layout:
            raise CalfarmError("a CabinetScene is built for one layout; build one for this layout")
        self.sim.reset(q)
        self.head.reset(self.camera_pitch_rad)
        m, d = self.sim.model, self.sim.data
        a = self.obj_qpos
        d.qpos[a : a + 7] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        d.qpos[self.bail_qpos : self.bail_qpos + 4] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[self.hinge_qpos] = 0.0
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        # the world pose on the floor, in the pinch frame's coordinates
        rot = d.xmat[self.pinch_body].reshape(3, 3)
        p_world = np.array([layout.x_m, layout.y_m, 0.0])
        d.qpos[a : a + 3] = rot.T @ (p_world - d.xpos[self.pinch_body])
        yaw = layout.yaw_rad
        q_world = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
        q_inv, q_rel = np.zeros(4), np.zeros(4)
        mujoco.mju_negQuat(q_inv, d.xquat[self.pinch_body])
        mujoco.mju_mulQuat(q_rel, q_inv, q_world)
        d.qpos[a + 3 : a + 7] = q_rel
        mujoco.mj_forward(m, d)

    def check(self, task: str, cfg: TaskConfig) -> None:
        if task != "cabinet":
            raise CalfarmError(f"this scene is the cabinet's, not {task!r}")

    # -- ground truth (the verdict and the test harness only) --------------------------------

    def door_angle_rad(self) -> float:
        return float(self.sim.data.qpos[self.hinge_qpos])

    def set_door(self, angle_rad: float) -> None:
        self.sim.data.qpos[self.hinge_qpos] = angle_rad
        self.sim.data.qvel[self.hinge_dof] = 0.0

    def basket_local(self) -> np.ndarray:
        """The basket body's origin (its bottom's centre) in the cabinet frame (truth)."""
        return self.layout.cabinet.to_local(self.sim.data.xpos[self.obj_body])

    def basket_in_cabinet(self) -> bool:
        """The basket's bottom centre inside the interior, resting on its floor, at rest."""
        p = self.basket_local()
        dep, w = cabinet_config().cabinet_inner_depth_m, cabinet_config().cabinet_inner_width_m
        t = cabinet_config().cabinet_wall_m
        inside = (
            0.01 + 0.5 * cabinet_config().basket_half_m <= p[0] <= 0.01 + dep and abs(p[1]) <= w / 2
        )
        on_floor = abs(p[2] - t) < 0.012
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(
            self.sim.model, self.sim.data, mujoco.mjtObj.mjOBJ_BODY, self.obj_body, vel, 0
        )
        still = float(np.linalg.norm(vel[3:])) < 0.05
        return bool(inside and on_floor and still)

    def close(self) -> None:
        self.sensor.close()
