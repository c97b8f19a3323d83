"""RGBD camera frames as plain data, the depth sensor's noise, and frames to world clouds.

A :class:`CameraFrame` is what a camera delivers (a simulated one in :mod:`toolcog.sim`, a
real one, or one off the bus: :mod:`toolcog.messages.sim` converts an
:class:`~toolcog.messages.sensors.RgbdFrame`): colour,
depth along the optical axis [m], the pinhole intrinsics ``K`` and the optical frame's
pose ``T_world_camera`` (OpenCV: x right, y down, z forward; model and back-projection as
:mod:`toolcog.kinematics.pinhole`). Pure numpy: no renderer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.pinhole import Pinhole
from toolcog.kinematics.poses import SE3, FloatArray


@dataclass(frozen=True)
class CameraFrame:
    """One RGBD frame.

    Fields:
        name: camera name.
        rgb: (H, W, 3) uint8 colour image.
        depth: (H, W) float32 depth along the optical axis [m]; 0 where nothing was seen.
        K: (3, 3) pinhole intrinsics [px].
        T_world_camera: optical frame in the world.
    """

    name: str
    rgb: np.ndarray
    depth: np.ndarray
    K: FloatArray
    T_world_camera: SE3

    @property
    def pinhole(self) -> Pinhole:
        """The camera's intrinsics and image size."""
        height, width = self.depth.shape
        return Pinhole.from_matrix(self.K, width, height)

    def point_cloud(
        self, rng: np.random.Generator | None = None, depth_noise: float = 0.0
    ) -> tuple[FloatArray, np.ndarray]:
        """Points (n, 3) in the world frame [m] and their colours (n, 3) uint8.

        Args:
            rng: generator for the depth noise (needed when ``depth_noise`` > 0).
            depth_noise: standard deviation of Gaussian noise added to the depth [m].
        """
        points, v, u = self.pinhole.depth_to_points(self.depth)
        if depth_noise > 0:
            if rng is None:
                raise ToolcogError("depth noise needs a random generator")
            noise = rng.normal(0.0, depth_noise, size=self.depth.shape)[v, u]
            # a point moves along its pixel's ray, in proportion to its depth
            points = points * ((points[:, 2] + noise) / points[:, 2])[:, None]
        return self.T_world_camera.apply(points), self.rgb[v, u]


def with_depth_noise(frame: CameraFrame, rng: np.random.Generator, sigma: float) -> CameraFrame:
    """``frame`` as a depth sensor with Gaussian noise of ``sigma`` [m] delivers it: each
    seen pixel's depth moved by its own draw (float32, as the sensor's image), unseen
    pixels left at 0. Draws a whole image of noise from ``rng``, as
    :meth:`CameraFrame.point_cloud` does, so both consume the generator alike."""
    if sigma < 0 or not np.isfinite(sigma):
        raise ToolcogError(f"depth noise must be a finite sigma >= 0 [m], got {sigma}")
    if sigma == 0:
        return frame
    noise = rng.normal(0.0, sigma, size=frame.depth.shape)
    seen = frame.depth > 0
    depth = np.where(seen, frame.depth + noise, 0.0)
    # a draw past the camera (about 50 sigma at the 5 cm near plane) would be unseen
    depth = np.where(depth > 0, depth, 0.0).astype(np.float32)
    return CameraFrame(frame.name, frame.rgb, depth, frame.K, frame.T_world_camera)


@dataclass(frozen=True)
class ViewCloud:
    """A camera's view as a world-frame cloud: points (N, 3) [m], colours (N, 3) RGB in
    [0, 1], and the camera's optical centre (3,) [m] (the viewpoint for normals)."""

    points: FloatArray
    colours: FloatArray
    viewpoint: FloatArray


def frame_cloud(frame: CameraFrame) -> ViewCloud:
    """``frame``'s depth back-projected into the world, with its pixels' colours."""
    points, rgb = frame.point_cloud()
    return ViewCloud(points, rgb.astype(float) / 255.0, frame.T_world_camera.translation)
