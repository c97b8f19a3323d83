"""Rigid transforms with the frames in their names.

Convention (as in mink / Pinocchio): a variable ``T_a_b`` is the pose of frame ``b``
expressed in frame ``a``; it maps coordinates in ``b`` to coordinates in ``a``. So
``T_world_tool @ T_tool_grasp`` is ``T_world_grasp``. Units: metres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolcog.errors import ToolcogError

FloatArray = NDArray[np.float64]


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Wrap angles [rad] to [-pi, pi)."""
    a = np.asarray(angle, dtype=float)
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def unit_vector(vector: ArrayLike, what: str = "direction") -> FloatArray:
    """``vector`` (3,) scaled to unit length; a ToolcogError naming ``what`` when it is zero
    or not finite."""
    v = np.asarray(vector, dtype=float).reshape(-1)
    norm = float(np.linalg.norm(v))
    if v.shape != (3,) or not norm > 0 or not np.all(np.isfinite(v)):
        raise ToolcogError(f"{what} must be a finite non-zero 3-vector, got {v.tolist()}")
    return v / norm


def unit_vectors(vectors: ArrayLike, what: str = "direction") -> FloatArray:
    """Each row of ``vectors`` (..., d) scaled to unit length; a ToolcogError naming ``what``
    when one is zero or not finite."""
    v = np.asarray(vectors, dtype=float)
    norms = np.linalg.norm(v, axis=-1, keepdims=True)
    if not (np.all(norms > 0) and np.all(np.isfinite(v))):
        raise ToolcogError(f"every {what} must be finite and non-zero")
    return v / norms


def skew(vectors: ArrayLike) -> FloatArray:
    """The cross-product matrices (..., 3, 3) of ``vectors`` (..., 3): skew(a) @ b = a × b."""
    v = np.asarray(vectors, dtype=float)
    k = np.zeros((*v.shape[:-1], 3, 3))
    k[..., 0, 1], k[..., 0, 2] = -v[..., 2], v[..., 1]
    k[..., 1, 0], k[..., 1, 2] = v[..., 2], -v[..., 0]
    k[..., 2, 0], k[..., 2, 1] = -v[..., 1], v[..., 0]
    return k


def rotations_about(axes: ArrayLike, angles: ArrayLike) -> FloatArray:
    """Rotations (..., 3, 3) by ``angles`` (...,) [rad] about the unit ``axes`` (..., 3),
    right-handed (Rodrigues' formula); axes and angles broadcast against each other."""
    angle = np.asarray(angles, dtype=float)
    axis = np.broadcast_to(np.asarray(axes, dtype=float), (*angle.shape, 3))
    angle = np.broadcast_to(angle, axis.shape[:-1])
    k = skew(axis)
    sin, one_minus_cos = np.sin(angle)[..., None, None], (1.0 - np.cos(angle))[..., None, None]
    return np.eye(3) + sin * k + one_minus_cos * (k @ k)


def rotation_x(angle: float) -> FloatArray:
    """The (3, 3) rotation by ``angle`` [rad] about x."""
    return rotations_about((1.0, 0.0, 0.0), angle)


def rotation_y(angle: float) -> FloatArray:
    """The (3, 3) rotation by ``angle`` [rad] about y."""
    return rotations_about((0.0, 1.0, 0.0), angle)


def rotation_z(angle: float) -> FloatArray:
    """The (3, 3) rotation by ``angle`` [rad] about z."""
    return rotations_about((0.0, 0.0, 1.0), angle)


def rotation_with_z(z_axis: ArrayLike, x_hint: ArrayLike) -> FloatArray:
    """The rotation (3, 3) whose z column is the unit ``z_axis`` (3,) and whose x column is
    the part of ``x_hint`` (3,) across it, made unit; y completes a right-handed frame."""
    z = np.asarray(z_axis, dtype=float)
    hint = np.asarray(x_hint, dtype=float)
    x = unit_vector(hint - (hint @ z) * z, "x hint across the z axis")
    return np.column_stack([x, np.cross(z, x), z])


def rotations_between(
    sources: ArrayLike, targets: ArrayLike, half_turn_axis: ArrayLike | None = None
) -> FloatArray:
    """Shortest-arc rotations (..., 3, 3) turning each unit ``sources`` (..., 3) onto the unit
    ``targets`` (..., 3) (they broadcast). Where the two are opposite the arc is not unique:
    half a turn about ``half_turn_axis`` (3,), a unit vector perpendicular to both (default:
    the first of :func:`plane_axes` of the source)."""
    a, b = np.broadcast_arrays(np.asarray(sources, dtype=float), np.asarray(targets, dtype=float))
    cross = np.cross(a, b)
    s = np.linalg.norm(cross, axis=-1)
    c = np.einsum("...i,...i->...", a, b)
    parallel = s < 1e-9
    fallback = plane_axes(a)[0] if half_turn_axis is None else np.asarray(half_turn_axis, float)
    axis = np.where(parallel[..., None], fallback, cross / np.maximum(s, 1e-12)[..., None])
    return rotations_about(axis, np.arctan2(np.where(parallel, 0.0, s), c))


