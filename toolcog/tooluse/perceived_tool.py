"""A tool as the robot perceived it on the rack: what the full-robot augmentation works on.

Everything here comes from the robot's cameras (segmented cloud, functionality detection,
the tool's 2D outline), never from the object library's truth; ``truth_name`` travels
along for reports only.

Frames. ``T_world_plane`` is the 2D tool's plane on the rack (world frame, metres): z is
the plane normal pointing towards the side the gripper comes from (out of the rack board,
towards the robot), x and y span the plane; ``tool2d`` (outline, push and grasp
candidates) is in this frame's x-y. A rack grasp approaches along -z, so once the hand
turns its approach straight down to use the tool on the table, the plane's z points up
and the outline lies on the table plane unmirrored, turned by the tool's heading.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.planar.tool2d import Tool2D

#: What a tool (or the hand) does to the object: push it away, or pull it back.
Motion = Literal["push", "pull"]
MOTIONS: tuple[Motion, ...] = ("push", "pull")


@dataclass(frozen=True)
class PerceivedTool:
    """One object seen on the rack, with its candidates.

    Fields:
        label: what the robot calls it (e.g. ``rack0``, in rack order).
        points: (N, 3) its segmented cloud, world frame [m].
        T_world_plane: the plane of its 2D tool, see the module docstring.
        tool2d: outline, push points (with outward normals) and medial-axis grasps, in the
            plane frame [m].
        functional: per motion, (P,) True where push point p of ``tool2d`` is backed by a
            detected functionality candidate of that motion's templates (push: push-forward
            and push-sideways; pull: pull-back). All False: the tool cannot do that motion.
        thickness: the tool's extent along the plane normal behind its seen surface [m]
            (estimated; used to keep the held tool clear of the table).
        truth_name: the library object's name, for reports only; planning never reads it.
    """

    label: str
    points: FloatArray
    T_world_plane: SE3
    tool2d: Tool2D
    functional: dict[str, NDArray[np.bool_]] = field(default_factory=dict)
    thickness: float = 0.03
    truth_name: str | None = None

    def usable(self, motion: Motion) -> NDArray[np.bool_]:
        """(P,) the push points usable for ``motion`` (none when it was not detected)."""
        mask = self.functional.get(motion)
        if mask is None:
            return np.zeros(self.tool2d.n_push, dtype=bool)
        return np.asarray(mask, dtype=bool)

    @property
    def approach(self) -> FloatArray:
        """(3,) the rack grasp's approach direction, world frame: into the plane (-z)."""
        return -self.T_world_plane.rotation[:, 2]
