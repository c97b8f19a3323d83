"""Scene segmentation (paper Sec. 4.6): table plane, clusters above it, object / goal /
obstacles by colour, and the tool on the rack in front of the rack's vertical plane.

Inputs are points (N, 3) [m] and colours (N, 3) RGB in [0, 1], in any one frame (the camera's
or the world's); every output is in that same frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import plane_axes, unit_vector
from toolcog.perception.cloud import check_cloud

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class Plane:
    """The plane normal · x + offset = 0; ``normal`` (3,) unit; ``inliers``: indices into the cloud."""

    normal: FloatArray
    offset: float
    inliers: IntArray

    def signed_distance(self, points: FloatArray) -> FloatArray:
        """Signed distances (N,) [m], positive on the normal's side."""
        return np.asarray(points, float) @ self.normal + self.offset

    def project(self, points: FloatArray) -> FloatArray:
        """Orthogonal projections (N, 3) of ``points`` onto the plane."""
        p = np.asarray(points, float)
        return p - self.signed_distance(p)[:, None] * self.normal


@dataclass(frozen=True)
class Cluster:
    """One segmented cluster.

    indices: into the input cloud; points (M, 3) [m]; mean_colour (3,) RGB;
    position (3,): centre of its footprint on the supporting plane (the midpoint of its
    extent along two in-plane axes, so a half-seen cylinder is still centred) [m];
    height: largest distance above that plane [m].
    """

    indices: IntArray
    points: FloatArray
    mean_colour: FloatArray
    position: FloatArray
    height: float


@dataclass(frozen=True)
class TableScene:
    """The tabletop: ``table`` plane (normal up, away from the table), the object and goal
    clusters (None when not seen), and every other cluster above the table as an obstacle.
    """

    table: Plane
    object: Cluster | None
    goal: Cluster | None
    obstacles: tuple[Cluster, ...]


@dataclass(frozen=True)
class RackTool:
    """The tool segmented from the rack: its cluster and the rack's vertical plane
    (normal towards the viewpoint)."""

    tool: Cluster
    rack: Plane


def _check_colours(colours: ArrayLike, n: int) -> FloatArray:
    c = np.asarray(colours, dtype=float)
    if c.shape != (n, 3):
        raise ToolcogError(f"colours: need an ({n}, 3) array to match the points, got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ToolcogError("colours: NaN or infinite values")
    if c.max(initial=0.0) > 1.5:
        c = c / 255.0  # 8-bit colours
    return np.clip(c, 0.0, 1.0)


def fit_plane(
    points: FloatArray,
    distance: float = 0.005,
    iterations: int = 500,
    seed: int = 0,
    allowed: NDArray[np.bool_] | None = None,
) -> Plane:
    """RANSAC plane (open3d) through ``points`` (or only those ``allowed``), inliers within ``distance`` [m]."""
    import open3d as o3d

    p = check_cloud(points, min_points=3)
    idx = np.arange(len(p)) if allowed is None else np.flatnonzero(allowed)
    if len(idx) < 3:
        raise ToolcogError("plane fitting needs at least 3 points")
    o3d.utility.random.seed(seed)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(p[idx]))
    model, inliers = pcd.segment_plane(distance, 3, iterations)
    normal = np.asarray(model[:3], dtype=float)
    scale = float(np.linalg.norm(normal))
    return Plane(normal / scale, float(model[3]) / scale, idx[np.asarray(inliers, dtype=np.int64)])


def _oriented(plane: Plane, towards: FloatArray) -> Plane:
    """The same plane with its normal turned to the side of ``towards`` (3,)."""
    if plane.signed_distance(towards[None])[0] >= 0:
        return plane
    return Plane(-plane.normal, -plane.offset, plane.inliers)


def _cluster(indices: IntArray, points: FloatArray, colours: FloatArray, plane: Plane) -> Cluster:
    p = points[indices]
    u, v = plane_axes(plane.normal)
    pu, pv = p @ u, p @ v
    foot_centre = u * (pu.min() + pu.max()) / 2 + v * (pv.min() + pv.max()) / 2
    centre = plane.project((foot_centre + plane.normal * (p @ plane.normal).mean())[None])[0]
    height = float(plane.signed_distance(p).max())
    return Cluster(indices, p, colours[indices].mean(axis=0), centre, height)


