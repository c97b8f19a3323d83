"""The 2D primitives of toolcog.planar.geometry2d against shapely, and overlaps against Coal.

Random cases are seeded; cases within a small margin of touching are skipped, since there
the two libraries may legitimately disagree by rounding.
"""

from __future__ import annotations

import coal
import numpy as np
import pytest
import shapely
from numpy.typing import NDArray

from toolcog.errors import GeometryError
from toolcog.planar import geometry2d as g2

FloatArray = NDArray[np.float64]

#: Skip a random case whose answer would flip within this distance [m] (shapely checks).
EPS = 1e-9
#: Skip a Coal case within this distance [m] of touching (GJK has its own tolerance).
COAL_EPS = 1e-4


def star_polygon(
    rng: np.random.Generator, n: int, centre: FloatArray, r_lo: float, r_hi: float
) -> FloatArray:
    """A random simple, counter-clockwise, generally non-convex polygon (n, 2) [m]."""
    gaps = rng.uniform(0.3, 1.0, n)
    angles = np.cumsum(gaps) / gaps.sum() * 2 * np.pi
    radii = rng.uniform(r_lo, r_hi, n)
    return centre + radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def convex_polygon(rng: np.random.Generator, centre: FloatArray, size: float) -> FloatArray:
    """The convex hull of random points, counter-clockwise (k, 2) [m]."""
    pts = centre + rng.uniform(-size, size, (10, 2))
    hull = shapely.MultiPoint(pts).convex_hull
    ring = np.asarray(shapely.geometry.polygon.orient(hull, 1.0).exterior.coords)[:-1]
    return ring


def test_point_segment_distance_matches_shapely(rng: np.random.Generator) -> None:
    points = rng.uniform(-1, 1, (300, 2))
    a = rng.uniform(-1, 1, (300, 2))
    b = rng.uniform(-1, 1, (300, 2))
    b[:20] = a[:20]  # degenerate segments: the distance to a point
    got = g2.point_segment_distance(points, a, b)
    expected = [
        shapely.Point(p).distance(
            shapely.LineString([s, t]) if not np.allclose(s, t) else shapely.Point(s)
        )
        for p, s, t in zip(points, a, b, strict=True)
    ]
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_point_segment_distance_broadcasts() -> None:
    points = np.array([[0.0, 1.0], [2.0, 0.0], [-3.0, 4.0]])[:, None, :]  # (3, 1, 2)
    a = np.array([[0.0, 0.0], [0.0, 0.0]])  # (2, 2)
    b = np.array([[1.0, 0.0], [0.0, 1.0]])
    got = g2.point_segment_distance(points, a, b)
    assert got.shape == (3, 2)
    np.testing.assert_allclose(got, [[1.0, 0.0], [1.0, 2.0], [5.0, np.hypot(3.0, 3.0)]])


def test_segments_intersect_matches_shapely_on_random_segments(rng: np.random.Generator) -> None:
    p1, p2, q1, q2 = (rng.uniform(0, 1, (1000, 2)) for _ in range(4))
    got = g2.segments_intersect(p1, p2, q1, q2)
    lines_p = shapely.linestrings(np.stack([p1, p2], axis=1))
    lines_q = shapely.linestrings(np.stack([q1, q2], axis=1))
    expected = shapely.intersects(lines_p, lines_q)
    gap = shapely.distance(lines_p, lines_q)
    clear = (gap > EPS) | expected  # random floats never touch exactly
    assert 100 < expected.sum() < 900  # both outcomes are exercised
    np.testing.assert_array_equal(got[clear], expected[clear])


@pytest.mark.parametrize(
    ("p", "q", "expected"),
    [
        ([[0, 0], [1, 0]], [[0.5, 0], [0.5, 1]], True),  # T: an end on the other's interior
        ([[0, 0], [1, 0]], [[1, 0], [2, 1]], True),  # shared end point
        ([[0, 0], [1, 1]], [[0, 1], [1, 0]], True),  # proper crossing
        ([[0, 0], [1, 0]], [[0, 0.5], [1, 0.5]], False),  # parallel
        ([[0, 0], [1, 0]], [[1.5, 0], [1.5, 1]], False),  # the line meets, the segment not
        ([[0, 0], [1, 0]], [[2, 0], [3, 0]], False),  # collinear, apart
    ],
)
def test_segments_intersect_special_cases(
    p: list[list[float]], q: list[list[float]], expected: bool
) -> None:
    pa, qa = np.array(p, dtype=float), np.array(q, dtype=float)
    assert bool(shapely.LineString(pa).intersects(shapely.LineString(qa))) is expected
    assert bool(g2.segments_intersect(pa[0], pa[1], qa[0], qa[1])) is expected
    assert bool(g2.segments_intersect(qa[0], qa[1], pa[0], pa[1])) is expected


