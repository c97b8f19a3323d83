"""A Cartesian task motion's joint path as a trajectory for the executor.

The push / pull / lift controllers (:mod:`toolcog.motion.task_controllers`) fix the time law
of the touching frame (minimum-jerk, at rest at both ends), and
:func:`toolcog.motion.cartesian_tracking.track_motion` samples its joint path at that law.
Here the samples are joined by a C2 cubic spline, at rest at both ends, and resampled at
the control period; the time law is kept, only stretched uniformly when the joints' limits
need it (velocity, acceleration and jerk scale as 1/s, 1/s^2 and 1/s^3 of a stretch s).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray
from toolcog.motion.cartesian_tracking import JointPath
from toolcog.motion.trajectory import JointLimits, TimedTrajectory


def _sampled(
    spline: CubicSpline, start: float, duration: float, stretch: float, period: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Times (T,) from 0 and q, qd, qdd (T, n) of the spline from ``start`` [s] on, run
    ``stretch`` times slower."""
    count = int(np.ceil(stretch * duration / period - 1e-9)) + 1
    times = period * np.arange(count, dtype=np.float64)
    t = start + np.minimum(times / stretch, duration)
    return times, spline(t), spline(t, 1) / stretch, spline(t, 2) / stretch**2


def timed_from_joint_path(
    path: JointPath,
    columns: ArrayLike,
    joint_names: tuple[str, ...],
    limits: JointLimits,
    period: float,
) -> TimedTrajectory:
    """The executor's trajectory of a tracked task motion.

    Args:
        path: the tracked joint path (its own sample times, full configurations).
        columns: indices (n,) of the executed joints in ``path.q`` (e.g. the planning
            joints' ``planning_q``); the others are not commanded.
        joint_names: names of those n joints.
        limits: their velocity, acceleration and jerk limits.
        period: control period [s].
    """
    idx = np.asarray(columns, dtype=int)
    if len(idx) != len(joint_names) or len(idx) != limits.n:
        raise ToolcogError(
            f"{len(idx)} columns, {len(joint_names)} joint names and limits for {limits.n} "
            f"joints do not match"
        )
    if not (np.isfinite(period) and period > 0):
        raise ToolcogError(f"control period must be finite and positive, got {period}")
    if len(path.times) < 2 or not np.all(np.diff(path.times) > 0):
        raise ToolcogError("a task motion's joint path needs >= 2 samples at increasing times")
    q = path.q[:, idx]
    spline = CubicSpline(path.times, q, axis=0, bc_type="clamped")
    duration = float(path.times[-1] - path.times[0])
    times, qs, qd, qdd = _sampled(spline, float(path.times[0]), duration, 1.0, period)
    jerk = np.diff(qdd, axis=0) / period
    stretch = max(
        1.0,
        float(np.max(np.abs(qd) / limits.velocity)),
        float(np.sqrt(np.max(np.abs(qdd) / limits.acceleration))),
        float(np.cbrt(np.max(np.abs(jerk) / limits.jerk, initial=0.0))),
    )
    if stretch > 1.0:
        times, qs, qd, qdd = _sampled(spline, float(path.times[0]), duration, stretch, period)
    return TimedTrajectory(joint_names, period, times, qs, qd, qdd)
