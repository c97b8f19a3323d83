"""Sensor messages: camera frames as raw arrays with their calibration."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field, model_validator

from toolcog.messages.arrays import ArraySpec
from toolcog.messages.codec import Message, register


@register
class RgbdFrame(Message):
    """One RGBD frame of a pinhole camera.

    ``T_world_camera`` is the camera pose in the world frame (4×4, metres), camera frame
    x right, y down, z forward (OpenCV); ``depth`` is the z distance along the optical axis
    [m], NaN where unknown.
    """

    MESSAGE_TYPE: ClassVar[str] = "RgbdFrame"
    MESSAGE_VERSION: ClassVar[int] = 1
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {
        "rgb": ArraySpec("u1", (None, None, 3)),
        "depth": ArraySpec("<f4", (None, None)),
        "K": ArraySpec("<f8", (3, 3)),
        "T_world_camera": ArraySpec("<f8", (4, 4)),
    }

    camera: str = Field(description="Camera name.")
    stamp_s: float = Field(description="Capture time [s, simulation clock].")
    seq: int = Field(ge=0, description="Frame counter of this camera.")
    rgb: np.ndarray = Field(description="Colour image, (H, W, 3) uint8.")
    depth: np.ndarray = Field(description="Depth image, (H, W) float32 [m].")
    K: np.ndarray = Field(description="Intrinsics [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] [px].")
    T_world_camera: np.ndarray = Field(description="Camera pose in the world frame, (4, 4) [m].")

    @model_validator(mode="after")
    def _same_size(self) -> RgbdFrame:
        if self.rgb.shape[:2] != self.depth.shape:
            raise ValueError(
                f"rgb {self.rgb.shape[:2]} and depth {self.depth.shape} differ in size"
            )
        return self
