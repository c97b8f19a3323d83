"""One push of a tool plan as the robot executes it: the held tool on the kinematics (eq.
20) and the touching frame's Cartesian motion, from the task controllers.

Shared by the simulated pipeline (:mod:`toolcog.sim.tooluse_task`) and the library call
(:func:`toolcog.tooluse.api.plan_tool_use`). World frame, metres.
"""

from __future__ import annotations

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_model import RobotModel
from toolcog.kinematics.tool_extension import attach_perceived_tool, perceived_tool_pieces
from toolcog.motion.planning import ToolAttachment
from toolcog.motion.task_controllers import MotionParams, TaskMotion, plan_push
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.robot_solve import ToolPush
from toolcog.tooluse.scene import OBJECT_HEIGHT, OBJECT_RADIUS

#: Tool points this close to the contact along the push [m] are the face that meets the object.
CONTACT_DEPTH = 0.01
#: The touching frame of the held tool on the kinematics.
TOUCH_FRAME = "tool_touch"
#: A push with a held tool: 6 cm/s, starting 5 mm from the object (the plan checked the
#: reach at the contact itself), the tool kept 1.5 cm clear of the table.
TOOL_PUSH = MotionParams(speed=0.06, approach_clearance=0.005, table_clearance=0.015)


def tool_points_in_plane(tool: PerceivedTool) -> FloatArray:
    """The tool's cloud (N, 3) in its plane frame [m]."""
    return tool.T_world_plane.inverse().apply(tool.points)


def held_tool(
    robot: RobotModel, parent_frame: str, T_parent_plane: SE3, tool: PerceivedTool, push: ToolPush
) -> tuple[RobotModel, ToolAttachment]:
    """``robot`` holding ``tool`` with its plane frame at ``T_parent_plane`` in
    ``parent_frame`` (the TCP), with the push's touching frame :data:`TOUCH_FRAME`; and the
    same tool for the planner."""
    points = tool_points_in_plane(tool)
    held = attach_perceived_tool(
        robot, parent_frame, T_parent_plane, points, frames={TOUCH_FRAME: push.T_plane_touch}
    )
    return held, ToolAttachment(parent_frame, T_parent_plane, perceived_tool_pieces(points))


def push_motion(
    tool: PerceivedTool,
    push: ToolPush,
    object_xy: FloatArray,
    table_z: float,
    params: MotionParams = TOOL_PUSH,
) -> TaskMotion | None:
    """The touching frame's motion pushing the object from ``object_xy`` (2,) [m], where it
    is believed to be, to the push's ``object_to``; None when it is there already (1 mm)."""
    start = np.asarray(object_xy, dtype=float)
    travel = np.asarray(push.object_to, dtype=float) - start
    distance = float(np.linalg.norm(travel))
    if distance < 1e-3:
        return None
    direction = np.array([*(travel / distance), 0.0])
    centre = np.array([*start, table_z + OBJECT_HEIGHT / 2])
    body = push.T_plane_touch.inverse().apply(tool_points_in_plane(tool))
    # What meets the object is the tool round the contact point (the plan checked that no
    # other part does; a shaft or a hook's tip may run on past the object, beside it or
    # beyond it): it decides how far the touching frame goes, and how high.
    body = body[(np.abs(body[:, 1]) < OBJECT_RADIUS) & (np.abs(body[:, 2]) < CONTACT_DEPTH)]
    if len(body) == 0:
        raise ToolcogError(f"{tool.label}: no tool point at the push's contact")
    # The object is a cylinder: a point beside the contact line meets its face that much
    # later (the plan's 2D check knows the circle; a flat face would start the push short).
    body[:, 2] -= OBJECT_RADIUS - np.sqrt(OBJECT_RADIUS**2 - body[:, 1] ** 2)
    # At the height the plan checked (its IK and collisions), not the object's middle.
    height = push.T_world_plane_start.translation[2] + push.T_plane_touch.translation[2]
    return plan_push(
        direction,
        centre,
        OBJECT_RADIUS,
        OBJECT_HEIGHT,
        table_z,
        body,
        distance,
        params,
        height=float(height - table_z),
    )
