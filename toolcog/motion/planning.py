"""Joint-space motion planning with OMPL (RRTConnect, then shortcutting) over a robot's
planning joints, collision-checked by Coal.

A :class:`MotionPlanner` is built once per robot, scene and (optional) grasped tool:

- Collision geometry: the robot's meshes are replaced by their convex hulls
  (:func:`~toolcog.kinematics.collision.with_convex_hulls`; hulls contain the meshes, and a
  hull pair costs a fraction of a mesh pair), primitives stay as they are. A pedestal named
  by the robot's configuration is added to the scene.
- Validity: self-collision over the robot's pairs (adjacent and SRDF-disabled links left
  out), every robot link and the tool against every scene primitive, the tool against every
  link but the gripper holding it. Robot-world and tool pairs count as colliding closer than
  ``world_margin``; the robot's own pairs closer than ``self_margin``.
- Motion validation: OMPL's discrete validator checks each segment at states at most
  ``resolution`` apart (Euclidean over the planning joints [rad]). By default the
  resolution is derived from the margins so that they provably cover the motion between
  two checks (:func:`guaranteed_resolution`: 0.010 rad for the Panda, 0.0086 rad holding a
  30 cm stick, 0.0052 rad for olivia's 10 joints at 1 cm), so no re-check at a finer step
  (:func:`first_collision`) can find a collision the planner missed.
- Goals: a joint configuration, or a pose of a frame, for which several collision-free IK
  solutions are found and handed to OMPL together (``GoalStates``).

A plan that fails (start or goal in collision, unreachable pose, no collision-free IK
solution, timeout) is a :class:`PlanResult` with ``success=False`` and a ``reason``; the
planner never raises for a query it cannot solve and stops at ``timeout``.

Joint values: ``q`` (nq,) is the full configuration of the robot; the planned path holds
the planning joints only, (k, n); the other joints (the gripper) stay as in the start ``q``.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import coal
import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from toolcog.kinematics.collision import CollisionChecker, with_convex_hulls
from toolcog.kinematics.ik import IKSolver
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig
from toolcog.kinematics.robot_model import RobotModel
from toolcog.kinematics.tool_extension import attach_tool_pieces
from toolcog.motion.planning_scene import PlanningScene, pedestal, to_coal

ou.setLogLevel(ou.LOG_ERROR)

_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


@dataclass(frozen=True)
class ToolAttachment:
    """A grasped tool as the planner sees it.

    Fields:
        parent_frame: robot frame holding the tool (e.g. the TCP).
        T_parent_tool: pose of the tool frame in the parent frame [m].
        pieces: the tool's collision shapes, each with its pose in the tool frame (e.g.
            convex pieces of its perceived point cloud).
        name: name of the tool frame (and of its collision objects: name, name_1, ...).
    """

    parent_frame: str
    T_parent_tool: SE3
    pieces: tuple[tuple[coal.CollisionGeometry, SE3], ...]
    name: str = "tool"


@dataclass(frozen=True)
class PlannerOptions:
    """Settings of :class:`MotionPlanner`.

    Fields:
        world_margin: robot-world and tool pairs closer than this collide [m].
        self_margin: the robot's own pairs closer than this collide [m].
        resolution: largest joint-space step between two checked states of a motion
            (Euclidean over the planning joints) [rad]; None: the step at which the
            smaller margin provably covers the motion between checks
            (:func:`guaranteed_resolution`).
        timeout: wall time for the whole query: IK, search and simplification [s].
        simplify_time: at most this much of it for shortcutting the path [s].
        planner_range: RRTConnect's longest edge [rad]; 0 lets OMPL choose.
        goal_solutions: IK solutions to collect as goals for a pose.
        ik_time: at most this much time to collect them [s].
        seed: seed of the IK restarts' generator.
    """

    world_margin: float = 0.01
    self_margin: float = 0.01
    resolution: float | None = None
    timeout: float = 5.0
    simplify_time: float = 0.5
    planner_range: float = 0.5
    goal_solutions: int = 4
    ik_time: float = 0.1
    seed: int = 0


@dataclass(frozen=True)
class PlanResult:
    """Outcome of a planning query.

    Fields:
        success: a collision-free path was found.
        reason: why not (empty on success).
        path: waypoints (k, n) of the planning joints, start first, goal last; (0, n) on
            failure. Straight segments in joint space between them.
        planning_time: wall time of the query [s].
        path_length: sum of the segments' Euclidean joint-space lengths [rad].
    """

    success: bool
    reason: str
    path: FloatArray
    planning_time: float
    path_length: float = 0.0
    goals: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))


def path_length(path: FloatArray) -> float:
    """Sum of the Euclidean lengths of a path's segments (k, n) [rad]."""
    p = np.asarray(path, dtype=float)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def densify(path: FloatArray, step: float) -> FloatArray:
    """States (m, n) along a path's straight segments, at most ``step`` apart [rad],
    waypoints included."""
    p = np.asarray(path, dtype=float)
    states = [p[:1]]
    for a, b in itertools.pairwise(p):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        t = np.arange(1, count + 1)[:, None] / count
        states.append(a + t * (b - a))
    return np.concatenate(states)


