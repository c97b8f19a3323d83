"""Point cloud input: validation, normal estimation and reading ``.ply``/``.pcd`` files.

Every function here works in the cloud's own frame, metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolcog.errors import ToolcogError

FloatArray = NDArray[np.float64]

#: [m] RMS spread along a principal axis below which a cloud has no extent there
DEGENERATE_SPREAD_M = 1e-6


def check_cloud(points: ArrayLike, what: str = "point cloud", min_points: int = 1) -> FloatArray:
    """Return ``points`` as a float (N, 3) array, or raise ToolcogError naming the problem."""
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ToolcogError(f"{what}: not numeric ({exc})") from exc
    if p.ndim != 2 or p.shape[1] != 3:
        raise ToolcogError(f"{what}: needs an (N, 3) array of points, got shape {p.shape}")
    if len(p) < min_points:
        raise ToolcogError(f"{what}: needs at least {min_points} points, got {len(p)}")
    bad = ~np.all(np.isfinite(p), axis=1)
    if np.any(bad):
        raise ToolcogError(
            f"{what}: {int(bad.sum())} of {len(p)} points are NaN or infinite "
            f"(first at index {int(np.argmax(bad))})"
        )
    return p


def check_tool_cloud(points: FloatArray, what: str = "point cloud") -> None:
    """Refuse what no tool's cloud is, before any work: coordinates or an extent beyond
    toolcog.limits, or points that all lie on one point, line or plane (which leave no
    surface to match, and break the Delaunay step of normal orientation)."""
    from toolcog.limits import check_cloud_extent

    check_cloud_extent(what, points)
    centred = points - points.mean(axis=0)
    spread = np.sqrt(np.maximum(np.linalg.eigvalsh(centred.T @ centred / len(points)), 0.0))
    flat = int(np.sum(spread < DEGENERATE_SPREAD_M))
    if flat:
        shape = {3: "coincide", 2: "lie on one line", 1: "lie in one plane"}[flat]
        raise ToolcogError(
            f"{what}: cannot detect on this cloud: its points {shape} (within "
            f"{DEGENERATE_SPREAD_M * 1e6:g} µm), and a tool's surface spans three dimensions"
        )


def thin_cloud(
    points: FloatArray, normals: FloatArray | None, max_points: int, rng: np.random.Generator
) -> tuple[FloatArray, FloatArray | None]:
    """At most ``max_points`` of the points (and their normals), drawn uniformly without
    replacement by ``rng`` and kept in their order; a cloud already small enough is returned
    unchanged. Uniform thinning keeps the cloud's noise and coverage as they were, only
    sparser (a voxel grid would smooth the noise away and change what the detector sees)."""
    if len(points) <= max_points:
        return points, normals
    keep = np.sort(rng.choice(len(points), max_points, replace=False))
    return points[keep], (normals[keep] if normals is not None else None)


def check_normals(normals: ArrayLike, n_points: int, what: str = "normals") -> FloatArray:
    """Return unit normals (N, 3) matching ``n_points``, or raise ToolcogError."""
    n = check_cloud(normals, what)
    if len(n) != n_points:
        raise ToolcogError(f"{what}: {len(n)} normals for {n_points} points")
    length = np.linalg.norm(n, axis=1)
    if np.any(length < 1e-9):
        raise ToolcogError(f"{what}: {int(np.sum(length < 1e-9))} normals have zero length")
    return n / length[:, None]


def unoriented_normals(points: FloatArray, radius: float = 0.01, max_nn: int = 30) -> FloatArray:
    """Unit PCA normals (N, 3) over neighbours within ``radius`` [m]; their signs are arbitrary."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    return np.asarray(pcd.normals, dtype=float)


def orient_normals(points: FloatArray, normals: FloatArray, k: int = 8) -> FloatArray:
    """Normals (N, 3) with signs made consistent along the surface (open3d's tangent-plane
    propagation over a k-neighbour graph), the global sign outward for most points."""
    import open3d as o3d

    outward = points - points.mean(axis=0)
    n = np.where((np.einsum("ij,ij->i", normals, outward) < 0)[:, None], -normals, normals)
    if len(points) <= k + 1:
        return n
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.normals = o3d.utility.Vector3dVector(n)
    pcd.orient_normals_consistent_tangent_plane(k)
    n = np.asarray(pcd.normals, dtype=float)
    if np.mean(np.einsum("ij,ij->i", n, outward) > 0) < 0.5:
        n = -n
    return n


