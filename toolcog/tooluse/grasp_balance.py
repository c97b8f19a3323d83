"""Which grasps the fingers can hold against gravity: a tool held far from its centre of
mass turns in the fingers (they hold it by friction alone, nothing welds it in SAPIEN).

The paper's grasp candidates leave this out. Here the tool's mass is estimated from what
was seen: its 2D outline's area times its estimated thickness times an assumed density;
the gravity torque about the grasp, ``m g d`` with ``d`` the distance from the grasp point
to the outline's centroid, must stay within the pads' torsional friction, ``(4/3) mu F a``
per pad pair (two disc contacts of radius ``a`` pressed with the grip force ``F``), with a
safety factor. Plane frame, metres, kilograms, newtons.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from toolcog.kinematics.poses import FloatArray
from toolcog.tooluse.perceived_tool import PerceivedTool

GRAVITY = 9.81  # [m/s^2]


@dataclass(frozen=True)
class BalanceParams:
    """Assumptions of the grasp check.

    Fields:
        density: of the tool [kg/m^3] (wood or plastic; the simulated tools' 500).
        friction: pad-tool friction coefficient.
        pad_radius: radius of each pad's contact patch [m].
        safety: the torsional friction must exceed the gravity torque this many times.
    """

    density: float = 500.0
    friction: float = 1.0
    pad_radius: float = 0.008
    safety: float = 1.0


def outline_centroid(outline: FloatArray) -> tuple[float, FloatArray]:
    """Area [m^2] and centroid (2,) of a simple polygon (N, 2) [m]."""
    x, y = outline[:, 0], outline[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * float(np.sum(cross))
    if abs(area) < 1e-12:
        return 0.0, outline.mean(axis=0)
    centroid = np.array([np.sum((x + xn) * cross), np.sum((y + yn) * cross)]) / (6.0 * area)
    return abs(area), centroid


def max_grasp_offset(tool: PerceivedTool, grip_force: float, params: BalanceParams) -> float:
    """How far from the centroid [m] a grasp may be for the fingers to hold the tool."""
    area, _ = outline_centroid(tool.tool2d.outline)
    mass = params.density * area * tool.thickness
    capacity = (4.0 / 3.0) * params.friction * grip_force * params.pad_radius
    return float(np.inf) if mass <= 0.0 else capacity / (params.safety * mass * GRAVITY)


def holdable_grasps(
    tool: PerceivedTool, grip_force: float, params: BalanceParams | None = None
) -> PerceivedTool:
    """``tool`` with only the grasp candidates within :func:`max_grasp_offset` of its
    outline's centroid."""
    params = params or BalanceParams()
    t2 = tool.tool2d
    _, centroid = outline_centroid(t2.outline)
    keep = np.linalg.norm(t2.grasp_points - centroid, axis=1) <= max_grasp_offset(
        tool, grip_force, params
    )
    if np.all(keep):
        return tool
    kept = replace(
        t2,
        grasp_points=t2.grasp_points[keep],
        grasp_axes=t2.grasp_axes[keep],
        covered=t2.covered[keep],
        rejected_grasps=np.vstack([t2.rejected_grasps, t2.grasp_points[~keep]]),
    )
    return replace(tool, tool2d=kept)
