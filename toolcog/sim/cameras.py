"""RGBD cameras: specs, rendering, and depth images to world-frame point clouds.

Conventions: a camera *body* frame (SAPIEN's) has x forward along the view axis, y left,
z up. ``CameraFrame.T_world_camera`` is the *optical* frame (OpenCV: x right, y down,
z forward), which goes with the pinhole intrinsics ``K`` (the model, and the back-projection
of depth to points, are :mod:`toolcog.kinematics.pinhole`'s). The frame itself,
:class:`~toolcog.perception.camera_frames.CameraFrame`, is plain data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.pinhole import Pinhole, look_at_optical
from toolcog.kinematics.poses import SE3
from toolcog.perception.camera_frames import CameraFrame

# Optical axes (x right, y down, z forward) expressed in the body frame (x fwd, y left, z up).
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
# OpenGL camera axes (x right, y up, z backward) in the optical frame.
R_OPTICAL_GL = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class CameraSpec:
    """A camera: image size [px], vertical field of view [rad], clip planes [m], and either
    a fixed body pose ``T_world_camera`` (body convention) or a robot link to ride on."""

    name: str
    width: int = 320
    height: int = 240
    fovy: float = float(np.deg2rad(58.0))
    near: float = 0.05
    far: float = 5.0
    pose: SE3 | None = None
    mount_link: str | None = None

    def __post_init__(self) -> None:
        if (self.pose is None) == (self.mount_link is None):
            raise ToolcogError(f"camera {self.name!r} needs exactly one of pose and mount_link")
        if (
            self.width < 1
            or self.height < 1
            or not 0 < self.fovy < np.pi
            or not 0 < self.near < self.far
        ):
            raise ToolcogError(
                f"camera {self.name!r}: bad image size, field of view or clip planes"
            )

    @property
    def pinhole(self) -> Pinhole:
        """The intrinsics this camera renders with (square pixels, centred)."""
        return Pinhole.from_fov(self.width, self.height, self.fovy)


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> SE3:
    """Body pose (x forward, y left, z up) of a camera at ``eye`` looking at ``target``."""
    return look_at_optical(eye, target, up) @ SE3(R_BODY_OPTICAL.T, np.zeros(3))


def capture(camera: sapien.render.RenderCameraComponent) -> CameraFrame:
    """Render ``camera`` (call ``scene.update_render()`` first) into a :class:`CameraFrame`."""
    camera.take_picture()
    rgba = camera.get_picture("Color")
    position = camera.get_picture("Position")  # (H, W, 4): OpenGL camera coordinates
    rgb = (np.clip(rgba[..., :3], 0.0, 1.0) * 255).astype(np.uint8)
    seen = position[..., 3] < 1.0
    depth = np.where(seen, -position[..., 2], 0.0).astype(np.float32)
    model = np.asarray(camera.get_model_matrix(), dtype=float)  # T_world_gl
    T_world_gl = SE3(model[:3, :3], model[:3, 3])
    T_world_optical = T_world_gl @ SE3(R_OPTICAL_GL.T, np.zeros(3))
    K = np.asarray(camera.get_intrinsic_matrix(), dtype=float)
    return CameraFrame(camera.name, rgb, depth, K, T_world_optical)
