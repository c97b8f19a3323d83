"""Collision geometry of a tool from its perceived point cloud: convex pieces of voxel cells.

The cloud (in the tool frame) is binned into cubic cells of side ``cell``; the points of
each cell holding at least ``min_points`` give one convex piece, the convex hull of those
points grown by ``margin`` (each point moved to the eight corners of a cube of half-side
``margin``, so the piece covers the points with at least that clearance). A long tool
becomes a chain of small hulls that follows its bends (an L's corner, a hook) where one
hull of the whole cloud would fill them in. Nothing comes from a simulator's mesh: what
the camera did not see (a tool's back face) is only covered as far as the hull over the
seen faces and the margin reach. Metres.
"""

from __future__ import annotations

import itertools

import coal
import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import ConvexHull, QhullError

from toolcog.errors import GeometryError
from toolcog.kinematics.poses import FloatArray

_CORNERS = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))  # (8, 3)


def convex_hull(points: ArrayLike) -> coal.ConvexBase:
    """Coal convex hull of points (k, 3), k >= 4 and not all in a plane [m]."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    vertices = coal.StdVec_Vec3s()
    for v in p:
        vertices.append(v)
    return coal.Convex.convexHull(vertices, False, "Qt")


def voxel_cells(points: ArrayLike, cell: float, min_points: int = 10) -> list[FloatArray]:
    """The points (N, 3) grouped by cubic cell of side ``cell`` [m], cells holding fewer
    than ``min_points`` left out; in order of their cell index."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if not cell > 0:
        raise GeometryError(f"voxel cell must be positive, got {cell}")
    keys = np.floor((p - p.min(axis=0)) / cell).astype(np.int64)
    _, group, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    group = group.reshape(-1)
    return [p[group == g] for g in np.flatnonzero(counts >= min_points)]


def _spanning(points: FloatArray) -> FloatArray:
    """The points (k, 3) of a cell that span its convex hull (all of them where qhull
    cannot tell): growing only these gives the same hull, and a cloud of 20k points grows
    in a tenth of the time."""
    if len(points) <= 8:
        return points
    try:
        return points[ConvexHull(points, qhull_options="QJ").vertices]
    except QhullError:
        return points


def convex_pieces(
    points: ArrayLike, cell: float = 0.04, margin: float = 0.005, min_points: int = 10
) -> tuple[coal.ConvexBase, ...]:
    """Convex pieces (Coal) covering a tool cloud (N, 3), one per occupied voxel cell.

    Args:
        points: the perceived tool points in the tool frame [m].
        cell: voxel side [m].
        margin: growth of each piece beyond its points [m] (> 0: also makes a flat patch
            of points a solid).
        min_points: cells with fewer points are noise and left out.
    """
    return tuple(convex_hull(v) for v in grown_cells(points, cell, margin, min_points))


def grown_cells(
    points: ArrayLike, cell: float = 0.04, margin: float = 0.005, min_points: int = 10
) -> list[FloatArray]:
    """The vertices (k_i, 3) of :func:`convex_pieces`' pieces before their hulls are taken:
    each occupied cell's points moved to the corners of a cube of half-side ``margin``."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(p) < min_points or not np.all(np.isfinite(p)):
        raise GeometryError(f"a tool's geometry needs >= {min_points} finite points, got {len(p)}")
    if not margin > 0:
        raise GeometryError(f"piece margin must be positive, got {margin}")
    cells = [
        (_spanning(c)[:, None, :] + margin * _CORNERS[None]).reshape(-1, 3)
        for c in voxel_cells(p, cell, min_points)
    ]
    if not cells:
        raise GeometryError(f"no voxel cell of {cell} m holds {min_points} points")
    return cells
