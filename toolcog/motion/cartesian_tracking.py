"""Joint-space paths that make a robot frame follow a task controller's Cartesian motion.

The frame is any frame of the robot model: a touching frame of the hand (``palm``,
``palm_side``, ``hand_flat``) or, once a tool is attached to the kinematics, the tool's
functionality frame. Each waypoint is solved by damped-least-squares IK warm-started from
the previous one, so the path stays on one branch of the inverse kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.ik import solve_ik
from toolcog.kinematics.poses import FloatArray
from toolcog.kinematics.robot_model import RobotModel
from toolcog.motion.task_controllers import TaskMotion


@dataclass(frozen=True)
class JointPath:
    """A sampled joint path.

    Fields:
        times: (n,) sample times [s].
        q: (n, nq) configurations.
        position_error: (n,) IK position error of each sample [m].
        rotation_error: (n,) IK rotation error of each sample [rad].
        success: every sample met the tolerance.
    """

    times: FloatArray
    q: FloatArray
    position_error: FloatArray
    rotation_error: FloatArray
    success: bool

    def at(self, t: float) -> FloatArray:
        """Configuration at time ``t`` [s], linearly interpolated (nq,)."""
        return np.array([np.interp(t, self.times, self.q[:, j]) for j in range(self.q.shape[1])])


def track_motion(
    robot: RobotModel,
    frame: str,
    motion: TaskMotion,
    q0: ArrayLike,
    rate: float = 50.0,
    tol: float = 1e-3,
    fixed_joints: dict[str, float] | None = None,
    rng: np.random.Generator | None = None,
    restarts: int = 0,
) -> JointPath:
    """Joint path putting ``frame`` on ``motion`` at ``rate`` samples per second.

    Args:
        robot: robot model (with the tool attached, for tool use).
        frame: the touching frame that ``motion`` moves.
        motion: the controller's Cartesian motion of that frame (world).
        q0: configuration to start the search from (nq,), e.g. the current one.
        rate: samples per second [Hz].
        tol: accepted IK error [m and rad].
        fixed_joints: joints held at a value (e.g. the torso, the fingers' opening) [rad or m];
            the others move.
        rng: generator for random restarts of the first waypoint's IK.
        restarts: extra random attempts for the first waypoint (needs ``rng``).
    """
    if not rate > 0:
        raise ToolcogError(f"tracking rate must be positive, got {rate}")
    q_full = np.asarray(q0, dtype=float).copy()
    if q_full.shape != (robot.nq,):
        raise ToolcogError(f"q0 must have shape ({robot.nq},), got {q_full.shape}")
    model, kept = robot, np.arange(robot.nq)
    if fixed_joints:
        model, kept = lock_joints(robot, fixed_joints)
        for name, value in fixed_joints.items():
            q_full[robot.model.joints[robot.model.getJointId(name)].idx_q] = value
    q = q_full[kept]
    n = max(2, int(np.ceil(motion.duration * rate)) + 1)
    times = np.linspace(0.0, motion.duration, n)
    qs, pos_err, rot_err = [], [], []
    for k, t in enumerate(times):
        # The first waypoint may be far from q0: give it more iterations.
        first = k == 0
        result = solve_ik(
            model,
            frame,
            motion.pose_at(float(t)),
            q,
            max_iters=400 if first else 60,
            tol=tol,
            rng=rng if first else None,
            restarts=restarts if first else 0,
        )
        q = result.q
        full = q_full.copy()
        full[kept] = q
        qs.append(full)
        pos_err.append(result.position_error)
        rot_err.append(result.rotation_error)
    pe, re = np.array(pos_err), np.array(rot_err)
    return JointPath(times, np.array(qs), pe, re, bool(np.all(pe < tol) and np.all(re < tol)))


def lock_joints(robot: RobotModel, locked: dict[str, float]) -> tuple[RobotModel, np.ndarray]:
    """A model of ``robot`` with the ``locked`` joints held at the given values.

    Returns the reduced model and the indices (nq_reduced,) of its joints in the full ``q``.
    Frames keep their names, so a touching frame can be tracked with the torso held still;
    the collision geometry (and its checked pairs) is carried over to the reduced joints.
    """
    unknown = [n for n in locked if n not in robot.joint_names]
    if unknown:
        raise ToolcogError(f"no joint(s) {unknown}; joints: {', '.join(robot.joint_names)}")
    q_ref = np.array(pin.neutral(robot.model))
    ids = []
    for name, value in locked.items():
        jid = robot.model.getJointId(name)
        q_ref[robot.model.joints[jid].idx_q] = value
        ids.append(jid)
    reduced, geometry = pin.buildReducedModel(robot.model, robot.collision_model, ids, q_ref)
    kept = [robot.model.joints[robot.model.getJointId(n)].idx_q for n in list(reduced.names)[1:]]
    model = RobotModel(
        name=f"{robot.name}-locked",
        urdf_path=robot.urdf_path,
        model=reduced,
        collision_model=geometry,
        ignored_pairs=robot.ignored_pairs,
    )
    return model, np.array(kept, dtype=int)
