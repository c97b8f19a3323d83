"""Collision and distance queries with Coal: a robot against itself and world obstacles.

:class:`CollisionChecker` owns a copy of the robot's collision model, to which obstacles
are added; the robot model itself is never modified. Self-collision pairs are those of
``robot.collision_model`` (adjacent links left out, see
:mod:`toolcog.kinematics.robot_model`); each obstacle is checked against every robot
geometry except those fixed to the world (a static base against a static obstacle), and
obstacles are never checked against each other.

Optional security margins [m] count a pair as colliding when its shapes are closer than
the margin (one for robot-world pairs, one for the robot's own pairs): a planner checking
states a step apart uses them so that the motion between its checks stays free.

:meth:`CollisionChecker.in_collision` runs through Pinocchio's naive broad phase (an AABB
test per pair before the narrow phase), several times faster than the plain pair loop for
a robot among obstacles. :func:`with_convex_hulls` gives a robot whose mesh geometry is
replaced by the meshes' convex hulls (conservative, and cheaper to test).

Like :mod:`toolcog.kinematics.kinematics`, queries write into the checker's own
``pin.Data`` and ``pin.GeometryData``: not thread-safe.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from toolcog.errors import GeometryError
from toolcog.kinematics.kinematics import check_configuration, se3_to_pin
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import RobotModel

_WORLD_JOINT = 0


def _transform(pose: SE3) -> coal.Transform3s:
    return coal.Transform3s(np.array(pose.rotation), np.array(pose.translation))


def shapes_collide(
    shape_a: coal.CollisionGeometry, T_world_a: SE3, shape_b: coal.CollisionGeometry, T_world_b: SE3
) -> bool:
    """Whether two Coal shapes at the given world poses overlap (touching counts)."""
    result = coal.CollisionResult()
    coal.collide(
        shape_a,
        _transform(T_world_a),
        shape_b,
        _transform(T_world_b),
        coal.CollisionRequest(),
        result,
    )
    return bool(result.isCollision())


def shapes_distance(
    shape_a: coal.CollisionGeometry, T_world_a: SE3, shape_b: coal.CollisionGeometry, T_world_b: SE3
) -> float:
    """Separation distance [m] of two Coal shapes; negative (penetration depth) when they
    overlap."""
    result = coal.DistanceResult()
    return float(
        coal.distance(
            shape_a,
            _transform(T_world_a),
            shape_b,
            _transform(T_world_b),
            coal.DistanceRequest(),
            result,
        )
    )


def with_convex_hulls(robot: RobotModel) -> RobotModel:
    """A copy of ``robot`` whose mesh collision objects are their convex hulls (the same
    collision pairs; primitives are kept). A hull contains its mesh, so a configuration free
    for the hulls is free for the meshes."""
    geom_model = robot.collision_model.copy()
    for index in range(geom_model.ngeoms):
        obj = geom_model.geometryObjects[index]
        geometry = obj.geometry
        if isinstance(geometry, coal.BVHModelBase):
            mesh = geometry.clone()
            mesh.buildConvexHull(False, "Qt")
            obj.geometry = mesh.convex
            geom_model.geometryObjects[index] = obj
    return RobotModel(
        name=robot.name,
        urdf_path=robot.urdf_path,
        model=robot.model,
        collision_model=geom_model,
        ignored_pairs=robot.ignored_pairs,
    )


class CollisionChecker:
    """Self- and obstacle-collision queries of one robot at configurations ``q``.

    Args:
        robot: the robot (its models are copied, not modified).
        world_margin: security margin of the robot-obstacle pairs [m].
        self_margin: security margin of the robot's own pairs [m].
    """

    def __init__(
        self, robot: RobotModel, *, world_margin: float = 0.0, self_margin: float = 0.0
    ) -> None:
        if not (world_margin >= 0.0 and self_margin >= 0.0):
            raise GeometryError(
                f"collision margins must be >= 0, got {world_margin} and {self_margin}"
            )
        self.robot = robot
        self.world_margin = world_margin
        self.self_margin = self_margin
        self._model = robot.model
        self._data = robot.model.createData()
        self._geom_model = robot.collision_model.copy()
        self._robot_geoms = list(range(self._geom_model.ngeoms))
        self._obstacles: dict[str, int] = {}
        self._rebuild()

    def _rebuild(self) -> None:
        """New geometry data (margins set) and broad phase, after the geometry changed."""
        self._geom_data = self._geom_model.createData()
        n_robot = len(self._robot_geoms)
        for k, pair in enumerate(self._geom_model.collisionPairs):
            world = pair.first >= n_robot or pair.second >= n_robot
            margin = self.world_margin if world else self.self_margin
            self._geom_data.collisionRequests[k].security_margin = margin
        self._broadphase = pin.BroadPhaseManager_NaiveCollisionManager(
            self._model, self._geom_model, self._geom_data
        )

    @property
    def obstacle_names(self) -> list[str]:
        return list(self._obstacles)

    @property
    def n_pairs(self) -> int:
        """Number of geometry pairs checked."""
        return len(self._geom_model.collisionPairs)

    def add_obstacle(
        self, name: str, geometry: coal.CollisionGeometry, T_world_obstacle: SE3
    ) -> None:
        """Add a static obstacle (a Coal shape: Box, Cylinder, Sphere, ...) at a world pose."""
        if name in self._obstacles or self._geom_model.existGeometryName(name):
            raise GeometryError(f"an obstacle or robot geometry named {name!r} already exists")
        if not isinstance(geometry, coal.CollisionGeometry):
            raise GeometryError(
                f"obstacle {name!r}: geometry must be a coal shape, got {type(geometry).__name__}"
            )
        obj = pin.GeometryObject(name, _WORLD_JOINT, 0, se3_to_pin(T_world_obstacle), geometry)
        index = self._geom_model.addGeometryObject(obj)
        for g in self._robot_geoms:
            if self._geom_model.geometryObjects[g].parentJoint != _WORLD_JOINT:
                self._geom_model.addCollisionPair(pin.CollisionPair(g, index))
        self._obstacles[name] = index
        self._rebuild()

    def set_obstacle_pose(self, name: str, T_world_obstacle: SE3) -> None:
        """Move an obstacle added before."""
        if name not in self._obstacles:
            raise GeometryError(f"no obstacle {name!r}; obstacles: {', '.join(self._obstacles)}")
        self._geom_model.geometryObjects[self._obstacles[name]].placement = se3_to_pin(
            T_world_obstacle
        )
        self._rebuild()

    def _label(self, geometry_index: int) -> str:
        if geometry_index in self._robot_geoms:
            return self.robot.link_of_geometry(geometry_index)
        return str(self._geom_model.geometryObjects[geometry_index].name)

    def in_collision(self, q: ArrayLike) -> bool:
        """Whether any checked pair collides at ``q`` (stops at the first collision)."""
        return self.in_collision_unchecked(check_configuration(self.robot, q))

    def in_collision_unchecked(self, q: np.ndarray) -> bool:
        """:meth:`in_collision` for a ``q`` known to be a finite float array (nq,): the hot
        path of a planner."""
        return bool(pin.computeCollisions(self._model, self._data, self._broadphase, q, True))

    def colliding_pairs(self, q: ArrayLike) -> list[tuple[str, str]]:
        """Pairs ``(link or obstacle, link or obstacle)`` that collide at ``q``."""
        qa = check_configuration(self.robot, q)
        pin.computeCollisions(self._model, self._data, self._geom_model, self._geom_data, qa, False)
        pairs: list[tuple[str, str]] = []
        for k, pair in enumerate(self._geom_model.collisionPairs):
            if self._geom_data.collisionResults[k].isCollision():
                labelled = (self._label(pair.first), self._label(pair.second))
                if labelled not in pairs:
                    pairs.append(labelled)
        return pairs

    def min_distance(self, q: ArrayLike) -> float:
        """Smallest distance [m] over the checked pairs at ``q`` (negative: penetration;
        inf when there is no pair to check)."""
        qa = check_configuration(self.robot, q)
        if self.n_pairs == 0:
            return float("inf")
        k = pin.computeDistances(self._model, self._data, self._geom_model, self._geom_data, qa)
        return float(self._geom_data.distanceResults[k].min_distance)
