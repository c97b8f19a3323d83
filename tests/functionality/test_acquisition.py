"""Eqs. 1-6: contact voxels, contracting spheres, task feature, size scaling."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.functionality.acquisition import (
    ContactAccumulator,
    contact_feature,
    contact_voxels,
    sphere_radius,
    task_feature,
    voxel_iou,
)
from toolcog.functionality.limb import VoxelSet, limb_geometry, limb_voxels
from toolcog.functionality.objects import ObjectSpec, length_scale, projected_area, size_scale
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import load_robot


def _plate(n: int = 21, size: float = 0.005) -> VoxelSet:
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    idx = np.stack([i.ravel(), j.ravel(), np.zeros(n * n, dtype=int)], axis=1)
    normals = np.tile([0.0, 0.0, 1.0], (n * n, 1))
    return VoxelSet(size, idx, normals, (idx + 0.5) * size)


def test_sphere_radius_schedule_eq4():
    theta, gamma, r_min = 0.2, 1e-3, 0.01
    radii = [sphere_radius(n, theta, gamma, r_min) for n in (0, 50, 100, 189, 190, 191, 1000)]
    assert radii[:3] == pytest.approx([0.2, 0.15, 0.1])
    assert radii[3] == pytest.approx(0.011)
    assert radii[4:] == pytest.approx([0.01, 0.01, 0.01])  # floor at r_min
    assert all(a >= b for a, b in itertools.pairwise(radii))
    with pytest.raises(ToolcogError):
        sphere_radius(-1, theta, gamma, r_min)
    with pytest.raises(ToolcogError):
        sphere_radius(0, theta, 0.0, r_min)


def test_contact_feature_is_the_union_of_spheres_within_the_limb_eq3():
    plate = _plate()
    contacted = np.zeros(len(plate), dtype=bool)
    center = np.flatnonzero((plate.indices == [10, 10, 0]).all(axis=1))[0]
    contacted[center] = True
    feature = contact_feature(plate, contacted, radius=0.0101)  # 2 voxels
    dist = np.linalg.norm(plate.indices - [10, 10, 0], axis=1)
    np.testing.assert_array_equal(feature, dist <= 2.02)
    assert feature.sum() == 13
    assert contact_feature(plate, contacted, radius=1.0).all()
    assert not contact_feature(plate, np.zeros(len(plate), bool), 1.0).any()


def test_accumulator_counts_and_shrinks():
    plate = _plate()
    acc = ContactAccumulator(plate)
    mask = np.zeros(len(plate), dtype=bool)
    mask[:5] = True
    for _ in range(10):
        acc.add(mask)
    assert acc.n_contacts == 50
    _, r_big = ContactAccumulator(plate).feature(0.2, 1e-3, 0.005)
    assert r_big == pytest.approx(0.2)
    _, r_small = acc.feature(0.2, 1e-3, 0.005)
    assert r_small == pytest.approx(0.15)
    acc2 = ContactAccumulator(plate)
    for _ in range(1000):
        acc2.add(mask)
    tight, r = acc2.feature(0.2, 1e-3, 0.005)
    assert r == pytest.approx(0.005) and tight.sum() < len(plate)


def test_accumulator_rejects_a_mask_of_the_wrong_shape():
    plate = _plate()
    acc = ContactAccumulator(plate)
    for bad in (np.ones(len(plate) - 1, bool), np.ones((len(plate), 1), bool), np.ones(1, bool)):
        with pytest.raises(ToolcogError, match="shape"):
            acc.add(bad)
    with pytest.raises(ToolcogError, match="boolean"):
        acc.add(np.ones(len(plate)))  # type: ignore[arg-type]
    assert acc.n_contacts == 0


def test_contact_voxels_of_a_box_pressed_on_the_plate_eq1():
    plate = _plate()
    cube = ObjectSpec("box", (0.02, 0.02, 0.02))
    # Cube resting on the plate's surface voxels (centres at z = 0.0025) around (0.05, 0.05).
    T = SE3.from_translation([0.05, 0.05, 0.0025 + 0.01])
    touched = contact_voxels(plate, cube, T, margin=0.001)
    centers = plate.centers[touched]
    assert touched.sum() > 0
    assert np.all(np.abs(centers[:, :2] - 0.05) <= 0.0111)
    away = contact_voxels(plate, cube, SE3.from_translation([0.05, 0.05, 0.05]), 0.001)
    assert not away.any()


def test_task_feature_is_the_mean_direction():
    d = task_feature([[0.1, 0.0, 0.0], [0.09, 0.01, 0.0], [0.11, -0.01, 0.0]])
    np.testing.assert_allclose(d, [1.0, 0.0, 0.0], atol=1e-2)
    assert np.linalg.norm(d) == pytest.approx(1.0)
    with pytest.raises(ToolcogError):
        task_feature(np.zeros((0, 3)))


def test_projected_area_and_ks_eq6():
    cube = ObjectSpec("box", (0.04, 0.04, 0.04))
    cyl = ObjectSpec("cylinder", (0.06, 0.06, 0.05))
    assert projected_area(cube, (1, 0, 0)) == pytest.approx(0.0016, rel=1e-6)
    assert projected_area(cyl, (1, 0, 0)) == pytest.approx(0.06 * 0.05, rel=1e-3)
    assert projected_area(cyl, (0, 0, 1)) == pytest.approx(np.pi * 0.03**2, rel=1e-3)
    k = size_scale(projected_area(cyl, (1, 0, 0)), projected_area(cube, (1, 0, 0)))
    assert k == pytest.approx(0.003 / 0.0016, rel=1e-3)
    with pytest.raises(ToolcogError):
        size_scale(0.0, 1.0)


def test_eq5_scales_lengths_by_the_square_root_of_the_area_ratio():
    small = ObjectSpec("box", (0.03, 0.03, 0.03))
    big = ObjectSpec("box", (0.06, 0.06, 0.06))  # twice the side: four times the area
    k_s = size_scale(projected_area(big, (1, 0, 0)), projected_area(small, (1, 0, 0)))
    assert k_s == pytest.approx(4.0, rel=1e-6)
    assert length_scale(k_s) == pytest.approx(2.0, rel=1e-6)
    # A square patch of contact points scaled by length_scale covers k_s times the area.
    patch = np.array([[0, 0, 0], [0.01, 0, 0], [0.01, 0.01, 0], [0, 0.01, 0]])
    side = np.ptp(length_scale(k_s) * patch, axis=0)[:2]
    assert side.prod() == pytest.approx(k_s * 1e-4)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(ToolcogError, match="k_s"):
            length_scale(bad)


def test_limb_voxels_cover_the_hand_surface():
    limb = limb_geometry(load_robot("olivia"), 0.04)
    voxels = limb_voxels(limb, 0.005)
    assert 1000 < len(voxels) < 10000
    # Every voxel centre is within a voxel diagonal of the surface.
    assert np.all(np.abs(limb.signed_distance_bound(voxels.centers)) < 0.005 * np.sqrt(3))
    np.testing.assert_allclose(np.linalg.norm(voxels.normals, axis=1), 1.0, atol=1e-9)


def test_voxel_iou():
    a = np.array([[0, 0, 0], [1, 0, 0]])
    assert voxel_iou(a, a) == 1.0
    assert voxel_iou(a, [[1, 0, 0], [2, 0, 0]]) == pytest.approx(1 / 3)


def test_voxel_surface_points_lie_in_their_voxels_and_on_the_hand():
    limb = limb_geometry(load_robot("olivia"), 0.0)
    voxels = limb_voxels(limb, 0.005)
    inside = np.floor(voxels.surface_points / 0.005).astype(int)
    np.testing.assert_array_equal(inside, voxels.indices)
    assert np.median(np.abs(limb.signed_distance_bound(voxels.surface_points))) < 1e-3
