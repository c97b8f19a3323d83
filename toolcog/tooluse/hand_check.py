"""The bare-hand check of Sec. 4.6: can the hand alone do the task with its learnt functionality?

The task is planned as the tool problem is (:func:`~toolcog.planar.routes.plan_routes`:
the direct leg, or two legs through a via point round an obstacle), but each leg is pushed
by one of the hand's own touching surfaces, the ones functionality acquisition learnt with
(``config/acquisition.yaml``): the palm pushes forward, the side of the palm pushes
sideways and pulls back. A push is :func:`~toolcog.motion.task_controllers.plan_push` of
the touching frame; its joint path follows it by IK of the planning joints warm-started
along the sweep (:func:`~toolcog.motion.cartesian_tracking.track_motion`), from the end of
the previous push (or home), with random restarts of the first pose. Every sample of the
path is checked with Coal: the robot against itself, the floor, the table, the rack and the
obstacles, and the arm and torso against the object where it is at that instant (the hand
is meant to touch the object, so the object is checked against what lies beyond that
contact). The hand can do the task only if a whole route works.

Not checked here: the transit moves between pushes (the hand lifts off and goes round to
the next push's start), which the motion planner finds when the plan is executed.

World frame: origin on the floor under the robot, x towards the table, y left, z up; metres,
seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin

from toolcog.errors import ToolcogError
from toolcog.functionality.config import AcquisitionConfig, load_acquisition_config
from toolcog.functionality.limb import HAND_LINKS, frame_in_limb, limb_geometry, surface_samples
from toolcog.kinematics.collision import CollisionChecker, with_convex_hulls
from toolcog.kinematics.ik import IKSolver
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig
from toolcog.kinematics.robot_model import RobotModel
from toolcog.motion.cartesian_tracking import track_motion
from toolcog.motion.planning_scene import (
    Cylinder,
    PlanningScene,
    TabletopLayout,
    tabletop_obstacles,
    to_coal,
)
from toolcog.motion.task_controllers import MotionParams, TaskMotion, plan_push
from toolcog.planar.routes import Leg, plan_routes
from toolcog.planar.task import PlanarTask
from toolcog.tooluse.scene import OBJECT_HEIGHT, OBSTACLE_HEIGHT, Motion

#: The hand's learnt functionalities (acquisition task names) that do each motion.
HAND_TASKS: dict[str, tuple[str, ...]] = {
    "push": ("push-forward", "push-sideways"),
    # the learnt hook (palm_hook) first; the side of the palm drags an object back too,
    # and reaches where the hook posture (the hand turned back towards the robot) cannot
    "pull": ("pull-back", "push-sideways"),
}


@dataclass(frozen=True)
class HandParams:
    """Parameters of the bare-hand check.

    Fields:
        motion: speed and clearances of each push (the acquisition's by default).
        via_distance: d_1 of eq. 22, via points at d_1 (r_obj + r_obs) from an obstacle.
        rate: joint-path samples per second of a push [Hz].
        tol: accepted IK error of each sample [m and rad].
        attempts: first-pose IK attempts per push (the first warm-started, then random).
        seed: seed of the random restarts.
        world_margin: collision margin of the robot against the world [m].
    """

    motion: MotionParams = field(default_factory=MotionParams)
    via_distance: float = 1.3
    rate: float = 25.0
    tol: float = 1e-3
    attempts: int = 6
    seed: int = 0
    world_margin: float = 0.0

    def __post_init__(self) -> None:
        if not (self.rate > 0 and self.tol > 0 and self.attempts >= 1 and self.via_distance > 0):
            raise ToolcogError(
                "hand check needs rate > 0, tol > 0, attempts >= 1 and via_distance > 0; got "
                f"{self.rate}, {self.tol}, {self.attempts}, {self.via_distance}"
            )


@dataclass(frozen=True)
class HandPush:
    """One push of the hand.

    Fields:
        object_from, object_to: (2,) the object's centre before and after it [m].
        motion: the touching frame's Cartesian motion (world).
        times: (T,) sample times of the joint path [s].
        q: (T, nq) full robot configurations (planning joints and the fingers' opening).
    """

    object_from: FloatArray
    object_to: FloatArray
    motion: TaskMotion
    times: FloatArray
    q: FloatArray


@dataclass(frozen=True)
class HandPlan:
    """The outcome of :func:`plan_by_hand`.

    Fields:
        feasible: a whole route works by hand.
        reason: the functionality and route used, or why each one tried fails (which leg,
            what failed there).
        frame: the touching frame of the pushes (of the first functionality tried when
            infeasible).
        functionality: the hand's learnt functionality used (an acquisition task name).
        pushes: the pushes of the route, in order (empty when infeasible).
    """

    feasible: bool
    reason: str
    frame: str
    functionality: str
    pushes: tuple[HandPush, ...] = ()


@dataclass(frozen=True)
class HandSurface:
    """A touching surface of the hand: its frame, the fingers' opening [m] (each finger) and
    points on the hand's surface in the touching frame (k, 3) [m]."""

    functionality: str
    frame: str
    finger_opening: float
    body_points_touch: FloatArray


def hand_surfaces(
    robot_config: RobotConfig, motion: Motion, acquisition: AcquisitionConfig | None = None
) -> list[HandSurface]:
    """The hand's touching surfaces that do ``motion``, as the acquisition learnt them."""
    if motion not in HAND_TASKS:
        raise ToolcogError(f"unknown motion {motion!r}; motions: {', '.join(HAND_TASKS)}")
    config = acquisition or load_acquisition_config()
    surfaces = []
    for name in HAND_TASKS[motion]:
        task = config.tasks[name]
        limb = limb_geometry(robot_config.robot, task.finger_opening, config.limb_frame)
        T_touch_limb = frame_in_limb(robot_config.robot, task.touch_frame, config.limb_frame)
        points = T_touch_limb.inverse().apply(surface_samples(limb, 0.004)[0])
        surfaces.append(HandSurface(name, task.touch_frame, task.finger_opening, points))
    return surfaces


def task_obstacles(task: PlanarTask, layout: TabletopLayout) -> PlanningScene:
    """The floor, table and rack of ``layout`` and the task's obstacles (cylinders
    standing on the table, :data:`~toolcog.tooluse.scene.OBSTACLE_HEIGHT` high)."""
    z = layout.table_z + OBSTACLE_HEIGHT / 2
    posts = tuple(
        Cylinder(f"obstacle_{i}", o.radius, OBSTACLE_HEIGHT, SE3.from_translation([*o.centre, z]))
        for i, o in enumerate(task.obstacles)
    )
    return tabletop_obstacles(layout).with_obstacles(*posts)


class _HandWorld:
    """Collision queries of one check: the robot (convex hulls) against the static world,
    and its arm and torso (everything but the hand) against the object."""

    def __init__(
        self, robot_config: RobotConfig, task: PlanarTask, layout: TabletopLayout, margin: float
    ) -> None:
        self.robot: RobotModel = with_convex_hulls(robot_config.robot)
        self.checker = CollisionChecker(self.robot, world_margin=margin)
        for obstacle in task_obstacles(task, layout).obstacles:
            self.checker.add_obstacle(obstacle.name, to_coal(obstacle), obstacle.pose)
        self._geom_model = self.robot.collision_model
        self._geom_data = self._geom_model.createData()
        self._data = self.robot.model.createData()
        self._arm = [
            k
            for k in range(self._geom_model.ngeoms)
            if self.robot.link_of_geometry(k) not in HAND_LINKS
            and self._geom_model.geometryObjects[k].parentJoint != 0
        ]
        self._object = coal.Cylinder(task.object.radius, OBJECT_HEIGHT)
        self._object_z = layout.table_z + OBJECT_HEIGHT / 2

    def collision(self, q: FloatArray, object_xy: FloatArray) -> str | None:
        """What collides at ``q`` with the object at ``object_xy``, or None."""
        if self.checker.in_collision(q):
            a, b = self.checker.colliding_pairs(q)[0]
            return f"{a} hits {b}"
        pin.updateGeometryPlacements(
            self.robot.model, self._data, self._geom_model, self._geom_data, q
        )
        T_object = coal.Transform3s(np.eye(3), np.array([*object_xy, self._object_z]))
        request = coal.CollisionRequest()
        for k in self._arm:
            placement = self._geom_data.oMg[k]
            result = coal.CollisionResult()
            transform = coal.Transform3s(placement.rotation, placement.translation)
            geometry = self._geom_model.geometryObjects[k].geometry
            if coal.collide(geometry, transform, self._object, T_object, request, result):
                return f"{self.robot.link_of_geometry(k)} hits the object"
        return None


def plan_by_hand(
    task: PlanarTask,
    robot_config: RobotConfig,
    motion: Motion,
    layout: TabletopLayout,
    params: HandParams | None = None,
    acquisition: AcquisitionConfig | None = None,
) -> HandPlan:
    """Plan ``task`` with the bare hand (module docstring); an impossible task is a plan
    with ``feasible=False`` and the reason, not an exception.

    Args:
        task: the planar task (world frame, the object's radius in ``task.object``).
        robot_config: the robot (its planning joints move; home is the start).
        motion: "push" or "pull" (:func:`~toolcog.tooluse.scene.default_motion`).
        layout: the table and rack (``toolcog.layout.WorldLayout`` in the simulated
            world).
        params: parameters of the check.
        acquisition: the acquisition config naming the touching frames (default: its file).
    """
    params = params or HandParams()
    surfaces = hand_surfaces(robot_config, motion, acquisition)
    legs, routes = plan_routes(task, params.via_distance)
    first = surfaces[0]
    if not routes:
        return HandPlan(
            False, "no route: the via points are blocked", first.frame, first.functionality
        )
    world = _HandWorld(robot_config, task, layout, params.world_margin)
    failures = []
    for surface in surfaces:
        for r, route in enumerate(routes):
            rng = np.random.default_rng(params.seed)
            pushes, why = _plan_route(
                [legs[i] for i in route.legs],
                task,
                surface,
                robot_config,
                world,
                layout,
                params,
                rng,
            )
            if pushes is not None:
                how = "direct" if route.via is None else f"via {np.round(route.via, 3).tolist()}"
                return HandPlan(
                    True,
                    f"{surface.functionality}, route {r} ({how})",
                    surface.frame,
                    surface.functionality,
                    pushes,
                )
            failures.append(f"{surface.functionality}, route {r}: {why}")
    return HandPlan(False, "; ".join(failures), first.frame, first.functionality)


def _plan_route(
    legs: list[Leg],
    task: PlanarTask,
    surface: HandSurface,
    robot_config: RobotConfig,
    world: _HandWorld,
    layout: TabletopLayout,
    params: HandParams,
    rng: np.random.Generator,
) -> tuple[tuple[HandPush, ...] | None, str]:
    """The pushes of one route, or None and why its first failing leg fails."""
    q = robot_config.home.copy()
    fingers = {name: surface.finger_opening for name in robot_config.gripper.joints}
    q[robot_config.gripper.q_indices] = surface.finger_opening
    pushes = []
    for k, leg in enumerate(legs):
        motion = plan_push(
            np.array([*leg.direction, 0.0]),
            np.array([*leg.start, layout.table_z + OBJECT_HEIGHT / 2]),
            task.object.radius,
            OBJECT_HEIGHT,
            layout.table_z,
            surface.body_points_touch,
            float(np.linalg.norm(leg.end - leg.start)),
            params.motion,
        )
        push, why = _track_push(motion, leg, surface, robot_config, world, params, q, fingers, rng)
        if push is None:
            where = f"leg {k} {np.round(leg.start, 3).tolist()} -> {np.round(leg.end, 3).tolist()}"
            return None, f"{where}: {why}"
        pushes.append(push)
        q = push.q[-1]
    return tuple(pushes), ""


def _track_push(
    motion: TaskMotion,
    leg: Leg,
    surface: HandSurface,
    robot_config: RobotConfig,
    world: _HandWorld,
    params: HandParams,
    q_start: FloatArray,
    fingers: dict[str, float],
    rng: np.random.Generator,
) -> tuple[HandPush | None, str]:
    """A collision-free joint path of one push, or None and the last attempt's failure."""
    robot = world.robot
    solver = IKSolver(robot, surface.frame, robot_config.planning_joints, tol=params.tol)
    why = "no attempt"
    for attempt in range(params.attempts):
        q0 = q_start if attempt == 0 else solver.random_configuration(q_start, rng)
        first = solver.solve(motion.pose_at(0.0), q0, max_iters=300)
        if not first.success:
            why = f"the start pose is out of reach ({first.position_error * 100:.1f} cm off)"
            continue
        path = track_motion(
            robot,
            surface.frame,
            motion,
            first.q,
            rate=params.rate,
            tol=params.tol,
            fixed_joints=fingers,
        )
        if not path.success:
            bad = int(
                np.argmax((path.position_error >= params.tol) | (path.rotation_error >= params.tol))
            )
            why = f"IK fails {path.times[bad]:.2f} s into the sweep ({path.position_error[bad] * 100:.1f} cm off)"
            continue
        hit = _first_collision(world, motion, leg, path.times, path.q, params)
        if hit is not None:
            why = hit
            continue
        return HandPush(leg.start.copy(), leg.end.copy(), motion, path.times, path.q), ""
    return None, why


def _first_collision(
    world: _HandWorld,
    motion: TaskMotion,
    leg: Leg,
    times: FloatArray,
    qs: FloatArray,
    params: HandParams,
) -> str | None:
    """The first collision along the path, the object moving once the hand meets it."""
    length = float(np.linalg.norm(motion.end - motion.start))
    clearance = params.motion.approach_clearance
    for t, q in zip(times, qs, strict=True):
        travelled = motion.progress(float(t)) * length
        object_xy = leg.start + max(0.0, travelled - clearance) * leg.direction
        hit = world.collision(q, object_xy)
        if hit is not None:
            return f"{hit} {t:.2f} s into the sweep"
    return None
