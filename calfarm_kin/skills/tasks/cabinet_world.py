"""The cabinet task's world: `TaskWorld` plus which red marker(s) the trackers follow (basket
knob, roof markers, door handle), the cabinet pose the robot estimated from its roof markers,
the door's arcs that tell the handle and the inner-face dot from the basket's knob, and the
squeeze of a gripper closed on something."""

from __future__ import annotations

import math
from pathlib import Path
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from calfarm_kin.model.robot import Robot
from calfarm_kin.perception.markers import MarkerDetection
from calfarm_kin.perception.tracker import MarkerTracker, TrackerOptions
from calfarm_kin.skills.body import HOLD, base_pose
from calfarm_kin.skills.cabinet_scene import (
    CABINET_MARKERS,
    HANDLE_MARKER,
    CabinetLayout,
    CabinetPose,
    CabinetScene,
    handle_local,
    hinge_local,
    inner_marker_local,
)
from calfarm_kin.skills.config import TaskConfig
from calfarm_kin.skills.scene import Placement, SceneObject
from calfarm_kin.skills.tasks.cabinet_config import CabinetConfig, cabinet_config
from calfarm_kin.skills.world import TaskScene, TaskWorld

__all__ = ["CabinetWorld", "CAB_MARKER_MIN_Z_M", "known_cabinet_pose", "pitch_towards"]

CAB_MARKER_MIN_Z_M = CabinetConfig.roof_marker_min_z_m  # the field's default, for importers


def known_cabinet_pose(w: CabinetWorld) -> CabinetPose:
    """The cabinet pose `w` estimated from the roof markers; an error before it has one."""
    if w.cabinet_pose is None:
        raise RuntimeError("no cabinet pose yet: FindCabinet has not estimated it")
    return w.cabinet_pose


