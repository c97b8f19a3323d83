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

from toolcog.errors import ToolcogError
from toolcog.objects.fixtures import Box, outside_boxes
from toolcog.perception.cloud import fuse_views
from toolcog.perception.segmentation import euclidean_clusters, rack_plane, segment_rack_tool

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: DBSCAN radius [m] of the rack tool's cluster: with 2 cm the strip a pan's rim hides of
#: its handle (seen from the upper rack camera) splits the two.
RACK_CLUSTER_EPS = 0.03
#: Fewer points than this make a cluster noise, not an object on the rack.
MIN_OBJECT_POINTS = 150
#: An object whose lowest point lies within this of the shelf stands on it [m].
SHELF_BAND = 0.03
#: Clusters whose tops lie within this of each other hang in one row [m].
ROW_BAND = 0.04
#: Points drawn from the views to fit the board's plane to.
PLANE_SAMPLES = 30_000
#: The cell [m] clustering thins the cloud to.
CLUSTER_VOXEL = 0.005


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


@dataclass(frozen=True)
class SeenObject:
    """One object the rack cameras saw, segmented: points (N, 3) [m] and unit normals
    (N, 3) facing the cameras (or None), world frame; ``viewpoint`` (3,) the cameras'
    mean optical centre [m]; ``label`` the robot's name for it (``rack0``, ... in rack
    order, see :func:`perceive_rack_objects`)."""

    label: str
    points: FloatArray
    normals: FloatArray | None
    viewpoint: FloatArray


def perceive_rack_objects(
    views: Sequence[ColouredView],
    fixtures: Sequence[Box] = (),
    shelf_z: float | None = None,
    cluster_eps: float = RACK_CLUSTER_EPS,
    min_points: int = MIN_OBJECT_POINTS,
    min_offset: float = 0.01,
    seed: int = 0,
) -> list[SeenObject]:
    """Every object in front of the rack board, each its own cluster, in rack order.

    The board plane is fitted (:func:`toolcog.perception.segmentation.rack_plane`) to
    PLANE_SAMPLES points drawn from all views (generator seeded by ``seed``); each view
    keeps the points more than ``min_offset`` [m] in front of it and off the rack's known
    ``fixtures`` (pegs; boxes grown by 3 mm), with normals estimated on its own and facing
    its camera; the fused points are clustered (:func:`voxel_clusters`, ``cluster_eps``
    [m], clusters under ``min_points`` dropped as noise). Order: the hanging objects row by
    row from the top (left to right within a row), then those standing on the shelf at
    ``shelf_z`` [m] (lowest point within SHELF_BAND of it) left to right; "left" is world
    -x. Labels ``rack0``, ``rack1``, ... follow that order.
    """
    if not views:
        raise ToolcogError("no rack view to perceive")
    middle = np.mean([v.viewpoint for v in views], axis=0)
    stacked = np.vstack([v.points for v in views])
    rng = np.random.default_rng(seed)
    sample = stacked[rng.choice(len(stacked), min(len(stacked), PLANE_SAMPLES), replace=False)]
    board = rack_plane(sample, middle)
    front = []
    for v in views:
        keep = (board.signed_distance(v.points) > min_offset) & outside_boxes(v.points, fixtures)
        if np.count_nonzero(keep) >= 3:
            front.append((v.points[keep], v.viewpoint))
    if not front:
        return []
    points, normals = fuse_views(front)
    groups = voxel_clusters(points, cluster_eps, min_points)
    ordered = rack_order([points[g] for g in groups], shelf_z)
    return [
        SeenObject(f"rack{i}", points[groups[k]], normals[groups[k]], middle)
        for i, k in enumerate(ordered)
    ]


def voxel_clusters(
    points: FloatArray, eps: float, min_points: int, voxel: float = CLUSTER_VOXEL
) -> list[IntArray]:
    """Euclidean clusters (index arrays, largest first) of ``points``: DBSCAN (``eps``
    [m]) over one point per occupied ``voxel`` [m] cell, each point joining its cell's
    cluster; clusters of fewer than ``min_points`` points are dropped."""
    cells = np.floor(points / voxel).astype(np.int64)
    _, first, cell_of = np.unique(cells, axis=0, return_index=True, return_inverse=True)
    labels = np.full(len(first), -1)
    for k, group in enumerate(euclidean_clusters(points[first], eps, min_points=1)):
        labels[group] = k
    point_labels = labels[cell_of.reshape(-1)]
    groups = [np.flatnonzero(point_labels == k) for k in range(int(labels.max(initial=-1)) + 1)]
    return sorted((g for g in groups if len(g) >= min_points), key=len, reverse=True)


def rack_order(clouds: Sequence[FloatArray], shelf_z: float | None = None) -> list[int]:
    """Indices of ``clouds`` (world frame, z up [m]) in rack order: hanging ones by rows
    from the top (tops within ROW_BAND of the row's highest), each row by x; then the ones
    standing on the shelf at ``shelf_z`` by x."""
    tops = np.array([c[:, 2].max() for c in clouds])
    lows = np.array([c[:, 2].min() for c in clouds])
    xs = np.array([c[:, 0].mean() for c in clouds])
    standing = np.zeros(len(clouds), dtype=bool) if shelf_z is None else lows < shelf_z + SHELF_BAND
    order: list[int] = []
    hanging = [int(i) for i in np.argsort(-tops) if not standing[i]]
    while hanging:
        row = [i for i in hanging if tops[i] > tops[hanging[0]] - ROW_BAND]
        order += sorted(row, key=lambda i: xs[i])
        hanging = [i for i in hanging if i not in row]
    order += sorted(np.flatnonzero(standing).tolist(), key=lambda i: xs[i])
    return order
