"""The walker's model of a held payload: the robot with the object's mass at the pinch point."""

from __future__ import annotations

import pinocchio as pin

from calfarm_kin.model.robot import Robot

__all__ = ["with_payload"]


def with_payload(robot: Robot, kg: float, side: str) -> Robot:
    """A copy of the robot whose pinch body carries `kg` at the pinch point."""
    if kg <= 0:
        return robot
    model = robot.model.copy()
    fid = robot.frame_id(robot.pinch_frame_name(side))
    frame = model.frames[fid]
    extra = pin.Inertia.FromSphere(kg, 0.01)
    model.appendBodyToJoint(frame.parentJoint, extra, frame.placement)
    return Robot(
        model=model,
        data=model.createData(),
        collision_model=robot.collision_model,
        visual_model=None,
        urdf_path=robot.urdf_path,
        package_dir=robot.package_dir,
        design=robot.design,
    )
