"""Vectorised 2D geometry for the planar experiment: polygons, circles and segments.

Everything broadcasts over leading axes, so one call checks a whole batch of tool poses.
Points are ``(..., 2)`` arrays in metres, all in the same (usually world) frame.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from toolcog.errors import GeometryError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def signed_area(outline: ArrayLike) -> float:
    """Shoelace area of a closed polygon (N, 2) [m^2]; positive when counter-clockwise."""
    p = np.asarray(outline, dtype=float)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def validate_outline(outline: ArrayLike, source: str) -> FloatArray:
    """Check a tool outline is a simple, counter-clockwise polygon; returns it as (N, 2).

    Raises GeometryError naming ``source`` and the problem otherwise.
    """
    p = np.asarray(outline, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise GeometryError(
            f"{source}: outline must be a list of [x, y] points, got shape {p.shape}"
        )
    if not np.all(np.isfinite(p)):
        raise GeometryError(f"{source}: outline has NaN or infinite coordinates")
    if np.allclose(p[0], p[-1]) and len(p) > 1:
        p = p[:-1]
    if len(p) < 3:
        raise GeometryError(f"{source}: outline needs at least 3 distinct vertices, got {len(p)}")
    edge_lengths = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    if np.any(edge_lengths < 1e-9):
        raise GeometryError(f"{source}: outline has repeated consecutive vertices")
    if np.linalg.matrix_rank(p - p.mean(axis=0), tol=1e-9) < 2:
        raise GeometryError(f"{source}: outline has no area (its vertices are collinear)")
    if not shapely.LinearRing(p).is_simple:
        raise GeometryError(f"{source}: outline is self-intersecting")
    area = signed_area(p)
    if abs(area) < 1e-8:
        raise GeometryError(f"{source}: outline has no area")
    if area < 0:
        raise GeometryError(f"{source}: outline is clockwise; list its vertices counter-clockwise")
    return p


def edges_of(vertices: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Edge start and end points (..., N, 2) of closed polygons given as (..., N, 2)."""
    return vertices, np.roll(vertices, -1, axis=-2)