@pytest.mark.parametrize(
    ("p", "q"),
    [
        ([[0, 0], [2, 0]], [[1, 0], [3, 0]]),  # collinear, overlapping
        ([[0, 0], [1, 0]], [[1, 0], [2, 0]]),  # collinear, sharing an end point
    ],
)
def test_segments_intersect_collinear_touching(p: list[list[float]], q: list[list[float]]) -> None:
    pa, qa = np.array(p, dtype=float), np.array(q, dtype=float)
    assert shapely.LineString(pa).intersects(shapely.LineString(qa))
    assert bool(g2.segments_intersect(pa[0], pa[1], qa[0], qa[1]))


def test_polygons_hit_segments_wall_along_an_edge() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    wall_a, wall_b = np.array([[0.2, 1.0]]), np.array([[0.8, 1.0]])
    assert shapely.Polygon(square).intersects(shapely.LineString([wall_a[0], wall_b[0]]))
    assert bool(g2.polygons_hit_segments(square, wall_a, wall_b)[0])


def test_segment_segment_distance_matches_shapely(rng: np.random.Generator) -> None:
    p1, p2, q1, q2 = (rng.uniform(0, 1, (1000, 2)) for _ in range(4))
    got = g2.segment_segment_distance(p1, p2, q1, q2)
    expected = shapely.distance(
        shapely.linestrings(np.stack([p1, p2], axis=1)),
        shapely.linestrings(np.stack([q1, q2], axis=1)),
    )
    assert np.any(expected == 0.0) and np.any(expected > 0.05)
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_segment_segment_distance_of_collinear_overlap_is_zero() -> None:
    got = g2.segment_segment_distance(
        np.array([0.0, 0.0]), np.array([2.0, 0.0]), np.array([1.0, 0.0]), np.array([3.0, 0.0])
    )
    assert float(got) == 0.0


def test_points_in_polygons_matches_shapely(rng: np.random.Generator) -> None:
    n_poly, n_vert, n_pts = 24, 9, 60
    centres = rng.uniform(-1, 1, (n_poly, 2))
    vertices = np.stack([star_polygon(rng, n_vert, c, 0.1, 0.5) for c in centres])  # (B, N, 2)
    points = centres[:, None, :] + rng.uniform(-0.45, 0.45, (n_poly, n_pts, 2))  # (B, M, 2)
    got = g2.points_in_polygons(points, vertices)
    assert got.shape == (n_poly, n_pts)
    polys = shapely.polygons(vertices)
    pts = shapely.points(points)
    expected = shapely.contains(polys[:, None], pts)
    clear = shapely.distance(shapely.boundary(polys)[:, None], pts) > EPS
    assert 0.2 < expected.mean() < 0.8
    np.testing.assert_array_equal(got[clear], expected[clear])
    # One polygon against a flat list of points broadcasts the same way.
    np.testing.assert_array_equal(g2.points_in_polygons(points[0], vertices[0]), got[0])


def test_polygons_hit_circles_matches_shapely(rng: np.random.Generator) -> None:
    n_poly, n_vert, n_circ = 20, 8, 30
    centres = rng.uniform(-1, 1, (n_poly, 2))
    vertices = np.stack([star_polygon(rng, n_vert, c, 0.1, 0.5) for c in centres])  # (B, N, 2)
    circle_c = rng.uniform(-1.5, 1.5, (n_circ, 2))
    circle_r = rng.uniform(0.01, 0.3, n_circ)
    got = g2.polygons_hit_circles(vertices, circle_c, circle_r)
    assert got.shape == (n_poly, n_circ)
    dist = shapely.distance(shapely.polygons(vertices)[:, None], shapely.points(circle_c)[None, :])
    expected = dist < circle_r
    clear = np.abs(dist - circle_r) > EPS
    assert 0.05 < expected.mean() < 0.95
    np.testing.assert_array_equal(got[clear], expected[clear])
    # The batch shape of the planar search, (M, K, N, 2), gives the same answers.
    shaped = g2.polygons_hit_circles(vertices.reshape(4, 5, n_vert, 2), circle_c, circle_r)
    np.testing.assert_array_equal(shaped.reshape(n_poly, n_circ), got)


