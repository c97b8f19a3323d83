"""Streams a timed trajectory to a robot's joint drives and watches how well it follows.

At every control cycle k the executor commands the trajectory's state for the end of the
cycle (position and velocity of sample k + 1), advances the drive by one period and then
compares the measured positions with that sample: the tracking error. It stops, holding the
robot where it is, when a joint's error exceeds the threshold or a robot link touches
something not allowed. Positions in radians (metres for prismatic joints), time in seconds.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray
from toolcog.motion.joint_drive import Contact, JointDrive
from toolcog.motion.trajectory import TimedTrajectory

StopReason = Literal["completed", "start_mismatch", "tracking_error", "contact"]


@dataclass(frozen=True)
class ExecutorOptions:
    """Thresholds of an execution.

    Fields:
        max_tracking_error: largest |measured - commanded| position of any joint before
            the motion is stopped [rad or m].
        start_tolerance: largest distance of the robot from the trajectory's first sample
            for the motion to start [rad or m, per joint].
        settle_time: time the final sample is held (and tracked) after the motion [s].
    """

    max_tracking_error: float = 0.05
    start_tolerance: float = 0.02
    settle_time: float = 0.1

    def __post_init__(self) -> None:
        for name in ("max_tracking_error", "start_tolerance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ToolcogError(f"executor {name} must be finite and positive, got {value}")
        if not (np.isfinite(self.settle_time) and self.settle_time >= 0):
            raise ToolcogError(f"executor settle_time must be >= 0, got {self.settle_time}")


@dataclass(frozen=True)
class TrackingError:
    """Position tracking error over the executed control cycles.

    Fields:
        max_per_joint: (n,) largest |error| of each joint [rad or m].
        rms_per_joint: (n,) root mean square error of each joint [rad or m].
        max: largest |error| of any joint [rad or m].
        rms: root mean square over all joints and cycles [rad or m].
        cycles: number of control cycles measured.
    """

    max_per_joint: FloatArray
    rms_per_joint: FloatArray
    max: float
    rms: float
    cycles: int

    @staticmethod
    def of(errors: FloatArray) -> TrackingError:
        """Statistics of the errors (cycles, n) of the cycles run."""
        if len(errors) == 0:
            zero = np.zeros(errors.shape[1])
            return TrackingError(zero, zero.copy(), 0.0, 0.0, 0)
        absolute = np.abs(errors)
        return TrackingError(
            max_per_joint=absolute.max(axis=0),
            rms_per_joint=np.sqrt(np.mean(errors**2, axis=0)),
            max=float(absolute.max()),
            rms=float(np.sqrt(np.mean(errors**2))),
            cycles=len(errors),
        )


@dataclass(frozen=True)
class ExecutionResult:
    """What happened when a trajectory was executed.

    Fields:
        success: the whole trajectory ran and settled with no stop.
        reason: why it ended ("completed", or what stopped it).
        message: the reason in words, with the numbers.
        time: trajectory time reached when it ended [s].
        tracking_error: error statistics up to the end (or the stop).
        final_q: (n,) measured positions at the end [rad or m].
        contacts: the unexpected contacts that stopped it (empty otherwise).
    """

    success: bool
    reason: StopReason
    message: str
    time: float
    tracking_error: TrackingError
    final_q: FloatArray
    contacts: tuple[Contact, ...] = field(default=())


class Executor:
    """Runs timed trajectories on a :class:`JointDrive` at its control period."""

    def __init__(self, drive: JointDrive, options: ExecutorOptions | None = None) -> None:
        self.drive = drive
        self.options = options or ExecutorOptions()

    def execute(
        self,
        trajectory: TimedTrajectory,
        allowed_contacts: Collection[str] = (),
        on_cycle: Callable[[float], None] | None = None,
    ) -> ExecutionResult:
        """Stream ``trajectory`` to the drive, stopping on a tracking error or contact.

        Args:
            trajectory: sampled at the drive's control period.
            allowed_contacts: names of things the robot may touch on the way (a grasped
                tool, the object a task motion pushes).
            on_cycle: called after each control cycle with the trajectory time [s] (e.g. to
                record a held tool's pose while it is carried).
        """
        drive, opts = self.drive, self.options
        if not np.isclose(trajectory.period, drive.control_period, rtol=1e-9, atol=1e-12):
            raise ToolcogError(
                f"trajectory period {trajectory.period} s differs from the drive's control "
                f"period {drive.control_period} s; time the path at the control period"
            )
        names = trajectory.joint_names
        q_start = drive.joint_positions(names)
        gap = float(np.max(np.abs(q_start - trajectory.q[0])))
        if gap > opts.start_tolerance:
            return self._result(
                "start_mismatch",
                f"the robot is {gap:.4f} from the trajectory's start (> {opts.start_tolerance})",
                0.0,
                np.zeros((0, len(names))),
                q_start,
            )
        settle = round(opts.settle_time / trajectory.period)
        # Cycle k commands sample k + 1; past the end the last sample is held.
        last = len(trajectory.times) - 1
        targets = [min(k + 1, last) for k in range(last + settle)]
        errors = np.zeros((len(targets), len(names)))
        for cycle, k in enumerate(targets):
            drive.set_targets(names, trajectory.q[k], trajectory.qd[k])
            drive.advance()
            q = drive.joint_positions(names)
            errors[cycle] = q - trajectory.q[k]
            t = (cycle + 1) * trajectory.period
            if on_cycle is not None:
                on_cycle(t)
            touched = drive.contacts(allowed_contacts)
            if touched:
                self._hold(names, q)
                what = ", ".join(f"{c.link} touched {c.other}" for c in touched)
                return self._result(
                    "contact", f"unexpected contact at t = {t:.3f} s: {what}",
                    t, errors[: cycle + 1], q, tuple(touched),
                )  # fmt: skip
            worst = float(np.max(np.abs(errors[cycle])))
            if worst > opts.max_tracking_error:
                self._hold(names, q)
                joint = names[int(np.argmax(np.abs(errors[cycle])))]
                return self._result(
                    "tracking_error",
                    f"tracking error {worst:.4f} of {joint} at t = {t:.3f} s "
                    f"(> {opts.max_tracking_error})",
                    t, errors[: cycle + 1], q,
                )  # fmt: skip
        q = drive.joint_positions(names)
        return self._result(
            "completed", "completed", trajectory.duration, errors, q
        )  # fmt: skip

    def _hold(self, names: tuple[str, ...], q: FloatArray) -> None:
        """Stop where the robot is: its measured positions as targets, at zero velocity."""
        self.drive.set_targets(names, q, np.zeros(len(names)))

    def _result(
        self,
        reason: StopReason,
        message: str,
        time: float,
        errors: FloatArray,
        final_q: FloatArray,
        contacts: tuple[Contact, ...] = (),
    ) -> ExecutionResult:
        return ExecutionResult(
            success=reason == "completed",
            reason=reason,
            message=message,
            time=time,
            tracking_error=TrackingError.of(errors),
            final_q=final_q,
            contacts=contacts,
        )
