"""Group axioms of the SE2 / SE3 pose types, on seeded random poses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import (
    SE2,
    SE3,
    plane_axes,
    rot2,
    rotation_with_z,
    rotation_x,
    rotation_y,
    rotation_z,
    rotations_about,
    rotations_between,
    skew,
    unit_vector,
    unit_vectors,
    wrap_angle,
)

SEEDS = list(range(8))


def random_se2(rng: np.random.Generator) -> SE2:
    x, y = rng.uniform(-2.0, 2.0, 2)
    return SE2(float(x), float(y), float(rng.uniform(-10.0, 10.0)))


def random_se3(rng: np.random.Generator) -> SE3:
    return SE3(pin.exp3(rng.normal(size=3) * 2.0), rng.uniform(-2.0, 2.0, 3))


def se2_close(a: SE2, b: SE2, atol: float = 1e-9) -> bool:
    return np.allclose(a.as_matrix(), b.as_matrix(), atol=atol)


def se3_close(a: SE3, b: SE3, atol: float = 1e-9) -> bool:
    return np.allclose(a.as_matrix(), b.as_matrix(), atol=atol)


@pytest.mark.parametrize("seed", SEEDS)
def test_se2_axioms(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b, c = random_se2(rng), random_se2(rng), random_se2(rng)
    assert se2_close((a @ b) @ c, a @ (b @ c))
    assert se2_close(a @ a.inverse(), SE2.identity())
    assert se2_close(a.inverse() @ a, SE2.identity())
    assert se2_close(a @ SE2.identity(), a) and se2_close(SE2.identity() @ a, a)
    assert se2_close(SE2.from_matrix(a.as_matrix()), a)
    assert np.allclose((a @ b).as_matrix(), a.as_matrix() @ b.as_matrix())
    assert -np.pi <= a.theta < np.pi


@pytest.mark.parametrize("seed", SEEDS)
def test_se2_apply_matches_matrix(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a = random_se2(rng)
    points = rng.normal(size=(5, 2))
    homogeneous = np.c_[points, np.ones(5)] @ a.as_matrix().T
    assert np.allclose(a.apply(points), homogeneous[:, :2])
    assert np.allclose(a.apply_direction(points), points @ a.rotation.T)


@pytest.mark.parametrize("seed", SEEDS)
def test_se3_axioms(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b, c = random_se3(rng), random_se3(rng), random_se3(rng)
    assert se3_close((a @ b) @ c, a @ (b @ c))
    assert se3_close(a @ a.inverse(), SE3.identity())
    assert se3_close(a.inverse() @ a, SE3.identity())
    assert se3_close(a @ SE3.identity(), a) and se3_close(SE3.identity() @ a, a)
    assert se3_close(SE3.from_matrix(a.as_matrix()), a)
    assert np.allclose((a @ b).as_matrix(), a.as_matrix() @ b.as_matrix())


@pytest.mark.parametrize("seed", SEEDS)
def test_se3_apply_matches_matrix(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a = random_se3(rng)
    points = rng.normal(size=(5, 3))
    homogeneous = np.c_[points, np.ones(5)] @ a.as_matrix().T
    assert np.allclose(a.apply(points), homogeneous[:, :3])


def test_wrap_angle_range() -> None:
    angles = np.linspace(-20.0, 20.0, 1001)
    wrapped = wrap_angle(angles)
    assert np.all(wrapped >= -np.pi) and np.all(wrapped < np.pi)
    assert np.allclose(np.cos(wrapped), np.cos(angles)) and np.allclose(
        np.sin(wrapped), np.sin(angles)
    )


@pytest.mark.parametrize("bad", [(np.nan, 0.0, 0.0), (0.0, np.inf, 0.0), (0.0, 0.0, np.nan)])
def test_se2_rejects_non_finite(bad: tuple[float, float, float]) -> None:
    with pytest.raises(ValueError, match="finite"):
        SE2(*bad)


def test_se3_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="finite"):
        SE3(np.eye(3), np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match="rotation"):
        SE3(np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    with pytest.raises(ValueError, match="4, 4"):
        SE3.from_matrix(np.eye(3))
    with pytest.raises(ValueError, match="3, 3"):
        SE2.from_matrix(np.eye(4))


def test_plane_axes_span_the_plane_across_each_normal() -> None:
    rng = np.random.default_rng(4)
    normals = rng.normal(size=(200, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[:2] = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]  # the helper axis itself
    u, v = plane_axes(normals)
    for a, b in ((u, v), (u, normals), (v, normals)):
        np.testing.assert_allclose(np.einsum("ij,ij->i", a, b), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", np.cross(u, v), normals), 1.0)
    one_u, one_v = plane_axes(normals[5])
    np.testing.assert_allclose(one_u, u[5])
    np.testing.assert_allclose(one_v, v[5])


def test_unit_vector_names_a_bad_direction() -> None:
    np.testing.assert_allclose(unit_vector([0.0, 3.0, 4.0]), [0.0, 0.6, 0.8])
    for bad in ([0.0, 0.0, 0.0], [np.nan, 1.0, 0.0], [1.0, 2.0]):
        with pytest.raises(ToolcogError, match="push direction"):
            unit_vector(bad, "push direction")


def test_unit_vectors_normalise_rows_and_refuse_a_zero_row() -> None:
    rows = np.array([[3.0, 4.0], [0.0, 2.0]])
    np.testing.assert_allclose(unit_vectors(rows), [[0.6, 0.8], [0.0, 1.0]])
    with pytest.raises(ToolcogError, match="every normal"):
        unit_vectors([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], "normal")


def test_axis_rotations_match_pinocchio_and_scipy_conventions() -> None:
    rng = np.random.default_rng(5)
    for angle in rng.uniform(-4.0, 4.0, 5):
        for axis, rotation in zip(np.eye(3), (rotation_x, rotation_y, rotation_z), strict=True):
            expected = pin.exp3(axis * angle)
            np.testing.assert_allclose(rotation(angle), expected, atol=1e-12)
    axes = rng.normal(size=(50, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(-np.pi, np.pi, 50)
    batch = rotations_about(axes, angles)
    for a, t, r in zip(axes, angles, batch, strict=True):
        np.testing.assert_allclose(r, pin.exp3(a * t), atol=1e-12)
    b = rng.normal(size=3)
    np.testing.assert_allclose(skew(axes[0]) @ b, np.cross(axes[0], b), atol=1e-12)


def test_rotations_between_turn_each_source_onto_its_target() -> None:
    rng = np.random.default_rng(6)
    sources = rng.normal(size=(100, 3))
    sources /= np.linalg.norm(sources, axis=1, keepdims=True)
    sources[:2] = [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]  # along and against the target
    target = np.array([0.0, 0.0, 1.0])
    r = rotations_between(sources, target, half_turn_axis=(1.0, 0.0, 0.0))
    np.testing.assert_allclose(
        np.einsum("mab,mb->ma", r, sources), np.tile(target, (100, 1)), atol=1e-9
    )
    np.testing.assert_allclose(np.linalg.det(r), 1.0)
    np.testing.assert_allclose(r[0], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r[1], np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    # the shortest arc: the rotation axis is perpendicular to both vectors
    angle = np.arccos(np.clip(sources[5] @ target, -1, 1))
    assert np.isclose(np.arccos((np.trace(r[5]) - 1) / 2), angle)
    default = rotations_between([0.0, 0.0, -1.0], target)
    np.testing.assert_allclose(default @ [0.0, 0.0, -1.0], target, atol=1e-12)


def test_rotation_with_z_keeps_the_hint_in_the_xz_plane() -> None:
    r = rotation_with_z([0.0, 1.0, 0.0], [1.0, 1.0, 0.0])
    np.testing.assert_allclose(r, [[1, 0, 0], [0, 0, 1], [0, -1, 0]], atol=1e-12)
    with pytest.raises(ToolcogError, match="x hint"):
        rotation_with_z([0.0, 0.0, 1.0], [0.0, 0.0, 2.0])


def test_rot2_takes_a_batch_of_angles() -> None:
    angles = np.array([0.0, 0.5, -2.0])
    batch = rot2(angles)
    assert batch.shape == (3, 2, 2)
    for a, r in zip(angles, batch, strict=True):
        np.testing.assert_allclose(r, SE2(0.0, 0.0, a).rotation)
        np.testing.assert_allclose(r @ [1.0, 0.0], [np.cos(a), np.sin(a)])