def test_polygon_containing_a_circle_hits_it() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    hit = g2.polygons_hit_circles(square, np.array([[0.5, 0.5], [2.0, 0.5]]), np.array([0.1, 0.5]))
    np.testing.assert_array_equal(hit, [True, False])


def test_polygons_hit_segments_matches_shapely(rng: np.random.Generator) -> None:
    n_poly, n_vert, n_seg = 20, 8, 40
    centres = rng.uniform(-1, 1, (n_poly, 2))
    vertices = np.stack([star_polygon(rng, n_vert, c, 0.1, 0.5) for c in centres])
    seg_a = rng.uniform(-1.5, 1.5, (n_seg, 2))
    seg_b = seg_a + rng.uniform(-0.4, 0.4, (n_seg, 2))
    # A few short segments at the polygon centres: entirely inside some polygon.
    seg_a[:5] = centres[:5] + 0.01
    seg_b[:5] = centres[:5] - 0.01
    got = g2.polygons_hit_segments(vertices, seg_a, seg_b)
    assert got.shape == (n_poly, n_seg)
    polys = shapely.polygons(vertices)[:, None]
    lines = shapely.linestrings(np.stack([seg_a, seg_b], axis=1))[None, :]
    expected = shapely.intersects(polys, lines)
    dist = shapely.distance(shapely.boundary(polys), lines)
    clear = (dist > EPS) | shapely.crosses(shapely.boundary(polys), lines)
    assert all(expected[i, i] for i in range(5))
    assert 0.05 < expected.mean() < 0.95
    np.testing.assert_array_equal(got[clear], expected[clear])


def test_capsules_hit_circles_matches_shapely(rng: np.random.Generator) -> None:
    seg_a = rng.uniform(-0.5, 0.5, (50, 2))
    seg_b = seg_a + rng.uniform(-0.5, 0.5, (50, 2))
    radius = 0.04
    centres = rng.uniform(-0.7, 0.7, (25, 2))
    radii = rng.uniform(0.01, 0.3, 25)
    got = g2.capsules_hit_circles(seg_a, seg_b, radius, centres, radii)
    assert got.shape == (50, 25)
    dist = shapely.distance(
        shapely.linestrings(np.stack([seg_a, seg_b], axis=1))[:, None],
        shapely.points(centres)[None, :],
    )
    expected = dist < radii + radius
    clear = np.abs(dist - radii - radius) > EPS
    assert 0.05 < expected.mean() < 0.95
    np.testing.assert_array_equal(got[clear], expected[clear])


def test_capsules_hit_segments_matches_shapely(rng: np.random.Generator) -> None:
    seg_a = rng.uniform(-1, 1, (50, 2))
    seg_b = seg_a + rng.uniform(-0.5, 0.5, (50, 2))
    wall_a = rng.uniform(-1, 1, (12, 2))
    wall_b = wall_a + rng.uniform(-0.8, 0.8, (12, 2))
    radius = 0.05
    got = g2.capsules_hit_segments(seg_a, seg_b, radius, wall_a, wall_b)
    assert got.shape == (50, 12)
    dist = shapely.distance(
        shapely.linestrings(np.stack([seg_a, seg_b], axis=1))[:, None],
        shapely.linestrings(np.stack([wall_a, wall_b], axis=1))[None, :],
    )
    expected = dist < radius
    clear = np.abs(dist - radius) > EPS
    assert 0.05 < expected.mean() < 0.95
    np.testing.assert_array_equal(got[clear], expected[clear])


