"""A pick and a push with a held tool, planned, timed and checked here and run by a
:class:`~toolcog.motion.robot_io.RobotIO` (a simulated robot, one in another process, a
real one).

The robot goes to a pre-grasp along an OMPL-planned, Ruckig-timed path, moves straight in,
closes its fingers on the tool, lifts it off its support and retreats. Free-space moves are
planned (:class:`~toolcog.motion.planning.MotionPlanner`, the perceived tool an obstacle
before the grasp and attached to the kinematics after it) and timed
(:func:`~toolcog.motion.trajectory_checks.time_path_checked`); Cartesian moves (approach,
lift, retreat, a push with the held tool) are tracked by IK
(:func:`~toolcog.motion.cartesian_tracking.track_motion`) and timed by
:func:`~toolcog.motion.task_trajectory.timed_from_joint_path`. Each timed trajectory is one
:meth:`RobotIO.execute`; the robot measures the slip of the tool in the hand (its pose change
in the TCP frame) at every control cycle. World frame [m], joints [rad or m], time [s].
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.ik import solve_ik
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig
from toolcog.kinematics.robot_model import RobotModel
from toolcog.motion.cartesian_tracking import JointPath, lock_joints, track_motion
from toolcog.motion.executor import ExecutionResult
from toolcog.motion.planning import MotionPlanner, ToolAttachment
from toolcog.motion.planning_scene import PlanningScene, Primitive
from toolcog.motion.robot_io import RobotIO
from toolcog.motion.slip import NO_SLIP, Slip, in_hand_pose, slip_between
from toolcog.motion.task_controllers import TaskMotion, straight_move
from toolcog.motion.task_trajectory import timed_from_joint_path
from toolcog.motion.timing import TimingOptions
from toolcog.motion.trajectory import TimedTrajectory, robot_limits
from toolcog.motion.trajectory_checks import time_path_checked

#: A push whose far end is out of reach is done as far as it is tracked when that is at
#: least this part of its duration.
MIN_PUSH_PART = 0.5
#: IK threshold of a push's start and path, position [m] and rotation [rad]: the
#: augmentation's (``ik_tol``); near the far end of the reach the IK converges no closer,
#: and a millimetre does not spoil a push.
PUSH_TOL = 1e-3
#: How many times a held tool reaching into the world is raised before a planned move.
LIFT_CLEAR_STEPS = 2


def tracked_head(path: JointPath, tol: float) -> JointPath | None:
    """The samples of ``path`` before the first whose IK error exceeds ``tol`` [m, rad], as
    a successful path; None when fewer than two are."""
    bad = (path.position_error >= tol) | (path.rotation_error >= tol)
    n = int(np.argmax(bad)) if bad.any() else len(bad)
    if n < 2:
        return None
    return JointPath(
        path.times[:n], path.q[:n], path.position_error[:n], path.rotation_error[:n], True
    )


@dataclass(frozen=True)
class GraspSequence:
    """The gripper's key poses, ``T_world_tcp`` each: pre_grasp, grasp, lifted, retreated."""

    pre_grasp: SE3
    grasp: SE3
    lifted: SE3
    retreated: SE3


@dataclass
class PickReport:
    """What happened during a pick.

    Fields:
        lifted: the tool left its support and stayed in the hand to the end.
        slip_carry: worst slip while lifting, retreating and holding (after closing).
        slip_hold: worst slip during the final hold.
        tool_rise: height the tool's origin rose from where it was when the fingers had
            closed [m] (closing may turn a tool held off its centre about the grasp).
        tracking_error: largest joint tracking error of the arm over the moves [rad].
        reason: why it failed ("" when it did not).
        T_tcp_tool_grasped: the tool's pose in the TCP frame right after closing.
    """

    lifted: bool = False
    slip_carry: Slip = NO_SLIP
    slip_hold: Slip = NO_SLIP
    tool_rise: float = 0.0
    tracking_error: float = 0.0
    reason: str = ""
    T_tcp_tool_grasped: SE3 | None = None


