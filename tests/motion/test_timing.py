"""Jerk-limited timing of joint paths: limits, rest at the ends, no stop at waypoints,
bounded deviation from the path, and clear errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_config import load_robot_config
from toolcog.motion.planning import MotionPlanner, densify, scene_checker
from toolcog.motion.planning_scene import Box, tabletop_obstacles
from toolcog.motion.timing import (
    TimingOptions,
    path_distance,
    ramp_time,
    simplify,
    speed_reachable,
    time_path,
)
from toolcog.motion.trajectory import JointLimits, robot_limits
from toolcog.motion.trajectory_checks import (
    deviation_from_path,
    first_invalid_time,
    limit_ratios,
    time_path_checked,
)
from toolcog.sim.world import WorldLayout

# Finite-difference jerk of the sampled accelerations: the accelerations are piecewise
# linear in time, so their differences stay within the limit up to rounding.
JERK_TOL = 1e-6


@pytest.fixture(scope="module")
def olivia():
    return load_robot_config("olivia")


@pytest.fixture(scope="module")
def limits(olivia):
    return robot_limits(olivia)


def random_walk(rng: np.random.Generator, n_points: int, n: int, step: float = 0.3) -> np.ndarray:
    """A smooth path: waypoints ``step`` apart whose direction turns a little each time."""
    direction = rng.normal(size=n)
    points = [rng.uniform(-0.5, 0.5, n)]
    for _ in range(n_points - 1):
        direction = direction / np.linalg.norm(direction) + 0.6 * rng.normal(size=n) / np.sqrt(n)
        direction /= np.linalg.norm(direction)
        points.append(points[-1] + step * rng.uniform(0.5, 1.5) * direction)
    return np.array(points)


def random_corners(rng: np.random.Generator, olivia) -> np.ndarray:
    """A planner-like path: 3-7 waypoints anywhere within the joint limits."""
    return rng.uniform(
        olivia.lower,
        olivia.upper,
        (rng.integers(3, 8), olivia.n_planning),
    )


@pytest.mark.parametrize("seed", range(6))
def test_limits_hold_on_dense_samples(seed, olivia, limits):
    rng = np.random.default_rng(seed)
    for path in (random_walk(rng, 12, limits.n), random_corners(rng, olivia)):
        trajectory = time_path(path, limits, olivia.planning_joints)
        v, a, j = limit_ratios(trajectory, limits)
        assert v <= 1 + 1e-9 and a <= 1 + 1e-9 and j <= 1 + JERK_TOL
        assert max(v, a) > 0.9  # and it does use them


def test_starts_and_ends_at_rest_on_the_path_ends(limits):
    path = random_walk(np.random.default_rng(7), 8, limits.n)
    trajectory = time_path(path, limits)
    np.testing.assert_allclose(trajectory.q[0], path[0], atol=1e-12)
    np.testing.assert_allclose(trajectory.q[-1], path[-1], atol=1e-12)
    for state in (trajectory.qd, trajectory.qdd):
        np.testing.assert_allclose(state[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(
        trajectory.times, trajectory.period * np.arange(len(trajectory.times))
    )


@pytest.mark.parametrize("seed", range(4))
def test_a_smooth_path_does_not_stop_at_its_waypoints(seed, limits):
    path = random_walk(np.random.default_rng(seed), 15, limits.n)
    trajectory = time_path(path, limits)
    speed = np.linalg.norm(trajectory.qd, axis=1)
    # From the sample nearest the second waypoint to the one nearest the last but one.
    first = int(np.argmin(np.linalg.norm(trajectory.q - path[1], axis=1)))
    last = int(np.argmin(np.linalg.norm(trajectory.q - path[-2], axis=1)))
    assert first < last
    assert np.min(speed[first : last + 1]) > 0.15  # [rad/s]; it would be 0 at a stop


def test_many_close_waypoints_on_a_curve_keep_moving(limits):
    # 200 waypoints 5 mrad apart, like an IK-tracked Cartesian path.
    s = np.linspace(0.0, 1.0, 200)[:, None]
    path = 0.5 * np.hstack([np.sin(2 * s + j) for j in range(limits.n)])
    trajectory = time_path(path, limits)
    speed = np.linalg.norm(trajectory.qd, axis=1)
    moving = speed[len(speed) // 5 : -len(speed) // 5]
    assert np.min(moving) > 0.5 * np.max(speed)


@pytest.mark.parametrize("bound", [0.005, 0.02, 0.1])
def test_deviation_from_the_path_stays_within_the_bound(bound, olivia, limits):
    rng = np.random.default_rng(11)
    for path in (random_walk(rng, 10, limits.n), random_corners(rng, olivia)):
        trajectory = time_path(path, limits, options=TimingOptions(max_deviation=bound))
        assert deviation_from_path(trajectory, path) <= bound
        # Between the samples too (Hermite-interpolated, 8 points per period).
        times = np.linspace(0.0, trajectory.duration, 8 * len(trajectory.times))
        between = np.array([trajectory.at(float(t)).q for t in times])
        assert np.max(path_distance(between, path)) <= bound + 1e-6


def test_a_tighter_bound_cuts_corners_less_and_takes_longer(olivia, limits):
    path = random_corners(np.random.default_rng(3), olivia)
    loose = time_path(path, limits, options=TimingOptions(max_deviation=0.2))
    tight = time_path(path, limits, options=TimingOptions(max_deviation=0.002))
    assert deviation_from_path(tight, path) < deviation_from_path(loose, path)
    assert tight.duration > loose.duration


def test_dense_recheck_finds_what_the_cut_corner_hits():
    limits = JointLimits(np.full(2, 1.0), np.full(2, 2.0), np.full(2, 20.0))
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    trajectory = time_path(path, limits, options=TimingOptions(max_deviation=0.05))
    # A disc just inside the corner: the waypoints and both segments miss it ...
    centre, radius = np.array([0.96, 0.04]), 0.02

    def is_valid(q):
        return bool(np.linalg.norm(q - centre) > radius)

    assert np.min(path_distance(centre[None], path)) > radius
    # ... the timed motion cuts the corner through it, and the re-check says when.
    hit = first_invalid_time(trajectory, is_valid, resolution=0.005)
    assert hit is not None
    assert np.linalg.norm(trajectory.at(hit).q - centre) <= radius + 1e-9
    assert (
        abs(hit - trajectory.times[np.argmin(np.linalg.norm(trajectory.q - centre, axis=1))]) < 0.3
    )
    far = first_invalid_time(
        trajectory, lambda q: bool(np.linalg.norm(q - [0.5, 0.5]) > 0.1), 0.005
    )
    assert far is None


def test_one_waypoint_is_a_trajectory_at_rest(limits):
    q = np.linspace(0.0, 0.3, limits.n)
    trajectory = time_path(np.vstack([q, q]), limits)
    assert trajectory.duration == 0.0
    np.testing.assert_array_equal(trajectory.q[0], q)
    np.testing.assert_array_equal(trajectory.at(1.0).q, q)


def test_at_interpolates_between_samples(limits):
    path = random_walk(np.random.default_rng(5), 6, limits.n)
    trajectory = time_path(path, limits)
    k = len(trajectory.times) // 2
    np.testing.assert_allclose(trajectory.at(float(trajectory.times[k])).q, trajectory.q[k])
    mid = trajectory.at(float(trajectory.times[k] + 0.5 * trajectory.period))
    np.testing.assert_allclose(mid.q, 0.5 * (trajectory.q[k] + trajectory.q[k + 1]), atol=1e-4)


def test_bad_input_is_refused_with_a_clear_error(limits):
    path = random_walk(np.random.default_rng(0), 4, limits.n)
    bad = path.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ToolcogError, match="waypoint 2 is not finite"):
        time_path(bad, limits)
    with pytest.raises(ToolcogError, match="shape"):
        time_path(path[:, :3], limits)
    with pytest.raises(ToolcogError, match="shape"):
        time_path(path[0], limits)
    with pytest.raises(ToolcogError, match="positive"):
        JointLimits(limits.velocity, -limits.acceleration, limits.jerk)
    with pytest.raises(ToolcogError, match="positive"):
        JointLimits(limits.velocity, limits.acceleration, np.zeros(limits.n))
    with pytest.raises(ToolcogError, match="one value per joint"):
        JointLimits(limits.velocity, limits.acceleration[:2], limits.jerk)
    with pytest.raises(ToolcogError, match="positive"):
        TimingOptions(period=0.0)
    with pytest.raises(ToolcogError, match="joint names"):
        time_path(path, limits, joint_names=("a", "b"))


def test_retiming_cuts_corners_less_until_the_recheck_passes():
    limits = JointLimits(np.full(2, 1.0), np.full(2, 2.0), np.full(2, 20.0))
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    centre, radius = np.array([0.96, 0.04]), 0.02

    def is_valid(q):
        return bool(np.linalg.norm(q - centre) > radius)

    wide = TimingOptions(max_deviation=0.05)
    trajectory = time_path_checked(path, limits, is_valid, 0.005, options=wide)
    assert trajectory is not None
    assert first_invalid_time(trajectory, is_valid, 0.002) is None
    assert deviation_from_path(trajectory, path) < 0.03
    # A disc on the path itself cannot be avoided by timing: no trajectory.
    assert (
        time_path_checked(
            path, limits, lambda q: bool(np.linalg.norm(q - [0.5, 0.0]) > 0.01), 0.005
        )
        is None
    )


def test_reversals_and_collinear_waypoints(limits):
    a = np.zeros(limits.n)
    b = np.full(limits.n, 0.2)
    for path in (np.array([a, b, a]), np.array([a, 0.5 * b, b]), np.array([a, b, b, 2 * b])):
        trajectory = time_path(path, limits)
        assert deviation_from_path(trajectory, path) <= 0.02
        np.testing.assert_allclose(trajectory.q[-1], path[-1], atol=1e-12)
        v, acc, j = limit_ratios(trajectory, limits)
        assert max(v, acc) <= 1 + 1e-9 and j <= 1 + JERK_TOL
    # Collinear waypoints are passed without slowing down: as fast as the plain segment.
    straight = time_path(np.array([a, b]), limits).duration
    assert time_path(np.array([a, 0.5 * b, b]), limits).duration <= straight + 0.01


def test_a_planned_timed_trajectory_passes_a_dense_recheck(olivia, limits):
    # The hand, pointing down over the table, moves from the left of a post to its right:
    # the planner's path bends around it; timed, it is re-checked at a quarter of the
    # planner's resolution with the planner's collision model.
    scene = tabletop_obstacles(WorldLayout()).with_obstacles(
        Box("post", (0.1, 0.1, 0.6), SE3.from_translation([0.6, -0.1, 1.02]))
    )
    planner = MotionPlanner(olivia, scene)
    left = [0.0, 0.0, 0.0, 0.401, 0.448, 0.45, -1.904, -0.255, 2.297, 1.568]
    right = [0.0, 0.0, 0.0, -0.041, 0.119, 0.168, -2.345, -0.031, 2.462, 0.736]
    start = olivia.full_from_planning(np.array(left))
    plan = planner.plan(start, np.array(right))
    assert plan.success, plan.reason
    assert len(plan.path) >= 3

    exact = scene_checker(planner.robot, planner.scene)  # no margin: touching is colliding

    def is_valid(q):
        return not exact.in_collision(olivia.full_from_planning(q, start))

    resolution = 0.25 * planner.resolution
    trajectory = time_path_checked(plan.path, limits, is_valid, resolution, olivia.planning_joints)
    assert trajectory is not None
    assert first_invalid_time(trajectory, is_valid, resolution) is None
    np.testing.assert_allclose(trajectory.q[-1], right, atol=1e-9)


@pytest.mark.parametrize(
    ("v0", "length", "acc", "jerk"),
    [(0.0, 0.01, 5.0, 50.0), (0.5, 0.3, 5.0, 50.0), (1.0, 2.0, 2.5, 25.0), (0.0, 5.0, 0.5, 5.0)],
)
def test_the_reachable_speed_takes_exactly_the_length(v0, length, acc, jerk):
    # Closed form against its definition: the speed change's duration times its mean speed.
    v1 = speed_reachable(v0, length, acc, jerk)
    assert v1 > v0
    assert 0.5 * (v0 + v1) * ramp_time(v1 - v0, acc, jerk) == pytest.approx(length, rel=1e-9)


def test_sampling_a_curve_densely_does_not_slow_it_down(limits):
    def curve(n_points: int) -> np.ndarray:
        s = np.linspace(0.0, 1.0, n_points)[:, None]
        return 0.5 * np.hstack([np.sin(2 * s + j) for j in range(limits.n)])

    coarse, dense = time_path(curve(20), limits), time_path(curve(400), limits)
    assert dense.duration < 1.15 * coarse.duration
    assert deviation_from_path(dense, curve(400)) <= TimingOptions().max_deviation


def test_simplified_path_stays_within_the_tolerance_both_ways():
    rng = np.random.default_rng(2)
    path = np.cumsum(rng.normal(scale=0.01, size=(300, 4)), axis=0)
    simple = simplify(path, 0.02)
    assert 2 <= len(simple) < len(path) // 3
    np.testing.assert_array_equal(simple[[0, -1]], path[[0, -1]])
    # Both ways, between the waypoints too.
    assert np.max(path_distance(densify(path, 0.001), simple)) <= 0.02 + 1e-12
    assert np.max(path_distance(densify(simple, 0.001), path)) <= 0.02 + 1e-12
