"""Depth-camera clouds of objects by ray casting: visible side only, seeded noise."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import GeometryError
from toolcog.kinematics.poses import SE3
from toolcog.objects.library import make_object
from toolcog.objects.sampling import cast_view, in_view, look_at_camera, region_visible


def test_cloud_is_the_visible_side_with_seeded_noise() -> None:
    obj = make_object("box")
    cam = look_at_camera(np.array([0.0, 0.0, 0.03]), 0.6, 0.3, 0.7)
    a = cast_view(obj.mesh, SE3.identity(), cam, np.random.default_rng(1))
    b = cast_view(obj.mesh, SE3.identity(), cam, np.random.default_rng(1))
    c = cast_view(obj.mesh, SE3.identity(), cam, np.random.default_rng(2))
    np.testing.assert_array_equal(a.points, b.points)
    assert not np.array_equal(a.points, c.points)
    towards = cam.position - a.points
    assert np.all(np.einsum("ij,ij->i", a.normals, towards) > 0)
    # the face turned away from the camera (normal -x, camera at +x) is never hit
    assert np.all(a.normals[:, 0] > -0.5)
    assert np.any(a.normals[:, 0] > 0.9) and np.any(a.normals[:, 2] > 0.9)
    # noise is small: points stay within a few mm of the box
    half = np.array([0.045, 0.035, 0.03])
    assert np.all(np.abs(a.points - [0, 0, 0.03]) < half + 0.004)


def test_thinning_and_pose() -> None:
    obj = make_object("ball")
    T = SE3.from_translation([1.0, 0.0, 0.0])
    cam = look_at_camera(np.array([1.0, 0.0, 0.045]), 0.5, 0.0, 0.5)
    view = cast_view(obj.mesh, T, cam, np.random.default_rng(0), max_points=500)
    assert len(view.points) == 500
    r = np.linalg.norm(view.points - [1.0, 0.0, 0.045], axis=1)
    assert np.all(np.abs(r - 0.045) < 0.003)


def test_camera_that_sees_nothing_is_an_error() -> None:
    obj = make_object("ball")
    cam = look_at_camera(np.array([5.0, 5.0, 0.0]), 0.5, 0.0, 0.5)
    with pytest.raises(GeometryError, match="sees no part"):
        cast_view(obj.mesh, SE3.identity(), cam, np.random.default_rng(0))


def test_region_visibility() -> None:
    obj = make_object("stick")
    far_end, near_end = obj.regions_for("push")
    assert far_end.normal[0] < 0
    cam = look_at_camera(np.array([0.5, 0.0, 0.016]), 0.5, 0.0, 0.5)  # beyond the +x end
    assert region_visible(obj.mesh, SE3.identity(), cam, near_end.position, near_end.normal)
    assert not region_visible(obj.mesh, SE3.identity(), cam, far_end.position, far_end.normal)
    assert in_view(cam, cam.target)
    assert not in_view(cam, cam.position - (cam.target - cam.position))