def estimate_normals(
    points: FloatArray,
    radius: float = 0.01,
    max_nn: int = 30,
    viewpoint: FloatArray | None = None,
) -> FloatArray:
    """Unit normals (N, 3) of an unorganised cloud.

    PCA over neighbours within ``radius`` [m]. With a ``viewpoint`` (3,) (the camera that
    took a single view) every normal is turned towards it. Without one, the sign is
    propagated over a neighbour graph (open3d's tangent-plane orientation) after starting
    from normals pointing away from the cloud's centroid, so a cloud of one object gets
    outward normals on its convex parts and the orientation follows the surface into
    concavities; the global sign is the one outward for most points (which can be wrong
    for a deep bowl seen from inside: give the viewpoint when it is known).
    """
    import open3d as o3d

    if viewpoint is not None:
        n = unoriented_normals(points, radius, max_nn)
        towards = np.asarray(viewpoint, dtype=float) - points
        n[np.einsum("ij,ij->i", n, towards) < 0] *= -1.0
        return n
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    normals = np.asarray(pcd.normals)
    outward = points - points.mean(axis=0)
    flip = np.einsum("ij,ij->i", normals, outward) < 0
    normals[flip] *= -1.0
    pcd.normals = o3d.utility.Vector3dVector(normals)
    if len(points) > max_nn:
        pcd.orient_normals_consistent_tangent_plane(8)
        normals = np.asarray(pcd.normals)
        # the propagation keeps relative signs; choose the global sign that is outward for most
        if np.mean(np.einsum("ij,ij->i", normals, outward) > 0) < 0.5:
            normals = -normals
    return np.asarray(normals, dtype=float)


def fuse_views(
    views: Sequence[tuple[FloatArray, FloatArray]], radius: float = 0.01
) -> tuple[FloatArray, FloatArray]:
    """One cloud from several views, each given as (points (N_k, 3) [m], its camera's
    position (3,) [m]) in one frame: the stacked points and their unit normals (N, 3), each
    view's estimated on its own and turned towards its camera, as a depth sensor's are."""
    if not views:
        raise ToolcogError("fusing views needs at least one view")
    points, normals = [], []
    for k, (view_points, viewpoint) in enumerate(views):
        p = check_cloud(view_points, f"view {k}", min_points=3)
        points.append(p)
        normals.append(estimate_normals(p, radius, viewpoint=np.asarray(viewpoint, float)))
    return np.vstack(points), np.vstack(normals)


def read_cloud(path: str | Path) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
    """Read a point cloud file (.ply, .pcd, .xyz, .pts) into (points, normals or None, colours or None).

    A .ply file is read by :func:`toolcog.perception.ply.read_ply`, which checks its header
    against its size and body; the other formats by open3d, below a size bound. Raises
    ToolcogError for a missing, lying or truncated file, or a cloud with no points,
    non-finite points or more than ``toolcog.limits.MAX_CLOUD_POINTS``.
    """
    from toolcog.limits import MAX_CLOUD_FILE_BYTES, check_cloud_size
    from toolcog.perception.ply import read_ply

    p = Path(path)
    if not p.is_file():
        raise ToolcogError(f"{p}: no such point cloud file")
    if p.suffix.lower() not in {".ply", ".pcd", ".xyz", ".xyzn", ".xyzrgb", ".pts"}:
        raise ToolcogError(f"{p}: not a point cloud file (expected .ply, .pcd, .xyz or .pts)")
    size = p.stat().st_size
    if size > MAX_CLOUD_FILE_BYTES:
        raise ToolcogError(f"{p}: {size} bytes, above the maximum {MAX_CLOUD_FILE_BYTES}")
    if p.suffix.lower() == ".ply":
        ply = read_ply(p)
        points, normals, colours = ply.points, ply.normals, ply.colours
    else:
        import open3d as o3d

        o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
        pcd = o3d.io.read_point_cloud(p)
        points = np.asarray(pcd.points, dtype=float)
        normals = np.asarray(pcd.normals) if pcd.has_normals() else None
        colours = np.asarray(pcd.colors, dtype=float) if pcd.has_colors() else None
    if len(points) == 0:
        raise ToolcogError(f"{p}: not a point cloud file, or a cloud with no points")
    check_cloud_size(str(p), len(points))
    points = check_cloud(points, str(p))
    normals = check_normals(normals, len(points), f"{p}: normals") if normals is not None else None
    return points, normals, colours


def write_cloud(
    path: str | Path, points: FloatArray, normals: FloatArray | None = None, ascii: bool = False
) -> None:
    """Write a cloud (and its normals) to a .ply file, binary unless ``ascii``."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(check_cloud(points)))
    if normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(check_normals(normals, len(points)))
    if not o3d.io.write_point_cloud(Path(path), pcd, write_ascii=ascii):
        raise ToolcogError(f"{path}: cannot write point cloud")
