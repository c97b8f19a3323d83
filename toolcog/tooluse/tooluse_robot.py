"""The robot as the full-robot tool augmentation sees it: IK, Jacobian, reach and collisions.

:class:`ToolUseRobot` bundles what every tool of one task shares, built once: the robot's
configuration, its convex-hull collision model, an IK solver of the TCP over the planning
joints, a Coal collision checker of the robot among the static world (floor, table, rack,
pedestal and the task's obstacle cylinders), the normalisation of det(JJ^T) and an
admissible reach bound. Tool-specific checks (the held tool against the arm, the arm
against the pushed object) go through :meth:`ToolUseRobot.hits`, against Coal shapes the
caller places. World frame as in :mod:`toolcog.layout`: x towards the table, y left,
z up; metres, radians.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from toolcog.kinematics.collision import CollisionChecker, with_convex_hulls
from toolcog.kinematics.ik import IKSolver
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.kinematics.robot_model import RobotModel
from toolcog.kinematics.tool_extension import descends_from
from toolcog.motion.planning import scene_checker
from toolcog.motion.planning_scene import (
    Cylinder,
    PlanningScene,
    Primitive,
    TabletopLayout,
    pedestal,
    tabletop_obstacles,
    to_coal,
)
from toolcog.planar.task import Circle
from toolcog.tooluse.robot_params import ToolUseParams

_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


@dataclass(frozen=True)
class Shapes:
    """Coal shapes at world poses, each with its bounding sphere (centres (m, 3), radii
    (m,) [m]) for a cheap first test."""

    geometries: tuple[coal.CollisionGeometry, ...]
    transforms: tuple[coal.Transform3s, ...]
    centres: FloatArray
    radii: FloatArray

    @staticmethod
    def at_poses(placed: Sequence[tuple[coal.CollisionGeometry, SE3]]) -> Shapes:
        """Shapes each at its own world pose."""
        centres, radii = _local_spheres([g for g, _ in placed])
        return Shapes(
            tuple(g for g, _ in placed),
            tuple(_transform(T.rotation, T.translation) for _, T in placed),
            np.array([T.apply(c) for (_, T), c in zip(placed, centres, strict=True)]).reshape(
                -1, 3
            ),
            radii,
        )


@dataclass(frozen=True)
class RigidShapes:
    """Coal shapes fixed in one body's frame (e.g. a held tool's pieces), placed together."""

    geometries: tuple[coal.CollisionGeometry, ...]
    local_centres: FloatArray
    radii: FloatArray

    @staticmethod
    def of(geometries: Sequence[coal.CollisionGeometry]) -> RigidShapes:
        centres, radii = _local_spheres(geometries)
        return RigidShapes(tuple(geometries), centres, radii)

    def placed(self, rotation: FloatArray, translation: FloatArray) -> Shapes:
        """The shapes with the body at (rotation (3, 3), translation (3,)), world frame."""
        transform = _transform(rotation, translation)
        return Shapes(
            self.geometries,
            (transform,) * len(self.geometries),
            self.local_centres @ rotation.T + translation,
            self.radii,
        )


@dataclass(frozen=True)
class ReachBound:
    """Every TCP position lies within ``radius`` [m] of the segment ``a``-``b`` (3,) [m]:
    the first revolute planning joint's origin, swept by the prismatic joints before it."""

    a: FloatArray
    b: FloatArray
    radius: float

    def within(self, points: FloatArray) -> NDArray[np.bool_]:
        """(...) whether points (..., 3) [m] may be reachable (False: certainly not)."""
        ab = self.b - self.a
        length2 = float(ab @ ab)
        t = np.zeros(points.shape[:-1])
        if length2 > 0:
            t = np.clip((points - self.a) @ ab / length2, 0.0, 1.0)
        nearest = self.a + t[..., None] * ab
        return np.asarray(np.linalg.norm(points - nearest, axis=-1) <= self.radius)


