"""What an executor needs from a robot: read joints, command their drives, step, feel contact.

:class:`JointDrive` is the contract between :class:`toolcog.motion.executor.Executor` and a
robot, simulated (``toolcog.sim.world_drive.WorldJointDrive``) or real. Joints are named;
positions in radians (metres for prismatic joints), velocities per second.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass
from typing import Protocol

from toolcog.kinematics.poses import FloatArray


@dataclass(frozen=True)
class Contact:
    """A robot link touching something.

    Fields:
        link: the robot link.
        other: what it touches (an object, the table, the rack ...).
        impulse: magnitude of the contact impulse over the last control period [N s].
    """

    link: str
    other: str
    impulse: float


class JointDrive(Protocol):
    """Position + velocity drives of a robot's joints, advanced one control period at a time."""

    @property
    def control_period(self) -> float:
        """Time one :meth:`advance` moves on [s]."""
        ...

    def joint_positions(self, names: Sequence[str]) -> FloatArray:
        """Measured positions (k,) of the named joints [rad or m]."""
        ...

    def joint_velocities(self, names: Sequence[str]) -> FloatArray:
        """Measured velocities (k,) of the named joints [rad/s or m/s]."""
        ...

    def set_targets(self, names: Sequence[str], q: FloatArray, qd: FloatArray) -> None:
        """Drive targets of the named joints: positions (k,) and velocities (k,); the other
        joints keep theirs."""
        ...

    def advance(self) -> None:
        """Move on by one control period."""
        ...

    def contacts(self, allowed: Collection[str]) -> list[Contact]:
        """Contacts of robot links, during the last period, with anything not in
        ``allowed`` (names of things the robot may touch, e.g. a grasped tool)."""
        ...
