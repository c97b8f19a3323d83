"""Execution in SAPIEN: tracking error of timed trajectories streamed to olivia's drives.

Twenty seeded random motions, each from where the last one ended through a random via
configuration to a random goal: both segments straight in joint space and checked
collision-free with Coal (table and rack inflated by a margin, since SAPIEN collides the
links' convex hulls), timed with ``time_path`` within the robot's configured limits and
executed by the ``Executor`` at 250 Hz on the World's PD drives. Each timed trajectory is
also re-checked densely (``first_invalid_time``), since it cuts the via corner.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/motion_execution.py [--motions 20]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from toolcog.kinematics.collision import CollisionChecker
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.kinematics.robot_model import RobotModel
from toolcog.motion.executor import Executor
from toolcog.motion.timing import time_path
from toolcog.motion.trajectory import robot_limits
from toolcog.motion.trajectory_checks import first_invalid_time
from toolcog.sim.world import World, WorldLayout
from toolcog.sim.world_drive import WorldJointDrive

CHECK_RESOLUTION = 0.01  # [rad] joint-space step of the collision checks


def world_boxes(layout: WorldLayout) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The World's static boxes: (name, half extents (3,), centre (3,)) [m], world frame."""
    top, centre = layout.table_top()
    rx, ry = layout.rack_center
    half = np.array([layout.rack_size[0] / 2, layout.rack_size[1] / 2, 0.01])
    post = np.array([half[0], half[1], (layout.rack_z - 0.02) / 2])
    return [
        ("table", top, centre),
        ("rack_shelf", half, np.array([rx, ry, layout.rack_z - 0.01])),
        ("rack_board", np.array([half[0], 0.01, 0.35]), np.array([rx, ry - half[1] - 0.01, layout.rack_z + 0.35])),
        ("rack_base", post, np.array([rx, ry, post[2]])),
    ]  # fmt: skip


def without_pairs_touching_at(robot: RobotModel, q: np.ndarray) -> RobotModel:
    """``robot`` without the self-collision pairs that already touch at ``q`` (olivia's
    upper arm touches its head at home in the collision model; its SRDF does not disable
    the pair), as a setup assistant's "default" pairs."""
    geometry = robot.collision_model.copy()
    data = geometry.createData()
    pin.computeCollisions(robot.model, robot.data, geometry, data, q, False)
    touching = [
        pair
        for k, pair in enumerate(geometry.collisionPairs)
        if data.collisionResults[k].isCollision()
    ]
    for pair in touching:
        geometry.removeCollisionPair(pair)
    return RobotModel(robot.name, robot.urdf_path, robot.model, geometry, robot.ignored_pairs)


def world_checker(config: RobotConfig, layout: WorldLayout, margin: float) -> CollisionChecker:
    """Coal checks of the robot against itself and the World's boxes grown by ``margin``."""
    checker = CollisionChecker(without_pairs_touching_at(config.robot, config.home))
    for name, half, centre in world_boxes(layout):
        checker.add_obstacle(name, coal.Box(*(2 * (half + margin))), SE3.from_translation(centre))
    return checker


def segment_free(
    checker: CollisionChecker, config: RobotConfig, a: np.ndarray, b: np.ndarray
) -> bool:
    """Whether the straight joint-space segment a-b (planning joints) is collision-free."""
    count = max(1, int(np.ceil(np.linalg.norm(b - a) / CHECK_RESOLUTION)))
    return not any(
        checker.in_collision(config.full_from_planning(a + s * (b - a)))
        for s in np.linspace(0.0, 1.0, count + 1)
    )


def random_motion(
    rng: np.random.Generator,
    checker: CollisionChecker,
    config: RobotConfig,
    start: np.ndarray,
    spread: float,
) -> np.ndarray:
    """A collision-free path (3, n) start -> via -> goal, via and goal drawn within
    ``spread`` [rad] of home in each joint (and the joint limits)."""
    home = config.planning_from_full(config.home)
    lo = np.maximum(config.lower[config.planning_q], home - spread)
    hi = np.minimum(config.upper[config.planning_q], home + spread)
    for _ in range(10_000):
        via, goal = rng.uniform(lo, hi), rng.uniform(lo, hi)
        if segment_free(checker, config, start, via) and segment_free(checker, config, via, goal):
            return np.array([start, via, goal])
    raise RuntimeError(f"no collision-free random motion from {start.round(3).tolist()}")


@dataclass(frozen=True)
class ExecutionRow:
    """One executed motion: duration [s], outcome, tracking error max / RMS [rad], whether
    the dense re-check passed, and the simulation's wall time [s]."""

    duration: float
    reason: str
    max_error: float
    rms_error: float
    recheck_ok: bool
    wall: float


def run_execution(
    robot: str = "olivia",
    n_motions: int = 20,
    seed: int = 0,
    spread: float = 0.8,
    margin: float = 0.03,
) -> list[ExecutionRow]:
    """Execute ``n_motions`` random timed motions in SAPIEN; print and return the rows."""
    config = load_robot_config(robot)
    limits = robot_limits(config)
    world = World(cameras=())
    checker = world_checker(config, world.layout, margin)
    drive = WorldJointDrive(world)
    executor = Executor(drive)
    rng = np.random.default_rng(seed)
    world.set_joint_positions(config.home)
    rows = []
    for _ in range(n_motions):
        start = drive.joint_positions(config.planning_joints)
        path = random_motion(rng, checker, config, start, spread)
        trajectory = time_path(path, limits, config.planning_joints)
        hit = first_invalid_time(
            trajectory,
            lambda q: not checker.in_collision(config.full_from_planning(q)),
            CHECK_RESOLUTION,
        )
        t0 = time.perf_counter()
        result = executor.execute(trajectory)
        wall = time.perf_counter() - t0
        error = result.tracking_error
        rows.append(
            ExecutionRow(
                trajectory.duration, result.reason, error.max, error.rms, hit is None, wall
            )
        )
        if not result.success:
            world.set_joint_positions(config.full_from_planning(path[0]))
    done = [r for r in rows if r.reason == "completed"]
    print(
        f"Execution on {robot} in SAPIEN at {1 / drive.control_period:.0f} Hz ({len(rows)} motions)"
    )
    print(f"  completed {len(done)}/{len(rows)}; reasons: {sorted({r.reason for r in rows})}")
    print(f"  dense re-check collision-free: {sum(r.recheck_ok for r in rows)}/{len(rows)}")
    if done:
        maxima = np.array([r.max_error for r in done])
        rms = np.sqrt(np.mean([r.rms_error**2 for r in done]))
        print(
            f"  tracking error: max {1e3 * maxima.max():.2f} mrad (median of per-motion max "
            f"{1e3 * np.median(maxima):.2f}), RMS {1e3 * rms:.2f} mrad"
        )
        sim = sum(r.duration for r in done) / sum(r.wall for r in done)
        print(
            f"  motion time {sum(r.duration for r in done):.1f} s, simulated {sim:.1f}x real time"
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
