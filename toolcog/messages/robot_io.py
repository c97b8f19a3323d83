"""Messages of the robot's operations (:class:`toolcog.motion.robot_io.RobotIO`) over the
bus: one request and one reply type per operation, on ``…/sim/robot/<op>``.

Joint vectors are (nq,) float64 in the robot's joint order (:class:`RobotInfo`), radians
(metres for prismatic joints); poses are ``T_world_<frame>`` as 4×4 float64 [m]; times in
seconds. Every reply carries ``wall_s``, the wall time the robot's side took.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from toolcog.messages.arrays import ArraySpec
from toolcog.messages.codec import Message, register

#: The operations, each the last chunk of its key ``…/sim/robot/<op>``.
ROBOT_OPS = (
    "info",
    "joint_positions",
    "joint_targets",
    "execute",
    "wait",
    "open_gripper",
    "hold_fingers",
    "close_gripper",
    "tcp_pose",
    "object_pose",
    "watch",
    "worst_slip",
)
#: [s] longest command (a trajectory, a wait, a gripper closing): a task's moves last seconds.
MAX_COMMAND_S = 600.0
#: samples of one trajectory (600 s at a 1 ms control period).
MAX_SAMPLES = 600_000
#: joints of a robot (olivia has 10).
MAX_JOINTS = 64


def _finite(message: Message, *names: str) -> None:
    for name in names:
        if not np.all(np.isfinite(getattr(message, name))):
            raise ValueError(f"{name} must be finite")


# --- requests -----------------------------------------------------------------------------
@register
class RobotQuery(Message):
    """Request of an operation without arguments (info, joint_positions, joint_targets,
    open_gripper, tcp_pose, worst_slip); an empty payload also does."""

    MESSAGE_TYPE: ClassVar[str] = "RobotQuery"
    MESSAGE_VERSION: ClassVar[int] = 1


@register
class ExecuteTrajectory(Message):
    """Request of ``execute``: a timed trajectory of some of the joints, sampled every
    ``period_s``, and what the robot may touch on the way."""

    MESSAGE_TYPE: ClassVar[str] = "ExecuteTrajectory"
    MESSAGE_VERSION: ClassVar[int] = 1
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {
        "times": ArraySpec("<f8", (None,)),
        "q": ArraySpec("<f8", (None, None)),
        "qd": ArraySpec("<f8", (None, None)),
        "qdd": ArraySpec("<f8", (None, None)),
    }

    joint_names: list[str] = Field(
        min_length=1, max_length=MAX_JOINTS, description="The n joints, in column order."
    )
    period_s: float = Field(gt=0, le=1.0, description="Sample period [s].")
    times: np.ndarray = Field(description="(T,) sample times [s].")
    q: np.ndarray = Field(description="(T, n) positions [rad or m].")
    qd: np.ndarray = Field(description="(T, n) velocities [rad/s or m/s].")
    qdd: np.ndarray = Field(description="(T, n) accelerations [rad/s^2 or m/s^2].")
    allowed_contacts: list[str] = Field(
        default_factory=list, description="Bodies the robot may touch (a held tool, ...)."
    )

    @model_validator(mode="after")
    def _consistent(self) -> ExecuteTrajectory:
        samples, n = len(self.times), len(self.joint_names)
        if not 1 <= samples <= MAX_SAMPLES:
            raise ValueError(f"a trajectory has 1 to {MAX_SAMPLES} samples, got {samples}")
        for name in ("q", "qd", "qdd"):
            if getattr(self, name).shape != (samples, n):
                raise ValueError(f"{name} must have shape ({samples}, {n})")
        _finite(self, "times", "q", "qd", "qdd")
        if samples * self.period_s > MAX_COMMAND_S:
            raise ValueError(f"a trajectory lasts at most {MAX_COMMAND_S} s")
        return self


@register
class WaitFor(Message):
    """Request of ``wait``: hold the arm (and the grip) for ``duration_s``."""

    MESSAGE_TYPE: ClassVar[str] = "WaitFor"
    MESSAGE_VERSION: ClassVar[int] = 1

    duration_s: float = Field(ge=0, le=MAX_COMMAND_S, description="How long [s].")


@register
class HoldFingers(Message):
    """Request of ``hold_fingers``: the gripper's joints to these positions, held."""

    MESSAGE_TYPE: ClassVar[str] = "HoldFingers"
    MESSAGE_VERSION: ClassVar[int] = 1
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {"q": ArraySpec("<f8", (None,))}

    q: np.ndarray = Field(description="(k,) finger positions, the gripper's joint order [m].")

    @model_validator(mode="after")
    def _check(self) -> HoldFingers:
        _finite(self, "q")
        return self


