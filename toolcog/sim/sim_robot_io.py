"""The robot of a SAPIEN :class:`~toolcog.sim.world.World` as a
:class:`~toolcog.motion.robot_io.RobotIO`: the physics side of a pick or a push.

Trajectories run through the :class:`~toolcog.motion.executor.Executor` on the World's
joint drives (:class:`~toolcog.sim.world_drive.WorldJointDrive`); the gripper is the
configured one (:class:`~toolcog.sim.gripper.GripperDrive`: coupled fingers squeezing with
the configured force, nothing welds a held object); the slip of the watched tool (its pose
change in the TCP frame) is measured after every physics step the robot is commanded
through. The TCP is the end-effector link composed with the model's fixed ``T_ee_tcp``.
World frame [m], joints [rad or m], time [s].
"""

from __future__ import annotations

from collections.abc import Collection

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig
from toolcog.motion.executor import ExecutionResult, Executor
from toolcog.motion.slip import NO_SLIP, Slip, in_hand_pose, slip_between
from toolcog.motion.trajectory import TimedTrajectory
from toolcog.sim.gripper import GripperDrive, prepare_gripper
from toolcog.sim.world import World
from toolcog.sim.world_drive import WorldJointDrive


class SimRobotIO:
    """The robot of ``world`` with the gripper and TCP of ``config`` (default the world's
    robot configuration); prepares the gripper's drives and pads."""

    def __init__(self, world: World, config: RobotConfig | None = None) -> None:
        config = config or world.robot_config
        if list(world.joint_names) != config.robot.joint_names:
            raise ToolcogError(
                f"world joints {world.joint_names} differ from the model's "
                f"{config.robot.joint_names}"
            )
        self.world, self.config = world, config
        self.gripper = GripperDrive.from_spec(config.gripper)
        self.arm = np.asarray(config.planning_q, dtype=int)
        self.fingers = np.asarray(config.gripper.q_indices, dtype=int)
        robot = config.robot
        self.T_ee_tcp = forward_kinematics(robot, config.home, config.end_effector).inverse() @ (
            forward_kinematics(robot, config.home, config.tcp)
        )
        prepare_gripper(world, self.gripper)
        self.drive = WorldJointDrive(world)
        self.executor = Executor(self.drive)
        self.squeezing = False
        self.finger_hold: FloatArray | None = None  # fingers held at these positions
        self._watch: list[tuple[str, SE3, FloatArray]] = []  # (tool, T_tcp_tool ref, point)
        self._worst = NO_SLIP

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.world.joint_names)

    @property
    def control_period(self) -> float:
        return self.drive.control_period

    def joint_positions(self) -> FloatArray:
        return self.world.joint_positions()

    def joint_targets(self) -> FloatArray:
        return self.world.joint_targets()

    # -- the arm -------------------------------------------------------------------------
    def execute(
        self, trajectory: TimedTrajectory, allowed_contacts: Collection[str] = ()
    ) -> ExecutionResult:
        return self.executor.execute(
            trajectory, allowed_contacts, on_cycle=lambda _t: self._measure()
        )

    def wait(self, duration: float) -> None:
        q = self.world.joint_targets()[self.arm]
        for _ in range(round(duration / self.world.layout.timestep)):
            self._command(q)
            self.world.step()
            self._measure()

    def _command(self, q_arm: FloatArray) -> None:
        targets = self.world.joint_targets()
        targets[self.arm] = q_arm
        targets[self.fingers] = self._finger_targets()
        self.world.set_joint_targets(targets)

    def _finger_targets(self) -> FloatArray:
        g = self.gripper
        if self.finger_hold is not None and not self.squeezing:
            return self.finger_hold.copy()
        if not self.squeezing:
            return np.full(len(self.fingers), g.open)
        mean = float(np.mean(self.world.joint_positions()[self.fingers]))
        return np.full(len(self.fingers), mean - g.force / g.stiffness)

    # -- the gripper -----------------------------------------------------------------------
    def open_gripper(self) -> None:
        self.squeezing = False
        self.finger_hold = None
        q = self.world.joint_positions()
        q[self.fingers] = self.gripper.open
        self.world.set_joint_positions(q)

    def hold_fingers(self, q_fingers: FloatArray) -> None:
        hold = np.asarray(q_fingers, dtype=float)
        if hold.shape != (len(self.fingers),) or not np.all(np.isfinite(hold)):
            raise ToolcogError(
                f"finger positions must be {len(self.fingers)} finite values, got {hold.shape}"
            )
        self.squeezing = False
        self.finger_hold = hold.copy()
        q = self.world.joint_positions()
        q[self.fingers] = self.finger_hold
        self.world.set_joint_positions(q)

    def close_gripper(self, timeout: float = 2.0, settle: float = 0.3) -> float:
        self.squeezing = True
        dt = self.world.layout.timestep
        q_arm = self.world.joint_targets()[self.arm]
        t, still = 0.0, 0.0
        while t < timeout and still < 0.05:
            self._command(q_arm)
            self.world.step()
            t += dt
            speed = np.abs(self.world.robot.get_qvel()[self.fingers]).max()
            still = still + dt if speed < 0.1 * self.gripper.speed and t > 0.1 else 0.0
        self.wait(settle)
        return float(np.mean(self.world.joint_positions()[self.fingers]))

    # -- sensing ------------------------------------------------------------------------------
    def tcp_pose(self) -> SE3:
        return self.world.link_pose(self.config.end_effector) @ self.T_ee_tcp

    def object_pose(self, name: str) -> SE3:
        return self.world.object_pose(name)

    def watch(self, tool: str) -> None:
        ref = in_hand_pose(self.tcp_pose(), self.world.object_pose(tool))
        self._watch = [(tool, ref, ref.inverse().translation)]
        self._worst = NO_SLIP

    def worst_slip(self) -> Slip:
        return self._worst

    def _measure(self) -> None:
        for tool, ref, point in self._watch:
            now = in_hand_pose(self.tcp_pose(), self.world.object_pose(tool))
            self._worst = self._worst.worst(slip_between(ref, now, point))