def point_segment_distance(points: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance [m] from points to segments [a, b]; all broadcast to a common shape (..., 2)."""
    # Component-wise: the last axis is always 2, and this is the planar search's hot loop.
    abx, aby = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    apx, apy = points[..., 0] - a[..., 0], points[..., 1] - a[..., 1]
    denom = np.maximum(abx * abx + aby * aby, 1e-18)
    t = np.clip((apx * abx + apy * aby) / denom, 0.0, 1.0)
    dx, dy = apx - t * abx, apy - t * aby
    return np.sqrt(dx * dx + dy * dy)


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def segments_intersect(p1: FloatArray, p2: FloatArray, q1: FloatArray, q2: FloatArray) -> BoolArray:
    """Whether segments [p1, p2] and [q1, q2] cross or touch (collinear overlaps included)."""
    d1 = _cross(q2 - q1, p1 - q1)
    d2 = _cross(q2 - q1, p2 - q1)
    d3 = _cross(p2 - p1, q1 - p1)
    d4 = _cross(p2 - p1, q2 - p1)
    collinear = (d1 == 0) & (d2 == 0) & (d3 == 0) & (d4 == 0)
    # Collinear: the two segments' projections on their common line must overlap.
    axis = p2 - p1
    tq1 = np.sum((q1 - p1) * axis, axis=-1)
    tq2 = np.sum((q2 - p1) * axis, axis=-1)
    length2 = np.sum(axis * axis, axis=-1)
    overlap = (np.maximum(tq1, tq2) >= 0) & (np.minimum(tq1, tq2) <= length2)
    return np.where(collinear, overlap, (d1 * d2 <= 0) & (d3 * d4 <= 0))


def segment_segment_distance(
    p1: FloatArray, p2: FloatArray, q1: FloatArray, q2: FloatArray
) -> FloatArray:
    """Minimum distance [m] between segments [p1, p2] and [q1, q2] (0 when they cross)."""
    d = np.minimum(
        np.minimum(point_segment_distance(p1, q1, q2), point_segment_distance(p2, q1, q2)),
        np.minimum(point_segment_distance(q1, p1, p2), point_segment_distance(q2, p1, p2)),
    )
    return np.where(segments_intersect(p1, p2, q1, q2), 0.0, d)


def points_in_polygons(points: FloatArray, vertices: FloatArray) -> BoolArray:
    """Crossing-number test of points (..., M, 2) against polygons (..., N, 2) -> (..., M)."""
    a, b = edges_of(vertices)
    a = a[..., None, :, :]  # (..., 1, N, 2)
    b = b[..., None, :, :]
    p = points[..., :, None, :]  # (..., M, 1, 2)
    straddles = (a[..., 1] > p[..., 1]) != (b[..., 1] > p[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[..., 0] + (p[..., 1] - a[..., 1]) * (b[..., 0] - a[..., 0]) / (
            b[..., 1] - a[..., 1]
        )
    crossings = straddles & (p[..., 0] < x_cross)
    return np.count_nonzero(crossings, axis=-1) % 2 == 1


def polygons_hit_circles(vertices: FloatArray, centres: FloatArray, radii: FloatArray) -> BoolArray:
    """Whether polygons (..., N, 2) overlap circles (C, 2) of radii (C,) -> (..., C)."""
    a, b = edges_of(vertices)
    c = centres[:, None, :]  # (C, 1, 2)
    dist = point_segment_distance(c, a[..., None, :, :], b[..., None, :, :])  # (..., C, N)
    near_edge = np.min(dist, axis=-1) < radii
    inside = points_in_polygons(
        np.broadcast_to(centres, (*vertices.shape[:-2], *centres.shape)), vertices
    )
    return near_edge | inside


def polygons_hit_segments(vertices: FloatArray, seg_a: FloatArray, seg_b: FloatArray) -> BoolArray:
    """Whether polygons (..., N, 2) touch or contain segments (W, 2)-(W, 2) -> (..., W)."""
    a, b = edges_of(vertices)
    crosses = segments_intersect(
        a[..., None, :, :], b[..., None, :, :], seg_a[:, None, :], seg_b[:, None, :]
    )  # (..., W, N)
    lead = vertices.shape[:-2]
    inside = points_in_polygons(np.broadcast_to(seg_a, (*lead, *seg_a.shape)), vertices)
    return np.any(crosses, axis=-1) | inside


def capsules_hit_circles(
    seg_a: FloatArray, seg_b: FloatArray, radius: float, centres: FloatArray, radii: FloatArray
) -> BoolArray:
    """Whether capsules (segments (..., 2) with ``radius``) overlap circles (C, 2) -> (..., C)."""
    dist = point_segment_distance(centres, seg_a[..., None, :], seg_b[..., None, :])
    return dist < radii + radius


def capsules_hit_segments(
    seg_a: FloatArray, seg_b: FloatArray, radius: float, wall_a: FloatArray, wall_b: FloatArray
) -> BoolArray:
    """Whether capsules (..., 2) of ``radius`` come within it of wall segments (W, 2) -> (..., W)."""
    dist = segment_segment_distance(seg_a[..., None, :], seg_b[..., None, :], wall_a, wall_b)
    return dist < radius


def capsules_hit_polygons(
    seg_a: FloatArray, seg_b: FloatArray, radius: float, vertices: FloatArray
) -> BoolArray:
    """Whether capsules (..., 2) overlap polygons (..., N, 2) of the same leading shape -> (...)."""
    a, b = edges_of(vertices)
    dist = segment_segment_distance(seg_a[..., None, :], seg_b[..., None, :], a, b)
    inside = points_in_polygons(seg_a[..., None, :], vertices)[..., 0]
    return (np.min(dist, axis=-1) < radius) | inside