class ToolUseRobot:
    """One robot in one task's static world (see the module docstring).

    Args:
        config: the robot; joint limits come from its model, never from here.
        layout: the table and rack (e.g. :class:`toolcog.layout.WorldLayout`; any
            :class:`~toolcog.motion.planning_scene.TabletopLayout`).
        obstacles: the task's obstacles, cylinders of ``params.obstacle_height`` standing
            on the table.
        params: margins, IK settings.
        fixtures: more static obstacles of the world (e.g. the rack's pegs), world frame.
    """

    def __init__(
        self,
        config: RobotConfig,
        layout: TabletopLayout,
        obstacles: Sequence[Circle] = (),
        params: ToolUseParams | None = None,
        fixtures: Sequence[Primitive] = (),
        *,
        _shared: ToolUseRobot | None = None,
    ) -> None:
        self.config = config
        self.fixtures = tuple(fixtures)
        self.layout = layout
        self.params = params or ToolUseParams()
        self.obstacles = tuple(obstacles)
        prm = self.params
        self.robot: RobotModel = (
            with_convex_hulls(config.robot) if _shared is None else _shared.robot
        )
        model = self.robot.model
        self._model = model
        self._data = model.createData()
        self._geom_model = self.robot.collision_model
        self._geom_data = self._geom_model.createData()
        self.tcp_id = model.getFrameId(config.tcp)
        # Per-tool geometry a problem derives (e.g. the held tool's collision pieces),
        # keyed by the problem and holding the tool itself; shared with with_obstacles.
        self.tool_cache: dict[tuple[int, float, float, float], tuple[object, RigidShapes]] = (
            {} if _shared is None else _shared.tool_cache
        )
        if _shared is None:
            self.ik = IKSolver(self.robot, config.tcp, config.planning_joints, tol=prm.ik_tol)
            self.c1 = 1.0 / self._max_manipulability(prm.manipulability_samples)
            self.reach = self._reach_bound()
        else:
            self.ik, self.c1, self.reach = _shared.ik, _shared.c1, _shared.reach
        objects = list(self._geom_model.geometryObjects)
        centres, self._geom_radii = _local_spheres([obj.geometry for obj in objects])
        # Bounding spheres in their joint's frame, and each geometry's joint among _joints.
        self._joint_centres = np.array(
            [obj.placement.act(c) for obj, c in zip(objects, centres, strict=True)]
        )
        self._joints = sorted({int(obj.parentJoint) for obj in objects})
        self._geom_slot = np.array([self._joints.index(int(obj.parentJoint)) for obj in objects])
        carrier = model.frames[self.tcp_id].parentJoint
        moving = [
            g for g, obj in enumerate(self._geom_model.geometryObjects) if obj.parentJoint != 0
        ]
        self.all_geoms = np.array(moving, dtype=int)
        # The held tool may touch the gripper: the body carrying the TCP and those below it.
        self.arm_geoms = np.array(
            [
                g
                for g in moving
                if not descends_from(
                    model, self._geom_model.geometryObjects[g].parentJoint, carrier
                )
            ],
            dtype=int,
        )
        self.scene = self._scene()
        self.checker: CollisionChecker = scene_checker(self.robot, self.scene, prm.world_margin)
        self.static_shapes = Shapes.at_poses(
            [(to_coal(o), o.pose) for o in self.scene.obstacles if o.name not in ("floor", "table")]
        )
        self._margin = prm.world_margin
        self._request = coal.CollisionRequest()
        self._request.security_margin = prm.world_margin

    @staticmethod
    def load(
        name: str,
        layout: TabletopLayout,
        obstacles: Sequence[Circle] = (),
        params: ToolUseParams | None = None,
        fixtures: Sequence[Primitive] = (),
    ) -> ToolUseRobot:
        """The robot of ``config/robots/<name>.yaml`` (or a robot YAML path)."""
        return ToolUseRobot(load_robot_config(name), layout, obstacles, params, fixtures)

    def with_obstacles(self, obstacles: Sequence[Circle]) -> ToolUseRobot:
        """The same robot among other obstacles (its model, IK solver, c1 and reach shared;
        only the collision checker is rebuilt)."""
        return ToolUseRobot(
            self.config, self.layout, obstacles, self.params, self.fixtures, _shared=self
        )

    # --- the world ------------------------------------------------------------------------
    def _scene(self) -> PlanningScene:
        """Floor, table, rack, the robot's pedestal, the fixtures and the obstacle cylinders."""
        scene = tabletop_obstacles(self.layout)
        config = self.config
        if config.pedestal_size is not None:
            scene = scene.with_obstacles(pedestal(config.T_world_base, config.pedestal_size))
        h = self.params.obstacle_height
        z = self.layout.table_z + h / 2
        cylinders = [
            Cylinder(f"obstacle{i}", o.radius, h, SE3.from_translation([*o.centre, z]))
            for i, o in enumerate(self.obstacles)
        ]
        return scene.with_obstacles(*self.fixtures, *cylinders)

    # --- kinematics -----------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of planning joints."""
        return self.config.n_planning

    def full(self, q_planning: FloatArray) -> FloatArray:
        """Full configuration (nq,) from planning joints (n,), the rest from ``home``."""
        return self.config.full_from_planning(q_planning)

    def solve_tcp(
        self, T_world_tcp: SE3, q_full: FloatArray, rng: np.random.Generator, restarts: int
    ) -> FloatArray | None:
        """Full configuration (nq,) putting the TCP at ``T_world_tcp``, started from
        ``q_full``; None when the IK fails (never raises for an unreachable pose)."""
        result = self.ik.solve(
            T_world_tcp, q_full, max_iters=self.params.ik_iters, rng=rng, restarts=restarts
        )
        return result.q if result.success else None

    def tcp_pose(self, q_full: FloatArray) -> SE3:
        """``T_world_tcp`` at ``q_full`` (nq,)."""
        pin.framesForwardKinematics(self._model, self._data, q_full)
        placement = self._data.oMf[self.tcp_id]
        return SE3(np.array(placement.rotation), np.array(placement.translation))

    def manipulability(self, q_full: FloatArray) -> float:
        """det(J J^T) of the TCP's 6 x n Jacobian over the planning joints (world-aligned)."""
        jac = pin.computeFrameJacobian(
            self._model, self._data, q_full, self.tcp_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:, self.config.planning_v]
        return float(np.linalg.det(jac @ jac.T))

    def _max_manipulability(self, samples: int) -> float:
        """Largest det(JJ^T) over uniformly sampled configurations (seeded: deterministic)."""
        rng = np.random.default_rng(0)
        lo, hi = self.config.lower, self.config.upper
        best = 0.0
        for _ in range(samples):
            best = max(best, self.manipulability(self.full(rng.uniform(lo, hi))))
        return best

    def _reach_bound(self) -> ReachBound:
        """Sum of the chain's link offsets from the first revolute planning joint to the TCP
        (triangle inequality: admissible), around that joint's origin swept by the
        prismatic planning joints before it (at their limits)."""
        model, config = self._model, self.config
        names = list(config.planning_joints)
        first = next(
            (
                i
                for i, name in enumerate(names)
                if model.joints[model.getJointId(name)].shortname() not in _PRISMATIC
            ),
            len(names),
        )
        pivot = model.getJointId(names[first]) if first < len(names) else 0
        data = model.createData()
        ends = []
        for limit in (config.lower, config.upper):
            q = config.home.copy()
            q[config.planning_q[:first]] = limit[:first]
            pin.forwardKinematics(model, data, q)
            ends.append(np.array(data.oMi[pivot].translation))
        frame = model.frames[self.tcp_id]
        radius = float(np.linalg.norm(frame.placement.translation))
        joint = frame.parentJoint
        while joint not in (pivot, 0):
            radius += float(np.linalg.norm(model.jointPlacements[joint].translation))
            joint = model.parents[joint]
        return ReachBound(ends[0], ends[1], radius)

    # --- collisions -----------------------------------------------------------------------
    def collides_with_world(self, q_full: FloatArray) -> bool:
        """The robot against itself and the static world (margin ``world_margin``)."""
        return self.checker.in_collision_unchecked(q_full)

    def hits(self, q_full: FloatArray, checks: Sequence[tuple[Shapes, bool]]) -> int | None:
        """The first check whose shapes a robot geometry touches at ``q_full`` (margin
        ``world_margin``), None if none; each check is (shapes, arm_only): with arm_only the
        gripper (the body carrying the TCP and those below it) is left out, as it holds
        the tool."""
        pin.forwardKinematics(self._model, self._data, q_full)
        oMi = self._data.oMi
        rotations = np.array([oMi[j].rotation for j in self._joints])  # (J, 3, 3)
        translations = np.array([oMi[j].translation for j in self._joints])  # (J, 3)
        slot = self._geom_slot
        centres = np.einsum("gij,gj->gi", rotations[slot], self._joint_centres) + translations[slot]
        for index, (shapes, arm_only) in enumerate(checks):
            geoms = self.arm_geoms if arm_only else self.all_geoms
            gap = np.linalg.norm(centres[geoms][:, None, :] - shapes.centres[None], axis=-1)
            near = gap < self._geom_radii[geoms][:, None] + shapes.radii[None] + self._margin
            for i, j in zip(*np.nonzero(near), strict=True):
                g = int(geoms[i])
                R, t = rotations[slot[g]], translations[slot[g]]
                local = self._geom_model.geometryObjects[g]
                R_p, t_p = local.placement.rotation, local.placement.translation
                if _collide(
                    local.geometry,
                    _transform(R @ R_p, R @ t_p + t),
                    shapes.geometries[j],
                    shapes.transforms[j],
                    self._request,
                ):
                    return index
        return None


