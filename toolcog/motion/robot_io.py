"""What a motion executor needs from a robot, one whole command at a time.

:class:`RobotIO` is the contract between the :class:`~toolcog.motion.picker.Picker` (which
plans, times and checks motions) and the robot that runs them: a simulated one
(``toolcog.sim.sim_robot_io.SimRobotIO``), one in another process
(``toolcog_services.robot_io_remote.RemoteRobotIO``) or a real one. Each operation is a
whole command (a trajectory, a gripper closing, a wait), never a single physics step, so
that each can be one request over a network; the control loop and the slip measurement
run on the robot's side.

Joint vectors are (nq,) in the order of :attr:`RobotIO.joint_names`, radians (metres for
prismatic joints); poses are in the world frame, translations in metres; times in seconds.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Protocol

from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.motion.executor import ExecutionResult
from toolcog.motion.slip import Slip
from toolcog.motion.trajectory import TimedTrajectory


class RobotIO(Protocol):
    """A robot arm with a parallel gripper and the sensors the picker reads."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The robot's nq joints, in the order of every joint vector."""
        ...

    @property
    def control_period(self) -> float:
        """Period a trajectory given to :meth:`execute` must be sampled at [s]."""
        ...

    def joint_positions(self) -> FloatArray:
        """Measured joint positions (nq,) now."""
        ...

    def joint_targets(self) -> FloatArray:
        """Joint drive targets (nq,) now (where the drives hold the robot)."""
        ...

    def execute(
        self, trajectory: TimedTrajectory, allowed_contacts: Collection[str] = ()
    ) -> ExecutionResult:
        """Stream ``trajectory`` (some of the joints, sampled at :attr:`control_period`) to
        the drives; stop, holding the robot where it is, on a tracking error or on a contact
        of a robot link with anything not named in ``allowed_contacts`` (a grasped tool, a
        pushed object). The watched tool's slip is measured at every control cycle."""
        ...

    def wait(self, duration: float) -> None:
        """Hold the arm's targets (and the gripper's grip) for ``duration`` [s]."""
        ...

    def open_gripper(self) -> None:
        """Fingers to their open position at once, and released from any hold or grip."""
        ...

    def hold_fingers(self, q_fingers: FloatArray) -> None:
        """Fingers (the gripper's joints, in its order) to positions ``q_fingers`` [m] at
        once, and held there (a hand posture for pushing with the bare hand)."""
        ...

    def close_gripper(self, timeout: float = 2.0, settle: float = 0.3) -> float:
        """Close the fingers with the gripper's force until they stop (on an object, or
        shut; at most ``timeout`` [s]), keep squeezing for ``settle`` [s] (and from then on,
        until opened); returns the opening left: the fingers' mean position [m]."""
        ...

    def tcp_pose(self) -> SE3:
        """``T_world_tcp``: the tool centre point's pose now (forward kinematics of the
        measured joints)."""
        ...

    def object_pose(self, name: str) -> SE3:
        """``T_world_object`` of object ``name`` now. The stand-in for a pose sensor we do
        not model (a tracked marker, the in-hand pose measurement): callers read it for an
        object in or at the hand only."""
        ...

    def watch(self, tool: str) -> None:
        """Measure the slip of ``tool`` in the hand from now on, at every control cycle of
        what follows, against its pose in the TCP frame now, at the tool point now at the
        TCP (the sliding between pads and tool); resets :meth:`worst_slip`."""
        ...

    def worst_slip(self) -> Slip:
        """The worst slip of the watched tool since :meth:`watch` (none before a watch)."""
        ...
