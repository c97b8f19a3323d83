"""The object's path: straight legs, via points round an obstacle (paper eq. 21, 22, S4).

World frame: the arm's base at the origin; metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.errors import GeometryError
from toolcog.kinematics.poses import FloatArray, unit_vectors
from toolcog.planar import geometry2d as g2
from toolcog.planar.task import PlanarTask

BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class Leg:
    """The object pushed in a straight line from ``start`` to ``end`` (2,) [m]."""

    start: FloatArray
    end: FloatArray

    @property
    def direction(self) -> FloatArray:
        return unit_vectors(self.end - self.start, "leg")

    def desired_contacts(self, object_radius: float, n: int) -> FloatArray:
        """Eq. 21 along the leg: n contact points (n, 2) behind the object, start to end."""
        s = np.linspace(0.0, 1.0, n)[:, None]
        centres = self.start + s * (self.end - self.start)
        return centres - object_radius * self.direction


@dataclass(frozen=True)
class Route:
    """One way to reach the target: indices into ``PlanarProblem.legs``; ``via`` (2,) or None."""

    legs: tuple[int, ...]
    via: FloatArray | None


def via_points(task: PlanarTask, obstacle: int, distance: float) -> FloatArray:
    """Eq. 22 with N_c = 1: two via points (2, 2) flanking ``obstacle`` across the path [m]."""
    e = task.target - task.object.centre
    perp = unit_vectors(np.array([-e[1], e[0]]), "path to the target")
    obs = task.obstacles[obstacle]
    offset = distance * (task.object.radius + obs.radius) * perp
    return np.stack([obs.centre - offset, obs.centre + offset])  # sgn(j - 1.5), j = 1, 2


def object_path_blocked(task: PlanarTask, leg: Leg) -> BoolArray:
    """Which obstacles (O,) the object, swept along ``leg``, would hit."""
    if not task.obstacles:
        return np.zeros(0, dtype=bool)
    d = g2.point_segment_distance(task.obstacle_centres, leg.start, leg.end)
    return d < task.obstacle_radii + task.object.radius


def object_path_clear(task: PlanarTask, leg: Leg) -> bool:
    """Whether the object can slide along ``leg`` without touching obstacles or walls."""
    if object_path_blocked(task, leg).any():
        return False
    if len(task.walls) == 0:
        return True
    d = g2.segment_segment_distance(leg.start, leg.end, task.walls[:, :2], task.walls[:, 2:])
    return bool(np.all(d >= task.object.radius - 1e-9))


def plan_routes(
    task: PlanarTask, via_distance: float, farther: Sequence[float] = ()
) -> tuple[list[Leg], list[Route]]:
    """Direct route if the path is clear, else via points round the first blocking obstacle.

    Routes whose own legs are blocked are dropped (the task may then have none). When the
    pair at ``via_distance`` leaves no route, the pairs at the ``farther`` distances (eq. 22's
    d_i, i > 1) are tried in turn and the first that gives one is used.
    """
    direct = Leg(task.object.centre, task.target)
    blocked = np.nonzero(object_path_blocked(task, direct))[0]
    if len(blocked) == 0:
        return [direct], ([Route((0,), None)] if object_path_clear(task, direct) else [])
    if len(blocked) > 1:
        raise GeometryError(
            f"{task.name}: {len(blocked)} obstacles block the straight path; "
            "via points are generated around one obstacle only (N_v = 1)"
        )
    for distance in (via_distance, *farther):
        legs, routes = _routes_via(task, int(blocked[0]), distance)
        if routes:
            break
    return legs, routes


def _routes_via(task: PlanarTask, obstacle: int, distance: float) -> tuple[list[Leg], list[Route]]:
    """The routes through the via pair at ``distance`` round ``obstacle`` whose legs are
    clear."""
    legs: list[Leg] = []
    routes: list[Route] = []
    for via in via_points(task, obstacle, distance):
        first, second = Leg(task.object.centre, via), Leg(via, task.target)
        if object_path_clear(task, first) and object_path_clear(task, second):
            legs += [first, second]
            routes.append(Route((len(legs) - 2, len(legs) - 1), via))
    return legs, routes
