"""Medial axis of a 2D outline and samples along it at a fixed arc-length spacing.

The outline is rasterised, skeletonised (scikit-image) and short spurs that run into
corners are pruned; the remaining skeleton is walked from a root tip, and a sample is
placed wherever the geodesic distance from the root crosses a multiple of the spacing,
so every branch of a T- or L-shaped tool gets evenly spaced samples.
Coordinates are metres in the outline's (tool) frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from skimage.draw import polygon2mask
from skimage.morphology import skeletonize

from toolcog.kinematics.poses import unit_vectors

FloatArray = NDArray[np.float64]

_NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


@dataclass(frozen=True)
class MedialAxisSamples:
    """Samples on the medial axis, in the tool frame.

    points: (S, 2) [m]; tangents: (S, 2) unit axis directions; radii: (S,) distance to the
    outline [m]; tip_distance: (S,) geodesic distance along the axis to the nearest tool end,
    including the stretch from the axis tip to the outline [m].
    """

    points: FloatArray
    tangents: FloatArray
    radii: FloatArray
    tip_distance: FloatArray


@dataclass(frozen=True)
class _Raster:
    mask: NDArray[np.bool_]
    origin: FloatArray  # world coordinates of pixel (0, 0) centre [m]
    resolution: float  # [m / pixel]

    def to_metric(self, rc: NDArray[np.int_]) -> FloatArray:
        return self.origin + rc[:, ::-1].astype(float) * self.resolution


def _rasterise(outline: FloatArray, resolution: float) -> _Raster:
    # The raster is anchored to the outline's bounding box, a quarter pixel off the grid, so a
    # translated outline gives the same pixels and edges on round coordinates never fall on
    # pixel centres (where float noise would decide inclusion).
    pad = 3.25 * resolution
    lo = outline.min(axis=0) - pad
    hi = outline.max(axis=0) + pad
    shape = tuple(int(v) for v in np.ceil((hi - lo) / resolution)[::-1] + 1)  # (rows=y, cols=x)
    rc = np.round((outline - lo)[:, ::-1] / resolution, 6)
    return _Raster(polygon2mask(shape, rc), lo, resolution)


def _pixel_graph(skeleton: NDArray[np.bool_]) -> tuple[NDArray[np.int_], coo_matrix]:
    """Skeleton pixel coordinates (K, 2) and their 8-connected graph weighted in pixels."""
    rc = np.argwhere(skeleton)
    index = -np.ones(skeleton.shape, dtype=int)
    index[rc[:, 0], rc[:, 1]] = np.arange(len(rc))
    rows, cols, weights = [], [], []
    for dr, dc in _NEIGHBOURS:
        r, c = rc[:, 0] + dr, rc[:, 1] + dc
        ok = (r >= 0) & (r < skeleton.shape[0]) & (c >= 0) & (c < skeleton.shape[1])
        j = np.full(len(rc), -1)
        j[ok] = index[r[ok], c[ok]]
        has = j >= 0
        rows.append(np.nonzero(has)[0])
        cols.append(j[has])
        weights.append(np.full(int(has.sum()), float(np.hypot(dr, dc))))
    graph = coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
        shape=(len(rc), len(rc)),
    )
    return rc, graph


def _degrees(skeleton: NDArray[np.bool_]) -> NDArray[np.int_]:
    kernel = np.ones((3, 3), dtype=int)
    kernel[1, 1] = 0
    return ndimage.convolve(skeleton.astype(int), kernel, mode="constant") * skeleton


def _prune_spurs(skeleton: NDArray[np.bool_], radius_px: FloatArray) -> NDArray[np.bool_]:
    """Remove branches from a tip to a junction that are shorter than the local radius.

    Such spurs are the medial axis running into convex corners; they are not where a
    gripper would hold the tool.
    """
    skel = skeleton.copy()
    for _ in range(3):
        degree = _degrees(skel)
        tips = np.argwhere((degree == 1) & skel)
        removed = False
        for tip in tips:
            path = [tuple(tip)]
            visited = {tuple(tip)}
            current = tuple(tip)
            while True:
                nxt = [
                    (current[0] + dr, current[1] + dc)
                    for dr, dc in _NEIGHBOURS
                    if 0 <= current[0] + dr < skel.shape[0]
                    and 0 <= current[1] + dc < skel.shape[1]
                    and skel[current[0] + dr, current[1] + dc]
                    and (current[0] + dr, current[1] + dc) not in visited
                ]
                if len(nxt) != 1:
                    break
                current = nxt[0]
                if degree[current] >= 3:
                    break
                path.append(current)
                visited.add(current)
            at_junction = degree[current] >= 3
            if at_junction and len(path) < 2.0 * radius_px[current]:
                for r, c in path:
                    skel[r, c] = False
                removed = True
        if not removed:
            break
    return skeletonize(skel)


def medial_axis_samples(
    outline: FloatArray, spacing: float, resolution: float = 0.001
) -> MedialAxisSamples:
    """Samples every ``spacing`` [m] along the medial axis of a simple polygon (N, 2) [m]."""
    raster = _rasterise(outline, resolution)
    radius_px = ndimage.distance_transform_edt(raster.mask)
    skeleton = _prune_spurs(skeletonize(raster.mask), radius_px)
    rc, graph = _pixel_graph(skeleton)
    if len(rc) == 0:
        empty = np.zeros((0, 2))
        return MedialAxisSamples(empty, empty, np.zeros(0), np.zeros(0))
    degree = _degrees(skeleton)[rc[:, 0], rc[:, 1]]
    tips = np.nonzero(degree <= 1)[0]
    if len(tips) == 0:  # a closed loop (ring-shaped tool): start anywhere
        tips = np.array([0])
    # Root: the tip with the lowest (x, y), so sample placement does not depend on pixel order.
    tip_xy = raster.to_metric(rc[tips])
    root = int(tips[np.lexsort((tip_xy[:, 1], tip_xy[:, 0]))[0]])
    dist_root = dijkstra(graph, directed=False, indices=root)
    dist_tips = dijkstra(graph, directed=False, indices=tips)  # (T, K)
    tip_reach = dist_tips + radius_px[rc[tips, 0], rc[tips, 1]][:, None]
    tip_distance_px = np.min(tip_reach, axis=0)

    step = spacing / resolution
    level = np.floor(dist_root / step + 1e-9)
    chosen = []
    coo = graph.tocoo()
    lower_neighbour_level = np.full(len(rc), np.inf)
    np.minimum.at(lower_neighbour_level, coo.row, level[coo.col])
    for k in range(len(rc)):
        crossed = lower_neighbour_level[k] < level[k] or k == root
        if crossed:
            chosen.append(k)
    chosen_idx = np.array(chosen, dtype=int)
    # Keep one pixel per level crossing and branch: drop chosen pixels adjacent to another chosen
    # pixel of the same level with a smaller root distance.
    keep = []
    chosen_set = {int(c): True for c in chosen_idx}
    adjacency = graph.tocsr()
    for k in chosen_idx:
        neighbours = adjacency.indices[adjacency.indptr[k] : adjacency.indptr[k + 1]]
        if any(
            int(n) in chosen_set and level[n] == level[k] and dist_root[n] < dist_root[k]
            for n in neighbours
        ):
            continue
        keep.append(int(k))
    kept = np.array(sorted(keep, key=lambda k: (dist_root[k], k)), dtype=int)

    points = raster.to_metric(rc[kept])
    all_xy = raster.to_metric(rc)
    tangents = np.array([_local_tangent(all_xy, p, 0.015) for p in points]).reshape(-1, 2)
    return MedialAxisSamples(
        points=points,
        tangents=tangents,
        radii=radius_px[rc[kept, 0], rc[kept, 1]] * resolution,
        tip_distance=tip_distance_px[kept] * resolution,
    )


def _local_tangent(skeleton_xy: FloatArray, point: FloatArray, window: float) -> FloatArray:
    """Principal direction of skeleton pixels within ``window`` [m] of ``point``."""
    near = skeleton_xy[np.linalg.norm(skeleton_xy - point, axis=1) <= window]
    if len(near) < 2:
        return np.array([1.0, 0.0])
    centred = near - near.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    t = vt[0]
    # A fixed sign convention keeps the two grasp orientations in a stable order.
    if t[0] < -1e-9 or (abs(t[0]) <= 1e-9 and t[1] < 0):
        t = -t
    return unit_vectors(t, "skeleton tangent")
