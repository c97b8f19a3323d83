"""Jerk-limited time parameterisation of a joint path, without stopping at its waypoints.

Ruckig's community edition computes state-to-state motions only (its waypoint mode calls a
cloud service), so the piecewise-linear path is cut into pieces that can each be timed
exactly within the per-joint velocity, acceleration and jerk limits:

- **corner blends.** Each interior waypoint p is cut by a blend from a = p - r u_in to
  b = p + r u_out (u: unit segment directions), entered at velocity s u_in and left at
  s u_out with zero acceleration. Every joint changes its velocity with the same
  jerk-limited S-shape over T = 2 r / s, so the blend stays in the plane of the corner,
  inside the triangle (a, p, b), and no farther from p than the parabolic blend, whose
  midpoint lies r sin(theta / 2) / 2 from p (theta: the turn). The radius is chosen from
  that so the blend keeps within ``max_deviation`` of the path, and takes at most 40 % of
  either segment.
- **straight pieces** between blends are timed by Ruckig as one degree of freedom along
  the line (with the line's own limits, the tightest of the joints' scaled by the
  direction), so the motion stays exactly on the line and is time-optimal on it.

The blend speeds come from the limits: a blend must turn the velocity within its duration,
and the two end speeds of a straight piece must be reachable from each other over its
length (a forward and a backward pass, as in time-optimal path parameterisation).

Units: seconds, and radians (metres for a prismatic joint). Distances between
configurations are Euclidean in joint space.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from ruckig import InputParameter, Result, Ruckig, Trajectory

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray
from toolcog.motion.trajectory import JointLimits, TimedTrajectory

# Margin on blend speeds and on the straight length they are reached over, so that Ruckig
# never needs to overshoot to meet a target speed that rounding made barely unreachable.
_MARGIN = 0.97
_MIN_SEGMENT = 1e-9  # [rad] waypoints closer than this are merged
_STRAIGHT = 1e-9  # a change of unit direction below this is no corner
_BLEND_SAMPLES = 65  # points (odd: the midpoint is one) at which a blend is re-measured
_MAX_REFINEMENTS = 12
# A blend takes at most this share of each of its two segments, so at least a fifth of every
# segment stays straight for the speed to change between blends (blends meeting
# mid-segment would pin every blend of a dense path to the speed of the first).
_SHARE = 0.4
_WIDEN = 0.95  # blends are widened or narrowed to this fraction of the allowed deviation
_SIMPLIFY = 0.25  # share of the allowed deviation spent on dropping waypoints


@dataclass(frozen=True)
class TimingOptions:
    """How a path is timed.

    Fields:
        period: sample period of the result [s]: the executor's control period (250 Hz,
            one physics step of the simulated World).
        max_deviation: largest Euclidean joint-space distance [rad] of the timed motion from
            the piecewise-linear path; corners are cut by at most this much.
    """

    period: float = 0.004
    max_deviation: float = 0.02

    def __post_init__(self) -> None:
        for name in ("period", "max_deviation"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ToolcogError(f"timing {name} must be finite and positive, got {value}")


def check_path(path: ArrayLike, limits: JointLimits) -> FloatArray:
    """``path`` as an (N, n) float array; a ToolcogError unless it has n = ``limits.n``
    columns, at least one row and only finite values."""
    arr = np.asarray(path, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] != limits.n:
        raise ToolcogError(f"a joint path must have shape (N >= 1, {limits.n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ToolcogError(f"joint path waypoint {bad} is not finite: {arr[bad].tolist()}")
    return arr


def distinct_waypoints(path: FloatArray) -> FloatArray:
    """``path`` without waypoints that repeat the previous one or lie on the straight line
    through their neighbours (neither is a corner to blend)."""
    keep = [0]
    for i in range(1, len(path)):
        if np.linalg.norm(path[i] - path[keep[-1]]) > _MIN_SEGMENT:
            keep.append(i)
    way = path[keep]
    if len(way) < 3:
        return way
    delta = np.diff(way, axis=0)
    units = delta / np.linalg.norm(delta, axis=1)[:, None]
    corner = np.linalg.norm(np.diff(units, axis=0), axis=1) > _STRAIGHT
    return way[np.concatenate([[True], corner, [True]])]


def simplify(path: FloatArray, tolerance: float) -> FloatArray:
    """The waypoints of ``path`` (N, n) that a piecewise-linear path needs to stay within
    ``tolerance`` [rad] of it (Douglas-Peucker); both ends kept.

    Each dropped stretch of the path lies within ``tolerance`` of the segment that replaces
    it, and that segment within ``tolerance`` of the stretch, so the two paths are within
    ``tolerance`` of each other both ways.
    """
    keep = np.zeros(len(path), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(path) - 1)]
    while stack:
        first, last = stack.pop()
        if last - first < 2:
            continue
        inner = path[first + 1 : last]
        distance = segment_distance(inner, path[first], path[last])
        worst = int(np.argmax(distance))
        if distance[worst] > tolerance:
            split = first + 1 + worst
            keep[split] = True
            stack += [(first, split), (split, last)]
    return path[keep]


def segment_distance(points: FloatArray, start: FloatArray, end: FloatArray) -> FloatArray:
    """Euclidean distances (k,) of ``points`` (k, n) to the segment ``start``-``end``."""
    d = end - start
    length2 = float(d @ d)
    s = np.clip((points - start) @ d / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(points))
    return np.linalg.norm(points - (start + s[:, None] * d), axis=1)


def path_distance(points: ArrayLike, path: ArrayLike) -> FloatArray:
    """Euclidean distances (k,) of configurations (k, n) to the piecewise-linear ``path``."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    way = np.atleast_2d(np.asarray(path, dtype=float))
    if len(way) == 1:
        return np.linalg.norm(pts - way[0], axis=1)
    dist = np.full(len(pts), np.inf)
    for i in range(len(way) - 1):
        dist = np.minimum(dist, segment_distance(pts, way[i], way[i + 1]))
    return dist


