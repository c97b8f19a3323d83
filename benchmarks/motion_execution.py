"""Execution in SAPIEN: tracking error of planned, timed trajectories streamed to the drives.

Twenty seeded random motions, each from where the last one ended to a random
collision-free goal: planned by the OMPL ``MotionPlanner`` among the table and the rack,
timed with ``time_path_checked`` within the robot's configured limits (re-checked densely,
finer than the planner's resolution, since the timing cuts corners) and executed by the
``Executor`` at 250 Hz on the World's PD drives.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/motion_execution.py [--motions 20]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.motion.executor import Executor
from toolcog.motion.planning import MotionPlanner
from toolcog.motion.planning_scene import tabletop_obstacles
from toolcog.motion.trajectory import robot_limits
from toolcog.motion.trajectory_checks import time_path_checked
from toolcog.sim.world import World
from toolcog.sim.world_drive import WorldJointDrive


def random_goal(
    rng: np.random.Generator, planner: MotionPlanner, config: RobotConfig, spread: float
) -> np.ndarray:
    """A collision-free configuration of the planning joints (n,) within ``spread`` [rad] of
    home in each joint (and the joint limits)."""
    home = config.planning_from_full(config.home)
    lo, hi = np.maximum(config.lower, home - spread), np.minimum(config.upper, home + spread)
    for _ in range(10_000):
        goal = rng.uniform(lo, hi)
        if planner.is_valid(config.full_from_planning(goal)):
            return goal
    raise RuntimeError("no collision-free random goal")


@dataclass(frozen=True)
class ExecutionRow:
    """One motion: outcome ("completed", a stop reason, or "no plan" / "no timing"),
    waypoints, duration [s], tracking error max / RMS [rad] and simulation wall time [s]."""

    reason: str
    waypoints: int
    duration: float
    max_error: float
    rms_error: float
    wall: float


def run_execution(
    robot: str = "olivia", n_motions: int = 20, seed: int = 0, spread: float = 1.2
) -> list[ExecutionRow]:
    """Plan, time and execute ``n_motions`` random motions in SAPIEN; print and return rows."""
    config = load_robot_config(robot)
    limits = robot_limits(config)
    world = World(cameras=())
    planner = MotionPlanner(config, tabletop_obstacles(world.layout))
    resolution = 0.5 * planner.resolution
    drive = WorldJointDrive(world)
    executor = Executor(drive)
    rng = np.random.default_rng(seed)
    world.set_joint_positions(config.home)
    rows = []
    for _ in range(n_motions):
        q_now = world.joint_positions()
        plan = planner.plan(q_now, random_goal(rng, planner, config, spread))
        if not plan.success:
            rows.append(ExecutionRow(f"no plan: {plan.reason}", 0, 0.0, 0.0, 0.0, 0.0))
            continue
        trajectory = time_path_checked(
            plan.path,
            limits,
            lambda q, rest=q_now: planner.is_valid(config.full_from_planning(q, rest)),
            resolution,
            config.planning_joints,
        )
        if trajectory is None:
            rows.append(ExecutionRow("no timing", len(plan.path), 0.0, 0.0, 0.0, 0.0))
            continue
        t0 = time.perf_counter()
        result = executor.execute(trajectory)
        wall = time.perf_counter() - t0
        error = result.tracking_error
        rows.append(
            ExecutionRow(
                result.reason, len(plan.path), trajectory.duration, error.max, error.rms, wall
            )
        )
        if not result.success:
            world.set_joint_positions(q_now)
    done = [r for r in rows if r.reason == "completed"]
    print(
        f"Execution on {robot} in SAPIEN at {1 / drive.control_period:.0f} Hz ({len(rows)} motions)"
    )
    reasons = {reason: sum(r.reason == reason for r in rows) for reason in {r.reason for r in rows}}
    print(f"  completed {len(done)}/{len(rows)}; outcomes: {reasons}")
    if done:
        maxima = np.array([r.max_error for r in done])
        rms = np.sqrt(np.mean([r.rms_error**2 for r in done]))
        waypoints = np.mean([r.waypoints for r in done])
        print(
            f"  tracking error: max {1e3 * maxima.max():.2f} mrad (median of per-motion max "
            f"{1e3 * np.median(maxima):.2f}), RMS {1e3 * rms:.2f} mrad"
        )
        total = sum(r.duration for r in done)
        print(
            f"  {waypoints:.1f} waypoints per path, motion time {total:.1f} s, simulated "
            f"{total / sum(r.wall for r in done):.1f}x real time"
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robot", default="olivia")
    parser.add_argument("--motions", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    run_execution(args.robot, args.motions, args.seed)


if __name__ == "__main__":
    main()
