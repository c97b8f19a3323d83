"""The robot's own task controllers: push forward, push sideways, pull back, lift.

Each controller moves a *touching frame* — any frame whose +z is the outward normal of the
surface that touches the object (the palm, the side of the palm, the flat of the hand, or
a tool's functionality frame) — so that the object moves by ``distance`` along the task
direction. It returns the Cartesian motion of that frame; whatever carries it (a hand
alone, the whole robot through IK, a hand holding a tool) follows
``T_world_touch(t) @ T_touch_body``.

World frame: x towards the table, y left, z up; metres, seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray, rotation_with_z, unit_vector
from toolcog.validation import require_non_negative, require_positive

#: Task name -> unit direction of the object's motion in the world frame.
TASK_DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "push-forward": (1.0, 0.0, 0.0),
    "push-sideways": (0.0, 1.0, 0.0),
    "pull-back": (-1.0, 0.0, 0.0),
    "lift": (0.0, 0.0, 1.0),
}
TASKS = tuple(TASK_DIRECTIONS)


def check_task(task: str) -> str:
    """``task`` if known; otherwise a ToolcogError listing the known tasks."""
    if task not in TASK_DIRECTIONS:
        raise ToolcogError(f"unknown task {task!r}; tasks: {', '.join(TASKS)}")
    return task


@dataclass(frozen=True)
class MotionParams:
    """Timing and clearances of a task motion.

    Fields:
        speed: mean speed of the touching frame while it moves [m/s].
        approach_clearance: gap between the touching surface and the object at the start [m].
        table_clearance: lowest point of the moving body above the table top [m].
        hold: time the body stays still before moving (a lifted object settles) [s].
        settle: time the body stays still after the motion [s].
    """

    speed: float = 0.15
    approach_clearance: float = 0.02
    table_clearance: float = 0.003
    hold: float = 0.0
    settle: float = 0.2

    def __post_init__(self) -> None:
        require_positive("motion", speed=self.speed)
        require_non_negative(
            "motion",
            approach_clearance=self.approach_clearance,
            table_clearance=self.table_clearance,
            hold=self.hold,
            settle=self.settle,
        )


@dataclass(frozen=True)
class TaskMotion:
    """A straight-line motion of the touching frame at constant orientation.

    Fields:
        rotation: R_world_touch (3, 3), constant.
        start: position of the touching frame's origin at t = 0 [m], world.
        end: its position at the end of the motion [m], world.
        hold: still time before moving [s].
        move: duration of the move (minimum-jerk profile) [s].
        settle: still time after it [s].
    """

    rotation: FloatArray
    start: FloatArray
    end: FloatArray
    hold: float
    move: float
    settle: float

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return self.hold + self.move + self.settle

    def progress(self, t: float) -> float:
        """Fraction of the path covered at time ``t`` [s] (minimum-jerk in time)."""
        s = float(np.clip((t - self.hold) / self.move, 0.0, 1.0))
        return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)

    def pose_at(self, t: float) -> SE3:
        """``T_world_touch`` at time ``t`` [s]."""
        s = self.progress(t)
        return SE3(self.rotation, self.start + s * (self.end - self.start))

    def body_pose_at(self, t: float, T_touch_body: SE3) -> SE3:
        """``T_world_body`` at time ``t`` of the body that carries the touching frame."""
        return self.pose_at(t) @ T_touch_body


def touch_rotation(direction: ArrayLike) -> FloatArray:
    """R_world_touch for pushing along ``direction``: z along it, x as close to up as can be.

    For a vertical direction (lifting), x points along world +x (away from the robot).
    """
    z = unit_vector(direction, "task direction")
    hint = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    return rotation_with_z(z, hint)


def clear_height(body_points_touch: ArrayLike, rotation: FloatArray, clearance: float) -> float:
    """Lowest height of the touching frame's origin above the table keeping the body clear.

    Args:
        body_points_touch: (k, 3) points of the moving body in the touching frame [m].
        rotation: R_world_touch.
        clearance: gap left between the body's lowest point and the table [m].
    """
    pts = np.asarray(body_points_touch, dtype=float).reshape(-1, 3)
    lowest = float(np.min(pts @ rotation[2]))
    return clearance - lowest


def plan_push(
    direction: ArrayLike,
    object_center: ArrayLike,
    object_half_extent: float,
    object_height: float,
    table_z: float,
    body_points_touch: ArrayLike,
    distance: float,
    params: MotionParams,
    lateral_band: tuple[float, float] | None = None,
    height: float | None = None,
) -> TaskMotion:
    """Push (or pull) an object on the table by ``distance`` [m] along a horizontal direction.

    The touching surface starts ``approach_clearance`` behind the object's face, meets it,
    and stops once the object's centre is ``distance`` beyond where it was.

    Args:
        direction: horizontal unit vector of the object's motion (world).
        object_center: where the controller believes the object's centre is [m], world.
        object_half_extent: object's half size along ``direction`` [m].
        object_height: object's height [m]; the frame aims at mid-height unless the body
            would then touch the table.
        table_z: height of the table top [m].
        body_points_touch: (k, 3) points on the moving body's surface, touching frame [m]
            (dense enough to find which part of it meets the object).
        distance: how far the object must move [m].
        params: timing and clearances.
        lateral_band: the span [m] of the object across the direction, as y of the touching
            frame: only the body's points there can meet it (None: any, the object being
            as wide as the body), so a finger beside the object is no part of the face.
        height: the touching frame's origin above the table [m] (e.g. where a plan checked
            the push); None: the object's mid-height. Either is raised where the body would
            otherwise come closer to the table than ``params.table_clearance``.
    """
    d = np.asarray(direction, dtype=float)
    if abs(d[2]) > 1e-9:
        raise ToolcogError(
            f"a push direction must be horizontal, got {np.asarray(direction).tolist()}"
        )
    rotation = touch_rotation(d)
    d = rotation[:, 2]
    if not distance > 0:
        raise ToolcogError(f"push distance must be positive, got {distance}")
    center = np.asarray(object_center, dtype=float)
    pts = np.asarray(body_points_touch, dtype=float).reshape(-1, 3)
    if not len(pts) or not np.all(np.isfinite(pts)):
        raise ToolcogError(
            f"a push needs finite points on the moving body's surface, got {len(pts)} points"
        )
    if height is not None and not np.isfinite(height):
        raise ToolcogError(f"a push's height above the table must be finite, got {height}")
    wanted = 0.5 * object_height if height is None else height
    height = max(wanted, clear_height(pts, rotation, params.table_clearance))
    # The part of the body that meets the object is the one at the object's heights: its
    # most advanced point along the push may lie ahead of or behind the frame's origin.
    z_rel = pts @ rotation[2]
    band = (z_rel >= -height) & (z_rel <= object_height - height)
    if lateral_band is not None:
        band &= (pts[:, 1] >= lateral_band[0]) & (pts[:, 1] <= lateral_band[1])
    lead = float(np.max(pts[band, 2])) if np.any(band) else 0.0
    face = center - object_half_extent * d
    face[2] = table_z + height
    origin = face - lead * d
    start = origin - params.approach_clearance * d
    end = origin + distance * d
    move = (params.approach_clearance + distance) / params.speed
    return TaskMotion(rotation, start, end, params.hold, move, params.settle)


def plan_lift(support_point: ArrayLike, distance: float, params: MotionParams) -> TaskMotion:
    """Lift an object resting on the touching surface by ``distance`` [m] straight up.

    Args:
        support_point: where the touching frame's origin starts [m], world.
        distance: lift height [m].
        params: timing (``hold`` lets the object settle on the surface first).
    """
    if not distance > 0:
        raise ToolcogError(f"lift distance must be positive, got {distance}")
    rotation = touch_rotation((0.0, 0.0, 1.0))
    start = np.asarray(support_point, dtype=float)
    end = start + np.array([0.0, 0.0, distance])
    return TaskMotion(rotation, start, end, params.hold, distance / params.speed, params.settle)


def straight_move(T_start: SE3, T_end: SE3, speed: float, settle: float = 0.0) -> TaskMotion:
    """A straight line of the TCP from ``T_start`` to ``T_end`` (same orientation) at mean
    ``speed`` [m/s], minimum-jerk in time, still for ``settle`` [s] after it."""
    if not np.allclose(T_start.rotation, T_end.rotation, atol=1e-9):
        raise ToolcogError("a straight move keeps the orientation: start and end differ")
    if not speed > 0:
        raise ToolcogError(f"move speed must be positive, got {speed}")
    length = float(np.linalg.norm(T_end.translation - T_start.translation))
    move = max(length / speed, 0.05)
    return TaskMotion(T_start.rotation, T_start.translation, T_end.translation, 0.0, move, settle)
