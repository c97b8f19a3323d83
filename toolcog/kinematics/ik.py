"""Inverse kinematics by damped Newton steps (Levenberg-Marquardt) with joint limits and
random restarts, for any serial chain and any subset of its joints.

Pose IK works in the frame's LOCAL coordinates: the error is the twist
``log6(T_world_frame^-1 T_world_target)`` (linear [m], angular [rad]) and the Jacobian the
frame's LOCAL one times ``Jlog6`` (the exact derivative of that error), so each step solves ``dq = J^T (J J^T + lambda I)^-1 e`` (a 6x6 Cholesky
solve) with ``lambda = damping + 0.01 |e|^2`` (damping 1e-6 by default): large far from the target
(robust), vanishing near it (quadratic convergence). Position-only IK uses the position
error and Jacobian in world axes (LOCAL_WORLD_ALIGNED). Each step is clamped into the joint
limits; joints pressed against a limit are dropped from the step. An attempt stops when both errors are under ``tol``, after ``max_iters``, or when
it stalls; then it restarts from a uniform random configuration.

The inner loop is written for speed from Python: one Pinocchio pass per iteration
(``computeJointJacobians``), LAPACK's ``dposv`` instead of ``numpy.linalg.solve`` (whose
per-call overhead is several times the 6x6 solve), squared norms, in-place clamping.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike
from scipy.linalg import blas, lapack

from toolcog.kinematics.kinematics import Frame, check_configuration, resolve_frame
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_model import RobotModel

# Largest joint step per iteration [rad or m]: keeps the linearisation honest near
# singularities, where small damping allows big steps.
_MAX_STEP = 0.5
# Weight of the squared error in the damping [1]: with an error of 0.3 (m or rad) the
# damping is ~1e-3, comparable to J J^T's small singular values at a reach's edge; near the
# target it vanishes. (A constant 1e-3 instead stalls near-singular targets short of 1e-5:
# 0.25% of random Panda poses fail with it, 0% without, in a third fewer iterations.)
_ERROR_DAMPING = 0.01
# An attempt stalls when its squared error has not halved over this many iterations.
_STALL_WINDOW = 12

_LOCAL = pin.ReferenceFrame.LOCAL
_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`solve_ik` / :meth:`IKSolver.solve`.

    Fields:
        q: best configuration found (nq,), inside the joint limits.
        success: both errors below ``tol`` (rotation ignored when position_only).
        position_error: distance of the frame from the target [m].
        rotation_error: angle between the frame and target orientations [rad].
        iterations: iterations run, summed over all attempts.
        attempts: attempts run (1 + the restarts used).
    """

    q: FloatArray
    success: bool
    position_error: float
    rotation_error: float
    iterations: int
    attempts: int = 1


