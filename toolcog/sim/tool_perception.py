"""The robot's view of a tool it is about to pick: the world's cameras rendered, the tool
segmented (on the rack: in front of the board, without the points on the rack's known
fixtures; on the table: the cluster of the tool's colour), world frame [m].

Only rendered depth and colour reach the returned cloud; nothing is read from the
simulator's meshes or poses.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.objects.fixtures import Box, outside_boxes
from toolcog.perception.cloud import fuse_views
from toolcog.perception.outline2d import plane_frame
from toolcog.perception.segmentation import segment_rack_tool, segment_table_scene
from toolcog.sim.object_scene import TOOL_COLOUR, render_cloud, render_rack_views
from toolcog.sim.world import World

#: DBSCAN radius of the rack tool's cluster [m] (as ``toolcog detect``).
RACK_CLUSTER_EPS = 0.03


@dataclass(frozen=True)
class SeenTool:
    """A segmented tool: points (N, 3) [m]; the approach (3,) a gripper takes to it (into
    the rack board, or down onto the table); the plane it lies on (None on the rack)."""

    points: FloatArray
    approach: FloatArray
    T_world_plane: SE3 | None


def see_rack_tool(
    world: World, rng: np.random.Generator, fixtures: Sequence[Box] = (), depth_noise: float = 0.001
) -> SeenTool:
    """The tool on the rack, seen by the world's rack cameras."""
    views = render_rack_views(world, rng, depth_noise)
    points, _ = fuse_views([(v.points, v.viewpoint) for v in views])
    colours = np.vstack([v.colours for v in views])
    viewpoint = np.mean([v.viewpoint for v in views], axis=0)
    rack = segment_rack_tool(points, colours, viewpoint=viewpoint, cluster_eps=RACK_CLUSTER_EPS)
    tool = rack.tool.points[outside_boxes(rack.tool.points, fixtures)]
    if len(tool) < 50:
        raise ToolcogError(f"only {len(tool)} tool points left off the rack's fixtures")
    return SeenTool(tool, -rack.rack.normal, None)


def see_table_tool(
    world: World, rng: np.random.Generator, camera: str = "table", depth_noise: float = 0.001
) -> SeenTool:
    """The tool lying on the table (the cluster of the tool's colour), seen by ``camera``."""
    cloud = render_cloud(world, camera, rng, depth_noise)
    scene = segment_table_scene(cloud.points, cloud.colours, object_colour=TOOL_COLOUR[:3])
    if scene.object is None:
        raise ToolcogError("no tool-coloured cluster on the table")
    normal = scene.table.normal
    origin = scene.table.project(scene.object.points.mean(axis=0)[None])[0]
    return SeenTool(scene.object.points, -normal, plane_frame(normal, origin))
