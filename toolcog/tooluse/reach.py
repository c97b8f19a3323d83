"""Reach maps over the table: where the bare hand can push, and where the TCP can hold a tool.

The hand's map asks the bare-hand check (:func:`~toolcog.tooluse.hand_check.plan_by_hand`,
IK along the sweep and Coal collisions) for a short push of the scene's object from each
point of a grid, in each of the hand's task directions: forward (+x), sideways to the left
(+y) and to the right (-y), and back towards the robot (-x, a pull). The tool's map asks IK
(planning joints, random restarts) and collisions for the TCP pointing straight down at a
height where a held tool's underside clears the table, the posture in which the robot
pushes with a tool.

World frame: origin on the floor under the robot, x towards the table, y left, z up; metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.kinematics.collision import CollisionChecker, with_convex_hulls
from toolcog.kinematics.ik import IKSolver
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig
from toolcog.motion.planning_scene import TabletopLayout, tabletop_obstacles, to_coal
from toolcog.planar.task import Circle, PlanarTask
from toolcog.tooluse.hand_check import HandParams, plan_by_hand
from toolcog.tooluse.scene import OBJECT_RADIUS

BoolArray = NDArray[np.bool_]

#: The hand's task directions in the world (x, y) and the motion that does each.
HAND_DIRECTIONS: dict[str, tuple[tuple[float, float], str]] = {
    "push forward": ((1.0, 0.0), "push"),
    "push left": ((0.0, 1.0), "push"),
    "push right": ((0.0, -1.0), "push"),
    "pull back": ((-1.0, 0.0), "pull"),
}
#: R_world_tcp with the approach (z) straight down and the fingers opening along world y.
TCP_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


@dataclass(frozen=True)
class ReachMap:
    """Which grid points (x_i, y_j) are reached: ``reached`` (len(xs), len(ys))."""

    label: str
    xs: FloatArray
    ys: FloatArray
    reached: BoolArray

    @property
    def fraction(self) -> float:
        return float(self.reached.mean())

    def farthest_x(self) -> float:
        """The largest x reached at any y [m] (nan when nothing is)."""
        rows = np.nonzero(self.reached.any(axis=1))[0]
        return float(self.xs[rows.max()]) if len(rows) else float("nan")


def table_grid(layout: TabletopLayout, step: float, margin: float) -> tuple[FloatArray, FloatArray]:
    """Grid points (xs, ys) over the table top, ``margin`` [m] in from its edges."""
    cx, cy = layout.table_center
    depth, width = layout.table_size
    xs = np.arange(cx - depth / 2 + margin, cx + depth / 2 - margin + 1e-9, step)
    ys = np.arange(cy - width / 2 + margin, cy + width / 2 - margin + 1e-9, step)
    return xs, ys


def hand_reach_map(
    robot_config: RobotConfig,
    direction: str,
    xs: FloatArray,
    ys: FloatArray,
    layout: TabletopLayout,
    distance: float = 0.1,
    params: HandParams | None = None,
) -> ReachMap:
    """Where the bare hand can move the object ``distance`` [m] along ``direction`` (a key
    of :data:`HAND_DIRECTIONS`) from each grid point, by the bare-hand check."""
    (dx, dy), motion = HAND_DIRECTIONS[direction]
    reached = np.zeros((len(xs), len(ys)), dtype=bool)
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            start = np.array([x, y])
            task = PlanarTask(
                name=f"reach {direction}",
                object=Circle(start, OBJECT_RADIUS),
                target=start + distance * np.array([dx, dy]),
            )
            plan = plan_by_hand(task, robot_config, motion, layout, params)  # type: ignore[arg-type]
            reached[i, j] = plan.feasible
    return ReachMap(f"hand, {direction}", np.asarray(xs), np.asarray(ys), reached)


def tcp_down_reach_map(
    robot_config: RobotConfig,
    xs: FloatArray,
    ys: FloatArray,
    layout: TabletopLayout,
    height: float = 0.78,
    attempts: int = 8,
    seed: int = 0,
) -> ReachMap:
    """Where the TCP reaches pointing straight down at ``height`` [m] (world z), collision
    free against the table and rack: the tool-holding posture."""
    robot = with_convex_hulls(robot_config.robot)
    checker = CollisionChecker(robot)
    for obstacle in tabletop_obstacles(layout).obstacles:
        checker.add_obstacle(obstacle.name, to_coal(obstacle), obstacle.pose)
    solver = IKSolver(robot, robot_config.tcp, robot_config.planning_joints, tol=1e-3)
    rng = np.random.default_rng(seed)
    reached = np.zeros((len(xs), len(ys)), dtype=bool)
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            target = SE3(TCP_DOWN, np.array([x, y, height]))
            reached[i, j] = reaches(solver, checker, target, robot_config.home, rng, attempts)
    return ReachMap(f"tcp down, z = {height:.2f} m", np.asarray(xs), np.asarray(ys), reached)


def reaches(
    solver: IKSolver,
    checker: CollisionChecker,
    target: SE3,
    q_home: FloatArray,
    rng: np.random.Generator,
    attempts: int,
) -> bool:
    """Whether IK puts the solver's frame at ``target`` collision-free in ``attempts`` tries
    (the first from ``q_home``, the others from random configurations)."""
    for attempt in range(attempts):
        q0 = q_home if attempt == 0 else solver.random_configuration(q_home, rng)
        result = solver.solve(target, q0, max_iters=200)
        if result.success and not checker.in_collision(result.q):
            return True
    return False
