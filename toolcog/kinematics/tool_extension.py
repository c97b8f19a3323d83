"""Kinematics extended by a grasped tool (paper eq. 20): X_tool = T_ee->tool f(q).

:func:`attach_tool` returns a new :class:`RobotModel` whose kinematic model has one more
fixed frame, rigidly attached to a parent frame (usually the end effector), so that
``forward_kinematics(with_tool, q, name) == forward_kinematics(robot, q, parent) @
T_parent_tool``. The tool can also bring collision geometry, checked against the rest of
the robot except the gripper that holds it.

A tool held after perception is known by its cloud only: :func:`attach_perceived_tool`
builds its collision geometry as convex pieces of voxel cells of that cloud
(:mod:`toolcog.kinematics.tool_geometry`), never from a simulator's mesh, and attaches it
at the planned grasp; :func:`corrected_tool_pose` gives the pose to re-attach it at once
the tool's measured pose in the hand shows it slipped.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import coal
import pinocchio as pin
from numpy.typing import ArrayLike

from toolcog.errors import GeometryError
from toolcog.kinematics.kinematics import se3_to_pin
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import LinkPair, RobotModel
from toolcog.kinematics.tool_geometry import convex_pieces


def descends_from(model: pin.Model, joint: int, ancestor: int) -> bool:
    """Whether ``joint`` is ``ancestor`` or below it in the kinematic tree."""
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
            if link in allowed or descends_from(model, other.parentJoint, parent.parentJoint):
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


#: A tool's collision pieces: each a Coal shape and its pose in the tool frame.
ToolPieces = tuple[tuple[coal.CollisionGeometry, SE3], ...]


def attach_tool_pieces(
    robot: RobotModel,
    parent_frame: str,
    T_parent_tool: SE3,
    pieces: ToolPieces,
    name: str = "tool",
    frames: Mapping[str, SE3] | None = None,
) -> RobotModel:
    """:func:`attach_tool` for a tool made of several collision pieces.

    Frame ``name`` at ``T_parent_tool``; piece 0 is object ``name``, piece k frame and
    object ``{name}_{k}`` (at identity in the tool frame); ``frames`` adds more named frames
    on the tool (e.g. its functionality frame), each given by its pose in the tool frame.
    Every piece collides with the robot but the gripper, never with another piece.
    """
    held = robot
    if not pieces:
        held = attach_tool(robot, parent_frame, T_parent_tool, None, name)
    for index, (shape, T_tool_shape) in enumerate(pieces):
        if index == 0:
            held = attach_tool(
                robot, parent_frame, T_parent_tool, shape, name, T_tool_geometry=T_tool_shape
            )
        else:
            held = attach_tool(
                held, name, SE3.identity(), shape, f"{name}_{index}", T_tool_geometry=T_tool_shape
            )
    for frame_name, T_tool_frame in (frames or {}).items():
        held = attach_tool(held, name, T_tool_frame, None, frame_name)
    return held


def perceived_tool_pieces(
    points_tool: ArrayLike, cell: float = 0.04, margin: float = 0.005
) -> ToolPieces:
    """Collision pieces of a tool from its perceived cloud (N, 3) in the tool frame [m]:
    the convex pieces of :func:`toolcog.kinematics.tool_geometry.convex_pieces` (voxel
    cells of side ``cell``, grown by ``margin``), each at identity in the tool frame."""
    return tuple((piece, SE3.identity()) for piece in convex_pieces(points_tool, cell, margin))


def attach_perceived_tool(
    robot: RobotModel,
    parent_frame: str,
    T_parent_tool: SE3,
    points_tool: ArrayLike,
    name: str = "tool",
    frames: Mapping[str, SE3] | None = None,
    cell: float = 0.04,
    margin: float = 0.005,
) -> RobotModel:
    """``robot`` holding a tool known only from its perceived cloud (N, 3, tool frame [m]):
    frame ``name`` at ``T_parent_tool`` (the planned grasp, or the measured in-hand pose
    after a slip: see :func:`corrected_tool_pose`), collision pieces from the cloud, and the
    tool's named ``frames`` (pose in the tool frame each)."""
    pieces = perceived_tool_pieces(points_tool, cell, margin)
    return attach_tool_pieces(robot, parent_frame, T_parent_tool, pieces, name, frames)


def corrected_tool_pose(
    T_parent_tool_planned: SE3, T_parent_body_planned: SE3, T_parent_body_measured: SE3
) -> SE3:
    """The tool frame in the parent frame after the tool slipped in the hand.

    ``T_parent_body_*`` are poses of one frame fixed on the tool (e.g. where it was seen)
    in the parent frame: as the plan expected it, and as measured in the hand. The tool
    frame moves with it: ``T_parent_body_measured @ T_parent_body_planned^-1 @
    T_parent_tool_planned``. Re-attach with :func:`attach_perceived_tool` at that pose.
    """
    return T_parent_body_measured @ T_parent_body_planned.inverse() @ T_parent_tool_planned