def first_collision(
    checker: CollisionChecker,
    config: RobotConfig,
    path: FloatArray,
    q_rest: FloatArray,
    step: float,
) -> FloatArray | None:
    """The first state (n,) along ``path`` (k, n) that collides when checked every ``step``
    [rad], or None; the other joints are those of ``q_rest`` (nq,)."""
    q = np.array(q_rest, dtype=float)
    for state in densify(path, step):
        q[config.planning_q] = state
        if checker.in_collision_unchecked(q):
            return state
    return None


def sweep_radii(robot: RobotModel, joints: Sequence[str]) -> FloatArray:
    """Per joint (n,): a bound on how far [m] any collision-geometry point moves per unit of
    that joint's motion, in any configuration.

    Revolute: the largest distance of a point carried by the joint from the joint's origin
    (>= its distance from the axis), bounded along the chain by the joint offsets plus each
    body's geometry radius. Prismatic: 1. So a joint step dq moves no point farther than
    ``sum_i |dq_i| r_i <= |dq| |r|``.
    """
    model, geom = robot.model, robot.collision_model
    reach = np.zeros(model.njoints)  # per joint: radius of its own body's geometry
    for obj in geom.geometryObjects:
        shape = obj.geometry
        shape.computeLocalAABB()
        centre = obj.placement.act(np.asarray(shape.aabb_center, dtype=float))
        radius = float(np.linalg.norm(centre)) + float(shape.aabb_radius)
        reach[obj.parentJoint] = max(reach[obj.parentJoint], radius)
    # Leaves first: Pinocchio numbers every joint after its parent.
    below = reach.copy()
    for joint in range(model.njoints - 1, 0, -1):
        parent = model.parents[joint]
        offset = float(np.linalg.norm(model.jointPlacements[joint].translation))
        below[parent] = max(below[parent], offset + below[joint])
    radii = []
    for name in joints:
        joint = model.getJointId(name)
        prismatic = model.joints[joint].shortname() in _PRISMATIC
        radii.append(1.0 if prismatic else below[joint])
    return np.array(radii)


def guaranteed_resolution(robot: RobotModel, joints: Sequence[str], margin: float) -> float:
    """The joint-space step [rad] between checked states at which a margin [m] covers the
    motion between them: any state of a segment is within step / 2 of a checked one, where
    no point has moved more than step / 2 |r| <= margin (see :func:`sweep_radii`)."""
    return 2.0 * margin / float(np.linalg.norm(sweep_radii(robot, joints)))


def planning_robot(
    config: RobotConfig, tool: ToolAttachment | None = None, *, convex: bool = True
) -> RobotModel:
    """The robot the planner checks: the convex hulls of the robot's meshes (the meshes
    themselves when ``convex`` is False), plus the tool's pieces."""
    robot = with_convex_hulls(config.robot) if convex else config.robot
    if tool is None:
        return robot
    return attach_tool_pieces(robot, tool.parent_frame, tool.T_parent_tool, tool.pieces, tool.name)


def scene_checker(
    robot: RobotModel, scene: PlanningScene, world_margin: float = 0.0, self_margin: float = 0.0
) -> CollisionChecker:
    """A :class:`CollisionChecker` of ``robot`` among the scene's primitives."""
    checker = CollisionChecker(robot, world_margin=world_margin, self_margin=self_margin)
    for primitive in scene.obstacles:
        checker.add_obstacle(primitive.name, to_coal(primitive), primitive.pose)
    return checker


