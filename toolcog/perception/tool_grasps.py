"""Grasp candidates on a perceived tool cloud, without functionality templates.

The same medial-axis grasps as :func:`toolcog.perception.detect.detect` (the tool's outline
in a plane, its 2D tool's grasps every ``spacing``, lifted back to 3D), for a robot that
only needs to pick the tool up. Cloud frame [m].
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.perception.cloud import check_cloud
from toolcog.perception.detect import GraspCandidate, grasps_from_tool2d
from toolcog.perception.outline2d import tool_outline


def grasp_candidates(
    points: ArrayLike,
    T_cloud_plane: SE3 | None = None,
    spacing: float = 0.03,
    resolution: float = 0.002,
) -> tuple[tuple[GraspCandidate, ...], SE3]:
    """Medial-axis grasp candidates of a segmented tool cloud (N, 3) and the plane frame of
    its outline: ``T_cloud_plane`` (e.g. the table's, for a tool lying on it) or the tool's
    own dominant plane."""
    from toolcog.planar.tool2d import Tool2D

    p = check_cloud(points, "tool cloud", min_points=3)
    outline, frame = tool_outline(p, T_cloud_plane, resolution=resolution)
    try:
        tool = Tool2D.from_outline(outline, "tool", grasp_spacing=spacing)
    except ToolcogError as exc:
        raise ToolcogError(f"the tool's outline gives no 2D tool ({exc})") from exc
    grasps = grasps_from_tool2d(
        p, frame, tool.grasp_points, tool.grasp_axes, supported=T_cloud_plane is not None
    )
    return grasps, frame


def local_axis(
    points: ArrayLike,
    candidate: GraspCandidate,
    approach: ArrayLike,
    radius: float = 0.08,
    max_turn: float = np.deg2rad(15.0),
) -> FloatArray:
    """The tool's axis at ``candidate`` (3,), re-estimated from the cloud (the medial axis's
    tangent is noisy on a traced outline): of the directions across the approach within
    ``max_turn`` [rad] of the candidate's axis, the one along which the points within
    ``radius`` [m] make the narrowest band (5-95 % spread across it), as a bar's own axis
    does. A spread of percentiles, unlike a principal axis, is not tilted by a face seen
    more densely at one end or a few points missing at the edge."""
    p = check_cloud(points, "tool cloud", min_points=1)
    z = np.asarray(approach, dtype=float) / np.linalg.norm(approach)
    axis0 = candidate.axis - (candidate.axis @ z) * z
    if np.linalg.norm(axis0) < 1e-6:
        return candidate.axis
    axis0 /= np.linalg.norm(axis0)
    side0 = np.cross(z, axis0)
    near = p[np.linalg.norm(p - candidate.position, axis=1) < radius] - candidate.position
    if len(near) < 20:
        return candidate.axis
    angles = np.linspace(-max_turn, max_turn, 121)
    sides = np.cos(angles)[:, None] * side0 - np.sin(angles)[:, None] * axis0  # (A, 3)
    across = near @ sides.T  # (n, A)
    spread = np.percentile(across, 95, axis=0) - np.percentile(across, 5, axis=0)
    best = angles[int(np.argmin(spread))]
    return np.cos(best) * axis0 + np.sin(best) * side0