def plane_axes(normals: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors u, v (..., 3) spanning the plane across each unit normal (..., 3):
    u = n × x (n × y when n is near x), v = n × u, so (u, v, n) is right-handed."""
    n = np.asarray(normals, dtype=float)
    near_x = (np.abs(n[..., 0]) >= 0.9)[..., None]
    helper = np.where(near_x, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    u = unit_vectors(np.cross(n, helper), "plane axis")
    return u, np.cross(n, u)


def rot2(theta: ArrayLike) -> FloatArray:
    """2x2 rotation matrices (..., 2, 2) of angles ``theta`` (...,) [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


@dataclass(frozen=True)
class SE2:
    """A planar rigid transform: translation ``(x, y)`` [m] and rotation ``theta`` [rad].

    The theta is kept wrapped to [-pi, pi).
    """

    x: float
    y: float
    theta: float

    def __post_init__(self) -> None:
        values = (self.x, self.y, self.theta)
        if not all(np.isfinite(values)):
            raise ValueError(f"SE2 needs finite values, got {values}")
        object.__setattr__(self, "theta", float(wrap_angle(self.theta)))

    @staticmethod
    def identity() -> SE2:
        return SE2(0.0, 0.0, 0.0)

    @staticmethod
    def from_matrix(matrix: ArrayLike) -> SE2:
        """From a 3x3 homogeneous matrix."""
        m = np.asarray(matrix, dtype=float)
        if m.shape != (3, 3):
            raise ValueError(f"SE2.from_matrix needs a (3, 3) matrix, got {m.shape}")
        return SE2(m[0, 2], m[1, 2], float(np.arctan2(m[1, 0], m[0, 0])))

    @property
    def translation(self) -> FloatArray:
        return np.array([self.x, self.y])

    @property
    def rotation(self) -> FloatArray:
        return rot2(self.theta)

    def as_matrix(self) -> FloatArray:
        """3x3 homogeneous matrix."""
        m = np.eye(3)
        m[:2, :2] = self.rotation
        m[:2, 2] = self.translation
        return m

    def inverse(self) -> SE2:
        r_t = self.rotation.T
        t = -r_t @ self.translation
        return SE2(t[0], t[1], -self.theta)

    def __matmul__(self, other: SE2) -> SE2:
        t = self.rotation @ other.translation + self.translation
        return SE2(t[0], t[1], self.theta + other.theta)

    def apply(self, points: ArrayLike) -> FloatArray:
        """Map points (..., 2) from this transform's child frame to its parent frame."""
        p = np.asarray(points, dtype=float)
        return p @ self.rotation.T + self.translation

    def apply_direction(self, vectors: ArrayLike) -> FloatArray:
        """Rotate direction vectors (..., 2) without translating them."""
        return np.asarray(vectors, dtype=float) @ self.rotation.T


@dataclass(frozen=True)
class SE3:
    """A rigid transform in 3D: rotation matrix ``rotation`` (3, 3) and ``translation`` (3,) [m]."""

    rotation: FloatArray
    translation: FloatArray

    def __post_init__(self) -> None:
        r = np.asarray(self.rotation, dtype=float).reshape(3, 3)
        t = np.asarray(self.translation, dtype=float).reshape(3)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(t))):
            raise ValueError("SE3 needs finite values")
        if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise ValueError("SE3 rotation is not a proper rotation matrix")
        r.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "translation", t)

    @staticmethod
    def identity() -> SE3:
        return SE3(np.eye(3), np.zeros(3))

    @staticmethod
    def from_matrix(matrix: ArrayLike) -> SE3:
        """From a 4x4 homogeneous matrix."""
        m = np.asarray(matrix, dtype=float)
        if m.shape != (4, 4):
            raise ValueError(f"SE3.from_matrix needs a (4, 4) matrix, got {m.shape}")
        return SE3(m[:3, :3], m[:3, 3])

    @staticmethod
    def from_translation(xyz: ArrayLike) -> SE3:
        return SE3(np.eye(3), np.asarray(xyz, dtype=float))

    def as_matrix(self) -> FloatArray:
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.translation
        return m

    def inverse(self) -> SE3:
        r_t = self.rotation.T
        return SE3(r_t, -r_t @ self.translation)

    def __matmul__(self, other: SE3) -> SE3:
        return SE3(
            self.rotation @ other.rotation, self.rotation @ other.translation + self.translation
        )

    def apply(self, points: ArrayLike) -> FloatArray:
        """Map points (..., 3) from this transform's child frame to its parent frame."""
        p = np.asarray(points, dtype=float)
        return p @ self.rotation.T + self.translation

    def apply_direction(self, vectors: ArrayLike) -> FloatArray:
        return np.asarray(vectors, dtype=float) @ self.rotation.T
