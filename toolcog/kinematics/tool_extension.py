"""Kinematics extended by a grasped tool (paper eq. 20): X_tool = T_ee->tool f(q).

:func:`attach_tool` returns a new :class:`RobotModel` whose kinematic model has one more
fixed frame, rigidly attached to a parent frame (usually the end effector), so that
``forward_kinematics(with_tool, q, name) == forward_kinematics(robot, q, parent) @
T_parent_tool``. The tool can also bring collision geometry, checked against the rest of
the robot except the gripper that holds it.
"""

from __future__ import annotations

from collections.abc import Sequence

import coal
import pinocchio as pin

from toolcog.errors import GeometryError
from toolcog.kinematics.kinematics import se3_to_pin
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import LinkPair, RobotModel


def _descends_from(model: pin.Model, joint: int, ancestor: int) -> bool:
    while joint != 0:
        if joint == ancestor:
            return True
        joint = model.parents[joint]
    return ancestor == 0


def attach_tool(
    robot: RobotModel,
    parent_frame: str,
    T_parent_tool: SE3,
    tool_geometry: coal.CollisionGeometry | None = None,
    name: str = "tool",
    *,
    T_tool_geometry: SE3 | None = None,
    allowed_contacts: Sequence[str] = (),
) -> RobotModel:
    """A copy of ``robot`` holding a tool: frame ``name`` at ``T_parent_tool`` from
    ``parent_frame``.

    Args:
        robot: the robot without the tool (left unchanged).
        parent_frame: frame the tool is fixed to, e.g. the end effector ``ee``.
        T_parent_tool: pose of the tool frame in the parent frame [m].
        tool_geometry: optional Coal shape of the tool, for collision checks.
        name: name of the new frame (and of the tool's link in collision reports).
        T_tool_geometry: pose of the shape in the tool frame (identity by default).
        allowed_contacts: more link names the tool may touch (besides the gripper).

    The tool's collisions are not checked against the links of the body carrying the
    parent frame (the gripper) nor of any body below it (fingers); every other robot link
    is checked.
    """
    model = pin.Model(robot.model)
    if model.existFrame(name):
        raise GeometryError(f"robot {robot.name!r} already has a frame named {name!r}")
    parent_id = robot.frame_id(parent_frame)
    parent = model.frames[parent_id]
    placement = parent.placement * se3_to_pin(T_parent_tool)
    frame = pin.Frame(name, parent.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
    model.addFrame(frame)
    tool_frame_id = model.getFrameId(name)

    collision_model = robot.collision_model.copy()
    ignored: set[LinkPair] = set(robot.ignored_pairs)
    if tool_geometry is not None:
        if not isinstance(tool_geometry, coal.CollisionGeometry):
            raise GeometryError(
                f"tool geometry must be a coal shape, got {type(tool_geometry).__name__}"
            )
        T_joint_geometry = placement * se3_to_pin(T_tool_geometry or SE3.identity())
        obj = pin.GeometryObject(
            name, parent.parentJoint, tool_frame_id, T_joint_geometry, tool_geometry
        )
        tool_index = collision_model.addGeometryObject(obj)
        allowed = set(allowed_contacts)
        for g, other in enumerate(collision_model.geometryObjects):
            if g == tool_index:
                continue
            link = str(model.frames[other.parentFrame].name)
            if link in allowed or _descends_from(model, other.parentJoint, parent.parentJoint):
                ignored.add((link, name) if link <= name else (name, link))
            else:
                collision_model.addCollisionPair(pin.CollisionPair(g, tool_index))
    return RobotModel(
        name=f"{robot.name}+{name}",
        urdf_path=robot.urdf_path,
        model=model,
        collision_model=collision_model,
        ignored_pairs=tuple(sorted(ignored)),
    )
