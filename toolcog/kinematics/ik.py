"""Damped-least-squares inverse kinematics with joint limits, for any serial chain.

Error and Jacobian are both in LOCAL_WORLD_ALIGNED: the position error is
``p_target - p_frame`` in world axes [m], the rotation error ``log3(R_target R_frame^T)``
in world axes [rad]. Each step solves ``dq = J^T (J J^T + damping I)^-1 e``, caps its size,
integrates and clamps ``q`` into the joint limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from toolcog.kinematics.kinematics import Frame, check_configuration, resolve_frame
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_model import RobotModel

# Largest joint step per iteration [rad or m]: keeps the linearisation honest near
# singularities, where small damping allows big steps.
_MAX_STEP = 0.5


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`solve_ik`.

    Fields:
        q: best configuration found (nq,), inside the joint limits.
        success: both errors below ``tol`` (rotation ignored when position_only).
        position_error: distance of the frame from the target [m].
        rotation_error: angle between the frame and target orientations [rad].
        iterations: iterations run, summed over all attempts.
    """

    q: FloatArray
    success: bool
    position_error: float
    rotation_error: float
    iterations: int


def _errors(robot: RobotModel, fid: int, q: FloatArray, target: pin.SE3) -> FloatArray:
    pin.forwardKinematics(robot.model, robot.data, q)
    placement = pin.updateFramePlacement(robot.model, robot.data, fid)
    e = np.empty(6)
    e[:3] = target.translation - placement.translation
    e[3:] = pin.log3(target.rotation @ placement.rotation.T)
    return e


def _dls_step(jac: FloatArray, err: FloatArray, damping: float) -> FloatArray:
    return jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(jac.shape[0]), err)


def _finite_bounds(robot: RobotModel) -> tuple[FloatArray, FloatArray]:
    # Unbounded joints are sampled over one turn.
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return lo, hi


def _attempt(
    robot: RobotModel,
    fid: int,
    target: pin.SE3,
    q0: FloatArray,
    max_iters: int,
    tol: float,
    damping: float,
    position_only: bool,
) -> tuple[FloatArray, FloatArray, int]:
    model, data = robot.model, robot.data
    rows = slice(0, 3) if position_only else slice(0, 6)
    same_dims = model.nq == model.nv
    lo, hi = robot.lower, robot.upper
    q = np.clip(q0, lo, hi)
    e = _errors(robot, fid, q, target)
    iters = 0
    while iters < max_iters:
        if np.linalg.norm(e[:3]) < tol and (position_only or np.linalg.norm(e[3:]) < tol):
            break
        pin.computeJointJacobians(model, data, q)
        jac = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[rows]
        err = e[rows]
        # The rotation error is used as an angular velocity (first order in the step);
        # the iteration absorbs the difference.
        dq = _dls_step(jac, err, damping)
        # Joints pressed against a limit cannot help: drop them and solve again, so the
        # others slide along the limit instead of stalling there (needs q and dq to index
        # the same joints, i.e. no continuous joints).
        blocked = ((q <= lo) & (dq < 0.0)) | ((q >= hi) & (dq > 0.0)) if same_dims else None
        if blocked is not None and np.any(blocked):
            dq = _dls_step(np.where(blocked, 0.0, jac), err, damping)
        norm = np.linalg.norm(dq)
        if norm > _MAX_STEP:
            dq *= _MAX_STEP / norm
        q = np.clip(pin.integrate(model, q, dq), lo, hi)
        e = _errors(robot, fid, q, target)
        iters += 1
    return q, e, iters


def solve_ik(
    robot: RobotModel,
    frame: Frame,
    T_world_target: SE3,
    q0: ArrayLike,
    *,
    max_iters: int = 200,
    tol: float = 1e-4,
    damping: float = 1e-3,
    position_only: bool = False,
    rng: np.random.Generator | None = None,
    restarts: int = 0,
) -> IKResult:
    """Find ``q`` within the joint limits putting ``frame`` at ``T_world_target``.

    Args:
        robot: the robot.
        frame: frame name or index to place.
        T_world_target: target pose of the frame in the world.
        q0: first guess (nq,).
        max_iters: iterations per attempt.
        tol: success threshold for the position [m] and the rotation [rad] errors.
        damping: lambda added to J J^T [m^2] (regularises singular configurations).
        position_only: ignore the orientation.
        rng: generator for the restarts' random starting configurations (uniform in the
            limits); needed when ``restarts > 0``.
        restarts: extra attempts after a failed one.

    An unreachable target is not an error: the result has ``success=False`` and the
    closest configuration found.
    """
    q_start = check_configuration(robot, q0)
    if max_iters < 0 or tol <= 0.0 or damping < 0.0 or restarts < 0:
        raise ValueError(
            f"solve_ik needs max_iters >= 0, tol > 0, damping >= 0, restarts >= 0; got "
            f"{max_iters}, {tol}, {damping}, {restarts}"
        )
    if restarts > 0 and rng is None:
        raise ValueError("solve_ik with restarts > 0 needs an rng (numpy.random.Generator)")
    fid = resolve_frame(robot, frame)
    target = pin.SE3(np.array(T_world_target.rotation), np.array(T_world_target.translation))
    lo, hi = _finite_bounds(robot)

    best: tuple[float, FloatArray, FloatArray] | None = None
    total = 0
    for attempt in range(restarts + 1):
        if attempt > 0 and rng is not None:
            q_start = rng.uniform(lo, hi)
        q, e, iters = _attempt(robot, fid, target, q_start, max_iters, tol, damping, position_only)
        total += iters
        pos_err = float(np.linalg.norm(e[:3]))
        rot_err = float(np.linalg.norm(e[3:]))
        score = pos_err if position_only else pos_err + rot_err
        if best is None or score < best[0]:
            best = (score, q, e)
        if pos_err < tol and (position_only or rot_err < tol):
            break
    assert best is not None
    _, q, e = best
    pos_err = float(np.linalg.norm(e[:3]))
    rot_err = float(np.linalg.norm(e[3:]))
    return IKResult(
        q=q,
        success=bool(pos_err < tol and (position_only or rot_err < tol)),
        position_error=pos_err,
        rotation_error=rot_err,
        iterations=total,
    )
