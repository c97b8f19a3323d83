"""The PLY reader: the same vertices as open3d on honest files, one-line refusals otherwise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from toolcog.errors import ConfigError
from toolcog.perception.ply import read_ply


def _cloud(n: int, seed: int = 0) -> o3d.geometry.PointCloud:
    rng = np.random.default_rng(seed)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(rng.normal(size=(n, 3))))
    normals = rng.normal(size=(n, 3))
    pcd.normals = o3d.utility.Vector3dVector(normals / np.linalg.norm(normals, axis=1)[:, None])
    pcd.colors = o3d.utility.Vector3dVector(rng.uniform(size=(n, 3)))
    return pcd


@pytest.mark.parametrize("ascii", [False, True])
def test_reads_what_open3d_reads(tmp_path: Path, ascii: bool) -> None:
    path = tmp_path / "cloud.ply"
    o3d.io.write_point_cloud(path, _cloud(300), write_ascii=ascii)
    reference = o3d.io.read_point_cloud(path)
    got = read_ply(path)
    assert got.normals is not None and got.colours is not None
    np.testing.assert_array_equal(got.points, np.asarray(reference.points))
    np.testing.assert_array_equal(got.normals, np.asarray(reference.normals))
    np.testing.assert_allclose(got.colours, np.asarray(reference.colors), atol=1e-12)


def test_big_endian_floats_and_a_face_element_after_the_vertices(tmp_path: Path) -> None:
    points = np.random.default_rng(1).normal(size=(5, 3)).astype(">f4")
    header = (
        "ply\nformat binary_big_endian 1.0\ncomment made by hand\nelement vertex 5\n"
        "property float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
    face = bytes([3]) + np.array([0, 1, 2], dtype=">i4").tobytes()
    path = tmp_path / "mesh.ply"
    path.write_bytes(header.encode() + points.tobytes() + face)
    got = read_ply(path)
    np.testing.assert_array_equal(got.points, points.astype(float))
    assert got.normals is None and got.colours is None


def test_refusals_name_the_problem(tmp_path: Path) -> None:
    path = tmp_path / "cloud.ply"
    o3d.io.write_point_cloud(path, _cloud(50))
    raw = path.read_bytes()
    cases = {
        b"ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\n"
        b"property float x\nproperty float y\nproperty float z\nend_header\n": "above the maximum",
        raw.replace(b"vertex 50", b"vertex 51"): "declares 51 vertices but the file holds only 50",
        raw[:-10]: "holds only 49",
        raw + b"\0\0\0\0": "4 bytes past the 50 vertices",
        raw.replace(b"format binary_little_endian", b"format exotic"): "header line 2",
        raw.replace(b"property double x\n", b""): "need scalar x, y and z",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        b"property float z\nend_header\n1.5 2.5 3.5\n4.5 5.5 6.5\n": "holds 2 rows",
        b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        b"property float z\nend_header\n1 2 3\n4 five 6\n": "not 3 numbers",
        b"ply\nformat ascii 1.0\nelement vertex 1000\nproperty float x\nproperty float y\n"
        b"property float z\nend_header\n1 2 3\n": "more than its 6-byte body can hold",
    }
    for k, (content, message) in enumerate(cases.items()):
        bad = tmp_path / f"bad{k}.ply"
        bad.write_bytes(content)
        with pytest.raises(ConfigError, match=message) as error:
            read_ply(bad)
        assert "\n" not in str(error.value)


def test_an_inf_token_is_read_as_inf_and_refused_by_read_cloud(tmp_path: Path) -> None:
    from toolcog.errors import ToolcogError
    from toolcog.perception.cloud import read_cloud

    path = tmp_path / "inf.ply"
    path.write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 0 0\n1 inf 0\n0 1 1\n"
    )
    assert np.isinf(read_ply(path).points[1, 1])
    with pytest.raises(ToolcogError, match="NaN or infinite"):
        read_cloud(path)
