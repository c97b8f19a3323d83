"""The robot's operations over the bus: :class:`RemoteRobotIO` asks them, and
:func:`serve_robot_io` answers them (mounted in the sim service on its robot).

Each :class:`~toolcog.motion.robot_io.RobotIO` operation is one query on
``…/sim/robot/<op>`` (:data:`toolcog.messages.robot_io.ROBOT_OPS`), its request and reply
the messages of :mod:`toolcog.messages.robot_io`. Every query has a timeout: a command's is
``timeout_s`` plus ``slowdown`` times the simulated time it commands (the sim may run slower
than real time), so a sim that stops answering ends the operation with a
:class:`RobotIOError` naming the operation, never a hang.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Collection
from typing import TypeVar

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.messages import Keys, MessageError, decode, encode
from toolcog.messages.codec import Message
from toolcog.messages.common import ErrorReport
from toolcog.messages.robot_io import (
    CloseGripper,
    ContactInfo,
    Done,
    Executed,
    ExecuteTrajectory,
    GripperOpening,
    HoldFingers,
    JointVector,
    NamedBody,
    PoseReading,
    RobotInfo,
    RobotQuery,
    SlipReading,
    WaitFor,
)
from toolcog.motion.executor import ExecutionResult, TrackingError
from toolcog.motion.joint_drive import Contact
from toolcog.motion.robot_io import RobotIO
from toolcog.motion.slip import Slip
from toolcog.motion.trajectory import TimedTrajectory
from toolcog_services.bus import Bus
from toolcog_services.node import ServiceNode

R = TypeVar("R", bound=Message)
Q = TypeVar("Q", bound=Message)


class RobotIOError(ToolcogError):
    """The robot did not do an operation: it refused it, or did not answer in time."""


# --- conversions (both sides) -------------------------------------------------------------
def trajectory_message(
    trajectory: TimedTrajectory, allowed_contacts: Collection[str]
) -> ExecuteTrajectory:
    return ExecuteTrajectory(
        joint_names=list(trajectory.joint_names),
        period_s=trajectory.period,
        times=np.asarray(trajectory.times, dtype=float),
        q=np.asarray(trajectory.q, dtype=float),
        qd=np.asarray(trajectory.qd, dtype=float),
        qdd=np.asarray(trajectory.qdd, dtype=float),
        allowed_contacts=sorted(allowed_contacts),
    )


def trajectory_of(message: ExecuteTrajectory) -> TimedTrajectory:
    return TimedTrajectory(
        tuple(message.joint_names),
        message.period_s,
        np.array(message.times),
        np.array(message.q),
        np.array(message.qd),
        np.array(message.qdd),
    )


def executed_message(result: ExecutionResult, wall_s: float) -> Executed:
    e = result.tracking_error
    return Executed(
        wall_s=wall_s,
        success=result.success,
        reason=result.reason,
        message=result.message,
        time_s=result.time,
        final_q=np.asarray(result.final_q, dtype=float),
        error_max_per_joint=np.asarray(e.max_per_joint, dtype=float),
        error_rms_per_joint=np.asarray(e.rms_per_joint, dtype=float),
        error_max=e.max,
        error_rms=e.rms,
        cycles=e.cycles,
        contacts=[
            ContactInfo(link=c.link, other=c.other, impulse=c.impulse) for c in result.contacts
        ],
    )


def execution_result(message: Executed) -> ExecutionResult:
    tracking = TrackingError(
        np.array(message.error_max_per_joint),
        np.array(message.error_rms_per_joint),
        message.error_max,
        message.error_rms,
        message.cycles,
    )
    return ExecutionResult(
        success=message.success,
        reason=message.reason,
        message=message.message,
        time=message.time_s,
        tracking_error=tracking,
        final_q=np.array(message.final_q),
        contacts=tuple(Contact(c.link, c.other, c.impulse) for c in message.contacts),
    )


# --- the asking side ----------------------------------------------------------------------
class RemoteRobotIO:
    """A :class:`~toolcog.motion.robot_io.RobotIO` whose every operation is a query to the
    robot served on ``bus`` under ``keys`` (asks ``info`` once, at construction).

    Args:
        timeout_s: longest wait for any answer [s], plus, for a command, ``slowdown`` times
            the simulated time it commands.
        on_command: called with the operation and the simulated time it commands [s]
            before each command that moves the robot (e.g. to report progress).
    """

    #: The operations that move the robot.
    COMMANDS = frozenset({"execute", "wait", "open_gripper", "hold_fingers", "close_gripper"})

    def __init__(
        self,
        bus: Bus,
        keys: Keys,
        timeout_s: float = 10.0,
        slowdown: float = 5.0,
        on_command: Callable[[str, float], None] | None = None,
    ):
        if not (timeout_s > 0 and slowdown >= 0):
            raise ToolcogError(
                f"timeout_s must be > 0 and slowdown >= 0, got {timeout_s}, {slowdown}"
            )
        self.bus, self.keys, self.timeout_s, self.slowdown = bus, keys, timeout_s, slowdown
        self.on_command = on_command
        #: op -> (queries, total round-trip wall time [s]) (for benchmarks).
        self.round_trips: dict[str, tuple[int, float]] = {}
        info = self._ask("info", RobotQuery(), RobotInfo)
        self._joint_names = tuple(info.joint_names)
        self._control_period = info.control_period_s

    def _ask(self, op: str, request: Message, reply: type[R], commanded_s: float = 0.0) -> R:
        if op in self.COMMANDS and self.on_command is not None:
            self.on_command(op, commanded_s)
        timeout = self.timeout_s + self.slowdown * commanded_s
        started = time.perf_counter()
        replies = self.bus.query(self.keys.sim_robot(op), encode(request), timeout_s=timeout)
        waited = time.perf_counter() - started
        count, total = self.round_trips.get(op, (0, 0.0))
        self.round_trips[op] = (count + 1, total + waited)
        if not replies or replies[0].timed_out:
            why = f"within {timeout:.1f} s" if waited >= 0.9 * timeout else "(no sim serves it)"
            raise RobotIOError(f"the sim did not answer robot/{op} {why}")
        answer = replies[0]
        if not answer.ok:
            raise RobotIOError(f"robot/{op} failed: {_reason(answer.payload)}")
        try:
            return decode(answer.payload, reply)
        except MessageError as error:
            raise RobotIOError(f"robot/{op}: bad reply: {error}") from error

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._joint_names

    @property
    def control_period(self) -> float:
        return self._control_period

    def joint_positions(self) -> FloatArray:
        return np.array(self._ask("joint_positions", RobotQuery(), JointVector).q)

    def joint_targets(self) -> FloatArray:
        return np.array(self._ask("joint_targets", RobotQuery(), JointVector).q)

    def execute(
        self, trajectory: TimedTrajectory, allowed_contacts: Collection[str] = ()
    ) -> ExecutionResult:
        request = trajectory_message(trajectory, allowed_contacts)
        return execution_result(self._ask("execute", request, Executed, trajectory.duration))

    def wait(self, duration: float) -> None:
        self._ask("wait", WaitFor(duration_s=duration), Done, duration)

    def open_gripper(self) -> None:
        self._ask("open_gripper", RobotQuery(), Done)

    def hold_fingers(self, q_fingers: FloatArray) -> None:
        self._ask("hold_fingers", HoldFingers(q=np.asarray(q_fingers, dtype=float)), Done)

    def close_gripper(self, timeout: float = 2.0, settle: float = 0.3) -> float:
        request = CloseGripper(timeout_s=timeout, settle_s=settle)
        return self._ask("close_gripper", request, GripperOpening, timeout + settle).opening_m

    def tcp_pose(self) -> SE3:
        return SE3.from_matrix(self._ask("tcp_pose", RobotQuery(), PoseReading).T)

    def object_pose(self, name: str) -> SE3:
        return SE3.from_matrix(self._ask("object_pose", NamedBody(name=name), PoseReading).T)

    def watch(self, tool: str) -> None:
        self._ask("watch", NamedBody(name=tool), Done)

    def worst_slip(self) -> Slip:
        reading = self._ask("worst_slip", RobotQuery(), SlipReading)
        return Slip(reading.mm, reading.deg)


def _reason(payload: bytes) -> str:
    """The reason in an error reply (an ErrorReport), else its text."""
    try:
        return decode(payload, ErrorReport).reason
    except MessageError:
        return payload.decode(errors="replace")[:300]


# --- the answering side -------------------------------------------------------------------
def serve_robot_io(
    node: ServiceNode,
    io: RobotIO,
    lock: threading.Lock,
    after_command: Callable[[str], None] | None = None,
) -> None:
    """Answer every operation of ``io`` on ``…/sim/robot/<op>`` of ``node``, each under
    ``lock`` (the sim's: nothing else steps or reads the world meanwhile). A request that is
    not the operation's message (or that the robot refuses) is rejected with the reason.
    ``after_command(op)``: called after each command that moves the robot, outside the lock
    and before the reply (e.g. to publish camera frames of the robot's new state)."""

    def serve(op: str, request: type[Q], act: Callable[[Q], Message], moves: bool = False) -> None:
        def work(payload: bytes) -> bytes:
            message = (
                request() if not payload and request is RobotQuery else node.read(payload, request)
            )
            with lock:
                started = time.perf_counter()
                reply = act(message)
                wall = time.perf_counter() - started
            if moves and after_command is not None:
                after_command(op)
            return encode(reply.model_copy(update={"wall_s": wall}))

        node.answer(node.keys.sim_robot(op), work, threaded=True)

    def done(op: str) -> Done:
        return Done(wall_s=0.0, op=op)

    def vector(q: FloatArray) -> JointVector:
        return JointVector(wall_s=0.0, q=np.asarray(q, dtype=float))

    def pose(T: SE3) -> PoseReading:
        return PoseReading(wall_s=0.0, T=T.as_matrix())

    def info(_: RobotQuery) -> RobotInfo:
        names, period = list(io.joint_names), io.control_period
        return RobotInfo(wall_s=0.0, joint_names=names, control_period_s=period)

    def execute(m: ExecuteTrajectory) -> Executed:
        return executed_message(io.execute(trajectory_of(m), set(m.allowed_contacts)), 0.0)

    def wait(m: WaitFor) -> Done:
        io.wait(m.duration_s)
        return done("wait")

    def open_gripper(_: RobotQuery) -> Done:
        io.open_gripper()
        return done("open_gripper")

    def hold_fingers(m: HoldFingers) -> Done:
        io.hold_fingers(np.array(m.q))
        return done("hold_fingers")

    def close_gripper(m: CloseGripper) -> GripperOpening:
        return GripperOpening(wall_s=0.0, opening_m=io.close_gripper(m.timeout_s, m.settle_s))

    def watch(m: NamedBody) -> Done:
        io.watch(m.name)
        return done("watch")

    def worst_slip(_: RobotQuery) -> SlipReading:
        worst = io.worst_slip()
        return SlipReading(wall_s=0.0, mm=worst.mm, deg=worst.deg)

    serve("info", RobotQuery, info)
    serve("joint_positions", RobotQuery, lambda _: vector(io.joint_positions()))
    serve("joint_targets", RobotQuery, lambda _: vector(io.joint_targets()))
    serve("execute", ExecuteTrajectory, execute, moves=True)
    serve("wait", WaitFor, wait, moves=True)
    serve("open_gripper", RobotQuery, open_gripper, moves=True)
    serve("hold_fingers", HoldFingers, hold_fingers, moves=True)
    serve("close_gripper", CloseGripper, close_gripper, moves=True)
    serve("tcp_pose", RobotQuery, lambda _: pose(io.tcp_pose()))
    serve("object_pose", NamedBody, lambda m: pose(io.object_pose(m.name)))
    serve("watch", NamedBody, watch)
    serve("worst_slip", RobotQuery, worst_slip)
