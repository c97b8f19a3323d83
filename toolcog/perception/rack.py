"""The rack's tool from several coloured camera views: fuse, estimate normals, segment.

The views are clouds in one frame (the world's, metres) with each camera's optical centre;
whoever rendered or captured them (``toolcog.sim.object_scene.render_rack_views``, a real
head camera) hands them over as plain data. Every output is in that same frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from toolcog.perception.cloud import fuse_views
from toolcog.perception.segmentation import segment_rack_tool

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: DBSCAN radius [m] of the rack tool's cluster: with 2 cm the strip a pan's rim hides of
#: its handle (seen from the upper rack camera) splits the two.
RACK_CLUSTER_EPS = 0.03


class ColouredView(Protocol):
    """One camera's view: points (N, 3) [m], colours (N, 3) RGB in [0, 1], and the camera's
    optical centre ``viewpoint`` (3,) [m], all in one frame."""

    @property
    def points(self) -> FloatArray: ...

    @property
    def colours(self) -> FloatArray: ...

    @property
    def viewpoint(self) -> FloatArray: ...


@dataclass(frozen=True)
class RackScene:
    """The fused views and the tool found in them.

    Fields:
        points: (N, 3) every view's points, stacked [m].
        normals: (N, 3) unit normals, each view's estimated on its own, facing its camera.
        view_of: (N,) the index of the view each point came from.
        tool: indices (M,) into ``points`` of the tool's cluster.
    """

    points: FloatArray
    normals: FloatArray
    view_of: IntArray
    tool: IntArray

    @property
    def tool_points(self) -> FloatArray:
        """The tool's points (M, 3) [m]."""
        return self.points[self.tool]

    @property
    def tool_normals(self) -> FloatArray:
        """The tool's unit normals (M, 3)."""
        return self.normals[self.tool]


def perceive_rack_tool(
    views: Sequence[ColouredView], cluster_eps: float = RACK_CLUSTER_EPS
) -> RackScene:
    """Fuse ``views`` (normals facing each view's camera) and segment the tool in front of
    the rack board (:func:`toolcog.perception.segmentation.segment_rack_tool`, seen from
    the cameras' mean position, clusters of ``cluster_eps`` [m])."""
    points, normals = fuse_views([(v.points, v.viewpoint) for v in views])
    view_of = np.repeat(np.arange(len(views)), [len(v.points) for v in views])
    colours = np.vstack([v.colours for v in views])
    middle = np.mean([v.viewpoint for v in views], axis=0)
    rack = segment_rack_tool(points, colours, viewpoint=middle, cluster_eps=cluster_eps)
    return RackScene(points, normals, view_of, rack.tool.indices)