def test_capsules_hit_polygons_matches_shapely(rng: np.random.Generator) -> None:
    n = 200
    centres = rng.uniform(-1, 1, (n, 2))
    vertices = np.stack([star_polygon(rng, 7, c, 0.1, 0.4) for c in centres])  # (n, N, 2)
    seg_a = centres + rng.uniform(-0.7, 0.7, (n, 2))
    seg_b = seg_a + rng.uniform(-0.3, 0.3, (n, 2))
    seg_a[:10] = centres[:10] + 0.02  # capsules entirely inside their polygon
    seg_b[:10] = centres[:10] - 0.02
    radius = 0.03
    got = g2.capsules_hit_polygons(seg_a, seg_b, radius, vertices)
    assert got.shape == (n,)
    dist = shapely.distance(
        shapely.linestrings(np.stack([seg_a, seg_b], axis=1)), shapely.polygons(vertices)
    )
    expected = dist < radius
    clear = np.abs(dist - radius) > EPS
    assert expected[:10].all()
    assert 0.1 < expected.mean() < 0.9
    np.testing.assert_array_equal(got[clear], expected[clear])


# --- cross-check against Coal (3D shapes with a z-extent) ------------------------------------

_HALF_HEIGHT = 0.05
_IDENTITY = coal.Transform3s(np.eye(3), np.zeros(3))


def _coal_prism(polygon_xy: FloatArray) -> coal.ConvexBase:
    """A convex polygon (k, 2) extruded to z in [-h, h], as a Coal convex hull."""
    points = coal.StdVec_Vec3s()
    for x, y in polygon_xy:
        for z in (-_HALF_HEIGHT, _HALF_HEIGHT):
            points.append(np.array([x, y, z], dtype=float))
    return coal.ConvexBase.convexHull(points, False, None)


def _coal_collide(
    a: coal.CollisionGeometry,
    T_a: coal.Transform3s,
    b: coal.CollisionGeometry,
    T_b: coal.Transform3s,
) -> bool:
    result = coal.CollisionResult()
    coal.collide(a, T_a, b, T_b, coal.CollisionRequest(), result)
    return bool(result.isCollision())


def _coal_polygon_hits_circle(
    pieces: list[coal.ConvexBase], centre: FloatArray, radius: float
) -> bool:
    cylinder = coal.Cylinder(radius, 2 * _HALF_HEIGHT)
    T_cyl = coal.Transform3s(np.eye(3), np.array([centre[0], centre[1], 0.0]))
    return any(_coal_collide(piece, _IDENTITY, cylinder, T_cyl) for piece in pieces)


def _convex_pieces(outline: FloatArray) -> list[FloatArray]:
    """Triangles (3, 2) of a simple polygon (constrained Delaunay, shapely)."""
    triangles = shapely.constrained_delaunay_triangles(shapely.Polygon(outline))
    return [np.asarray(t.exterior.coords)[:-1] for t in triangles.geoms]


def _random_pose(rng: np.random.Generator, outline: FloatArray) -> FloatArray:
    angle = rng.uniform(-np.pi, np.pi)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return outline @ rot.T + rng.uniform(-0.3, 0.3, 2)


def _tool_outlines() -> list[FloatArray]:
    """The L and T outlines of the configured tools (non-convex)."""
    l_tool = [[0.0, 0.0], [0.26, 0.0], [0.26, 0.14], [0.22, 0.14], [0.22, 0.04], [0.0, 0.04]]
    t_tool = [
        [0, -0.02],
        [0.28, -0.02],
        [0.28, -0.11],
        [0.32, -0.11],
        [0.32, 0.11],
        [0.28, 0.11],
        [0.28, 0.02],
        [0, 0.02],
    ]
    return [np.array(l_tool, dtype=float), np.array(t_tool, dtype=float)]


def test_polygons_hit_circles_agrees_with_coal(rng: np.random.Generator) -> None:
    checked = hits = 0
    shapes = [convex_polygon(rng, np.zeros(2), 0.15) for _ in range(10)]
    shapes += [_random_pose(rng, outline) for outline in _tool_outlines() for _ in range(5)]
    for outline in shapes:
        pieces = [_coal_prism(piece) for piece in _convex_pieces(outline)]
        poly = shapely.Polygon(outline)
        centre = shapely.Polygon(outline).centroid.coords[0]
        centres = np.asarray(centre) + rng.uniform(-0.3, 0.3, (30, 2))
        radii = rng.uniform(0.005, 0.12, 30)
        ours = g2.polygons_hit_circles(outline, centres, radii)
        for centre, radius, hit in zip(centres, radii, ours, strict=True):
            gap = poly.distance(shapely.Point(centre))
            if gap > 0.0 and abs(gap - radius) < COAL_EPS:
                continue  # within COAL_EPS of touching
            coal_hit = _coal_polygon_hits_circle(pieces, centre, float(radius))
            assert bool(hit) == coal_hit, (outline.tolist(), centre.tolist(), float(radius))
            checked += 1
            hits += coal_hit
    assert checked > 500 and 0.1 * checked < hits < 0.9 * checked