def line_limits(direction: FloatArray, limits: JointLimits) -> tuple[float, float, float]:
    """Velocity, acceleration and jerk limits along a unit joint-space direction."""
    moving = np.abs(direction) > 1e-12
    d = np.abs(direction[moving])
    return (
        float(np.min(limits.velocity[moving] / d)),
        float(np.min(limits.acceleration[moving] / d)),
        float(np.min(limits.jerk[moving] / d)),
    )


def ramp_time(dv: float, acc: float, jerk: float) -> float:
    """Shortest time [s] to change a speed by ``dv`` >= 0, from and to zero acceleration."""
    if dv <= acc**2 / jerk:
        return 2.0 * np.sqrt(dv / jerk)
    return dv / acc + acc / jerk


def speed_reachable(v0: float, length: float, acc: float, jerk: float) -> float:
    """Largest speed reachable from speed ``v0`` over ``length`` [rad] along a line.

    A speed change dv by a symmetric acceleration pulse covers its duration
    (:func:`ramp_time`) times the mean speed v0 + dv / 2; solved for dv in closed form: a
    cubic in sqrt(dv) while the pulse is a triangle, a quadratic in dv once it is a
    trapezoid.
    """
    if length <= 0:
        return v0
    # Triangle: length = (2 v0 + x^2) x / sqrt(jerk), x = sqrt(dv); Cardano's real root.
    p, q = 2.0 * v0, length * np.sqrt(jerk)
    root = np.sqrt(q * q / 4.0 + p**3 / 27.0)
    x = np.cbrt(q / 2.0 + root) + np.cbrt(q / 2.0 - root)
    dv = x * x
    if dv > acc * acc / jerk:
        # Trapezoid: dv^2 / (2 acc) + dv (v0 / acc + acc / (2 jerk)) + v0 acc / jerk = length.
        b = v0 / acc + acc / (2.0 * jerk)
        c = v0 * acc / jerk - length
        dv = acc * (-b + np.sqrt(b * b - 2.0 * c / acc))
    return v0 + float(dv)


def blend_ramp(change: FloatArray, duration: FloatArray, limits: JointLimits) -> FloatArray:
    """Ramp times tau (m,) [s] of the common S-shaped velocity change of m candidate blends;
    NaN where none fits the limits.

    Each joint's acceleration is a trapezoid: up in tau, flat, down in tau, over
    ``duration`` T (m,); for velocity changes ``change`` (m, n) its peak is
    |dv| / (T - tau) and its jerk |dv| / ((T - tau) tau). The longest tau that the
    accelerations allow is taken (the gentlest jerk).
    """
    dv = np.abs(np.atleast_2d(change))
    T = np.atleast_1d(duration)
    tau = np.minimum(0.5 * T, np.min(T[:, None] - dv / limits.acceleration, axis=1))
    need = np.max(dv / limits.jerk, axis=1)  # tau (T - tau) must reach this
    ok = (tau > 0) & (tau * (T - tau) >= need)
    return np.where(ok, tau, np.nan)


