"""Where a tool is along a push, and whether its 2D outline stays clear (paper eq. 21, C1, C4).

Shared by the planar problem and the full-robot tool-use problem: both place the tool on
the table plane so that push point p meets the object's desired contact (eq. 12: the push
point's outward normal along the push), and both check the tool's outline against the
object, the obstacles and the channel walls in 2D. World frame, metres, radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.kinematics.poses import FloatArray, rot2
from toolcog.planar import geometry2d as g2
from toolcog.planar.routes import Leg
from toolcog.planar.task import PlanarTask
from toolcog.planar.tool2d import Tool2D

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int_]


@dataclass(frozen=True)
class ToolSweep:
    """The tool's 2D poses for M pushes at K object positions along one leg.

    heading: (M,) tool orientation psi [rad], constant along a push; rot: (M, 2, 2) its
    rotation matrices; tool_origin: (M, K, 2) the tool frame's origin [m]; centres: (K, 2)
    the object's centre at each sample [m].
    """

    heading: FloatArray
    rot: FloatArray
    tool_origin: FloatArray
    centres: FloatArray


def sweep_samples(leg: Leg, step: float) -> int:
    """Number K of object positions checked along ``leg``, at most ``step`` [m] apart."""
    return max(2, int(np.ceil(np.linalg.norm(leg.end - leg.start) / step)) + 1)


def tool_sweep(task: PlanarTask, tool: Tool2D, p: IntArray, leg: Leg, step: float) -> ToolSweep:
    """Eq. 21 along ``leg``: the tool placed so push point ``p`` (M,) meets the desired
    contact behind the object at K samples, its outward normal along the push (C1, eq. 12)."""
    n = sweep_samples(leg, step)
    contacts = leg.desired_contacts(task.object.radius, n)  # (K, 2)
    heading = float(np.arctan2(leg.direction[1], leg.direction[0]))
    normal = tool.push_normals[p]
    psi = heading - np.arctan2(normal[:, 1], normal[:, 0])  # (M,)
    rot = rot2(psi)  # (M, 2, 2)
    push_world = np.einsum("mij,mj->mi", rot, tool.push_points[p])
    tool_origin = contacts[None, :, :] - push_world[:, None, :]  # (M, K, 2)
    return ToolSweep(psi, rot, tool_origin, contacts + task.object.radius * leg.direction)


def outline_clear_of_object(
    task: PlanarTask, outlines: FloatArray, sweep: ToolSweep, tolerance: float
) -> BoolArray:
    """(M,) the tool (rotated outlines (M, N, 2)) does not cut into the object beyond
    ``tolerance`` [m] at the contact; the object rides with the tool, so the leg's first
    pose tells for the whole leg."""
    return ~g2.polygons_hit_circles(
        outlines + sweep.tool_origin[:, :1, :],
        sweep.centres[:1],
        np.array([task.object.radius - tolerance]),
    )[:, 0]


def tool_hits_task(task: PlanarTask, vertices: FloatArray) -> BoolArray:
    """(n,) whether tool polygons (n, N, 2) [m] hit an obstacle or a channel wall."""
    hits = np.zeros(vertices.shape[0], dtype=bool)
    if task.obstacles:
        hits |= g2.polygons_hit_circles(vertices, task.obstacle_centres, task.obstacle_radii).any(
            -1
        )
    if len(task.walls):
        hits |= g2.polygons_hit_segments(vertices, task.walls[:, :2], task.walls[:, 2:]).any(-1)
    return hits