def test_capsules_hit_circles_agrees_with_coal(rng: np.random.Generator) -> None:
    checked = hits = 0
    z_axis = np.array([0.0, 0.0, 1.0])
    for _ in range(30):
        a = rng.uniform(-0.3, 0.3, 2)
        b = a + rng.uniform(-0.35, 0.35, 2)
        radius = float(rng.uniform(0.01, 0.05))
        length = float(np.linalg.norm(b - a))
        direction = np.array([*(b - a) / length, 0.0])
        # Coal's capsule lies along its z axis: rotate z onto the segment's direction.
        rot = coal.Quaternion.FromTwoVectors(z_axis, direction).toRotationMatrix()
        middle = np.array([*(a + b) / 2, 0.0])
        capsule = coal.Capsule(radius, length)
        T_capsule = coal.Transform3s(np.asarray(rot), middle)
        centres = (a + b) / 2 + rng.uniform(-0.3, 0.3, (20, 2))
        radii = rng.uniform(0.005, 0.15, 20)
        ours = g2.capsules_hit_circles(a, b, radius, centres, radii)
        line = shapely.LineString([a, b])
        for centre, r, hit in zip(centres, radii, ours, strict=True):
            gap = line.distance(shapely.Point(centre))
            if abs(gap - radius - r) < COAL_EPS:
                continue
            cylinder = coal.Cylinder(float(r), 1.0)  # taller than the capsule is thick
            T_cyl = coal.Transform3s(np.eye(3), np.array([centre[0], centre[1], 0.0]))
            coal_hit = _coal_collide(capsule, T_capsule, cylinder, T_cyl)
            assert bool(hit) == coal_hit, (
                a.tolist(),
                b.tolist(),
                radius,
                centre.tolist(),
                float(r),
            )
            checked += 1
            hits += coal_hit
    assert checked > 500 and 0.1 * checked < hits < 0.9 * checked


# --- validate_outline ----------------------------------------------------------------------


def test_validate_outline_accepts_a_ccw_polygon_and_drops_a_repeated_closing_vertex() -> None:
    square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    np.testing.assert_array_equal(g2.validate_outline(square, "sq"), square)
    np.testing.assert_array_equal(g2.validate_outline([*square, square[0]], "sq"), square)


@pytest.mark.parametrize(
    ("outline", "problem"),
    [
        ([[0, 0], [0, 1], [1, 1], [1, 0]], "clockwise"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting"),  # bow-tie
        ([[0, 0], [2, 0], [2, 1], [1, -1], [0, 1]], "self-intersecting"),
        ([[0, 0], [1, 0], [float("nan"), 1]], "NaN"),
        ([[0, 0], [1, 0], [float("inf"), 1]], "infinite"),
        ([[0, 0], [1, 0]], "at least 3"),
        ([[0, 0], [1, 0], [0, 0]], "at least 3"),
        ([[0, 0], [1, 0], [0.5, 1e-9]], "no area"),  # a sliver of 5e-10 m^2
        ([[0, 0], [1, 0], [1, 0], [0, 1]], "repeated"),
        ([0.0, 1.0, 2.0], "list of [x, y]"),
    ],
)
def test_validate_outline_names_the_problem(outline: list[list[float]], problem: str) -> None:
    with pytest.raises(GeometryError, match=r"^my-tool: ") as error:
        g2.validate_outline(outline, "my-tool")
    assert problem in str(error.value)


def test_validate_outline_collinear_vertices_are_reported_as_zero_area() -> None:
    with pytest.raises(GeometryError, match="area"):
        g2.validate_outline([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], "line")


def test_signed_area_sign_and_value(rng: np.random.Generator) -> None:
    outline = star_polygon(rng, 11, np.array([0.3, -0.2]), 0.1, 0.5)
    area = shapely.Polygon(outline).area
    assert g2.signed_area(outline) == pytest.approx(area, rel=1e-12)
    assert g2.signed_area(outline[::-1]) == pytest.approx(-area, rel=1e-12)
