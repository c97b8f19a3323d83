"""The pinhole camera model: projection round trips, depth images, look-at axes, no SAPIEN."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.pinhole import Pinhole, look_at_optical


def test_project_and_back_project_round_trip() -> None:
    cam = Pinhole(64, 48, 100.0, 110.0, 31.0, 25.0)
    rng = np.random.default_rng(0)
    points = rng.uniform([-0.5, -0.5, 0.5], [0.5, 0.5, 2.0], size=(100, 3))
    pixels = cam.project(points)
    np.testing.assert_allclose(cam.back_project(pixels, points[:, 2]), points, atol=1e-12)
    np.testing.assert_allclose(cam.project([[0.0, 0.0, 1.0]]), [[31.0, 25.0]])
    np.testing.assert_allclose(Pinhole.from_matrix(cam.K, 64, 48).K, cam.K)


def test_from_fov_puts_the_image_edge_at_half_the_field_of_view() -> None:
    cam = Pinhole.from_fov(320, 240, np.deg2rad(60.0))
    top = cam.back_project([[160.0, 0.0]], [1.0])[0]
    assert np.isclose(np.arctan2(-top[1], top[2]), np.deg2rad(30.0))
    assert cam.in_image([[0.0, 0.0], [319.9, 239.9]]).all()
    assert not cam.in_image([[320.0, 10.0], [-0.1, 10.0]]).any()


def test_depth_image_to_points_skips_empty_pixels() -> None:
    cam = Pinhole.from_fov(4, 3, 1.0)
    depth = np.zeros((3, 4))
    depth[1, 2] = 2.0
    depth[0, 0] = 1.0
    points, rows, cols = cam.depth_to_points(depth)
    assert rows.tolist() == [0, 1] and cols.tolist() == [0, 2]
    np.testing.assert_allclose(points[:, 2], [1.0, 2.0])
    np.testing.assert_allclose(cam.project(points), [[0.5, 0.5], [2.5, 1.5]])
    assert len(cam.pixel_rays()) == 12
    np.testing.assert_allclose(np.linalg.norm(cam.pixel_rays(), axis=1), 1.0)
    with pytest.raises(ToolcogError, match="depth image"):
        cam.depth_to_points(np.zeros((4, 3)))


def test_look_at_axes_are_optical() -> None:
    T = look_at_optical((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))
    np.testing.assert_allclose(T.rotation[:, 2], [1, 0, 0], atol=1e-12)  # z forward
    np.testing.assert_allclose(T.rotation[:, 0], [0, -1, 0], atol=1e-12)  # x right
    np.testing.assert_allclose(T.rotation[:, 1], [0, 0, -1], atol=1e-12)  # y down
    with pytest.raises(ToolcogError, match="parallel"):
        look_at_optical((0, 0, 0), (0, 0, 1))
    with pytest.raises(ToolcogError, match="coincide"):
        look_at_optical((0, 0, 0), (0, 0, 0))


def test_bad_intrinsics_are_refused() -> None:
    with pytest.raises(ToolcogError, match="focal"):
        Pinhole(10, 10, 0.0, 1.0, 5.0, 5.0)
    with pytest.raises(ToolcogError, match="field of view"):
        Pinhole.from_fov(10, 10, 4.0)


def test_imports_without_sapien() -> None:
    code = "import sys, toolcog.kinematics.pinhole; print('sapien' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