class CabinetWorld(TaskWorld):
    """`TaskWorld` plus what the cabinet's skills share: which red marker(s) the trackers
    follow (basket knob, roof markers, door handle), the cabinet pose the robot estimated
    (world frame), and the carry walker."""

    def __init__(
        self,
        robot: Robot,
        scene: CabinetScene,
        layout: CabinetLayout,
        cfg: TaskConfig,
        rng: np.random.Generator,
        video: str | Path | None = None,
        viewer: bool = False,
    ) -> None:
        self._objects = {
            "basket": scene.obj,
            "cabinet": SceneObject("cabinet", "cabinet", CABINET_MARKERS, ((0, 0, 0),) * 2, 0.0),
            "handle": SceneObject("cabinet", "cab_door", (HANDLE_MARKER,), ((0, 0, 0),), 0.0),
        }
        self.target = "basket"
        self.cabinet_pose: CabinetPose | None = None
        self.detection_filter = self._accept
        self._squeeze = {"left": 0.0, "right": 0.0}
        # CabinetScene and CabinetLayout stand in for TaskScene and Placement (same fields)
        super().__init__(
            robot,
            cast(TaskScene, scene),
            cast(Placement, layout),
            cfg,
            rng,
            video=video,
            viewer=viewer,
        )

    def _command(self) -> None:
        """TaskWorld's tick, plus the squeeze of a gripper closed on something: its position
        servo alone pushes finger a with kp x opening (~4.5 N on the 18 mm knobs), which a
        trot shakes loose; like a current-limited gripper the pinion then drives both racks
        at the rated effort (`locomotion.grip_squeeze`, the carry's grip)."""
        from calfarm_kin.locomotion.walk_world import grip_squeeze

        super()._command()
        for s in ("left", "right"):
            if not self.holding(s):
                self._squeeze[s] = 0.0
                continue
            dofs, f = grip_squeeze(self.sim, s)
            # only once the fingers have stopped on something, ramped in (cabinet_config)
            cc = cabinet_config()
            still = abs(float(self.sim.state.v()[self._grip_v[s]])) < cc.grip_still_m_s
            if self._squeeze[s] > 0.0 or still:
                self._squeeze[s] = min(self._squeeze[s] + self.dt / cc.squeeze_ramp_s, 1.0)
                self.d.qfrc_applied[dofs] += self._squeeze[s] * f

    def solve_to(self, side: str, target: ArrayLike) -> float:
        """Reach-mode IK from the arm's last command to `target` (the rate limit then moves the
        arm at its joint speeds): one track step per tick crawls near the reach's edge."""
        from calfarm_kin.ik.dls import solve_dls

        res = solve_dls(self.robot, np.asarray(target, float), side, self._ik_q(side), mode="reach")
        self.set_arm_goal(side, res.q[self.arm_idx[side]].copy())
        return float(res.residual_m)

    def set_target(self, kind: str) -> None:
        """Point the trackers at the basket's knob, the cabinet's roof markers or the handle."""
        self.target = kind
        self.obj = self._objects[kind]
        cc = cabinet_config()
        self.trackers = [
            MarkerTracker(
                TrackerOptions(history_frames=cc.tracker_history, gate_min_m=cc.tracker_gate_m)
            )
            for _ in self.obj.markers
        ]
        self.reset_perception()

    def _near_handle_arc(self, p: np.ndarray) -> bool:
        if self.cabinet_pose is None:
            return False
        loc = self.cabinet_pose.to_local(p)
        r = float(np.linalg.norm(handle_local(0.0)[:2] - hinge_local()))
        d = float(np.linalg.norm(loc[:2] - hinge_local()))
        cc = cabinet_config()
        return (
            abs(d - r) < cc.handle_arc_tol_m
            and loc[0] < cc.handle_arc_front_m
            and cc.handle_arc_z_lo_m < loc[2] < cc.handle_arc_z_hi_m
        )

    def near_inner_arc(self, p: np.ndarray) -> bool:
        """Is p (world) where the door's inner-face marker can be, for some door angle?"""
        if self.cabinet_pose is None:
            return False
        loc = self.cabinet_pose.to_local(p)
        r = float(np.linalg.norm(inner_marker_local(0.0)[:2] - hinge_local()))
        d = float(np.linalg.norm(loc[:2] - hinge_local()))
        cc = cabinet_config()
        return (
            abs(d - r) < cc.inner_arc_tol_m
            and loc[0] < cc.inner_arc_front_m
            and cc.inner_arc_z_lo_m < loc[2] < cc.roof_marker_min_z_m
        )

    def _accept(self, det: MarkerDetection) -> bool:
        p = det.p_world
        min_z = cabinet_config().roof_marker_min_z_m
        if self.target == "cabinet":
            return bool(p[2] > min_z)
        if p[2] > min_z:
            return False
        if self.target == "handle":
            return self._near_handle_arc(p)
        return not (self._near_handle_arc(p) or self.near_inner_arc(p))

    def update_cabinet_pose(self) -> bool:
        """The cabinet pose from both roof markers' recent means (when both are tracked)."""
        if self.target != "cabinet" or any(e is None for e in self.est):
            return False
        if min(len(tr.recent) for tr in self.trackers) < cabinet_config().roof_pose_min_detections:
            return False
        a, b = self.est_mean(0), self.est_mean(1)
        gap = 2 * (
            cabinet_config().cabinet_roof_half_width_m - cabinet_config().cabinet_marker_radius_m
        )
        if abs(float(np.linalg.norm(a[:2] - b[:2])) - gap) > cabinet_config().roof_pair_tol_m:
            return False  # one marker seen (both trackers on it) or a wrong pairing
        pose = CabinetPose.from_markers(a, b)
        # the two markers look alike: the cabinet's +x points away from the robot (it sees
        # the front), which fixes which one is the left
        away = (a[:2] + b[:2]) / 2 - base_pose(self.sim)[0]
        if away @ np.array([math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)]) < 0:
            pose = CabinetPose.from_markers(b, a)
        self.cabinet_pose = pose
        return True

    def carry_mode(self) -> None:
        """Walk on the carry trot while the left gripper holds the basket, else the stance
        trot with the arms home (the walker is swapped only while the feet are planted)."""
        if self.legs.mode != HOLD:
            return
        carrying = self.holding("left")
        self.legs.carrying = carrying
        carry_walker = cast(CabinetScene, self.scene).carry_walker  # the scene built in __init__
        self.legs.walker = carry_walker if carrying else self.scene.walker


def pitch_towards(w: CabinetWorld, p_world: ArrayLike, lo_rad: float) -> float:
    """The head pitch that centres p_world vertically, within [lo_rad, near]."""
    cam, _ = w.sim.state.camera_pose(w.head.cam_id)
    rel = w.sim.state.rotation().T @ (np.asarray(p_world, float) - cam)
    pitch = math.atan2(-rel[2], max(rel[0], 1e-6))
    return float(np.clip(pitch, lo_rad, w.cfg.phases.head_tilt_near_rad))
