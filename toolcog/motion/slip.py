"""Slip of a held tool: how far its pose in the hand frame moved from a reference.

``T_hand_tool = T_world_hand^-1 T_world_tool``; the slip between two such poses is the
distance [mm] a reference point on the tool moved in the hand frame and the angle [deg] of
the relative rotation. The reference point is the tool frame's origin unless one is given
(e.g. the functionality point, where slip matters for the task).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from toolcog.kinematics.poses import SE3


def in_hand_pose(T_world_hand: SE3, T_world_tool: SE3) -> SE3:
    """``T_hand_tool``: the tool's pose in the hand frame."""
    return T_world_hand.inverse() @ T_world_tool


@dataclass(frozen=True)
class Slip:
    """Pose change of a tool in the hand: translation [mm] and rotation [deg]."""

    mm: float
    deg: float

    def worst(self, other: Slip) -> Slip:
        """The larger of each component."""
        return Slip(max(self.mm, other.mm), max(self.deg, other.deg))


NO_SLIP = Slip(0.0, 0.0)


def slip_between(
    T_hand_tool_ref: SE3, T_hand_tool: SE3, point_tool: ArrayLike = (0.0, 0.0, 0.0)
) -> Slip:
    """Slip from ``T_hand_tool_ref`` to ``T_hand_tool`` of ``point_tool`` (3,) [m, tool
    frame]."""
    p = np.asarray(point_tool, dtype=float)
    moved = T_hand_tool.apply(p) - T_hand_tool_ref.apply(p)
    R = T_hand_tool_ref.rotation.T @ T_hand_tool.rotation
    angle = float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))
    return Slip(1e3 * float(np.linalg.norm(moved)), float(np.degrees(angle)))
