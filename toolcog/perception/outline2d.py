"""The 2D tool of Sec. 4.6: the tool's outline in a plane, concavities kept.

Points are projected into a plane frame (``T_cloud_plane``: z the plane normal), rasterised,
closed morphologically to bridge sampling gaps, and traced (skimage); the traced contour is
simplified (shapely) into a simple counter-clockwise polygon in the plane frame [m]. The
paper takes the convex hull of the cross-section instead, which would erase the hook a
pulling task needs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolcog.errors import GeometryError
from toolcog.kinematics.poses import SE3, rotation_with_z, unit_vector
from toolcog.perception.cloud import check_cloud

FloatArray = NDArray[np.float64]


def plane_frame(normal: ArrayLike, origin: ArrayLike, x_hint: ArrayLike | None = None) -> SE3:
    """T_cloud_plane: origin (3,) on the plane, z along ``normal``, x along ``x_hint``'s
    in-plane part (any in-plane direction when None)."""
    z = unit_vector(normal, "plane normal")
    hint = np.asarray(x_hint, float) if x_hint is not None else None
    if hint is None or np.linalg.norm(np.cross(hint, z)) < 1e-6:
        hint = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    return SE3(rotation_with_z(z, hint), np.asarray(origin, float))


def dominant_plane_frame(points: ArrayLike) -> SE3:
    """T_cloud_plane of a flat-ish object's own plane: origin at its centroid, x along its
    longest principal axis, z along its thinnest (PCA)."""
    p = check_cloud(points, min_points=3)
    centre = p.mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov((p - centre).T))
    return plane_frame(vecs[:, 0], centre, vecs[:, 2])


def outline_in_plane(
    points: ArrayLike,
    T_cloud_plane: SE3,
    resolution: float = 0.002,
    closing: float = 0.006,
    simplify: float = 0.0015,
    height_range: tuple[float, float] | None = None,
) -> FloatArray:
    """Outline (K, 2) [m] of the points' projection on a plane, counter-clockwise, plane frame.

    resolution: raster cell [m]; closing: gaps narrower than about twice this are bridged [m];
    simplify: Douglas-Peucker tolerance [m]; height_range: only points whose height above the
    plane lies in [lo, hi] [m] (a cross-section slab); all points when None.
    Holes are filled and only the largest connected part is kept.
    """
    from scipy import ndimage
    from shapely.geometry import Polygon
    from shapely.geometry.polygon import orient
    from skimage import measure, morphology

    p = T_cloud_plane.inverse().apply(check_cloud(points, min_points=3))
    if height_range is not None:
        p = p[(p[:, 2] >= height_range[0]) & (p[:, 2] <= height_range[1])]
        if len(p) < 3:
            raise GeometryError(f"fewer than 3 points between heights {height_range} [m]")
    pad = int(np.ceil(closing / resolution)) + 2
    lo = p[:, :2].min(axis=0)
    cells = np.floor((p[:, :2] - lo) / resolution).astype(np.int64) + pad
    shape = tuple(cells.max(axis=0) + pad + 1)
    if shape[0] * shape[1] > 25_000_000:
        raise GeometryError(f"outline raster too large ({shape}); raise the resolution")
    image = np.zeros(shape, dtype=bool)
    image[cells[:, 0], cells[:, 1]] = True
    radius = max(1, round(closing / resolution))
    image = ndimage.binary_closing(image, morphology.disk(radius))
    image = ndimage.binary_fill_holes(image)
    labels = measure.label(image, connectivity=2)
    if labels.max() == 0:
        raise GeometryError("no outline: the projected points cover no area")
    largest = np.argmax(np.bincount(labels.ravel())[1:]) + 1
    contours = measure.find_contours((labels == largest).astype(float), 0.5)
    contour = max(contours, key=len)
    xy = (contour - pad + 0.5) * resolution + lo  # contour rows/cols are x/y cells here
    poly = Polygon(xy).buffer(0)
    if poly.geom_type != "Polygon":
        poly = max(poly.geoms, key=lambda g: g.area)
    poly = orient(poly.simplify(simplify, preserve_topology=True), 1.0)
    if not poly.is_valid or poly.area <= 0:
        raise GeometryError("the traced outline is not a simple polygon")
    return np.asarray(poly.exterior.coords, dtype=float)[:-1]


def tool_outline(
    points: ArrayLike, T_cloud_plane: SE3 | None = None, **kwargs: float
) -> tuple[FloatArray, SE3]:
    """Outline of a tool (K, 2) [m] and the plane frame it is in: the given plane (e.g. the
    table's, for a tool lying on it) or the tool's own dominant plane."""
    frame = T_cloud_plane if T_cloud_plane is not None else dominant_plane_frame(points)
    return outline_in_plane(points, frame, **kwargs), frame  # type: ignore[arg-type]
