"""OMPL planning among Coal primitives: planned paths survive a dense re-check with the
exact meshes, alone and holding a tool, and every impossible query gives a reason."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.kinematics.robot_model import RobotModel
from toolcog.motion.planning import (
    MotionPlanner,
    PlannerOptions,
    ToolAttachment,
    densify,
    first_collision,
    guaranteed_resolution,
    path_length,
    planning_robot,
    scene_checker,
    sweep_radii,
)
from toolcog.motion.planning_scene import Box, Cylinder, PlanningScene, tabletop_obstacles
from toolcog.sim.world import WorldLayout

DOWN = np.diag([1.0, -1.0, -1.0])  # TCP z pointing down, x along the world x


@pytest.fixture(scope="module")
def panda() -> RobotConfig:
    return load_robot_config("panda")


def obstacle_scene() -> PlanningScene:
    return tabletop_obstacles(WorldLayout()).with_obstacles(
        Box("block", (0.08, 0.3, 0.35), SE3.from_translation([0.65, 0.0, 0.895])),
        Cylinder("post", 0.04, 0.3, SE3.from_translation([0.45, -0.3, 0.87])),
    )


def stick_tool() -> ToolAttachment:
    # A 30 cm stick held at its end, sticking out of the fingers along the TCP's z.
    piece = (coal.Box(0.03, 0.03, 0.3), SE3.from_translation([0.0, 0.0, 0.12]))
    return ToolAttachment("tcp", SE3.identity(), (piece,))


@pytest.mark.parametrize(
    ("name", "with_tool"),
    [("panda", False), ("panda", True), ("olivia", False), ("olivia", True)],
    ids=["panda-alone", "panda-with_tool", "olivia-alone", "olivia-with_tool"],
)
def test_paths_survive_a_dense_exact_recheck(name: str, with_tool: bool) -> None:
    config = load_robot_config(name)
    tool = stick_tool() if with_tool else None
    planner = MotionPlanner(config, obstacle_scene(), tool=tool, options=PlannerOptions(seed=3))
    # The exact meshes, no margin, every resolution / 4 along the path.
    exact = scene_checker(planning_robot(config, tool, convex=False), planner.scene)
    q = config.home.copy()
    # Across the block and the post, and back: each goal is on the other side.
    goals = [(0.8, 0.1, 0.95), (0.45, 0.3, 0.85), (0.75, -0.3, 0.9)]
    frame = tool.name if tool else config.tcp
    lift = 0.3 if with_tool else 0.0  # the stick hangs 0.27 m below the TCP
    for x, y, z0 in goals:
        z = z0 + lift
        result = planner.plan_to_pose(q, SE3(DOWN, np.array([x, y, z])), frame=frame)
        assert result.success, result.reason
        assert result.reason == ""
        np.testing.assert_allclose(result.path[0], q[config.planning_q])
        assert any(np.allclose(result.path[-1], g) for g in result.goals)
        assert result.path_length == pytest.approx(path_length(result.path))
        assert first_collision(exact, config, result.path, q, planner.resolution / 4) is None
        q = planner.full(result.path[-1], q)
        reached = forward_kinematics(planner.robot, q, frame).translation
        np.testing.assert_allclose(reached, [x, y, z], atol=1e-3)


def test_recheck_finds_a_collision_on_a_straight_line(panda: RobotConfig) -> None:
    """The re-check is not vacuous: the straight joint line through the block collides."""
    planner = MotionPlanner(panda, obstacle_scene())
    exact = scene_checker(planning_robot(panda, convex=False), planner.scene)
    near, reason = planner.goal_configurations(panda.home, SE3(DOWN, np.array([0.5, 0.0, 0.95])))
    far, reason = planner.goal_configurations(panda.home, SE3(DOWN, np.array([0.8, 0.0, 0.95])))
    assert len(near) and len(far), reason
    through = np.array([near[0], far[0]])
    assert len(densify(through, 0.005)) > 10
    assert first_collision(exact, panda, through, panda.home, 0.005) is not None


def test_start_in_collision(panda: RobotConfig) -> None:
    scene = obstacle_scene().with_obstacles(
        Box("on_hand", (0.2, 0.2, 0.2), forward_kinematics(panda.robot, panda.home, panda.tcp))
    )
    result = MotionPlanner(panda, scene).plan(panda.home, panda.home[panda.planning_q])
    assert not result.success and result.path.shape == (0, 7)
    assert result.reason.startswith("start in collision") and "on_hand" in result.reason


def test_goal_in_collision(panda: RobotConfig) -> None:
    planner = MotionPlanner(panda, obstacle_scene())
    goal = panda.home[panda.planning_q].copy()
    goal[1] = 1.7  # shoulder forward and down: the hand hits the arm's base
    result = planner.plan(panda.home, goal)
    assert not result.success
    assert (
        result.reason.startswith("goal in collision: ")
        and "panda_link0 vs panda_hand" in result.reason
    )


def test_unreachable_pose(panda: RobotConfig) -> None:
    planner = MotionPlanner(panda, obstacle_scene(), options=PlannerOptions(ik_time=0.05))
    result = planner.plan_to_pose(panda.home, SE3(DOWN, np.array([0.5, 0.0, 3.0])))
    assert not result.success and result.reason.startswith("pose unreachable")


def test_pose_behind_the_robot(panda: RobotConfig) -> None:
    """Behind the pedestal, 10 cm above the floor: out of the arm's reach."""
    planner = MotionPlanner(panda, obstacle_scene(), options=PlannerOptions(ik_time=0.05))
    base = panda.T_world_base.translation
    result = planner.plan_to_pose(panda.home, SE3(DOWN, np.array([base[0] - 0.3, 0.0, 0.1])))
    assert not result.success and result.reason.startswith("pose unreachable")


