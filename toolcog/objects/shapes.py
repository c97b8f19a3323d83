"""Mesh primitives for the procedural object library (trimesh), in metres.

Parts of an object are concatenated, not fused: overlapping parts are fine for ray casting
(the camera sees the first surface hit) and keep the builders short.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from toolcog.kinematics.poses import unit_vectors

FloatArray = NDArray[np.float64]


def box(extents: ArrayLike, centre: ArrayLike, yaw: float = 0.0) -> trimesh.Trimesh:
    """Axis-aligned box of ``extents`` (3,) [m] centred at ``centre`` (3,), turned by ``yaw`` about z."""
    transform = trimesh.transformations.rotation_matrix(yaw, [0.0, 0.0, 1.0])
    transform[:3, 3] = np.asarray(centre, dtype=float)
    return trimesh.creation.box(extents=np.asarray(extents, dtype=float), transform=transform)


def circle_profile(radius: float, sections: int = 16) -> FloatArray:
    """Closed circle as a (sections, 2) counter-clockwise polygon [m]."""
    a = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    return radius * np.column_stack([np.cos(a), np.sin(a)])


def rect_profile(width: float, height: float) -> FloatArray:
    """Rectangle (width along the profile's u axis, height along v) as a (4, 2) polygon [m]."""
    w, h = width / 2.0, height / 2.0
    return np.array([[-w, -h], [w, -h], [w, h], [-w, h]])


def sweep(profile: ArrayLike, path: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> trimesh.Trimesh:
    """Sweep a convex 2D ``profile`` (K, 2) along a polyline ``path`` (M, 3), both in metres.

    The profile's v axis stays as close to ``up`` as the path allows (paths here lie in
    planes that do not contain ``up``'s direction as a tangent), so a rectangle keeps its
    height vertical along a curved handle. The ends are closed with flat caps.
    """
    prof = np.asarray(profile, dtype=float)
    pts = np.asarray(path, dtype=float)
    up_v = np.asarray(up, dtype=float)
    tangents = unit_vectors(np.gradient(pts, axis=0), "path tangent")
    u_axes = unit_vectors(np.cross(up_v, tangents), "sweep axis (a tangent along up?)")
    v_axes = np.cross(tangents, u_axes)
    rings = pts[:, None, :] + prof[None, :, 0, None] * u_axes[:, None, :]
    rings = rings + prof[None, :, 1, None] * v_axes[:, None, :]
    m, k = rings.shape[:2]
    vertices = rings.reshape(-1, 3)
    faces = []
    for i in range(m - 1):
        for j in range(k):
            a, b = i * k + j, i * k + (j + 1) % k
            c, d = a + k, b + k
            faces += [[a, b, d], [a, d, c]]
    start_centre, end_centre = len(vertices), len(vertices) + 1
    vertices = np.vstack([vertices, pts[0], pts[-1]])
    for j in range(k):
        faces.append([start_centre, (j + 1) % k, j])
        faces.append([end_centre, (m - 1) * k + j, (m - 1) * k + (j + 1) % k])
    mesh = trimesh.Trimesh(vertices=vertices, faces=np.asarray(faces), process=True)
    mesh.fix_normals()
    return mesh


def arc_path(
    centre: ArrayLike, radius: float, start: float, stop: float, samples: int = 24
) -> FloatArray:
    """Points (samples, 3) on a circular arc in the plane z = centre[2], angles [rad] about z."""
    c = np.asarray(centre, dtype=float)
    a = np.linspace(start, stop, samples)
    return np.column_stack(
        [c[0] + radius * np.cos(a), c[1] + radius * np.sin(a), np.full(samples, c[2])]
    )


def cylinder_x(radius: float, start: ArrayLike, length: float) -> trimesh.Trimesh:
    """Cylinder of ``radius`` [m] along +x from ``start`` (3,) over ``length`` [m]."""
    s = np.asarray(start, dtype=float)
    return sweep(circle_profile(radius, 20), [s, s + np.array([length, 0.0, 0.0])])


def vertical_cylinder(radius: float, height: float, base: ArrayLike) -> trimesh.Trimesh:
    """Solid cylinder along +z from ``base`` (3,) [m]."""
    transform = np.eye(4)
    transform[:3, 3] = np.asarray(base, dtype=float) + np.array([0.0, 0.0, height / 2.0])
    return trimesh.creation.cylinder(radius=radius, height=height, sections=32, transform=transform)


def vertical_tube(
    r_inner: float, r_outer: float, height: float, base: ArrayLike
) -> trimesh.Trimesh:
    """Open-topped ring wall (annulus) along +z from ``base`` (3,) [m]."""
    transform = np.eye(4)
    transform[:3, 3] = np.asarray(base, dtype=float) + np.array([0.0, 0.0, height / 2.0])
    return trimesh.creation.annulus(
        r_min=r_inner, r_max=r_outer, height=height, sections=40, transform=transform
    )


def merge(parts: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Concatenate parts into one mesh."""
    merged = trimesh.util.concatenate(parts)
    assert isinstance(merged, trimesh.Trimesh)
    return merged
