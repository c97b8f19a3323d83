"""Execution in SAPIEN: tracking error of planned, timed trajectories streamed to the drives.

The planning benchmark's seeded tabletop queries (``benchmarks/motion.py``: table, rack and
three random boxes or cylinders on the table; start and goal with the hand over the table,
pointing down), on olivia: the obstacles are put into the SAPIEN world too, the path is
planned by the OMPL ``MotionPlanner``, timed with ``time_path_checked`` within the robot's
configured limits (re-checked densely at half the planner's resolution for contact of the
planner's collision model without its margin, since the timing cuts corners) and executed by the ``Executor`` at 250 Hz on the World's PD drives, which
stops on any contact of the robot with the world.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/motion_execution.py [--motions 20]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.robot_config import load_robot_config
from toolcog.motion.executor import Executor
from toolcog.motion.planning import MotionPlanner, PlannerOptions, scene_checker
from toolcog.motion.planning_scene import Box, Cylinder, PlanningScene, tabletop_obstacles
from toolcog.motion.trajectory import robot_limits
from toolcog.motion.trajectory_checks import time_path_checked
from toolcog.sim.world import PlacedObject, World
from toolcog.sim.world_drive import WorldJointDrive


def place_obstacles(world: World, scene: PlanningScene, base: PlanningScene) -> None:
    """Put the scene's obstacles that are not in ``base`` into the world (kinematic), in
    place of the last query's."""
    for name in list(world.objects):
        world.remove_object(name)
    for primitive in scene.obstacles:
        if primitive.name in base.names:
            continue
        if isinstance(primitive, Box):
            spec = ObjectSpec("box", primitive.size)
        elif isinstance(primitive, Cylinder):
            d = 2.0 * primitive.radius
            spec = ObjectSpec("cylinder", (d, d, primitive.length))
        else:
            raise TypeError(f"no SAPIEN stand-in for {type(primitive).__name__}")
        world.add_object(PlacedObject(primitive.name, spec, primitive.pose), kinematic=True)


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


def run_execution(robot: str = "olivia", n_motions: int = 20, seed: int = 0) -> list[ExecutionRow]:
    """Plan, time and execute ``n_motions`` seeded tabletop queries in SAPIEN; print and
    return the rows."""
    from motion import make_queries  # the planning benchmark's queries, beside this file

    config = load_robot_config(robot)
    limits = robot_limits(config)
    world = World(cameras=())
    base = tabletop_obstacles(world.layout)
    drive = WorldJointDrive(world)
    executor = Executor(drive)
    rows = []
    for scene, start, goal in make_queries(config, base, None, n_motions, seed):
        place_obstacles(world, scene, base)
        world.set_joint_positions(start)
        planner = MotionPlanner(config, scene, options=PlannerOptions(seed=seed))
        plan = planner.plan(start, config.planning_from_full(goal))
        if not plan.success:
            rows.append(ExecutionRow(f"no plan: {plan.reason}", 0, 0.0, 0.0, 0.0, 0.0))
            continue
        # Collision-free means no contact of the planner's convex hulls, without its margin
        # (which covers the motion between the planner's own checks).
        exact = scene_checker(planner.robot, planner.scene)
        trajectory = time_path_checked(
            plan.path,
            limits,
            lambda q, rest=start, c=exact: not c.in_collision(config.full_from_planning(q, rest)),
            0.5 * planner.resolution,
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
