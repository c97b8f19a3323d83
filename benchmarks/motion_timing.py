"""Timing of joint paths: our jerk-limited Ruckig timing against TOPP-RA's time-optimal
acceleration-limited timing on the same paths.

For each seeded random path it prints our computation time per trajectory [ms] and the
ratio of our duration to TOPP-RA's (toppra 0.6, `pip install -e .[bench]`), on two
geometries:
- "same curve": TOPP-RA times the very curve our trajectory follows (a cubic spline through
  our dense samples, by arc length): the cost of the jerk limit and of our scheduling alone.
- "waypoint spline": TOPP-RA times a cubic spline through the waypoints, the usual way to
  use it (e.g. mplib); that spline may leave the collision-checked piecewise-linear path by
  far more than our deviation bound (its largest deviation is printed).
Path families: "smooth" (random walks, steps of ~0.3 rad turning a little), "corners"
(3-7 waypoints anywhere within the joint limits) and "planner" (the OMPL planner's paths on
the planning benchmark's tabletop queries).
The target is a mean ratio within 1.5 while jerk-limited.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/motion_timing.py [--paths 20]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint

from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.motion.planning import MotionPlanner, PlannerOptions
from toolcog.motion.planning_scene import tabletop_obstacles
from toolcog.motion.timing import TimingOptions, path_distance, time_path
from toolcog.motion.trajectory import JointLimits, robot_limits
from toolcog.sim.world import WorldLayout

toppra.setup_logging("WARNING")


def smooth_path(rng: np.random.Generator, config: RobotConfig, n_points: int = 12) -> np.ndarray:
    """A random walk (n_points, n) from a random configuration, steps of 0.15-0.45 rad whose
    direction turns a little each time, kept inside the joint limits."""
    lo, hi = config.lower, config.upper
    direction = rng.normal(size=len(lo))
    points = [rng.uniform(0.7 * lo + 0.3 * hi, 0.3 * lo + 0.7 * hi)]
    for _ in range(n_points - 1):
        direction = direction / np.linalg.norm(direction)
        direction = direction + 0.6 * rng.normal(size=len(lo)) / np.sqrt(len(lo))
        direction /= np.linalg.norm(direction)
        points.append(np.clip(points[-1] + rng.uniform(0.15, 0.45) * direction, lo, hi))
    return np.array(points)


def corner_path(rng: np.random.Generator, config: RobotConfig) -> np.ndarray:
    """3-7 waypoints (k, n) drawn uniformly within the joint limits."""
    lo, hi = config.lower, config.upper
    return rng.uniform(lo, hi, (int(rng.integers(3, 8)), len(lo)))


def planner_paths(config: RobotConfig, count: int, seed: int) -> list[np.ndarray]:
    """Paths (k, n) of the OMPL planner on the planning benchmark's seeded tabletop queries
    (table, rack and three random obstacles; ``benchmarks/motion.py``), the failed ones
    left out."""
    from motion import make_queries  # the planning benchmark's queries, beside this file

    paths = []
    for scene, start, goal in make_queries(
        config, tabletop_obstacles(WorldLayout()), None, count, seed
    ):
        plan = MotionPlanner(config, scene, options=PlannerOptions(seed=seed)).plan(
            start, config.planning_from_full(goal)
        )
        if plan.success:
            paths.append(plan.path)
    return paths


def toppra_duration(points: np.ndarray, limits: JointLimits, gridpoints: int = 1000) -> float:
    """TOPP-RA's time-optimal duration [s] along a cubic spline through ``points`` (k, n)
    (parametrised by arc length), within the velocity and acceleration limits, rest to rest."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    keep = np.concatenate([[True], np.diff(arc) > 1e-7])
    path = toppra.SplineInterpolator(arc[keep] / arc[keep][-1], points[keep])
    v = np.stack([-limits.velocity, limits.velocity], axis=1)
    a = np.stack([-limits.acceleration, limits.acceleration], axis=1)
    constraints = [
        toppra.constraint.JointVelocityConstraint(v),
        toppra.constraint.JointAccelerationConstraint(a),
    ]
    solver = toppra.algorithm.TOPPRA(
        constraints, path, parametrizer="ParametrizeConstAccel",
        gridpoints=np.linspace(0.0, 1.0, gridpoints + 1),
    )  # fmt: skip
    trajectory = solver.compute_trajectory(0.0, 0.0)
    if trajectory is None:
        raise RuntimeError("TOPP-RA found no parameterisation")
    return float(trajectory.duration)