def euclidean_clusters(
    points: FloatArray, eps: float = 0.02, min_points: int = 20
) -> list[IntArray]:
    """DBSCAN (open3d) clusters as index arrays, largest first; noise points dropped."""
    import open3d as o3d

    if len(points) == 0:
        return []
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    labels = np.asarray(pcd.cluster_dbscan(eps, min_points))
    groups = [np.flatnonzero(labels == k) for k in range(int(labels.max(initial=-1)) + 1)]
    return sorted(groups, key=len, reverse=True)


def colour_match(colours: FloatArray, target: FloatArray, tolerance: float) -> NDArray[np.bool_]:
    """Which colours (N, 3) lie within ``tolerance`` (RGB distance in [0, 1] units) of ``target``."""
    return np.linalg.norm(colours - np.asarray(target, float), axis=1) < tolerance


def segment_table_scene(
    points: ArrayLike,
    colours: ArrayLike,
    up_hint: ArrayLike = (0.0, 0.0, 1.0),
    object_colour: ArrayLike = (1.0, 1.0, 0.0),
    goal_colour: ArrayLike = (1.0, 0.0, 0.0),
    colour_tolerance: float = 0.3,
    table_colour_tolerance: float = 0.1,
    plane_distance: float = 0.005,
    min_height: float = 0.008,
    cluster_eps: float = 0.02,
    min_cluster_points: int = 20,
) -> TableScene:
    """Segment a tabletop: RANSAC table plane (the largest plane roughly perpendicular to
    ``up_hint``), DBSCAN clusters of the points above it, the object and goal as the largest
    clusters whose mean colour matches ``object_colour`` / ``goal_colour``, the rest obstacles.

    The flat goal disc and thin things (a spatula's blade) lie within ``plane_distance`` of
    the table, so goal-coloured points and points more than ``table_colour_tolerance`` from
    the table's median colour are kept whatever their height.
    """
    p = check_cloud(points, min_points=3)
    c = _check_colours(colours, len(p))
    up = unit_vector(up_hint, "up hint")
    goal_rgb, object_rgb = np.asarray(goal_colour, float), np.asarray(object_colour, float)
    is_goal = colour_match(c, goal_rgb, colour_tolerance)
    table = fit_plane(p, plane_distance, allowed=~is_goal)
    if abs(table.normal @ up) < np.cos(np.deg2rad(30.0)):
        raise ToolcogError("no table plane: the largest plane is not horizontal")
    if table.normal @ up < 0:
        table = Plane(-table.normal, -table.offset, table.inliers)
    height = table.signed_distance(p)
    # a thin blade lies within the plane's band, but unlike the table in colour
    table_rgb = np.median(c[table.inliers], axis=0)
    unlike_table = np.linalg.norm(c - table_rgb, axis=1) > table_colour_tolerance
    low = (is_goal | unlike_table) & (height > -plane_distance)
    candidate = np.flatnonzero((height > min_height) | low)
    clusters = [
        _cluster(candidate[g], p, c, table)
        for g in euclidean_clusters(p[candidate], cluster_eps, min_cluster_points)
    ]
    goal = _pick(clusters, goal_rgb, colour_tolerance)
    if goal is None:  # beside the object or an obstacle, their cluster is of neither colour
        clusters, goal = _split_by_colour(
            clusters, p, c, table, goal_rgb, colour_tolerance, cluster_eps
        )
    rest = [k for k in clusters if k is not goal]
    obj = _pick(rest, object_rgb, colour_tolerance)
    if obj is None:  # touching an obstacle, their cluster is not of the object's colour
        rest, obj = _split_by_colour(rest, p, c, table, object_rgb, colour_tolerance, cluster_eps)
    obstacles = tuple(k for k in rest if k is not obj)
    return TableScene(table, obj, goal, obstacles)


