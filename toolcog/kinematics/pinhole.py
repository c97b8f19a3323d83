"""The pinhole camera model: intrinsics, projection, back-projection, depth images to points.

Camera-axis convention: the *optical* frame (OpenCV): x right, y down, z forward along the
view axis; units metres and pixels. Pixel (u, v) is (column, row); it covers
[u, u+1) x [v, v+1), so its centre is at (u + 0.5, v + 0.5). A pose ``T_world_optical``
places the optical frame in the world. Pure numpy: no renderer, no SAPIEN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray, unit_vector, unit_vectors


@dataclass(frozen=True)
class Pinhole:
    """Intrinsics of an image ``width`` x ``height`` [px]: focal lengths ``fx``, ``fy`` [px]
    and principal point ``cx``, ``cy`` [px] (optical frame, see the module docstring)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ToolcogError(
                f"pinhole image must be at least 1x1 px, got {self.width}x{self.height}"
            )
        if not (self.fx > 0 and self.fy > 0 and np.isfinite([self.cx, self.cy]).all()):
            raise ToolcogError(
                f"pinhole needs positive focal lengths, got fx={self.fx}, fy={self.fy}"
            )

    @staticmethod
    def from_fov(width: int, height: int, fov_y: float) -> Pinhole:
        """Square pixels, the principal point at the image centre, vertical field of view
        ``fov_y`` [rad]."""
        if not 0 < fov_y < np.pi:
            raise ToolcogError(f"vertical field of view must be in (0, pi) rad, got {fov_y}")
        f = 0.5 * height / float(np.tan(0.5 * fov_y))
        return Pinhole(width, height, f, f, 0.5 * width, 0.5 * height)

    @staticmethod
    def from_matrix(K: ArrayLike, width: int, height: int) -> Pinhole:
        """From a (3, 3) intrinsic matrix [px] (no skew)."""
        k = np.asarray(K, dtype=float)
        if k.shape != (3, 3):
            raise ToolcogError(f"an intrinsic matrix is (3, 3), got {k.shape}")
        return Pinhole(
            width, height, float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2])
        )

    @property
    def K(self) -> FloatArray:
        """The (3, 3) intrinsic matrix [px]."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, points: ArrayLike) -> FloatArray:
        """Image coordinates (n, 2) [px] of points (n, 3) in the optical frame [m] (z > 0)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        u = self.fx * p[:, 0] / p[:, 2] + self.cx
        v = self.fy * p[:, 1] / p[:, 2] + self.cy
        return np.stack([u, v], axis=1)

    def back_project(self, pixels: ArrayLike, depth: ArrayLike) -> FloatArray:
        """Points (n, 3) in the optical frame [m] at image coordinates (n, 2) [px] and depth
        (n,) along the optical axis [m]."""
        uv = np.asarray(pixels, dtype=float).reshape(-1, 2)
        z = np.asarray(depth, dtype=float).reshape(-1)
        return np.stack(
            [(uv[:, 0] - self.cx) / self.fx * z, (uv[:, 1] - self.cy) / self.fy * z, z], axis=1
        )

    def in_image(self, pixels: ArrayLike) -> np.ndarray:
        """Whether each image coordinate (n, 2) [px] falls inside the image, (n,) bool."""
        uv = np.asarray(pixels, dtype=float).reshape(-1, 2)
        return (
            (uv[:, 0] >= 0) & (uv[:, 0] < self.width) & (uv[:, 1] >= 0) & (uv[:, 1] < self.height)
        )

    def pixel_centres(self) -> FloatArray:
        """Image coordinates (height * width, 2) [px] of every pixel centre, row by row."""
        uu, vv = np.meshgrid(np.arange(self.width) + 0.5, np.arange(self.height) + 0.5)
        return np.stack([uu.reshape(-1), vv.reshape(-1)], axis=1)

    def pixel_rays(self) -> FloatArray:
        """Unit ray directions (height * width, 3) through every pixel centre, row by row,
        optical frame."""
        rays = self.back_project(self.pixel_centres(), np.ones(self.width * self.height))
        return unit_vectors(rays, "pixel ray")

    def depth_to_points(self, depth: ArrayLike) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """The points (n, 3) in the optical frame [m] of a (height, width) depth image along
        the optical axis [m] (0 where nothing was seen), with their rows and columns (n,)."""
        d = np.asarray(depth, dtype=float)
        if d.shape != (self.height, self.width):
            raise ToolcogError(
                f"depth image is {d.shape}, the camera's is {(self.height, self.width)}"
            )
        v, u = np.nonzero(d > 0)
        pixels = np.stack([u + 0.5, v + 0.5], axis=1)
        return self.back_project(pixels, d[v, u]), v, u


def look_at_optical(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> SE3:
    """``T_world_optical`` of a camera at ``eye`` looking at ``target`` (world [m]): z towards
    the target, x to the right of it and y downwards with respect to ``up``."""
    e = np.asarray(eye, dtype=float)
    forward = np.asarray(target, dtype=float) - e
    if np.linalg.norm(forward) < 1e-9:
        raise ToolcogError("look_at: eye and target coincide")
    z = unit_vector(forward, "view direction")
    right = np.cross(z, np.asarray(up, dtype=float))
    if np.linalg.norm(right) < 1e-9:
        raise ToolcogError("look_at: the up vector is parallel to the view direction")
    x = unit_vector(right, "camera x axis")
    return SE3(np.column_stack([x, np.cross(z, x), z]), e)