class IKSolver:
    """IK of one frame of one robot over a chosen set of joints (the others stay at q0).

    Args:
        robot: the robot (its cached ``data`` is not used: the solver has its own).
        frame: frame name or index to place.
        joints: names of the joints that move (default: all); each a 1-DoF joint when a
            subset is given.
        tol: success threshold for the position [m] and the rotation [rad] errors.
        damping: constant part of lambda [m^2].
        position_only: ignore the orientation.
    """

    def __init__(
        self,
        robot: RobotModel,
        frame: Frame,
        joints: Sequence[str] | None = None,
        *,
        tol: float = 1e-4,
        damping: float = 1e-6,
        position_only: bool = False,
    ) -> None:
        if tol <= 0.0 or damping < 0.0:
            raise ValueError(f"IKSolver needs tol > 0 and damping >= 0; got {tol}, {damping}")
        self.robot = robot
        self.frame_id = resolve_frame(robot, frame)
        self.tol = tol
        self.damping = damping
        self.position_only = position_only
        model = robot.model
        self._model = model
        self._data = model.createData()
        if joints is None:
            self._q_idx: np.ndarray | None = None
            self._v_idx = np.arange(model.nv)
            self._additive = model.nq == model.nv
            self.lower, self.upper = robot.lower, robot.upper
        else:
            ids = []
            for name in joints:
                if not model.existJointName(name):
                    raise ValueError(
                        f"robot {robot.name!r} has no joint {name!r}; joints: "
                        f"{', '.join(robot.joint_names)}"
                    )
                jid = model.getJointId(name)
                if model.nqs[jid] != 1 or model.nvs[jid] != 1:
                    raise ValueError(f"IK over a joint subset needs 1-DoF joints; {name!r} is not")
                ids.append(jid)
            self._q_idx = np.array([model.idx_qs[j] for j in ids], dtype=int)
            self._v_idx = np.array([model.idx_vs[j] for j in ids], dtype=int)
            self._additive = True
            self.lower, self.upper = robot.lower[self._q_idx], robot.upper[self._q_idx]
        # Unbounded joints are sampled over one turn.
        self._sample_lo = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        self._sample_hi = np.where(np.isfinite(self.upper), self.upper, np.pi)
        self._rows = 3 if position_only else 6
        # Columns of the moving joints: a view when they are contiguous (cheaper).
        first = int(self._v_idx[0]) if len(self._v_idx) else 0
        contiguous = np.array_equal(self._v_idx, np.arange(first, first + len(self._v_idx)))
        self._cols: slice | np.ndarray = (
            slice(first, first + len(self._v_idx)) if contiguous else self._v_idx
        )
        # The moving joints' positions in q (1-DoF joints: at the same offsets as in v).
        q_first = int(self._q_idx[0]) if self._q_idx is not None and len(self._q_idx) else 0
        self._q_sel: slice | np.ndarray = (
            slice(None)
            if self._q_idx is None
            else (
                slice(q_first, q_first + len(self._q_idx))
                if np.array_equal(self._q_idx, np.arange(q_first, q_first + len(self._q_idx)))
                else self._q_idx
            )
        )
        self._offset = pin.SE3.Identity()
        self._eye = np.eye(self._rows)

    @property
    def n_joints(self) -> int:
        """Number of joints the solver moves."""
        return len(self._v_idx)

    def random_configuration(self, q_rest: FloatArray, rng: np.random.Generator) -> FloatArray:
        """``q_rest`` (nq,) with the moving joints drawn uniformly within their limits."""
        q = np.array(q_rest, dtype=float)
        sample = rng.uniform(self._sample_lo, self._sample_hi)
        if self._q_idx is None:
            return sample
        q[self._q_idx] = sample
        return q

    def solve(
        self,
        T_world_target: SE3,
        q0: ArrayLike,
        *,
        max_iters: int = 200,
        rng: np.random.Generator | None = None,
        restarts: int = 0,
        time_limit: float | None = None,
    ) -> IKResult:
        """Find ``q`` within the joint limits putting the frame at ``T_world_target``.

        Args:
            T_world_target: target pose of the frame in the world.
            q0: first guess (nq,); the joints that do not move keep their values.
            max_iters: iterations per attempt.
            rng: generator of the restarts' random configurations (needed if restarts > 0).
            restarts: extra attempts after a failed one.
            time_limit: stop restarting after this wall time [s] (None: no limit).

        An unreachable target is not an error: the result has ``success=False`` and the
        closest configuration found.
        """
        q_start = check_configuration(self.robot, q0)
        if max_iters < 0 or restarts < 0:
            raise ValueError(
                f"solve needs max_iters >= 0, restarts >= 0; got {max_iters}, {restarts}"
            )
        if restarts > 0 and rng is None:
            raise ValueError("IK with restarts > 0 needs an rng (numpy.random.Generator)")
        target = pin.SE3(np.array(T_world_target.rotation), np.array(T_world_target.translation))
        deadline = None if time_limit is None else time.perf_counter() + time_limit
        q_rest = np.clip(q_start, self.robot.lower, self.robot.upper)

        best: tuple[float, FloatArray, float, float] | None = None
        total = 0
        attempt = 0
        for attempt in range(restarts + 1):
            if attempt == 0:
                q = q_rest.copy()
            else:
                assert rng is not None
                q = self.random_configuration(q_rest, rng)
            q, pos2, rot2, iters = self._attempt(q, target, max_iters)
            total += iters
            score = pos2 if self.position_only else pos2 + rot2
            if best is None or score < best[0]:
                best = (score, q, pos2, rot2)
            if self._converged(pos2, rot2):
                break
            if deadline is not None and time.perf_counter() > deadline:
                break
        assert best is not None
        _, q, pos2, rot2 = best
        return IKResult(
            q=q,
            success=self._converged(pos2, rot2),
            position_error=float(np.sqrt(pos2)),
            rotation_error=float(np.sqrt(rot2)),
            iterations=total,
            attempts=attempt + 1,
        )

    def _converged(self, pos2: float, rot2: float) -> bool:
        tol2 = self.tol * self.tol
        return pos2 < tol2 and (self.position_only or rot2 < tol2)

    def _error(self, target: pin.SE3) -> tuple[FloatArray, float, float]:
        """Error vector (rows,) at the current data, and the squared position and rotation
        errors [m^2, rad^2]. Keeps the frame-to-target offset for the Jacobian."""
        placement = pin.updateFramePlacement(self._model, self._data, self.frame_id)
        if self.position_only:
            e = target.translation - placement.translation
            pos2 = float(e.dot(e))
            rotation = pin.log3(target.rotation @ placement.rotation.T)
            return e, pos2, float(rotation.dot(rotation))
        # log6(T_frame^-1 T_target): the twist from the frame to the target, LOCAL.
        offset = placement.actInv(target)
        self._offset = offset
        e = pin.log6(offset).vector
        translation = offset.translation
        angular = e[3:]
        return e, float(translation.dot(translation)), float(angular.dot(angular))

    def _attempt(
        self, q: FloatArray, target: pin.SE3, max_iters: int
    ) -> tuple[FloatArray, float, float, int]:
        if self.position_only or not self._additive:
            return self._attempt_general(q, target, max_iters)
        # The hot path: pose IK over 1-DoF joints, written out for speed (see the module doc).
        model, data, fid = self._model, self._data, self.frame_id
        sel = self._q_sel
        lo, hi, eye, damping = self.lower, self.upper, self._eye, self.damping
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        tol2 = self.tol * self.tol
        history = [np.inf] * _STALL_WINDOW
        pos2 = rot2 = np.inf
        iters = 0
        while True:
            pin.computeJointJacobians(model, data, q)
            offset = pin.updateFramePlacement(model, data, fid).actInv(target)
            e = pin.log6(offset).vector
            translation = offset.translation
            pos2 = float(translation.dot(translation))
            rot2 = float(e[3:].dot(e[3:]))
            if (pos2 < tol2 and rot2 < tol2) or iters >= max_iters:
                break
            err2 = pos2 + rot2
            slot = iters % _STALL_WINDOW
            if err2 > 0.5 * history[slot]:
                break  # stalled: not halved over the window
            history[slot] = err2
            jac = pin.Jlog6(offset) @ pin.getFrameJacobian(model, data, fid, _LOCAL)[:, self._cols]
            lam = damping + _ERROR_DAMPING * err2
            # J J^T + lambda I in one BLAS call (upper triangle), then its Cholesky solve.
            _, y, info = lapack.dposv(blas.dsyrk(1.0, jac, beta=lam, c=eye), e, lower=0)
            if info != 0:
                break
            dq = jac.T.dot(y)
            qa = q[sel]
            if (np.abs(qa - mid) >= half).any():
                dq = _slide_along_limits(jac, e, lam, eye, dq, qa, lo, hi)
            qa += _capped(dq)
            np.maximum(qa, lo, out=qa)
            np.minimum(qa, hi, out=qa)
            q[sel] = qa
            iters += 1
        return q, pos2, rot2, iters

    def _attempt_general(
        self, q: FloatArray, target: pin.SE3, max_iters: int
    ) -> tuple[FloatArray, float, float, int]:
        """Position-only IK, or joints with nq != nv (integrated on the manifold)."""
        model, data, fid = self._model, self._data, self.frame_id
        q_idx, cols = self._q_idx, self._cols
        lo, hi = self.lower, self.upper
        reference = _WORLD_ALIGNED if self.position_only else _LOCAL
        rows, eye = self._rows, self._eye
        history = [np.inf] * _STALL_WINDOW
        pin.computeJointJacobians(model, data, q)
        e, pos2, rot2 = self._error(target)
        iters = 0
        while iters < max_iters and not self._converged(pos2, rot2):
            err2 = pos2 if self.position_only else pos2 + rot2
            if err2 > 0.5 * history[iters % _STALL_WINDOW]:
                break  # stalled: not halved over the window
            history[iters % _STALL_WINDOW] = err2
            jac = pin.getFrameJacobian(model, data, fid, reference)[:rows, cols]
            if not self.position_only:
                jac = pin.Jlog6(self._offset) @ jac
            lam = self.damping + _ERROR_DAMPING * err2
            _, y, info = lapack.dposv(jac @ jac.T + lam * eye, e)
            if info != 0:
                break
            dq = jac.T.dot(y)
            if self._additive:
                qa = q if q_idx is None else q[q_idx]
                dq = _slide_along_limits(jac, e, lam, eye, dq, qa, lo, hi)
            dq = _capped(dq)
            if q_idx is None:
                q = q + dq if self._additive else pin.integrate(model, q, dq)
                np.maximum(q, lo, out=q)
                np.minimum(q, hi, out=q)
            else:
                qa = q[q_idx] + dq
                np.maximum(qa, lo, out=qa)
                np.minimum(qa, hi, out=qa)
                q[q_idx] = qa
            pin.computeJointJacobians(model, data, q)
            e, pos2, rot2 = self._error(target)
            iters += 1
        return q, pos2, rot2, iters


