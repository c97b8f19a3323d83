"""Frames on a grasped tool, from its perceived cloud alone.

The tool frame is the planned grasp frame at the time the tool was seen: a frame fixed on
the tool that coincides with the TCP when the grasp goes as planned, so ``T_tcp_tool`` is
the identity until a slip is measured (then see
:func:`toolcog.kinematics.tool_extension.corrected_tool_pose`). Its axes are the grasp's:
x along the tool's axis at the grasp, y the fingers' closing direction, z the approach.

:func:`end_push_frame` puts a touching frame (z the outward normal, as the task controllers
want) on the end face of the tool's longer arm from the grasp, x back along the approach
(towards the hand), so that a push, which turns the frame's x up, keeps the hand above the
tool and clear of the table. Metres.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray


def cloud_in_tool_frame(points_world: ArrayLike, T_world_grasp: SE3) -> FloatArray:
    """The tool's cloud (N, 3) in the tool frame (the planned grasp frame)."""
    return T_world_grasp.inverse().apply(np.asarray(points_world, dtype=float).reshape(-1, 3))


def end_push_frame(points_tool: ArrayLike, face_depth: float = 0.01) -> SE3:
    """``T_tool_push``: on the centre of the tool's end face farther from the grasp along
    the tool frame's x axis, z outward along that axis, x along the tool frame's -z (back
    along the approach, towards the hand).

    Args:
        points_tool: the cloud (N, 3) in the tool frame [m].
        face_depth: points this close to the end along x [m] make the end face.
    """
    p = np.asarray(points_tool, dtype=float).reshape(-1, 3)
    if len(p) < 10:
        raise ToolcogError(f"a tool end needs at least 10 points, got {len(p)}")
    lo, hi = float(p[:, 0].min()), float(p[:, 0].max())
    sign = 1.0 if hi >= -lo else -1.0
    end = hi if sign > 0 else lo
    face = p[np.abs(p[:, 0] - end) < face_depth]
    origin = np.array([end, float(np.median(face[:, 1])), float(np.median(face[:, 2]))])
    z = np.array([sign, 0.0, 0.0])
    x = np.array([0.0, 0.0, -1.0])
    return SE3(np.column_stack([x, np.cross(z, x), z]), origin)