def test_pose_inside_an_obstacle(panda: RobotConfig) -> None:
    planner = MotionPlanner(panda, obstacle_scene(), options=PlannerOptions(ik_time=0.1))
    result = planner.plan_to_pose(panda.home, SE3(DOWN, np.array([0.65, 0.0, 0.9])))
    assert not result.success
    assert "every IK solution" in result.reason and "block" in result.reason


def test_timeout_is_a_result(panda: RobotConfig) -> None:
    """Around the block between two configurations in 0.1 ms: OMPL stops, a timeout."""
    solver = MotionPlanner(panda, obstacle_scene())
    near, _ = solver.goal_configurations(panda.home, SE3(DOWN, np.array([0.5, 0.0, 0.95])))
    far, _ = solver.goal_configurations(panda.home, SE3(DOWN, np.array([0.8, 0.0, 0.95])))
    planner = MotionPlanner(panda, obstacle_scene(), options=PlannerOptions(timeout=1e-4))
    result = planner.plan(planner.full(near[0], panda.home), far[0])
    assert not result.success and "timeout" in result.reason and "OMPL" in result.reason


def _hull_points_world(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    data, geom_data = robot.model.createData(), robot.collision_model.createData()
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, geom_data, q)
    points = []
    for obj, placement in zip(robot.collision_model.geometryObjects, geom_data.oMg, strict=True):
        if hasattr(obj.geometry, "points"):
            local = np.asarray(obj.geometry.points())
        else:  # a primitive: the corners of its bounding box
            obj.geometry.computeLocalAABB()
            box = obj.geometry.aabb_local
            lo, hi = np.asarray(box.min_), np.asarray(box.max_)
            local = np.array(
                [[a[0], b[1], c[2]] for a in (lo, hi) for b in (lo, hi) for c in (lo, hi)]
            )
        points.append(local @ placement.rotation.T + placement.translation)
    return np.concatenate(points)


@pytest.mark.parametrize("name", ["panda", "olivia"])
def test_sweep_radii_bound_every_point_motion(name: str) -> None:
    """No collision-geometry point moves farther than sum |dq_i| r_i for a joint step."""
    rng = np.random.default_rng(11)
    config = load_robot_config(name)
    robot = planning_robot(config, stick_tool())
    radii = sweep_radii(robot, config.planning_joints)
    assert np.all(radii > 0)
    worst = 0.0
    for _ in range(30):
        q = config.full_from_planning(rng.uniform(config.lower, config.upper))
        dq = rng.normal(size=config.n_planning) * 0.05
        moved = q.copy()
        moved[config.planning_q] += dq
        shift = np.linalg.norm(
            _hull_points_world(robot, moved) - _hull_points_world(robot, q), axis=1
        )
        bound = float(np.abs(dq) @ radii)
        assert shift.max() <= bound + 1e-9
        worst = max(worst, shift.max() / bound)
    assert worst > 0.3  # the bound is not vacuous
    step = guaranteed_resolution(robot, config.planning_joints, 0.01)
    assert step == pytest.approx(0.02 / np.linalg.norm(radii))
