"""Conversions between SAPIEN poses and toolcog's :class:`SE3`."""

from __future__ import annotations

import numpy as np
import sapien

from toolcog.kinematics.poses import SE3


def se3_from_sapien(pose: sapien.Pose) -> SE3:
    """SE3 from a SAPIEN pose (float32 inside SAPIEN; re-orthonormalised here)."""
    m = np.asarray(pose.to_transformation_matrix(), dtype=float)
    u, _, vt = np.linalg.svd(m[:3, :3])
    return SE3(u @ vt, m[:3, 3])


def sapien_from_se3(pose: SE3) -> sapien.Pose:
    return sapien.Pose(pose.as_matrix().astype(np.float32))