class MotionPlanner:
    """Plans collision-free joint paths for one robot in one scene (see the module doc).

    Args:
        config: the robot.
        scene: the obstacles (world frame); the robot's pedestal is added if it has one.
        tool: the grasped tool, if any.
        options: resolution, margins, time limits.
    """

    def __init__(
        self,
        config: RobotConfig,
        scene: PlanningScene,
        *,
        tool: ToolAttachment | None = None,
        options: PlannerOptions | None = None,
    ) -> None:
        self.config = config
        self.options = options or PlannerOptions()
        if config.pedestal_size is not None and "pedestal" not in scene.names:
            scene = scene.with_obstacles(pedestal(config.T_world_base, config.pedestal_size))
        self.scene = scene
        self.robot = planning_robot(config, tool)
        opts = self.options
        self.checker = scene_checker(self.robot, scene, opts.world_margin, opts.self_margin)
        if opts.resolution is not None:
            self.resolution = opts.resolution
        else:
            margin = min(opts.world_margin, opts.self_margin)
            if margin <= 0:
                raise ValueError("PlannerOptions: give a resolution, or margins > 0 to derive it")
            self.resolution = guaranteed_resolution(self.robot, config.planning_joints, margin)
        self._rng = np.random.default_rng(opts.seed)
        self._ik: dict[str, IKSolver] = {}

    @property
    def n(self) -> int:
        """Number of planning joints."""
        return self.config.n_planning

    def full(self, q_planning: FloatArray, q_rest: FloatArray) -> FloatArray:
        """Full configuration (nq,) from the planning joints (n,) and the rest of q_rest."""
        return self.config.full_from_planning(q_planning, q_rest)

    def full_path(self, path: FloatArray, q_rest: FloatArray) -> FloatArray:
        """A path (k, n) of planning joints as full configurations (k, nq)."""
        out = np.tile(np.asarray(q_rest, dtype=float), (len(path), 1))
        out[:, self.config.planning_q] = path
        return out

    def is_valid(self, q: FloatArray) -> bool:
        """Whether the full configuration ``q`` (nq,) is collision-free and within limits."""
        qa = np.asarray(q, dtype=float)
        qp = qa[self.config.planning_q]
        inside = bool(np.all(qp >= self.config.lower) and np.all(qp <= self.config.upper))
        return inside and not self.checker.in_collision(qa)

    def plan(self, q_start: FloatArray, q_goal: FloatArray) -> PlanResult:
        """A path from the full configuration ``q_start`` (nq,) to the planning joints'
        values ``q_goal`` (n,)."""
        t0 = time.perf_counter()
        q_start = np.asarray(q_start, dtype=float)
        goal = np.asarray(q_goal, dtype=float).reshape(-1)
        if goal.shape != (self.n,):
            return self._fail(f"goal must have the {self.n} planning joints, got {goal.shape}", t0)
        problem = self._check_start(q_start)
        if problem:
            return self._fail(problem, t0)
        if not self._within_limits(goal):
            return self._fail("goal outside the joint limits", t0)
        q_goal_full = self.full(goal, q_start)
        if self.checker.in_collision(q_goal_full):
            return self._fail(f"goal in collision: {self._pairs(q_goal_full)}", t0)
        return self._search(q_start, goal[None, :], t0)

    def plan_to_pose(
        self, q_start: FloatArray, T_world_target: SE3, frame: str | None = None
    ) -> PlanResult:
        """A path from ``q_start`` (nq,) to a configuration putting ``frame`` (default: the
        TCP; with a tool, e.g. the tool's frame) at ``T_world_target``."""
        t0 = time.perf_counter()
        q_start = np.asarray(q_start, dtype=float)
        problem = self._check_start(q_start)
        if problem:
            return self._fail(problem, t0)
        goals, problem = self.goal_configurations(q_start, T_world_target, frame)
        if not len(goals):
            return self._fail(problem, t0)
        return self._search(q_start, goals, t0)

    def goal_configurations(
        self, q_start: FloatArray, T_world_target: SE3, frame: str | None = None
    ) -> tuple[FloatArray, str]:
        """Up to ``goal_solutions`` distinct collision-free IK solutions (m, n) of the
        planning joints for a pose, and a reason when there is none."""
        name = frame or self.config.tcp
        if name not in self._ik:
            self._ik[name] = IKSolver(self.robot, name, self.config.planning_joints)
        solver = self._ik[name]
        opts = self.options
        deadline = time.perf_counter() + opts.ik_time
        found: list[FloatArray] = []
        colliding: list[str] = []
        closest = np.inf
        seed = np.asarray(q_start, dtype=float)
        while len(found) < opts.goal_solutions and time.perf_counter() < deadline:
            left = deadline - time.perf_counter()
            result = solver.solve(
                T_world_target,
                seed,
                rng=self._rng,
                restarts=1000,
                max_iters=100,
                time_limit=max(left, 0.0),
            )
            seed = solver.random_configuration(q_start, self._rng)
            if not result.success:
                closest = min(closest, result.position_error + result.rotation_error)
                continue
            qp = result.q[self.config.planning_q]
            if any(np.linalg.norm(qp - other) < 0.1 for other in found):
                continue
            if self.checker.in_collision(result.q):
                colliding.append(self._pairs(result.q))
                if len(colliding) >= 4 * opts.goal_solutions:
                    break
                continue
            found.append(qp)
        if found:
            return np.array(found), ""
        if colliding:
            return np.zeros((0, self.n)), (
                f"pose reachable but every IK solution found ({len(colliding)}) is in "
                f"collision, e.g. {colliding[0]}"
            )
        return np.zeros((0, self.n)), (
            f"pose unreachable: no IK solution for frame {name!r} within {opts.ik_time} s "
            f"(closest: {closest:.3g} m + rad away)"
        )

    # -- internals --------------------------------------------------------------------
    def _within_limits(self, qp: FloatArray) -> bool:
        c = self.config
        return bool(np.all(qp >= c.lower - 1e-9) and np.all(qp <= c.upper + 1e-9))

    def _check_start(self, q_start: FloatArray) -> str:
        if q_start.shape != (self.config.robot.nq,) or not np.all(np.isfinite(q_start)):
            return f"start must be a finite configuration ({self.config.robot.nq},)"
        if not self._within_limits(q_start[self.config.planning_q]):
            return "start outside the joint limits"
        if self.checker.in_collision(q_start):
            return f"start in collision: {self._pairs(q_start)}"
        return ""

    def _pairs(self, q: FloatArray) -> str:
        pairs = self.checker.colliding_pairs(q)
        return ", ".join(f"{a} vs {b}" for a, b in pairs[:3]) or "(none)"

    def _fail(self, reason: str, t0: float) -> PlanResult:
        return PlanResult(False, reason, np.zeros((0, self.n)), time.perf_counter() - t0)

    def _search(self, q_start: FloatArray, goals: FloatArray, t0: float) -> PlanResult:
        opts, c, n = self.options, self.config, self.n
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(c.lower[i]))
            bounds.setHigh(i, float(c.upper[i]))
        space.setBounds(bounds)
        space.setLongestValidSegmentFraction(self.resolution / space.getMaximumExtent())
        setup = og.SimpleSetup(space)
        setup.setStateValidityChecker(self._validity_fn(q_start))
        si = setup.getSpaceInformation()
        start = space.allocState()
        for i, v in enumerate(q_start[c.planning_q]):
            start[i] = float(v)
        setup.setStartState(start)
        goal = ob.GoalStates(si)
        for qg in goals:
            state = space.allocState()
            for i, v in enumerate(qg):
                state[i] = float(v)
            goal.addState(state)
        setup.setGoal(goal)
        planner = og.RRTConnect(si)
        if opts.planner_range > 0:
            planner.setRange(opts.planner_range)
        setup.setPlanner(planner)

        left = max(opts.timeout - (time.perf_counter() - t0), 0.0)
        status = setup.solve(left)
        if not setup.haveExactSolutionPath():
            return self._fail(
                f"no path found within the timeout of {opts.timeout} s (OMPL: {status.asString()})",
                t0,
            )
        path = setup.getSolutionPath()
        left = opts.timeout - (time.perf_counter() - t0)
        if left > 0:
            og.PathSimplifier(si).simplify(path, min(opts.simplify_time, left))
        waypoints = np.array(
            [[path.getState(k)[i] for i in range(n)] for k in range(path.getStateCount())]
        )
        return PlanResult(
            success=True,
            reason="",
            path=waypoints,
            planning_time=time.perf_counter() - t0,
            path_length=path_length(waypoints),
            goals=goals,
        )

    def _validity_fn(self, q_rest: FloatArray) -> Callable[[ob.State], bool]:
        q = np.array(q_rest, dtype=float)
        index = [int(i) for i in self.config.planning_q]
        collides = self.checker.in_collision_unchecked

        def valid(state: ob.State) -> bool:
            for i, k in enumerate(index):
                q[k] = state[i]
            return not collides(q)

        return valid
