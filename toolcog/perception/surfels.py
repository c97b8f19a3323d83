"""Voxel surfels (paper eq. 7): per voxel, centroid ω, dominant-plane normal η and flatness ξ.

The space is cut into cubes of edge ``voxel_size`` [m] aligned with the cloud's frame. In each
voxel the dominant plane is the largest group of points whose normals agree (point normals
binned on 42 directions): that keeps a voxel straddling an edge from getting the diagonal
normal a plain PCA would give it. ω is that group's centroid, η the mean of its point normals
(local PCA normals, estimated when the cloud has none), and ξ = 1 − 3 λ_min / (λ1 + λ2 + λ3)
∈ [0, 1] from the eigenvalues of the group's covariance (1: perfectly flat).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import unit_vectors
from toolcog.perception.cloud import (
    check_cloud,
    check_normals,
    orient_normals,
    unoriented_normals,
)

FloatArray = NDArray[np.float64]

INITIAL_VOXEL_SIZE = 0.01  # 1 cm cubes to start (paper Sec. 4.6)
_BIN_DIRECTIONS = unit_vectors(trimesh.creation.icosphere(subdivisions=1).vertices)
_DOMINANT_COS = np.cos(np.deg2rad(35.0))


@dataclass(frozen=True)
class Surfels:
    """Voxel surfels of a cloud, in the cloud's frame.

    centroids: ω (M, 3) [m]; normals: η (M, 3) unit; flatness: ξ (M,) in [0, 1];
    counts: points behind each surfel (M,); voxel_size: cube edge [m].
    """

    centroids: FloatArray
    normals: FloatArray
    flatness: FloatArray
    counts: NDArray[np.int64]
    voxel_size: float

    def __len__(self) -> int:
        return len(self.centroids)


def _group_sums(group: NDArray[np.int64], values: FloatArray, n_groups: int) -> FloatArray:
    """Sum rows of ``values`` (N, k) per group id -> (n_groups, k)."""
    out = np.zeros((n_groups, values.shape[1]))
    np.add.at(out, group, values)
    return out


def compute_surfels(
    points: ArrayLike,
    normals: ArrayLike | None = None,
    voxel_size: float = INITIAL_VOXEL_SIZE,
    min_points: int = 3,
    viewpoint: ArrayLike | None = None,
) -> Surfels:
    """Voxel surfels of ``points`` (N, 3) [m]; ``normals`` (N, 3) are estimated when None.

    Estimated normals are turned towards ``viewpoint`` (3,) [m] (the camera of a single
    view) when given, else oriented consistently along the surface, outward for most.

    Voxels with fewer than ``min_points`` points in their dominant plane are dropped.
    Raises ToolcogError for an empty cloud, NaN/inf values or a cloud too sparse to give
    a single surfel.
    """
    if not (np.isfinite(voxel_size) and voxel_size > 0):
        raise ToolcogError(f"voxel size must be a positive number of metres, got {voxel_size}")
    p = check_cloud(points, "point cloud", min_points=min_points)
    cells = np.floor(p / voxel_size).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    flat = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]  # one key per voxel
    _, first, voxel = np.unique(flat, return_index=True, return_inverse=True)
    voxel = voxel.ravel()
    if normals is None:
        # estimated normals have arbitrary signs: make them agree within each voxel here,
        # and orient the (far fewer) surfels along the surface at the end
        n = unoriented_normals(p, radius=max(voxel_size, 0.008))
        n[np.einsum("ij,ij->i", n, n[first][voxel]) < 0] *= -1.0
    else:
        n = check_normals(normals, len(p))
    n_vox = int(voxel.max()) + 1
    n_bins = len(_BIN_DIRECTIONS)
    bins = np.argmax(n @ _BIN_DIRECTIONS.T, axis=1)
    counts = np.bincount(voxel * n_bins + bins, minlength=n_vox * n_bins).reshape(n_vox, n_bins)
    dominant = _BIN_DIRECTIONS[np.argmax(counts, axis=1)]
    inlier = np.einsum("ij,ij->i", n, dominant[voxel]) > _DOMINANT_COS
    v, pi, ni = voxel[inlier], p[inlier], n[inlier]

    count = np.bincount(v, minlength=n_vox)
    keep = count >= min_points
    if not np.any(keep):
        raise ToolcogError(
            f"point cloud too sparse for {voxel_size * 100:.1f} cm voxels: no voxel holds "
            f"{min_points} points on one plane ({len(p)} points)"
        )
    sums = _group_sums(
        v, np.hstack([pi, ni, (pi[:, :, None] * pi[:, None, :]).reshape(-1, 9)]), n_vox
    )
    c = count[keep].astype(float)
    centroid = sums[keep, :3] / c[:, None]
    second = sums[keep, 6:].reshape(-1, 3, 3) / c[:, None, None]
    cov = second - centroid[:, :, None] * centroid[:, None, :]
    eigval = np.linalg.eigvalsh(cov)
    # η: the mean of the dominant plane's point normals (each a PCA fit over its own, wider
    # neighbourhood), which is steadier than a PCA of the few points inside one voxel
    mean_normal = sums[keep, 3:6]
    normal = mean_normal / np.maximum(np.linalg.norm(mean_normal, axis=1, keepdims=True), 1e-12)
    total = np.maximum(eigval.sum(axis=1), 1e-18)
    flatness = np.clip(1.0 - 3.0 * np.maximum(eigval[:, 0], 0.0) / total, 0.0, 1.0)
    if normals is None and viewpoint is not None:
        towards = np.asarray(viewpoint, dtype=float) - centroid
        normal[np.einsum("ij,ij->i", normal, towards) < 0] *= -1.0
    elif normals is None:
        normal = orient_normals(centroid, normal)
    return Surfels(centroid, normal, flatness, count[keep].astype(np.int64), float(voxel_size))


def surfels_in_count_range(
    points: ArrayLike,
    normals: ArrayLike | None,
    min_surfels: int,
    max_surfels: int,
    initial_size: float = INITIAL_VOXEL_SIZE,
    smallest_size: float = 0.0025,
    largest_size: float = 0.04,
    factor: float = 0.75,
) -> Surfels:
    """Dynamic voxel size: start at ``initial_size`` [m]; shrink it by ``factor`` while fewer
    than ``min_surfels`` result, or grow it by 1 / ``factor`` while more than ``max_surfels``
    do (never below ``min_surfels``); sizes stay within [smallest_size, largest_size].
    """
    if not 0.0 < factor < 1.0:
        raise ToolcogError(f"voxel size factor must be in (0, 1), got {factor}")
    if not 1 <= min_surfels <= max_surfels:
        raise ToolcogError(
            f"need 1 <= min_surfels <= max_surfels, got {min_surfels}, {max_surfels}"
        )
    p = check_cloud(points)
    n = None if normals is None else check_normals(normals, len(p))
    size = initial_size
    s = compute_surfels(p, n, size)
    while len(s) > max_surfels and size / factor <= largest_size:
        bigger = compute_surfels(p, n, size / factor)
        if len(bigger) < min_surfels:
            break
        size, s = size / factor, bigger
    while len(s) < min_surfels and size * factor >= smallest_size:
        size *= factor
        s = compute_surfels(p, n, size)
    return s