@dataclass(frozen=True)
class TimingRow:
    """One path: our wall-clock and CPU time [ms] and duration [s], TOPP-RA's durations [s] on the same curve
    and on the waypoint spline, and how far that spline strays from the path [rad]."""

    family: str
    ms: float
    cpu_ms: float
    ours: float
    toppra_same_curve: float
    toppra_waypoint_spline: float
    waypoint_spline_deviation: float


def time_one(
    family: str, path: np.ndarray, limits: JointLimits, options: TimingOptions
) -> TimingRow:
    start, cpu = time.perf_counter(), time.process_time()
    trajectory = time_path(path, limits, options=options)
    ms, cpu_ms = 1e3 * (time.perf_counter() - start), 1e3 * (time.process_time() - cpu)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    spline = toppra.SplineInterpolator(arc / arc[-1], path)
    deviation = float(np.max(path_distance(spline(np.linspace(0.0, 1.0, 2000)), path)))
    return TimingRow(
        family,
        ms,
        cpu_ms,
        trajectory.duration,
        toppra_duration(trajectory.q, limits),
        toppra_duration(path, limits),
        deviation,
    )


def run_timing(
    robot: str = "olivia",
    n_paths: int = 20,
    seed: int = 0,
    max_deviation: float = 0.02,
    n_planned: int = 20,
    extra_paths: Sequence[tuple[str, np.ndarray]] = (),
) -> list[TimingRow]:
    """Time ``n_paths`` smooth and ``n_paths`` corner paths, the planner's paths of
    ``n_planned`` tabletop queries (plus ``extra_paths`` as (family, (N, n) array)) with ours
    and TOPP-RA; print and return the rows."""
    config = load_robot_config(robot)
    limits = robot_limits(config)
    options = TimingOptions(max_deviation=max_deviation)
    rng = np.random.default_rng(seed)
    paths = [("smooth", smooth_path(rng, config)) for _ in range(n_paths)]
    paths += [("corners", corner_path(rng, config)) for _ in range(n_paths)]
    paths += [("planner", p) for p in planner_paths(config, n_planned, seed)] if n_planned else []
    paths += list(extra_paths)
    time_path(paths[0][1], limits, options=options)  # warm-up
    rows = [time_one(family, path, limits, options) for family, path in paths]
    print(
        f"Timing on {robot} ({limits.n} joints), jerk-limited within {max_deviation} rad of "
        f"the path, against TOPP-RA (acceleration-limited)"
    )
    print(
        f"{'paths':>10} {'n':>3} {'ours ms':>9} {'ms p95':>7} {'cpu ms':>7} {'ratio same curve':>17} "
        f"{'ratio wp spline':>16} {'wp spline dev':>14}"
    )
    print(
        f"{'':>10} {'':>3} {'mean':>9} {'':>7} {'mean':>7} {'mean / max':>17} {'mean / max':>16} {'max rad':>14}"
    )
    for family in dict.fromkeys(r.family for r in rows):
        sel = [r for r in rows if r.family == family]
        ms = np.array([r.ms for r in sel])
        cpu = np.mean([r.cpu_ms for r in sel])
        same = np.array([r.ours / r.toppra_same_curve for r in sel])
        spline = np.array([r.ours / r.toppra_waypoint_spline for r in sel])
        dev = max(r.waypoint_spline_deviation for r in sel)
        print(
            f"{family:>10} {len(sel):>3} {ms.mean():>9.2f} {np.percentile(ms, 95):>7.2f} {cpu:>7.2f} "
            f"{same.mean():>8.2f} / {same.max():<6.2f} {spline.mean():>7.2f} / {spline.max():<6.2f} "
            f"{dev:>14.2f}"
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robot", default="olivia")
    parser.add_argument("--paths", type=int, default=20, help="random paths per family")
    parser.add_argument("--planned", type=int, default=20, help="planner queries")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-deviation", type=float, default=0.02, help="[rad]")
    args = parser.parse_args()
    run_timing(args.robot, args.paths, args.seed, args.max_deviation, args.planned)


if __name__ == "__main__":
    main()