@dataclass
class PushReport:
    """What happened during a push with a held tool: ``done`` (the motion ran), the worst
    slip of the tool in the hand during the push and while carrying it to the push's start,
    and why it did not run ("" when it did)."""

    done: bool = False
    slip: Slip = NO_SLIP
    slip_carry: Slip = NO_SLIP
    reason: str = ""


class Picker:
    """Plans and checks picks and pushes for the robot ``io`` of ``config``.

    The arm moves the configured planning joints; the gripper is the configured one.
    ``scene`` holds the planner's obstacles (e.g. the table and the rack,
    :func:`~toolcog.motion.planning_scene.tabletop_obstacles`).
    """

    def __init__(self, io: RobotIO, config: RobotConfig, scene: PlanningScene) -> None:
        robot = config.robot
        if list(io.joint_names) != robot.joint_names:
            raise ToolcogError(
                f"robot joints {list(io.joint_names)} differ from the model's {robot.joint_names}"
            )
        self.io, self.config, self.robot, self.scene = io, config, robot, scene
        self.tcp = config.tcp
        self.arm = np.asarray(config.planning_q, dtype=int)
        self.fingers = np.asarray(config.gripper.q_indices, dtype=int)
        self.held = [n for n in robot.joint_names if n not in config.planning_joints]
        self.limits = robot_limits(config)
        self.straight_in_failures: list[str] = []  # why each attempt of straight_in failed
        self.tracking_error = 0.0

    # -- the one place that moves the arm ------------------------------------------------
    def run(self, trajectory: TimedTrajectory, allowed: Collection[str] = ()) -> ExecutionResult:
        """Stream a timed trajectory of the planning joints through the executor (stops on
        a tracking error or a contact with anything not ``allowed``), measuring slip."""
        return self.io.execute(trajectory, allowed)

    def follow(self, path: JointPath, allowed: Collection[str] = ()) -> ExecutionResult:
        """Execute a tracked Cartesian motion's joint path (timed at the control period)."""
        trajectory = timed_from_joint_path(
            path, self.arm, self.config.planning_joints, self.limits, self.io.control_period
        )
        return self.run(trajectory, allowed)

    def planner(
        self, tool: ToolAttachment | None = None, obstacles: Sequence[Primitive] = ()
    ) -> MotionPlanner:
        """The OMPL planner of the scene plus ``obstacles``, the held ``tool`` attached."""
        return MotionPlanner(self.config, self.scene.with_obstacles(*obstacles), tool=tool)

    def move_to(
        self, q_goal: FloatArray, planner: MotionPlanner, allowed: Collection[str] = ()
    ) -> str:
        """Plan (OMPL), time (jerk-limited, re-checked densely) and execute a free-space move
        of the planning joints to those of ``q_goal`` (nq,). Returns "" or why not."""
        q_start = self._measured_in_limits()
        plan = planner.plan(q_start, np.asarray(q_goal, dtype=float)[self.arm])
        if not plan.success:
            return f"planning: {plan.reason}"
        trajectory = time_path_checked(
            plan.path,
            self.limits,
            lambda qp: planner.is_valid(planner.full(qp, q_start)),
            0.5 * planner.resolution,
            self.config.planning_joints,
            TimingOptions(period=self.io.control_period),
        )
        if trajectory is None:
            return "timing: no timed motion passes the dense re-check"
        result = self.run(trajectory, allowed)
        return "" if result.success else f"execution: {result.message}"

    def _measured_in_limits(self, tolerance: float = 0.02) -> FloatArray:
        """The measured joints, the arm's brought inside its limits when the drives' tracking
        left them just past one (by at most ``tolerance`` [rad or m]: a joint held at its
        limit overshoots it by a hair)."""
        q = self.io.joint_positions()
        lower, upper = self.config.lower, self.config.upper
        arm = q[self.arm]
        near = (arm >= lower - tolerance) & (arm <= upper + tolerance)
        q[self.arm] = np.where(near, np.clip(arm, lower, upper), arm)
        return q

    # -- slip --------------------------------------------------------------------------------
    def in_hand(self, tool: str) -> SE3:
        """``T_tcp_tool`` of object ``tool`` now (the robot's in-hand pose measurement)."""
        return in_hand_pose(self.io.tcp_pose(), self.io.object_pose(tool))

    def slip(self, tool: str, T_tcp_tool_ref: SE3) -> Slip:
        """Slip of ``tool`` since ``T_tcp_tool_ref``, at the tool point then at the TCP."""
        return slip_between(
            T_tcp_tool_ref, self.in_hand(tool), T_tcp_tool_ref.inverse().translation
        )

    # -- paths ---------------------------------------------------------------------------------
    def straight(
        self,
        T_start: SE3,
        T_end: SE3,
        q0: FloatArray,
        speed: float,
        model: RobotModel | None = None,
        frame: str | None = None,
    ) -> JointPath:
        """Joint path moving ``frame`` (default the TCP) of ``model`` (default the robot's)
        on a straight line (IK tracking from ``q0``), non-arm joints held."""
        model = model or self.robot
        held = {n: float(q0[self.robot.joint_names.index(n)]) for n in self.held}
        motion = straight_move(T_start, T_end, speed)
        return track_motion(model, frame or self.tcp, motion, q0, fixed_joints=held)

    def solve(
        self,
        T_world_frame: SE3,
        rng: np.random.Generator,
        model: RobotModel | None = None,
        frame: str | None = None,
        restarts: int = 30,
        random_start: bool = False,
        q_seed: FloatArray | None = None,
        tol: float = 1e-4,
    ) -> FloatArray | None:
        """An IK solution (nq,) putting ``frame`` (default the TCP) of ``model`` (default the
        robot's) at ``T_world_frame``, non-arm joints as commanded now; the search starts
        from the arm's commanded joints, or (``random_start``) from random ones; None when
        none is found; ``q_seed`` (nq,) replaces the commanded joints as the start (e.g. a
        plan's configuration there); ``tol`` the IK's position [m] and rotation [rad]
        threshold."""
        model = model or self.robot
        q0 = self.io.joint_targets() if q_seed is None else np.array(q_seed, dtype=float)
        if random_start:
            q0[self.arm] = rng.uniform(self.config.lower, self.config.upper)
        q0[self.fingers] = self.io.joint_positions()[self.fingers]
        held = {n: float(q0[self.robot.joint_names.index(n)]) for n in self.held}
        reduced, kept = lock_joints(model, held) if held else (model, np.arange(len(q0)))
        result = solve_ik(
            reduced, frame or self.tcp, T_world_frame, q0[kept], rng=rng, restarts=restarts, tol=tol
        )
        if not result.success:
            return None
        q = q0.copy()
        q[kept] = result.q
        return q

    def straight_in(
        self,
        T_target: SE3,
        T_outside: SE3,
        rng: np.random.Generator,
        speed: float,
        model: RobotModel | None = None,
        frame: str | None = None,
        valid: Callable[[FloatArray], bool] | None = None,
        attempts: int = 8,
        q_seed: FloatArray | None = None,
        tol: float = 1e-4,
    ) -> JointPath | None:
        """A straight joint path of ``frame`` from ``T_outside`` in to ``T_target``, found
        from an IK solution at the target tracked back out (so the target is reached on
        the branch it was solved on), whose outside end passes ``valid`` (e.g. the
        planner's collision check: it is the planner's goal); None after ``attempts``. The
        first attempt starts from ``q_seed`` when given; ``tol`` is the target IK's."""
        failures: list[str] = []
        for attempt in range(attempts):
            seed = q_seed if attempt == 0 else None
            q_target = self.solve(
                T_target, rng, model, frame, random_start=attempt > 0, q_seed=seed, tol=tol
            )
            if q_target is None:
                failures.append("no IK")
                continue
            out = self.straight(T_target, T_outside, q_target, speed, model, frame)
            if not out.success:
                failures.append("no straight path")
                continue
            if valid is not None and not valid(out.q[-1]):
                failures.append("outside end in collision")
                continue
            return JointPath(
                out.times,
                out.q[::-1].copy(),
                out.position_error[::-1],
                out.rotation_error[::-1],
                True,
            )
        self.straight_in_failures = failures
        return None

    def move_by(
        self, offset: FloatArray, allowed: Collection[str] = (), speed: float = 0.08
    ) -> str:
        """Move the TCP straight by ``offset`` (3,) [m] (world, orientation kept), e.g. to
        lift a held tool off the object after a push; "" or why not."""
        here = self.io.tcp_pose()
        there = SE3(here.rotation, here.translation + np.asarray(offset, dtype=float))
        return self._cartesian(here, there, speed, allowed)

    # -- the pick ------------------------------------------------------------------------------
    def _cartesian(self, T_start: SE3, T_end: SE3, speed: float, allowed: Collection[str]) -> str:
        """Track a straight TCP move from where the arm is; "" or why it failed."""
        path = self.straight(T_start, T_end, self.io.joint_positions(), speed)
        if not path.success:
            return "no IK path for a straight move"
        result = self.follow(path, allowed)
        self.tracking_error = max(self.tracking_error, result.tracking_error.max)
        return "" if result.success else f"execution: {result.message}"

    def pick(
        self,
        tool: str,
        sequence: GraspSequence,
        rng: np.random.Generator,
        obstacles: Sequence[Primitive] = (),
        speed: float = 0.08,
        hold: float = 2.0,
    ) -> PickReport:
        """Pick object ``tool``: planned move to the pre-grasp (``obstacles``: e.g. the
        perceived tool and the rack's pegs), straight in, close, lift, retreat, hold."""
        report = PickReport()
        self.tracking_error = 0.0
        lift_height = float(sequence.lifted.translation[2] - sequence.grasp.translation[2])
        self.io.open_gripper()
        planner = self.planner(obstacles=obstacles)
        inward = self.straight_in(
            sequence.grasp, sequence.pre_grasp, rng, speed, valid=planner.is_valid
        )
        if inward is None:
            report.reason = "no collision-free IK path straight in to the grasp"
            return report
        report.reason = self.move_to(inward.q[0], planner)
        if report.reason:
            return report
        result = self.follow(inward, allowed={tool})
        self.tracking_error = result.tracking_error.max
        if not result.success:
            report.reason = f"approach: {result.message}"
            return report
        self.io.close_gripper()
        start_z = self.io.object_pose(tool).translation[2]
        report.T_tcp_tool_grasped = self.in_hand(tool)
        self.io.watch(tool)
        for T_start, T_end in (
            (sequence.grasp, sequence.lifted),
            (sequence.lifted, sequence.retreated),
        ):
            report.reason = self._cartesian(T_start, T_end, speed, {tool})
            if report.reason:
                return report
        report.slip_carry = self.io.worst_slip()
        self.io.watch(tool)
        self.io.wait(hold)
        report.slip_hold = self.io.worst_slip()
        report.slip_carry = report.slip_carry.worst(self.slip(tool, report.T_tcp_tool_grasped))
        report.tracking_error = self.tracking_error
        report.tool_rise = float(self.io.object_pose(tool).translation[2] - start_z)
        # Held, the tool went out with the hand (a tool left on its pegs slips by the whole
        # retreat); it rises by less than the lift where the arm sags under its weight.
        report.lifted = report.tool_rise > 0.25 * lift_height and report.slip_carry.mm < 20.0
        if not report.lifted:
            report.reason = "the tool did not come up with the hand"
        return report

    # -- tool use ----------------------------------------------------------------------------
    def _push_paths(
        self,
        held: RobotModel,
        frame: str,
        motion: TaskMotion,
        rng: np.random.Generator,
        clearance: float,
        speed: float,
        planner: MotionPlanner,
        q_seed: FloatArray | None,
        attempts: int = 4,
    ) -> tuple[JointPath, JointPath] | str:
        """The straight descent to a push's start from ``clearance`` [m] above it and the
        push's own IK path from where the descent ends, or why there are none. The IK at
        the start that :meth:`straight_in` finds first (from ``q_seed``) may lie on a branch
        from which the push runs into a joint limit: the next attempts start elsewhere."""
        start = motion.pose_at(0.0)
        above = SE3(start.rotation, start.translation + np.array([0.0, 0.0, clearance]))
        reason = ""
        best: tuple[JointPath, JointPath] | None = None  # the longest tracked start of it
        for attempt in range(attempts):
            seed = q_seed if attempt == 0 else None
            down = self.straight_in(
                start,
                above,
                rng,
                speed,
                held,
                frame,
                valid=planner.is_valid,
                q_seed=seed,
                tol=PUSH_TOL,
            )
            if down is None:
                why = ", ".join(sorted(set(self.straight_in_failures)))
                reason = reason or f"no collision-free IK path down to the push's start ({why})"
                continue
            end = down.q[-1]
            fixed = {n: float(end[self.robot.joint_names.index(n)]) for n in self.held}
            path = track_motion(held, frame, motion, end, fixed_joints=fixed, tol=PUSH_TOL)
            if path.success:
                return down, path
            reason = "the push has no IK path"
            head = tracked_head(path, PUSH_TOL)
            if head is not None and (best is None or len(head.times) > len(best[1].times)):
                best = down, head
        # Most of the push within reach: do that much; the closed loop sees where the
        # object went and re-plans the rest.
        if best is not None and best[1].times[-1] >= MIN_PUSH_PART * motion.duration:
            return best
        return reason

    def _lift_clear(self, planner: MotionPlanner, tool: str, step: float = 0.1) -> str:
        """Raise the TCP straight up by ``step`` [m], at most twice, until the planner can
        start from where the arm is: a tool that turned in the hand (the in-hand measurement
        shows it tilted) may reach into the table where the hand left it. "" or why not."""
        for _ in range(LIFT_CLEAR_STEPS):
            if planner.is_valid(self._measured_in_limits()):
                return ""
            why = self.move_by(np.array([0.0, 0.0, step]), allowed={tool})
            if why:
                return f"lifting the tool clear: {why}"
        return ""  # the planner says what still collides

    def push(
        self,
        tool: str,
        held: RobotModel,
        attachment: ToolAttachment,
        frame: str,
        motion: TaskMotion,
        rng: np.random.Generator,
        target: str,
        obstacles: Sequence[Primitive] = (),
        clearance: float = 0.15,
        speed: float = 0.1,
        q_seed: FloatArray | None = None,
    ) -> PushReport:
        """Push object ``target`` with the held ``tool``: ``held`` is the robot model holding
        it (the tool's ``frame`` on it, eq. 20) and ``attachment`` the same tool for the
        planner. A planned move (the tool attached, ``obstacles`` added) takes the frame to
        ``clearance`` [m] above the motion's start, a straight move down to it, then the
        frame follows ``motion`` (a task controller's), tracked exactly as the hand's own
        frames are. The slip is measured while carrying and during the push. ``q_seed``
        (nq,): where to start the IK of the push's start (e.g. the plan's joints there)."""
        report = PushReport()
        planner = self.planner(attachment, obstacles)
        found = self._push_paths(held, frame, motion, rng, clearance, speed, planner, q_seed)
        if isinstance(found, str):
            report.reason = found
            return report
        down, path = found
        self.io.watch(tool)
        report.reason = self._lift_clear(planner, tool) or self.move_to(
            down.q[0], planner, allowed={tool}
        )
        if not report.reason:
            result = self.follow(down, allowed={tool})
            report.reason = "" if result.success else f"descent: {result.message}"
        report.slip_carry = self.io.worst_slip()
        if report.reason:
            return report
        self.io.watch(tool)
        result = self.follow(path, allowed={tool, target})
        report.slip = self.io.worst_slip()
        report.done = result.success
        report.reason = "" if result.success else f"push: {result.message}"
        return report