def blend_speed(u_in: FloatArray, u_out: FloatArray, radius: float, limits: JointLimits) -> float:
    """Largest speed [rad/s] at which a blend of ``radius`` turns from ``u_in`` to ``u_out``
    within the limits (velocity at both ends, acceleration and jerk of the turn).

    Feasibility falls with speed, so the largest feasible speed is bracketed on grids of
    candidates, each refining the last (relative precision 32^-4).
    """
    v_cap = float(np.min(limits.velocity / np.maximum(np.maximum(abs(u_in), abs(u_out)), 1e-12)))
    turn = np.abs(u_out - u_in)
    lo, hi = 0.0, v_cap
    for _ in range(4):
        speeds = np.linspace(lo, hi, 33)[1:]
        ok = ~np.isnan(blend_ramp(np.outer(speeds, turn), 2.0 * radius / speeds, limits))
        if ok[-1]:
            return hi if hi == v_cap else float(speeds[-1])
        best = int(np.argmin(ok)) - 1  # last feasible before the first infeasible one
        lo = float(speeds[best]) if best >= 0 else lo
        hi = float(speeds[best + 1])
    return lo


class _Line:
    """A straight piece: Ruckig's one-DoF motion s(t) along ``start + s u``."""

    def __init__(self, trajectory: Trajectory, start: FloatArray, direction: FloatArray) -> None:
        self.trajectory, self.start, self.direction = trajectory, start, direction
        self.duration = float(trajectory.duration)

    def _profile(self, t: FloatArray) -> FloatArray:
        """s, sd, sdd (k, 3) at times ``t``: Ruckig's seven constant-jerk phases evaluated
        at once (its ``at_time`` one time per call, for the rare profile with a pre-phase)."""
        profile = self.trajectory.profiles[0][0]
        if profile.brake.duration > 0 or profile.accel.duration > 0:
            return np.array([[x[0] for x in self.trajectory.at_time(float(ti))] for ti in t])
        ends = np.cumsum(profile.t)
        phase = np.minimum(np.searchsorted(ends, t, side="right"), 6)
        dt = t - np.concatenate([[0.0], ends])[phase]
        j = np.asarray(profile.j)[phase]
        a, v, p = (np.asarray(x)[phase] for x in (profile.a, profile.v, profile.p))
        return np.column_stack(
            [p + v * dt + a * dt**2 / 2 + j * dt**3 / 6, v + a * dt + j * dt**2 / 2, a + j * dt]
        )

    def states(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions, velocities, accelerations (k, n) at times ``t`` (k,) [s] from the
        piece's start."""
        s = self._profile(t)
        u = self.direction
        return self.start + np.outer(s[:, 0], u), np.outer(s[:, 1], u), np.outer(s[:, 2], u)


class _Blend:
    """A corner blend from ``start`` at velocity ``v0`` to velocity ``v1`` over
    ``duration``, with the trapezoidal acceleration shape of :func:`blend_ramp`."""

    def __init__(
        self, start: FloatArray, v0: FloatArray, v1: FloatArray, duration: float, tau: float
    ) -> None:
        self.start, self.v0, self.dv = start, v0, v1 - v0
        self.duration, self.tau = duration, tau

    def _shape(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The unit-area acceleration shape f, its integral F (0 -> 1) and F's integral H
        at times ``t`` (k,) within the first half of the blend."""
        tau, k = self.tau, 1.0 / (self.duration - self.tau)
        d = np.maximum(t - tau, 0.0)
        ramp = np.minimum(t, tau)
        f = np.where(t <= tau, k * t / tau, k)
        F = k * (ramp * ramp / (2 * tau) + d)
        H = k * (ramp**3 / (6 * tau) + 0.5 * tau * d + 0.5 * d * d)
        return f, F, H

    def states(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions, velocities, accelerations (k, n) at times ``t`` (k,) [s] from the
        blend's start."""
        T = self.duration
        t = np.clip(t, 0.0, T)
        late = t > 0.5 * T
        # The second half mirrors the first: F(t) = 1 - F(T - t), H(t) = t - T/2 + H(T - t).
        f, F, H = self._shape(np.where(late, T - t, t))
        F = np.where(late, 1.0 - F, F)
        H = np.where(late, t - 0.5 * T + H, H)
        q = self.start + np.outer(t, self.v0) + np.outer(H, self.dv)
        return q, self.v0 + np.outer(F, self.dv), np.outer(f, self.dv)


_Piece = _Line | _Blend


class _LineTimer:
    """Ruckig set up once for one DoF along a line of the path."""

    def __init__(self, limits: JointLimits) -> None:
        self.limits = limits
        self.otg = Ruckig(1)
        self.inp = InputParameter(1)

    def line(self, p0: FloatArray, v0: float, p1: FloatArray, v1: float) -> _Line:
        """Straight motion from ``p0`` at speed ``v0`` to ``p1`` at speed ``v1`` [rad/s]."""
        length = float(np.linalg.norm(p1 - p0))
        u = (p1 - p0) / length
        v_max, a_max, j_max = line_limits(u, self.limits)
        inp = self.inp
        inp.current_position, inp.current_velocity = [0.0], [v0]
        inp.target_position, inp.target_velocity = [length], [v1]
        inp.current_acceleration = inp.target_acceleration = [0.0]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [j_max]
        trajectory = Trajectory(1)
        result = self.otg.calculate(inp, trajectory)
        if result not in (Result.Working, Result.Finished):
            raise ToolcogError(f"Ruckig could not time a straight path piece: {result}")
        return _Line(trajectory, p0, u)


def _corners(way: FloatArray, max_deviation: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Unit directions (M, n) and lengths (M,) of the M segments, and the largest blend
    radius (M + 1,) at each waypoint (0 at the ends)."""
    delta = np.diff(way, axis=0)
    lengths = np.linalg.norm(delta, axis=1)
    units = delta / lengths[:, None]
    radius = np.zeros(len(way))
    for i in range(1, len(way) - 1):
        half_turn = 0.5 * np.linalg.norm(units[i] - units[i - 1])  # sin(theta / 2)
        r = _SHARE * min(lengths[i - 1], lengths[i])
        if half_turn > 1e-12:
            r = min(r, 2.0 * max_deviation / half_turn)
        radius[i] = r
    return units, lengths, radius


def _speeds(
    units: FloatArray, lengths: FloatArray, radius: FloatArray, limits: JointLimits
) -> FloatArray:
    """Blend speed (M + 1,) at each waypoint (0 at the ends): the corner's own limit, then
    lowered so that each straight piece can change between its two end speeds."""
    speed = np.zeros(len(radius))
    for i in range(1, len(radius) - 1):
        speed[i] = _MARGIN * blend_speed(units[i - 1], units[i], radius[i], limits)
    free = _MARGIN * (lengths - radius[:-1] - radius[1:])  # straight length of each segment
    line = [line_limits(u, limits) for u in units]
    for k in range(len(lengths)):  # forward pass
        _, a, j = line[k]
        speed[k + 1] = min(speed[k + 1], speed_reachable(speed[k], free[k], a, j))
    for k in reversed(range(len(lengths))):  # backward pass
        _, a, j = line[k]
        speed[k] = min(speed[k], speed_reachable(speed[k + 1], free[k], a, j))
    return speed


def _blend(
    way: FloatArray, i: int, units: FloatArray, radius: float, speed: float, limits: JointLimits
) -> _Blend:
    """The blend at waypoint ``i`` of ``radius`` at ``speed``."""
    duration = 2.0 * radius / speed
    tau = float(blend_ramp(speed * (units[i] - units[i - 1]), np.array([duration]), limits)[0])
    if np.isnan(tau):  # cannot happen for a speed from blend_speed; a guard against misuse
        raise ToolcogError(f"no jerk-limited blend at waypoint {i} at speed {speed}")
    start = way[i] - radius * units[i - 1]
    return _Blend(start, speed * units[i - 1], speed * units[i], duration, tau)


def _deviation(blend: _Blend, corner: FloatArray) -> float:
    """Largest distance of a blend from the two path segments around its corner."""
    points = blend.states(np.linspace(0.0, blend.duration, _BLEND_SAMPLES))[0]
    return float(np.max(path_distance(points, corner)))


def _build(
    way: FloatArray, units: FloatArray, lengths: FloatArray, radius: FloatArray, limits: JointLimits
) -> tuple[list[_Piece], FloatArray]:
    """The straight pieces and corner blends along ``way`` for the given blend radii, in
    order, and each blend's distance from the path (M + 1,) (0 at the ends)."""
    timer = _LineTimer(limits)
    speed = _speeds(units, lengths, radius, limits)
    pieces: list[_Piece] = []
    deviation = np.zeros(len(way))
    pos = way[0]
    for k in range(len(lengths)):
        end = way[k + 1] - radius[k + 1] * units[k]
        if np.linalg.norm(end - pos) > _MIN_SEGMENT:
            pieces.append(timer.line(pos, speed[k], end, speed[k + 1]))
        if k + 1 == len(lengths):
            break
        blend = _blend(way, k + 1, units, radius[k + 1], speed[k + 1], limits)
        deviation[k + 1] = _deviation(blend, way[k : k + 3])
        pieces.append(blend)
        pos = way[k + 1] + radius[k + 1] * units[k + 1]
    return pieces, deviation


def _pieces(way: FloatArray, limits: JointLimits, max_deviation: float) -> list[_Piece]:
    """Pieces along ``way`` whose blends use most of ``max_deviation`` without exceeding it.

    The radii start from the parabolic bound; blends that keep well inside it (the S-shaped
    velocity change bulges less) are widened once in proportion, then any blend beyond the
    bound is narrowed in proportion until none is.
    """
    units, lengths, radius = _corners(way, max_deviation)
    widest = _SHARE * np.minimum(np.concatenate([[0.0], lengths]), np.concatenate([lengths, [0.0]]))
    pieces, deviation = _build(way, units, lengths, radius, limits)
    slack = (deviation > 0) & (deviation < _WIDEN * max_deviation)
    if np.any(slack):
        gain = _WIDEN * max_deviation / np.where(slack, deviation, 1.0)
        radius = np.where(slack, np.minimum(widest, radius * gain), radius)
        pieces, deviation = _build(way, units, lengths, radius, limits)
    for _ in range(_MAX_REFINEMENTS):
        over = deviation > max_deviation
        if not np.any(over):
            return pieces
        radius[over] *= _WIDEN * max_deviation / deviation[over]
        pieces, deviation = _build(way, units, lengths, radius, limits)
    raise ToolcogError(f"could not keep the timed path within {max_deviation} rad of the waypoints")


def _sample(
    pieces: list[_Piece], end: FloatArray, period: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Positions, velocities, accelerations (T, n) every ``period`` along the pieces; from
    the end of the last piece the motion rests at ``end``."""
    starts = np.concatenate([[0.0], np.cumsum([p.duration for p in pieces])])
    count = int(np.ceil(starts[-1] / period - 1e-9)) + 1
    t = period * np.arange(count)
    n = len(end)
    q, qd, qdd = np.tile(end, (count, 1)), np.zeros((count, n)), np.zeros((count, n))
    which = np.searchsorted(starts, t, side="right") - 1
    for i, piece in enumerate(pieces):
        rows = which == i
        if np.any(rows):
            q[rows], qd[rows], qdd[rows] = piece.states(t[rows] - starts[i])
    return q, qd, qdd


def time_path(
    path: ArrayLike,
    limits: JointLimits,
    joint_names: tuple[str, ...] | None = None,
    options: TimingOptions | None = None,
) -> TimedTrajectory:
    """Jerk-limited trajectory along the joint path ``path``, at rest at its two ends.

    Args:
        path: (N, n) waypoints [rad or m], e.g. a planner's collision-checked path.
        limits: per-joint velocity, acceleration and jerk limits (n,).
        joint_names: names of the n joints (default ``joint0`` ...).
        options: sample period and the largest deviation from the piecewise-linear path.

    Returns:
        The trajectory sampled at ``options.period``; it stays within
        ``options.max_deviation`` (Euclidean, joint space) of the piecewise-linear path and
        slows down only where a corner or the limits need it.
    """
    opts = options or TimingOptions()
    # A share of the deviation goes to dropping waypoints that a straighter path does not
    # need: a dense path would otherwise be cut into tiny blends, each starting and ending
    # at zero acceleration, which the jerk limit makes slow.
    way = simplify(distinct_waypoints(check_path(path, limits)), _SIMPLIFY * opts.max_deviation)
    blend_deviation = (1.0 - _SIMPLIFY) * opts.max_deviation
    names = joint_names if joint_names is not None else tuple(f"joint{j}" for j in range(limits.n))
    if len(names) != limits.n:
        raise ToolcogError(f"{len(names)} joint names for {limits.n} joints")
    if len(way) == 1:
        rest = np.zeros((1, limits.n))
        return TimedTrajectory(tuple(names), opts.period, np.zeros(1), way.copy(), rest, rest)
    q, qd, qdd = _sample(_pieces(way, limits, blend_deviation), way[-1], opts.period)
    times: FloatArray = opts.period * np.arange(len(q), dtype=np.float64)
    return TimedTrajectory(tuple(names), opts.period, times, q, qd, qdd)