def _slide_along_limits(
    jac: FloatArray,
    e: FloatArray,
    lam: float,
    eye: FloatArray,
    dq: FloatArray,
    q: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
) -> FloatArray:
    """The step ``dq`` again without the joints it pushes against a limit: they cannot
    help, and the others then slide along the limit instead of stalling there."""
    blocked = ((q <= lo) & (dq < 0.0)) | ((q >= hi) & (dq > 0.0))
    if not blocked.any():
        return dq
    free = np.where(blocked, 0.0, jac)
    _, y, info = lapack.dposv(free @ free.T + lam * eye, e)
    return free.T.dot(y) if info == 0 else np.where(blocked, 0.0, dq)


def _capped(dq: FloatArray) -> FloatArray:
    """``dq`` scaled down to at most ``_MAX_STEP`` long."""
    step2 = float(dq.dot(dq))
    return dq * (_MAX_STEP / np.sqrt(step2)) if step2 > _MAX_STEP * _MAX_STEP else dq


def solve_ik(
    robot: RobotModel,
    frame: Frame,
    T_world_target: SE3,
    q0: ArrayLike,
    *,
    max_iters: int = 200,
    tol: float = 1e-4,
    damping: float = 1e-6,
    position_only: bool = False,
    rng: np.random.Generator | None = None,
    restarts: int = 0,
    joints: Sequence[str] | None = None,
    time_limit: float | None = None,
) -> IKResult:
    """Find ``q`` within the joint limits putting ``frame`` at ``T_world_target``.

    Args:
        robot: the robot.
        frame: frame name or index to place.
        T_world_target: target pose of the frame in the world.
        q0: first guess (nq,).
        max_iters: iterations per attempt.
        tol: success threshold for the position [m] and the rotation [rad] errors.
        damping: constant part of the damping lambda added to J J^T [m^2].
        position_only: ignore the orientation.
        rng: generator for the restarts' random starting configurations (uniform in the
            limits); needed when ``restarts > 0``.
        restarts: extra attempts after a failed one.
        joints: names of the joints that move (default: all); the others keep q0's values.
        time_limit: stop restarting after this wall time [s] (None: no limit).

    An unreachable target is not an error: the result has ``success=False`` and the
    closest configuration found. For many calls on one frame build an :class:`IKSolver`
    once instead.
    """
    if max_iters < 0 or tol <= 0.0 or damping < 0.0 or restarts < 0:
        raise ValueError(
            f"solve_ik needs max_iters >= 0, tol > 0, damping >= 0, restarts >= 0; got "
            f"{max_iters}, {tol}, {damping}, {restarts}"
        )
    solver = IKSolver(robot, frame, joints, tol=tol, damping=damping, position_only=position_only)
    return solver.solve(
        T_world_target, q0, max_iters=max_iters, rng=rng, restarts=restarts, time_limit=time_limit
    )
