"""Vectorised kinematics of one arm's pinch point over (q1, q2, q3), legs and base held fixed.

The chain (world placement of the slider, joint axes, fixed offsets, pinch point) is read out of
the Pinocchio model at a given configuration, so there is no second hand-typed copy of the
geometry; `ArmChain.fk` then evaluates N samples with a handful of numpy array operations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .model import Robot

__all__ = ["ArmChain", "arm_chain", "joint_axis"]

_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]),
         "Z": np.array([0.0, 0.0, 1.0])}


def joint_axis(joint: pin.JointModel) -> tuple[str, np.ndarray]:
    """('revolute'|'prismatic', unit axis in the joint frame) of a 1-DoF Pinocchio joint."""
    short = joint.shortname()
    if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        kind = "revolute" if "Revolute" in short else "prismatic"
        return kind, np.asarray(joint.extract().axis, dtype=float).copy()
    for kind, tag in (("revolute", "JointModelR"), ("prismatic", "JointModelP")):
        if short.startswith(tag) and short[len(tag):] in _AXES:
            return kind, _AXES[short[len(tag):]].copy()
    raise ValueError(f"joint {short} is not a 1-DoF revolute or prismatic joint")


def _rotate(axis: np.ndarray, angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rodrigues: rotate the (N,3) or (3,) vectors v about a fixed unit axis by N angles."""
    c = np.cos(angle)[:, None]
    s = np.sin(angle)[:, None]
    v = np.broadcast_to(v, (angle.shape[0], 3))
    kxv = np.cross(axis, v)
    kdv = v @ axis
    return v * c + kxv * s + np.outer(kdv, axis) * (1.0 - c)


@dataclass(frozen=True)
class ArmChain:
    """Slider -> pitch -> yaw -> pinch of one arm, with everything before q1 frozen at some q."""

    side: str
    base_rotation: np.ndarray     # world rotation of the slider joint frame (q1 = 0)
    base_translation: np.ndarray  # world position of the slider origin = the arm base [m]
    slide_axis: np.ndarray        # in the slider joint frame
    pitch_rotation: np.ndarray    # fixed placement of the pitch joint in the slider child frame
    pitch_translation: np.ndarray
    pitch_axis: np.ndarray        # in the pitch joint frame
    yaw_rotation: np.ndarray      # fixed placement of the yaw joint in the pitch child frame
    yaw_translation: np.ndarray
    yaw_axis: np.ndarray          # in the yaw joint frame
    pinch_local: np.ndarray       # pinch point in the yaw joint frame [m]
    lower: np.ndarray             # (q1 [m], q2 [rad], q3 [rad]) limits
    upper: np.ndarray

    def _check(self, arm_q) -> np.ndarray:
        a = np.asarray(arm_q, dtype=float)
        if a.ndim == 1 and a.shape == (3,):
            a = a[None, :]
        if a.ndim != 2 or a.shape[1] != 3:
            raise ValueError(f"arm_q must have shape (N, 3) in (q1, q2, q3) order, got {a.shape}")
        return a

    def _yaw_frame_vectors(self, a: np.ndarray):
        """Pinch point relative to the pitch joint, expressed in the pitch joint's child frame."""
        v_yaw = _rotate(self.yaw_axis, a[:, 2], self.pinch_local)
        return self.yaw_rotation @ self.yaw_axis, v_yaw @ self.yaw_rotation.T + self.yaw_translation

    def fk(self, arm_q) -> np.ndarray:
        """(N, 3) world pinch points for arm joint values of shape (N, 3) (or one (3,))."""
        a = self._check(arm_q)
        _, v_pitch = self._yaw_frame_vectors(a)
        v = _rotate(self.pitch_axis, a[:, 1], v_pitch)
        v = v @ self.pitch_rotation.T + self.pitch_translation + np.outer(a[:, 0], self.slide_axis)
        return v @ self.base_rotation.T + self.base_translation

    def fk_jacobian(self, arm_q) -> tuple[np.ndarray, np.ndarray]:
        """World pinch points (N, 3) and their 3x3 position Jacobians (N, 3, 3) w.r.t. (q1,q2,q3)."""
        a = self._check(arm_q)
        yaw_axis_p, v_pitch = self._yaw_frame_vectors(a)
        r_pitch_world = self.base_rotation @ self.pitch_rotation
        v = _rotate(self.pitch_axis, a[:, 1], v_pitch)            # pinch - pitch origin, pitch frame
        yaw_axis = _rotate(self.pitch_axis, a[:, 1], yaw_axis_p)  # yaw axis, pitch joint frame
        yaw_origin = _rotate(self.pitch_axis, a[:, 1], self.yaw_translation)
        p_rel = v @ r_pitch_world.T                                # world, from the pitch origin
        p = p_rel + (self.pitch_translation + np.outer(a[:, 0], self.slide_axis)) \
            @ self.base_rotation.T + self.base_translation
        n = a.shape[0]
        jac = np.empty((n, 3, 3))
        jac[:, :, 0] = self.base_rotation @ self.slide_axis
        jac[:, :, 1] = np.cross(r_pitch_world @ self.pitch_axis, p_rel)
        jac[:, :, 2] = np.cross(yaw_axis @ r_pitch_world.T, (v - yaw_origin) @ r_pitch_world.T)
        return p, jac

    def clip(self, arm_q) -> np.ndarray:
        return np.clip(self._check(arm_q), self.lower, self.upper)


def arm_chain(robot: Robot, side: str, q=None) -> ArmChain:
    """The arm chain of `side` with legs and base frozen at q (default: the standing stance)."""
    names = robot.arm_joint_names(side)
    q = robot.standing_configuration() if q is None else robot.check_q(q)
    m = robot.model
    ids = [robot.joint_id(n) for n in names]
    pinch = m.frames[robot.frame_id(robot.pinch_frame_name(side))]
    if not (m.parents[ids[1]] == ids[0] and m.parents[ids[2]] == ids[1]
            and pinch.parentJoint == ids[2]):
        raise ValueError(f"{side} arm is not a slider -> pitch -> yaw -> pinch chain in "
                         f"{robot.urdf_path}")
    kinds_axes = [joint_axis(m.joints[i]) for i in ids]
    if [k for k, _ in kinds_axes] != ["prismatic", "revolute", "revolute"]:
        raise ValueError(f"{side} arm joints are {kinds_axes}, expected prismatic, revolute, revolute")
    pin.forwardKinematics(m, robot.data, q)
    parent = robot.data.oMi[m.parents[ids[0]]]
    slide_frame = parent * m.jointPlacements[ids[0]]
    lower, upper = robot.arm_limits(side)
    return ArmChain(
        side=side,
        base_rotation=slide_frame.rotation.copy(),
        base_translation=slide_frame.translation.copy(),
        slide_axis=kinds_axes[0][1],
        pitch_rotation=m.jointPlacements[ids[1]].rotation.copy(),
        pitch_translation=m.jointPlacements[ids[1]].translation.copy(),
        pitch_axis=kinds_axes[1][1],
        yaw_rotation=m.jointPlacements[ids[2]].rotation.copy(),
        yaw_translation=m.jointPlacements[ids[2]].translation.copy(),
        yaw_axis=kinds_axes[2][1],
        pinch_local=pinch.placement.translation.copy(),
        lower=lower,
        upper=upper,
    )
