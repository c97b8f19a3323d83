"""The sim service's robot: the loaded scene's :class:`~toolcog.sim.sim_robot_io.SimRobotIO`
behind one :class:`~toolcog.motion.robot_io.RobotIO` that outlives scene loads.

:class:`SteppedRobotIO` calls ``after_step`` after every physics step (or control cycle) it
commands, so the service publishes joint states and camera frames during a motion as well
as while idle. :class:`SceneRobotIO` forwards each operation to the current scene's robot
and tells the service when a command (a motion, a gripper action, a wait) starts and ends.
The caller holds the service's world lock around each operation (the robot-io server
does); nothing here locks.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from typing import TypeVar

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.motion.executor import ExecutionResult
from toolcog.motion.slip import Slip
from toolcog.motion.trajectory import TimedTrajectory
from toolcog.sim.sim_robot_io import SimRobotIO
from toolcog.sim.world import World

T = TypeVar("T")


class SteppedRobotIO(SimRobotIO):
    """A :class:`SimRobotIO` that calls ``after_step()`` after each step it measures at."""

    def __init__(self, world: World, after_step: Callable[[], None]) -> None:
        super().__init__(world)
        self.after_step = after_step

    def _measure(self) -> None:
        # SimRobotIO measures slip after every physics step (control cycle) it commands
        super()._measure()
        self.after_step()


class NoScene(ToolcogError):
    """A robot operation came before any scene was loaded."""


class SceneRobotIO:
    """The RobotIO of whichever scene is loaded (``current()``, None before the first);
    ``started()`` / ``ended()`` bracket every command."""

    def __init__(
        self,
        current: Callable[[], SteppedRobotIO | None],
        started: Callable[[], None],
        ended: Callable[[], None],
    ) -> None:
        self._current, self._started, self._ended = current, started, ended

    def _io(self) -> SteppedRobotIO:
        io = self._current()
        if io is None:
            raise NoScene("no scene is loaded: send a LoadScene to the sim service first")
        return io

    def _command(self, run: Callable[[SteppedRobotIO], T]) -> T:
        io = self._io()
        self._started()
        try:
            return run(io)
        finally:
            self._ended()

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._io().joint_names

    @property
    def control_period(self) -> float:
        return self._io().control_period

    def joint_positions(self) -> FloatArray:
        return self._io().joint_positions()

    def joint_targets(self) -> FloatArray:
        return self._io().joint_targets()

    def execute(
        self, trajectory: TimedTrajectory, allowed_contacts: Collection[str] = ()
    ) -> ExecutionResult:
        return self._command(lambda io: io.execute(trajectory, allowed_contacts))

    def wait(self, duration: float) -> None:
        self._command(lambda io: io.wait(duration))

    def open_gripper(self) -> None:
        self._command(lambda io: io.open_gripper())

    def hold_fingers(self, q_fingers: FloatArray) -> None:
        self._command(lambda io: io.hold_fingers(q_fingers))

    def close_gripper(self, timeout: float = 2.0, settle: float = 0.3) -> float:
        return self._command(lambda io: io.close_gripper(timeout, settle))

    def tcp_pose(self) -> SE3:
        return self._io().tcp_pose()

    def object_pose(self, name: str) -> SE3:
        return self._io().object_pose(name)

    def watch(self, tool: str) -> None:
        self._io().watch(tool)

    def worst_slip(self) -> Slip:
        return self._io().worst_slip()
