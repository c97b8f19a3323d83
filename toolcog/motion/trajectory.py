"""Timed joint trajectories and the joint limits they are timed within.

A :class:`TimedTrajectory` is plain data: positions, velocities and accelerations of named
joints sampled at a fixed period from t = 0. Units: seconds, and radians (metres for a
prismatic joint) per second, per second squared.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray

if TYPE_CHECKING:
    from toolcog.kinematics.robot_config import RobotConfig


def _positive_vector(values: ArrayLike, what: str) -> FloatArray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or len(arr) == 0:
        raise ToolcogError(f"{what} limits must be a non-empty vector, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise ToolcogError(f"{what} limits must be finite and positive, got {arr.tolist()}")
    return arr


@dataclass(frozen=True)
class JointLimits:
    """Symmetric per-joint limits of a motion.

    Fields:
        velocity: (n,) maximum |qd| [rad/s or m/s].
        acceleration: (n,) maximum |qdd| [rad/s^2 or m/s^2].
        jerk: (n,) maximum |qddd| [rad/s^3 or m/s^3].
    """

    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray

    def __post_init__(self) -> None:
        v = _positive_vector(self.velocity, "velocity")
        a = _positive_vector(self.acceleration, "acceleration")
        j = _positive_vector(self.jerk, "jerk")
        if not len(v) == len(a) == len(j):
            raise ToolcogError(
                f"velocity, acceleration and jerk limits must have one value per joint, "
                f"got {len(v)}, {len(a)} and {len(j)}"
            )
        object.__setattr__(self, "velocity", v)
        object.__setattr__(self, "acceleration", a)
        object.__setattr__(self, "jerk", j)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.velocity)

    def scaled(self, factor: float) -> JointLimits:
        """These limits with every entry multiplied by ``factor`` (> 0), e.g. a safety margin."""
        if not factor > 0:
            raise ToolcogError(f"a limit scale factor must be positive, got {factor}")
        return JointLimits(self.velocity * factor, self.acceleration * factor, self.jerk * factor)


@dataclass(frozen=True)
class JointState:
    """Positions, velocities and accelerations (n,) of the joints at one instant."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


@dataclass(frozen=True)
class TimedTrajectory:
    """A joint trajectory sampled every ``period`` seconds, from rest to rest.

    Fields:
        joint_names: the n joints, in column order.
        period: sample period [s] (the control period it is meant to be streamed at).
        times: (T,) sample times, ``period * arange(T)`` [s].
        q: (T, n) positions [rad or m].
        qd: (T, n) velocities [rad/s or m/s].
        qdd: (T, n) accelerations [rad/s^2 or m/s^2].
    """

    joint_names: tuple[str, ...]
    period: float
    times: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray

    def __post_init__(self) -> None:
        if not self.period > 0:
            raise ToolcogError(f"trajectory period must be positive, got {self.period}")
        n_samples = len(self.times)
        n = len(self.joint_names)
        for name in ("q", "qd", "qdd"):
            arr = getattr(self, name)
            if arr.shape != (n_samples, n) or not np.all(np.isfinite(arr)):
                raise ToolcogError(
                    f"trajectory {name} must be finite with shape ({n_samples}, {n}), "
                    f"got {arr.shape}"
                )
        if n_samples == 0:
            raise ToolcogError("a trajectory needs at least one sample")

    @property
    def duration(self) -> float:
        """Time of the last sample [s]."""
        return float(self.times[-1])

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def at(self, t: float) -> JointState:
        """State at time ``t`` [s]: positions by cubic Hermite interpolation of (q, qd),
        velocities and accelerations linearly; held at the ends outside [0, duration]."""
        if not np.isfinite(t):
            raise ToolcogError(f"trajectory time must be finite, got {t}")
        if t <= 0.0 or len(self.times) == 1:
            k = 0 if t <= 0.0 else len(self.times) - 1
            return JointState(self.q[k].copy(), self.qd[k].copy(), self.qdd[k].copy())
        if t >= self.duration:
            return JointState(self.q[-1].copy(), self.qd[-1].copy(), self.qdd[-1].copy())
        k = min(int(t / self.period), len(self.times) - 2)
        h = self.period
        s = (t - self.times[k]) / h
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        q = h00 * self.q[k] + h10 * h * self.qd[k] + h01 * self.q[k + 1] + h11 * h * self.qd[k + 1]
        qd = (1 - s) * self.qd[k] + s * self.qd[k + 1]
        qdd = (1 - s) * self.qdd[k] + s * self.qdd[k + 1]
        return JointState(q, qd, qdd)

    def jerk(self) -> FloatArray:
        """(T - 1, n) jerk by finite differences of the sampled accelerations [rad/s^3]."""
        return np.diff(self.qdd, axis=0) / self.period


def robot_limits(config: RobotConfig) -> JointLimits:
    """The velocity, acceleration and jerk limits of a robot's planning joints (its YAML)."""
    return JointLimits(config.velocity.copy(), config.acceleration.copy(), config.jerk.copy())
