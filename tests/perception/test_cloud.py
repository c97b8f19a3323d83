"""Point cloud files: round trip, and clear errors for anything that is not a point cloud."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.perception.cloud import check_cloud, estimate_normals, read_cloud, write_cloud


def test_ply_round_trip_with_and_without_normals(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.1, 0.1, (300, 3))
    normals = np.tile([0.0, 0.0, 1.0], (300, 1))
    write_cloud(tmp_path / "a.ply", points, normals)
    p, n, c = read_cloud(tmp_path / "a.ply")
    np.testing.assert_allclose(p, points, atol=1e-6)
    assert n is not None and np.allclose(n, normals)
    assert c is None
    write_cloud(tmp_path / "b.ply", points)
    _, n, _ = read_cloud(tmp_path / "b.ply")
    assert n is None


def test_not_a_point_cloud(tmp_path: Path) -> None:
    with pytest.raises(ToolcogError, match="no such"):
        read_cloud(tmp_path / "missing.ply")
    text = tmp_path / "notes.txt"
    text.write_text("hello")
    with pytest.raises(ToolcogError, match="not a point cloud file"):
        read_cloud(text)
    fake = tmp_path / "fake.ply"
    fake.write_text("this is not a ply file\n")
    with pytest.raises(ToolcogError, match="not a point cloud file"):
        read_cloud(fake)


def test_check_cloud_names_the_problem() -> None:
    with pytest.raises(ToolcogError, match=r"\(N, 3\)"):
        check_cloud(np.zeros((4, 4)))
    with pytest.raises(ToolcogError, match="at least 1"):
        check_cloud(np.zeros((0, 3)))
    bad = np.zeros((5, 3))
    bad[3, 1] = np.inf
    with pytest.raises(ToolcogError, match="index 3"):
        check_cloud(bad)
    with pytest.raises(ToolcogError, match="numeric"):
        check_cloud([["a", "b", "c"]])


def test_estimated_normals_point_out_of_a_sphere_or_to_the_viewpoint() -> None:
    rng = np.random.default_rng(1)
    d = rng.normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    points = 0.05 * d
    n = estimate_normals(points)
    assert np.mean(np.einsum("ij,ij->i", n, d) > 0.9) > 0.97
    towards = estimate_normals(points, viewpoint=np.zeros(3))
    assert np.mean(np.einsum("ij,ij->i", towards, d) < -0.9) > 0.97
