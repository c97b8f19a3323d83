"""Checks of a timed trajectory against the path it was timed from and against the world.

A timed trajectory cuts the corners of its piecewise-linear path (by at most the timing's
``max_deviation``), so the planner's collision checks of the path do not cover it by
themselves: :func:`first_invalid_time` re-checks the trajectory itself, densely, and
:func:`time_path_checked` times a path again with smaller corner cuts until it passes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray
from toolcog.motion.timing import TimingOptions, path_distance, time_path
from toolcog.motion.trajectory import JointLimits, TimedTrajectory


def deviation_from_path(trajectory: TimedTrajectory, path: ArrayLike) -> float:
    """Largest Euclidean joint-space distance [rad] of the trajectory's samples from the
    piecewise-linear ``path`` (N, n)."""
    return float(np.max(path_distance(trajectory.q, path)))


def limit_ratios(trajectory: TimedTrajectory, limits: JointLimits) -> tuple[float, float, float]:
    """Largest |qd| / v_max, |qdd| / a_max and finite-difference |jerk| / j_max over the
    samples and joints (1.0: at the limit)."""
    return (
        float(np.max(np.abs(trajectory.qd) / limits.velocity)),
        float(np.max(np.abs(trajectory.qdd) / limits.acceleration)),
        float(np.max(np.abs(trajectory.jerk()) / limits.jerk, initial=0.0)),
    )


def first_invalid_time(
    trajectory: TimedTrajectory,
    is_valid: Callable[[FloatArray], bool],
    resolution: float,
) -> float | None:
    """Earliest time [s] at which ``is_valid(q)`` fails along the trajectory, or None.

    Args:
        trajectory: the timed motion.
        is_valid: validity of a configuration (n,), e.g. "not in collision".
        resolution: largest Euclidean joint-space step [rad] between two checked
            configurations; between samples the trajectory is interpolated (cubic Hermite).
    """
    if not (np.isfinite(resolution) and resolution > 0):
        raise ToolcogError(f"check resolution must be finite and positive, got {resolution}")
    if not is_valid(trajectory.q[0]):
        return 0.0
    steps = np.linalg.norm(np.diff(trajectory.q, axis=0), axis=1)
    for k, step in enumerate(steps):
        count = int(np.ceil(step / resolution))
        for s in np.arange(1, count + 1) / max(count, 1):
            t = float(trajectory.times[k] + s * trajectory.period)
            q = trajectory.q[k + 1] if s == 1.0 else trajectory.at(t).q
            if not is_valid(q):
                return t
    return None


def time_path_checked(
    path: ArrayLike,
    limits: JointLimits,
    is_valid: Callable[[FloatArray], bool],
    resolution: float,
    joint_names: tuple[str, ...] | None = None,
    options: TimingOptions | None = None,
    attempts: int = 5,
) -> TimedTrajectory | None:
    """:func:`time_path`, re-checked densely; while the timed motion is invalid somewhere,
    timed again cutting corners half as much. None if the last attempt still fails (the
    piecewise-linear path itself is then invalid between the planner's checks)."""
    opts = options or TimingOptions()
    for _ in range(attempts):
        trajectory = time_path(path, limits, joint_names, opts)
        if first_invalid_time(trajectory, is_valid, resolution) is None:
            return trajectory
        opts = replace(opts, max_deviation=0.5 * opts.max_deviation)
    return None
