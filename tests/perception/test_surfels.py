"""Voxel surfels (eq. 7): normals on a plane and a cylinder, flatness, bad clouds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from toolcog.errors import ToolcogError
from toolcog.perception.surfels import compute_surfels, surfels_in_count_range


def _tilted_plane(rng: np.random.Generator, n: int = 6000, noise: float = 0.0005):
    rot = Rotation.random(random_state=3).as_matrix()
    uv = rng.uniform(-0.1, 0.1, (n, 2))
    local = np.column_stack([uv, rng.normal(0.0, noise, n)])
    return local @ rot.T + [0.2, -0.1, 0.5], rot[:, 2]


def _angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", a, b), -1.0, 1.0)))


def test_plane_normals_and_flatness() -> None:
    rng = np.random.default_rng(0)
    points, normal = _tilted_plane(rng)
    given = np.tile(normal, (len(points), 1))
    s = compute_surfels(points, given, 0.01)
    assert len(s) > 200
    assert np.median(_angles(s.normals, np.tile(normal, (len(s), 1)))) < 3.0
    assert np.all(_angles(s.normals, np.tile(normal, (len(s), 1))) < 25.0)
    assert np.median(s.flatness) > 0.9
    # centroids lie on the plane
    assert np.all(np.abs((s.centroids - [0.2, -0.1, 0.5]) @ normal) < 0.002)


def test_plane_normals_estimated_when_missing() -> None:
    rng = np.random.default_rng(1)
    points, normal = _tilted_plane(rng)
    s = compute_surfels(points, None, 0.01)
    cos = s.normals @ normal
    # one consistent side for the whole plane
    assert np.all(cos > 0.95) or np.all(cos < -0.95)


def test_cylinder_normals_are_radial() -> None:
    rng = np.random.default_rng(2)
    n, r = 8000, 0.04
    a = rng.uniform(0, 2 * np.pi, n)
    z = rng.uniform(0.0, 0.2, n)
    radial = np.column_stack([np.cos(a), np.sin(a), np.zeros(n)])
    points = radial * (r + rng.normal(0, 0.0003, n))[:, None] + np.column_stack(
        [np.zeros((n, 2)), z]
    )
    s = compute_surfels(points, radial, 0.01)
    expected = s.centroids * [1.0, 1.0, 0.0]
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    assert np.median(_angles(s.normals, expected)) < 5.0
    assert np.all(_angles(s.normals, expected) < 20.0)
    # a 4 cm cylinder is less flat than a plane at 1 cm voxels but still mostly flat
    assert 0.5 < np.median(s.flatness) < 1.0
    s_est = compute_surfels(points, None, 0.01)
    assert np.mean(np.einsum("ij,ij->i", s_est.normals, s_est.centroids * [1, 1, 0]) > 0) > 0.95


def test_dynamic_voxel_size_shrinks_or_grows_into_the_range() -> None:
    u, v = np.meshgrid(np.arange(-0.01, 0.01, 0.001), np.arange(-0.01, 0.01, 0.001))
    points = np.column_stack([u.ravel(), v.ravel(), np.zeros(u.size)])
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    assert len(compute_surfels(points, normals, 0.01)) < 20
    small = surfels_in_count_range(points, normals, 20, 60)
    assert small.voxel_size < 0.01 and 20 <= len(small) <= 60
    big_points = points * 5.0
    assert len(compute_surfels(big_points, normals, 0.01)) > 60
    big = surfels_in_count_range(big_points, normals, 20, 60)
    assert big.voxel_size > 0.01 and 20 <= len(big) <= 60
    with pytest.raises(ToolcogError, match="min_surfels"):
        surfels_in_count_range(points, normals, 30, 20)


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.zeros((0, 3)), "at least"),
        (np.array([[0.0, 0.0, np.nan]] * 10), "NaN or infinite"),
        (np.array([[np.inf, 0.0, 0.0]] * 10), "NaN or infinite"),
        (np.zeros((10, 2)), "shape"),
    ],
)
def test_bad_clouds_are_refused(points: np.ndarray, message: str) -> None:
    with pytest.raises(ToolcogError, match=message):
        compute_surfels(points, None, 0.01)


def test_bad_normals_and_voxel_size_are_refused() -> None:
    points = np.random.default_rng(0).uniform(0, 0.05, (100, 3))
    with pytest.raises(ToolcogError, match="normals"):
        compute_surfels(points, np.zeros((99, 3)), 0.01)
    with pytest.raises(ToolcogError, match="voxel size"):
        compute_surfels(points, None, 0.0)
    with pytest.raises(ToolcogError, match="too sparse"):
        compute_surfels(points[:5] * 100, None, 0.01)
