"""The 3-DoF planar arm of paper Sec. 4.5, as the planar search sees it (from its URDF)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolcog.kinematics.planar_ik import planar3_manipulability
from toolcog.kinematics.poses import FloatArray


@dataclass(frozen=True)
class PlanarArm:
    """The 3-DoF planar arm: link lengths (3,) [m], joint limits (3,) [rad] and the half-widths
    (3,) [m] of the links' collision shapes (capsules of those radii in the plane)."""

    lengths: FloatArray
    lower: FloatArray
    upper: FloatArray
    link_radii: FloatArray

    @staticmethod
    def from_urdf(name: str = "planar3") -> PlanarArm:
        """Read everything from ``robots/<name>/<name>.urdf`` through Pinocchio (and Coal)."""
        from toolcog.kinematics.planar_ik import planar3_lengths
        from toolcog.kinematics.robot_model import load_robot

        robot = load_robot(name)
        radii = np.zeros(3)
        for geometry in robot.collision_model.geometryObjects:
            joint = geometry.parentJoint
            if 1 <= joint <= 3:
                shape = geometry.geometry
                # in-plane half-width: a cylinder's radius, a box's half side across the link
                half = float(shape.radius) if hasattr(shape, "radius") else float(shape.halfSide[1])
                radii[joint - 1] = max(radii[joint - 1], half)
        return PlanarArm(
            planar3_lengths(robot), np.array(robot.lower), np.array(robot.upper), radii
        )

    @property
    def max_manipulability(self) -> float:
        """max over q of det(JJ^T) [m^4], reached with the elbow at a right angle."""
        return float(planar3_manipulability(np.array([0.0, np.pi / 2, 0.0]), self.lengths))


def joint_positions(q: FloatArray, lengths: FloatArray) -> FloatArray:
    """Base, elbow, wrist and tip positions (..., 4, 2) [m] of configurations q (..., 3)."""
    angles = np.cumsum(q, axis=-1)
    steps = np.stack([np.cos(angles), np.sin(angles)], axis=-1) * lengths[:, None]  # (..., 3, 2)
    points = np.cumsum(steps, axis=-2)
    base = np.zeros((*q.shape[:-1], 1, 2))
    return np.concatenate([base, points], axis=-2)
