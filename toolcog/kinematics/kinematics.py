"""Forward kinematics, Jacobians, manipulability and joint limits over a :class:`RobotModel`.

Free functions over (robot, q), as Pinocchio's algorithms are over (model, data, q). They
use the ``pin.Data`` cached in ``robot.data``: calls are NOT thread-safe (one data per
model, overwritten by every call).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_model import RobotModel

Frame = str | int


def check_configuration(robot: RobotModel, q: ArrayLike) -> FloatArray:
    """``q`` as a float array (nq,); a ValueError names a bad shape or non-finite entry."""
    arr = np.asarray(q, dtype=float)
    if arr.shape != (robot.nq,):
        raise ValueError(f"{robot.name}: q must have shape ({robot.nq},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{robot.name}: q must be finite, got {arr}")
    return arr


def resolve_frame(robot: RobotModel, frame: Frame) -> int:
    """Frame index from a name or an index (checked)."""
    if isinstance(frame, str):
        return robot.frame_id(frame)
    index = int(frame)
    if not 0 <= index < robot.model.nframes:
        raise ValueError(
            f"{robot.name}: frame index {index} out of range [0, {robot.model.nframes})"
        )
    return index


def se3_from_pin(placement: pin.SE3) -> SE3:
    return SE3(np.array(placement.rotation), np.array(placement.translation))


def se3_to_pin(pose: SE3) -> pin.SE3:
    return pin.SE3(np.array(pose.rotation), np.array(pose.translation))


def forward_kinematics(robot: RobotModel, q: ArrayLike, frame: Frame) -> SE3:
    """Pose ``T_world_frame`` of ``frame`` at configuration ``q`` (world = model root)."""
    qa = check_configuration(robot, q)
    fid = resolve_frame(robot, frame)
    pin.framesForwardKinematics(robot.model, robot.data, qa)
    return se3_from_pin(robot.data.oMf[fid])


def frame_jacobian(robot: RobotModel, q: ArrayLike, frame: Frame) -> FloatArray:
    """Jacobian (6, nv) of ``frame`` in LOCAL_WORLD_ALIGNED: rows (v [m/s], w [rad/s]).

    Linear velocity of the frame's origin and angular velocity, both in world axes.
    """
    qa = check_configuration(robot, q)
    fid = resolve_frame(robot, frame)
    jac = pin.computeFrameJacobian(
        robot.model, robot.data, qa, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    return np.array(jac)


def manipulability(jacobian: ArrayLike) -> float:
    """Yoshikawa's measure squared, det(J J^T), of a Jacobian (m, n)."""
    j = np.asarray(jacobian, dtype=float)
    if j.ndim != 2:
        raise ValueError(f"manipulability needs a 2-D Jacobian, got shape {j.shape}")
    return float(np.linalg.det(j @ j.T))


def within_limits(robot: RobotModel, q: ArrayLike, tol: float = 0.0) -> bool:
    """Whether ``lower - tol <= q <= upper + tol`` holds for every joint."""
    qa = check_configuration(robot, q)
    return bool(np.all(qa >= robot.lower - tol) and np.all(qa <= robot.upper + tol))


def clamp_to_limits(robot: RobotModel, q: ArrayLike) -> FloatArray:
    """``q`` clipped into the joint limits, (nq,)."""
    qa = check_configuration(robot, q)
    return np.clip(qa, robot.lower, robot.upper)