def shapes_overlap(a: Shapes, b: Shapes, margin: float) -> bool:
    """Whether any shape of ``a`` touches any of ``b`` (closer than ``margin`` [m])."""
    if not len(a.radii) or not len(b.radii):
        return False
    gap = np.linalg.norm(a.centres[:, None] - b.centres[None], axis=-1)
    near = gap < a.radii[:, None] + b.radii[None] + margin
    if not near.any():
        return False
    request = coal.CollisionRequest()
    request.security_margin = margin
    return any(
        _collide(a.geometries[i], a.transforms[i], b.geometries[j], b.transforms[j], request)
        for i, j in zip(*np.nonzero(near), strict=True)
    )


def _collide(
    a: coal.CollisionGeometry,
    Ta: coal.Transform3s,
    b: coal.CollisionGeometry,
    Tb: coal.Transform3s,
    request: coal.CollisionRequest,
) -> bool:
    result = coal.CollisionResult()
    coal.collide(a, Ta, b, Tb, request, result)
    return bool(result.isCollision())


def _transform(rotation: FloatArray, translation: FloatArray) -> coal.Transform3s:
    return coal.Transform3s(np.array(rotation), np.array(translation))


def _local_spheres(
    geometries: Sequence[coal.CollisionGeometry],
) -> tuple[FloatArray, FloatArray]:
    """Per shape: its bounding sphere's centre (m, 3) in its own frame and radius (m,)."""
    centres, radii = [], []
    for shape in geometries:
        shape.computeLocalAABB()
        centres.append(np.asarray(shape.aabb_center, dtype=float))
        radii.append(float(shape.aabb_radius))
    return np.array(centres).reshape(-1, 3), np.array(radii)
