"""Closed-form kinematics of the 3-DoF planar arm (paper Sec. 4.5), vectorised over poses.

Frames: the arm moves in the world x-y plane, base at the origin; the end-effector pose is
``(x, y, phi)`` of the ``ee`` frame: its origin [m] and the angle [rad] of its x axis
(along link 3) from the world x axis. ``lengths = (l1, l2, l3)`` [m].

    x   = l1 cos q1 + l2 cos(q1 + q2) + l3 cos(q1 + q2 + q3)
    y   = l1 sin q1 + l2 sin(q1 + q2) + l3 sin(q1 + q2 + q3)
    phi = q1 + q2 + q3

Every function takes arrays with any leading shape ``(...)`` and loops over nothing.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray, wrap_angle
from toolcog.kinematics.robot_model import RobotModel

# A wrist point this far [in cos(q2)] outside the annulus still counts as reachable, so that
# fk -> ik of a fully stretched arm is not lost to rounding.
_COS_TOL = 1e-12


def _lengths(lengths: ArrayLike) -> tuple[float, float, float]:
    # Scalar checks: this runs on every call of the hot-loop functions below.
    try:
        values = np.asarray(lengths, dtype=float)
    except (TypeError, ValueError):
        values = np.full(1, np.nan)
    l1, l2, l3 = values.tolist() if values.shape == (3,) else (math.nan,) * 3
    if not (0.0 < l1 < math.inf and 0.0 < l2 < math.inf and 0.0 < l3 < math.inf):
        raise ValueError(f"planar3 lengths must be 3 positive finite numbers [m], got {lengths!r}")
    return l1, l2, l3


def _joints(q: ArrayLike) -> FloatArray:
    arr = np.asarray(q, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"planar3 q must have shape (..., 3), got {arr.shape}")
    return arr


def planar3_fk(q: ArrayLike, lengths: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """End-effector pose of joint angles ``q`` (..., 3) [rad].

    Returns ``(x, y, phi)``, each of shape (...): position [m] and heading [rad] wrapped to
    [-pi, pi).
    """
    qa = _joints(q)
    l1, l2, l3 = _lengths(lengths)
    a1 = qa[..., 0]
    a12 = a1 + qa[..., 1]
    a123 = a12 + qa[..., 2]
    x = l1 * np.cos(a1) + l2 * np.cos(a12) + l3 * np.cos(a123)
    y = l1 * np.sin(a1) + l2 * np.sin(a12) + l3 * np.sin(a123)
    return x, y, wrap_angle(a123)


def planar3_ik(
    x: ArrayLike, y: ArrayLike, phi: ArrayLike, lengths: ArrayLike
) -> tuple[FloatArray, np.ndarray]:
    """Analytic inverse kinematics of the ``ee`` pose ``(x, y, phi)`` [m, m, rad].

    Inputs broadcast to a common shape (...). Returns:
        q: (..., 2, 3) joint angles [rad] of the two elbow branches; branch 0 has
            q2 >= 0, branch 1 has q2 <= 0. q1 and q3 are wrapped to [-pi, pi); q2 lies in
            [-pi, pi] (it is +-pi only for a fully folded arm).
        ok: (..., 2) bool, whether the wrist point is reachable. Where it is not, ``q`` is
            finite but meaningless. Joint limits are not applied.
    """
    l1, l2, l3 = _lengths(lengths)
    xa = np.asarray(x, dtype=float)
    ya = np.asarray(y, dtype=float)
    pa = np.asarray(phi, dtype=float)
    # Wrist = the joint3 axis, l3 back from the tip along the gripper.
    wx = xa - l3 * np.cos(pa)
    wy = ya - l3 * np.sin(pa)
    wx, wy, pa = np.broadcast_arrays(wx, wy, pa)
    c2 = (wx * wx + wy * wy - (l1 * l1 + l2 * l2)) / (2.0 * l1 * l2)
    reachable = np.abs(c2) <= 1.0 + _COS_TOL
    c2 = np.minimum(np.maximum(c2, -1.0), 1.0)
    s2 = np.sqrt(1.0 - c2 * c2)  # sin q2 of branch 0 (q2 >= 0)
    base = np.arctan2(wy, wx)
    # Elbow offset angle of branch 0; branch 1 (-q2) mirrors it.
    offset = np.arctan2(l2 * s2, l1 + l2 * c2)

    q = np.empty((*wx.shape, 2, 3))
    q2 = np.arccos(c2)
    q[..., 0, 1] = q2
    q[..., 1, 1] = -q2
    q[..., 0, 0] = base - offset
    q[..., 1, 0] = base + offset
    q[..., :, 2] = pa[..., None] - q[..., :, 0] - q[..., :, 1]
    # Wrap q1, q3 to [-pi, pi) in place.
    ends = q[..., ::2]
    ends += np.pi
    np.mod(ends, 2.0 * np.pi, out=ends)
    ends -= np.pi
    ok = np.empty((*wx.shape, 2), dtype=bool)
    ok[...] = reachable[..., None]
    return q, ok


def planar3_manipulability(q: ArrayLike, lengths: ArrayLike) -> FloatArray:
    """det(J J^T) (...) of the 3x3 Jacobian of (x, y, phi) at ``q`` (..., 3).

    Closed form: det J = l1 l2 sin q2, so det(J J^T) = (l1 l2 sin q2)^2 [m^4].
    """
    qa = _joints(q)
    l1, l2, _ = _lengths(lengths)
    return (l1 * l2 * np.sin(qa[..., 1])) ** 2


def planar3_lengths(robot: RobotModel) -> FloatArray:
    """Link lengths (3,) [m] read from the robot's URDF: the joint2 and joint3 offsets and the
    ``ee`` frame offset on link 3.

    Raises ToolcogError if the model is not a 3-revolute-about-z chain whose links lie along
    their x axes (the shape the closed form assumes).
    """
    model = robot.model
    if model.njoints != 4 or any(model.joints[i].shortname() != "JointModelRZ" for i in (1, 2, 3)):
        raise ToolcogError(f"{robot.name} is not a planar 3R arm (3 revolute joints about z)")
    if model.parents[2] != 1 or model.parents[3] != 2:
        raise ToolcogError(f"{robot.name}: joints 1-3 are not one serial chain")
    ee = model.frames[robot.frame_id("ee")]
    if ee.parentJoint != 3:
        raise ToolcogError(f"{robot.name}: frame 'ee' is not on joint3")
    offsets: list[pin.SE3] = [model.jointPlacements[2], model.jointPlacements[3], ee.placement]
    lengths = []
    for name, placement in zip(("joint2", "joint3", "ee"), offsets, strict=True):
        t = np.array(placement.translation)
        if not (
            np.allclose(placement.rotation, np.eye(3), atol=1e-9)
            and abs(t[1]) < 1e-9
            and abs(t[2]) < 1e-9
            and t[0] > 0.0
        ):
            raise ToolcogError(
                f"{robot.name}: {name} must sit along the previous link's +x axis with no "
                f"rotation, got translation {t.tolist()}"
            )
        lengths.append(float(t[0]))
    j1 = model.jointPlacements[1]
    if not (
        np.allclose(j1.translation, 0.0, atol=1e-12)
        and np.allclose(j1.rotation, np.eye(3), atol=1e-9)
    ):
        raise ToolcogError(f"{robot.name}: joint1 must sit at the origin, unrotated")
    return np.array(lengths)