@register
class CloseGripper(Message):
    """Request of ``close_gripper``."""

    MESSAGE_TYPE: ClassVar[str] = "CloseGripper"
    MESSAGE_VERSION: ClassVar[int] = 1

    timeout_s: float = Field(default=2.0, gt=0, le=MAX_COMMAND_S, description="At most [s].")
    settle_s: float = Field(default=0.3, ge=0, le=MAX_COMMAND_S, description="Squeeze [s].")


@register
class NamedBody(Message):
    """Request of ``object_pose`` and ``watch``: a body of the world by name."""

    MESSAGE_TYPE: ClassVar[str] = "NamedBody"
    MESSAGE_VERSION: ClassVar[int] = 1

    name: str = Field(min_length=1, max_length=200, description="The body's name.")


# --- replies ------------------------------------------------------------------------------
class _Reply(Message):
    wall_s: float = Field(ge=0, description="Wall time the operation took on the robot [s].")


@register
class RobotInfo(_Reply):
    """Reply of ``info``: the robot's joints and control period."""

    MESSAGE_TYPE: ClassVar[str] = "RobotInfo"
    MESSAGE_VERSION: ClassVar[int] = 1

    joint_names: list[str] = Field(min_length=1, max_length=MAX_JOINTS, description="Joints.")
    control_period_s: float = Field(gt=0, le=1.0, description="Control period [s].")


@register
class JointVector(_Reply):
    """Reply of ``joint_positions`` and ``joint_targets``."""

    MESSAGE_TYPE: ClassVar[str] = "JointVector"
    MESSAGE_VERSION: ClassVar[int] = 1
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {"q": ArraySpec("<f8", (None,))}

    q: np.ndarray = Field(description="(nq,) joint values [rad or m].")

    @model_validator(mode="after")
    def _check(self) -> JointVector:
        _finite(self, "q")
        return self


class ContactInfo(BaseModel):
    """A robot link touching something (:class:`toolcog.motion.joint_drive.Contact`)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    link: str
    other: str
    impulse: float = Field(ge=0, description="Over the last control period [N s].")


@register
class Executed(_Reply):
    """Reply of ``execute``: the fields of :class:`toolcog.motion.executor.ExecutionResult`
    (its tracking error flattened)."""

    MESSAGE_TYPE: ClassVar[str] = "Executed"
    MESSAGE_VERSION: ClassVar[int] = 1
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {
        "final_q": ArraySpec("<f8", (None,)),
        "error_max_per_joint": ArraySpec("<f8", (None,)),
        "error_rms_per_joint": ArraySpec("<f8", (None,)),
    }

    success: bool
    reason: Literal["completed", "start_mismatch", "tracking_error", "contact"]
    message: str
    time_s: float = Field(ge=0, description="Trajectory time reached [s].")
    final_q: np.ndarray = Field(description="(n,) measured positions at the end.")
    error_max_per_joint: np.ndarray = Field(description="(n,) largest |tracking error|.")
    error_rms_per_joint: np.ndarray = Field(description="(n,) RMS tracking error.")
    error_max: float = Field(ge=0, description="Largest |tracking error| [rad or m].")
    error_rms: float = Field(ge=0, description="RMS tracking error [rad or m].")
    cycles: int = Field(ge=0, description="Control cycles measured.")
    contacts: list[ContactInfo] = Field(default_factory=list, description="What stopped it.")

    @model_validator(mode="after")
    def _check(self) -> Executed:
        _finite(self, "final_q", "error_max_per_joint", "error_rms_per_joint")
        return self


@register
class Done(_Reply):
    """Reply of ``wait``, ``open_gripper``, ``hold_fingers`` and ``watch``."""

    MESSAGE_TYPE: ClassVar[str] = "RobotDone"
    MESSAGE_VERSION: ClassVar[int] = 1

    op: str = Field(description="The operation done.")


@register
class GripperOpening(_Reply):
    """Reply of ``close_gripper``: the fingers' mean position left [m]."""

    MESSAGE_TYPE: ClassVar[str] = "GripperOpening"
    MESSAGE_VERSION: ClassVar[int] = 1

    opening_m: float


@register
class PoseReading(_Reply):
    """Reply of ``tcp_pose`` and ``object_pose``: ``T_world_<frame>``."""

    MESSAGE_TYPE: ClassVar[str] = "PoseReading"
    MESSAGE_VERSION: ClassVar[int] = 1
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {"T": ArraySpec("<f8", (4, 4))}

    T: np.ndarray = Field(description="(4, 4) homogeneous pose [m].")

    @model_validator(mode="after")
    def _check(self) -> PoseReading:
        _finite(self, "T")
        return self


@register
class SlipReading(_Reply):
    """Reply of ``worst_slip``: the watched tool's worst slip since the watch."""

    MESSAGE_TYPE: ClassVar[str] = "SlipReading"
    MESSAGE_VERSION: ClassVar[int] = 1

    mm: float = Field(ge=0, description="Translation of the reference point [mm].")
    deg: float = Field(ge=0, description="Rotation [deg].")
