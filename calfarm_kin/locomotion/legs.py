"""Leg kinematics on the Pinocchio model: foot positions, contact Jacobians, leg IK, stance q.

Works on any Go2-like model with FL/FR/RL/RR hip, thigh and calf joints (ours with the arms, or
the stock Go2 of example-robot-data), so the same controller runs on both.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from calfarm_kin.locomotion.leg_ik import ClosedFormLegIK
from calfarm_kin.model.robot import LEG_PREFIXES, Robot

__all__ = ["LegKinematics", "nominal_stance", "foot_radius_m"]

_SIDE_SIGN = np.array([1.0, -1.0, 1.0, -1.0])


def _lowest_foot_point_z(robot: Robot, q: ArrayLike) -> float:
    from calfarm_kin.model.geometry import geometry_vertices

    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    zmin = np.inf
    for go in robot.collision_model.geometryObjects:
        if go.name.split("_")[0] in LEG_PREFIXES and "_foot" in go.name:
            oMg = robot.data.oMi[go.parentJoint] * go.placement
            z = geometry_vertices(go) @ oMg.rotation[2] + oMg.translation[2]
            zmin = min(zmin, float(z.min()))
    return zmin


def nominal_stance(robot: Robot) -> NDArray[np.float64]:
    """The standing stance (stock Go2 SRDF angles, arms in hold pose if any) with feet on z = 0."""
    q: NDArray[np.float64] = pin.neutral(robot.model)
    d = robot.design
    for i, leg in enumerate(LEG_PREFIXES):
        q[robot.idx_q(f"{leg}_hip_joint")] = _SIDE_SIGN[i] * d.stance_hip_rad
        q[robot.idx_q(f"{leg}_thigh_joint")] = d.stance_thigh_rad
        q[robot.idx_q(f"{leg}_calf_joint")] = d.stance_calf_rad
    for side in ("left", "right"):
        names = [
            f"{'FL' if side == 'left' else 'FR'}_{s}"
            for s in ("arm_slide_joint", "arm_pitch_joint", "arm_yaw_joint")
        ]
        if all(robot.model.existJointName(n) for n in names):
            q[robot.arm_q_indices(side)] = robot.hold_arm_q()
    q[2] = 0.0
    q[2] = -_lowest_foot_point_z(robot, q)
    return q


def foot_radius_m(robot: Robot) -> float:
    """Height of the foot frames above the floor in the stance (the foot sphere's radius)."""
    q = nominal_stance(robot)
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    return float(
        np.mean(
            [robot.data.oMf[robot.frame_id(f"{leg}_foot")].translation[2] for leg in LEG_PREFIXES]
        )
    )


class LegKinematics:
    """Per-leg index maps, a private pin.Data, foot-frame IK in the base frame."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.ik_data = robot.model.createData()
        self.foot_frames = [robot.frame_id(f"{leg}_foot") for leg in LEG_PREFIXES]
        names = [[f"{leg}_{j}_joint" for j in ("hip", "thigh", "calf")] for leg in LEG_PREFIXES]
        self.q_idx = np.array([[robot.idx_q(n) for n in row] for row in names])  # (4, 3)
        self.v_idx = np.array([[robot.idx_v(n) for n in row] for row in names])  # (4, 3)
        self.lower = self.model.lowerPositionLimit[self.q_idx]
        self.upper = self.model.upperPositionLimit[self.q_idx]
        self.radius_m = foot_radius_m(robot)
        self._contact_skew = pin.skew(np.array([0.0, 0.0, -self.radius_m]))
        joints = np.array([[robot.joint_id(n) for n in row] for row in names])
        self.closed_form = ClosedFormLegIK.from_model(self.model, joints, self.foot_frames)

    def update(self, q: ArrayLike, v: ArrayLike) -> None:
        """Kinematics, Jacobians, mass matrix terms and CoM of the measured state (one forward
        pass; the Jacobians and the CoM reuse its placements and velocities)."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, q, v)
        pin.computeJointJacobians(m, d)
        pin.updateFramePlacements(m, d)
        pin.centerOfMass(m, d, pin.KinematicLevel.VELOCITY)
        self.nle: NDArray[np.float64] = pin.nonLinearEffects(m, d, q, v).copy()
        pin.ccrba(m, d, q, v)

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """(nv,) generalized forces for accelerations a at (q, v) (RNEA, base rows included)."""
        tau: NDArray[np.float64] = pin.rnea(self.model, self.ik_data, q, v, a).copy()
        return tau

    def foot_positions(self) -> NDArray[np.float64]:
        """(4, 3) world foot-frame positions (after `update`)."""
        return np.array([self.data.oMf[f].translation for f in self.foot_frames])

    def contact_jacobians(self) -> NDArray[np.float64]:
        """(4, 3, nv) world Jacobians of the floor contact points under the foot spheres."""
        out = np.empty((4, 3, self.model.nv))
        for leg, f in enumerate(self.foot_frames):
            j6 = pin.getFrameJacobian(self.model, self.data, f, pin.LOCAL_WORLD_ALIGNED)
            out[leg] = j6[:3] - self._contact_skew @ j6[3:]
        return out

    def foot_velocities(self) -> NDArray[np.float64]:
        """(4, 3) world foot-frame velocities (after `update`)."""
        return np.array(
            [
                pin.getFrameVelocity(self.model, self.data, f, pin.LOCAL_WORLD_ALIGNED).linear
                for f in self.foot_frames
            ]
        )

    def ik_base_frame(
        self, q_guess: ArrayLike, targets_base: ArrayLike, *, iters: int = 3, tol_m: float = 1e-4
    ) -> NDArray[np.float64]:
        """Leg joints (4, 3) putting each foot frame at targets_base (4, 3) in the base frame,
        within the joint limits; unreachable targets end at the closest reachable point (the
        Newton's near it).

        On a model with the Go2 leg layout the closed form (`leg_ik`: exact, no iterations).
        Otherwise damped Newton from `q_guess` (full q; its leg joints are the warm start) for
        at most `iters` steps or until within `tol_m`, the four legs solved together, joint
        limits projected each step.
        """
        if self.closed_form is not None:
            return self.closed_form.solve(targets_base)[0]
        return self._newton(q_guess, targets_base, iters, tol_m)

    def _newton(
        self, q_guess: ArrayLike, targets_base: ArrayLike, iters: int, tol_m: float
    ) -> NDArray[np.float64]:
        """Damped Newton leg IK from q_guess's leg joints, limits projected each iteration."""
        m, d = self.model, self.ik_data
        q = np.array(q_guess, float)
        q[:7] = (0, 0, 0, 0, 0, 0, 1)
        tgt = np.asarray(targets_base, float)
        jac = np.empty((4, 3, 3))
        for _ in range(iters):
            pin.computeJointJacobians(m, d, q)
            pin.updateFramePlacements(m, d)
            err = tgt - np.array([d.oMf[f].translation for f in self.foot_frames])
            if np.max(np.abs(err)) < tol_m:
                break
            for leg, f in enumerate(self.foot_frames):
                jac[leg] = pin.getFrameJacobian(m, d, f, pin.LOCAL_WORLD_ALIGNED)[
                    :3, self.v_idx[leg]
                ]
            jt = np.transpose(jac, (0, 2, 1))
            dq = np.linalg.solve(jt @ jac + 1e-4 * np.eye(3), (jt @ err[:, :, None]))[..., 0]
            q[self.q_idx] = np.clip(q[self.q_idx] + dq, self.lower, self.upper)
        q_legs: NDArray[np.float64] = q[self.q_idx]
        return q_legs

    def feet_in_base(self, q_legs_full: ArrayLike) -> NDArray[np.float64]:
        """(4, 3) foot-frame positions in the base frame at a full q (base pose ignored)."""
        q = np.array(q_legs_full, float)
        q[:7] = (0, 0, 0, 0, 0, 0, 1)
        pin.forwardKinematics(self.model, self.ik_data, q)
        pin.updateFramePlacements(self.model, self.ik_data)
        return np.array([self.ik_data.oMf[f].translation for f in self.foot_frames])