def _split_by_colour(
    clusters: list[Cluster],
    points: FloatArray,
    colours: FloatArray,
    table: Plane,
    colour: FloatArray,
    tolerance: float,
    eps: float,
    min_points: int = 20,
) -> tuple[list[Cluster], Cluster | None]:
    """The cluster holding the most ``colour`` points split into its largest cluster of
    them (returned as the second item) and the clusters of its other points outside that
    one's footprint (with the untouched ``clusters``, the first item); ``clusters`` and
    None when none holds at least ``min_points`` of them."""
    matching = [
        np.flatnonzero(colour_match(colours[k.indices], colour, tolerance)) for k in clusters
    ]
    if not clusters or max(len(m) for m in matching) < min_points:
        return clusters, None
    i = int(np.argmax([len(m) for m in matching]))
    merged, of_colour = clusters[i], clusters[i].indices[matching[i]]
    parts = euclidean_clusters(points[of_colour], eps, min_points)
    if not parts:
        return clusters, None
    found = _cluster(of_colour[parts[0]], points, colours, table)
    # Its points off its colour (shaded, at its rim) stand within its footprint.
    u, v = plane_axes(table.normal)
    flat = np.column_stack([found.points @ u, found.points @ v])
    radius = 0.5 * float((flat.max(axis=0) - flat.min(axis=0)).max()) + 0.005
    others = np.setdiff1d(merged.indices, of_colour)
    offset = points[others] - found.position
    others = others[np.hypot(offset @ u, offset @ v) > radius]
    split = [
        _cluster(others[g], points, colours, table)
        for g in euclidean_clusters(points[others], eps, min_points)
    ]
    return [*clusters[:i], *split, *clusters[i + 1 :], found], found


def _pick(clusters: list[Cluster], colour: FloatArray, tolerance: float) -> Cluster | None:
    matching = [k for k in clusters if np.linalg.norm(k.mean_colour - colour) < tolerance]
    return max(matching, key=lambda k: len(k.indices)) if matching else None


def rack_plane(
    points: FloatArray,
    viewpoint: ArrayLike,
    up_hint: ArrayLike = (0.0, 0.0, 1.0),
    plane_distance: float = 0.006,
) -> Plane:
    """The rack's vertical plane (its board): the largest RANSAC plane whose normal is within
    30° of horizontal (perpendicular to ``up_hint``), normal towards ``viewpoint``."""
    p = check_cloud(points, min_points=3)
    up = unit_vector(up_hint, "up hint")
    allowed = np.ones(len(p), dtype=bool)
    for attempt in range(4):
        rack = fit_plane(p, plane_distance, allowed=allowed, seed=attempt)
        if abs(rack.normal @ up) < np.sin(np.deg2rad(30.0)):
            return _oriented(rack, np.asarray(viewpoint, float))
        allowed[rack.inliers] = False  # a horizontal plane (floor, shelf): look for the next
    raise ToolcogError("no vertical rack plane found in the cloud")


def segment_rack_tool(
    points: ArrayLike,
    colours: ArrayLike | None = None,
    viewpoint: ArrayLike = (0.0, 0.0, 0.0),
    up_hint: ArrayLike = (0.0, 0.0, 1.0),
    plane_distance: float = 0.006,
    min_offset: float = 0.01,
    cluster_eps: float = 0.02,
    min_cluster_points: int = 50,
) -> RackTool:
    """The tool on the rack: fit the rack's vertical plane (:func:`rack_plane`), keep points
    more than ``min_offset`` [m] in front of it (on the ``viewpoint``'s side), and return
    their largest cluster.
    """
    p = check_cloud(points, min_points=3)
    c = np.zeros_like(p) if colours is None else _check_colours(colours, len(p))
    rack = rack_plane(p, viewpoint, up_hint, plane_distance)
    groups = rack_clusters(p, rack, min_offset, cluster_eps, min_cluster_points)
    if not groups:
        raise ToolcogError("nothing in front of the rack plane: no tool on the rack")
    return RackTool(_cluster(groups[0], p, c, rack), rack)


def rack_clusters(
    points: FloatArray,
    rack: Plane,
    min_offset: float = 0.01,
    cluster_eps: float = 0.02,
    min_cluster_points: int = 50,
    keep: NDArray[np.bool_] | None = None,
) -> list[IntArray]:
    """DBSCAN clusters (indices into ``points``, largest first) of the points more than
    ``min_offset`` [m] in front of the ``rack`` plane (and ``keep``, when given)."""
    front = rack.signed_distance(points) > min_offset
    if keep is not None:
        front &= keep
    index = np.flatnonzero(front)
    return [index[g] for g in euclidean_clusters(points[index], cluster_eps, min_cluster_points)]
