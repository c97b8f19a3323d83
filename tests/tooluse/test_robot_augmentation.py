"""Augmentation on the full robot (olivia): an L tool hung on the rack, as perception would
hand it over (a cloud of its seen face, its plane frame, its 2D tool), no SAPIEN."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.kinematics.poses import SE3
from toolcog.layout import WorldLayout
from toolcog.motion.task_controllers import touch_rotation
from toolcog.planar.geometry2d import points_in_polygons
from toolcog.planar.task import Circle, PlanarTask
from toolcog.planar.tool2d import Tool2D
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.rack_bodies import RackBody, neighbour_shapes
from toolcog.tooluse.robot_problem import FAIL_NEIGHBOUR, RobotToolProblem
from toolcog.tooluse.robot_solve import NO_TOOL, choose_tool, solve_tool
from toolcog.tooluse.robot_space import RobotToolSpace
from toolcog.tooluse.tooluse_robot import ToolUseRobot

#: The L: a 40 cm handle and a 12 cm blade, 3 cm wide (config/objects/l_tool.yaml).
L_OUTLINE = np.array(
    [[0.0, 0.0], [0.40, 0.0], [0.40, 0.12], [0.37, 0.12], [0.37, 0.03], [0.0, 0.03]]
) - np.array([0.2, 0.0])

#: Table S2's first placement: object to target, world frame [m].
S2_OBJECT, S2_TARGET = (0.89, 0.16), (0.94, -0.09)


def rack_tool(label: str = "rack0", functional: np.ndarray | None = None) -> PerceivedTool:
    """The L on the rack: its plane parallel to the board, z towards the robot (+y), the
    seen face a 4 mm grid of points."""
    tool2d = Tool2D.from_outline(L_OUTLINE, label)
    R = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    T_world_plane = SE3(R, np.array([0.15, -1.0, 1.2]))
    xs, ys = np.meshgrid(np.arange(-0.2, 0.2, 0.004), np.arange(0.0, 0.12, 0.004))
    grid = np.stack([xs.ravel(), ys.ravel()], axis=1)
    grid = grid[points_in_polygons(grid, L_OUTLINE)]
    points = T_world_plane.apply(np.column_stack([grid, np.zeros(len(grid))]))
    mask = np.ones(tool2d.n_push, dtype=bool) if functional is None else functional
    return PerceivedTool(label, points, T_world_plane, tool2d, {"push": mask}, thickness=0.025)


def task(obj: tuple[float, float], target: tuple[float, float]) -> PlanarTask:
    return PlanarTask("t", Circle(np.array(obj), 0.04), np.array(target))


@pytest.fixture(scope="module")
def robot() -> ToolUseRobot:
    return ToolUseRobot.load("olivia", WorldLayout())


@pytest.fixture(scope="module")
def s2_result(robot: ToolUseRobot):
    return solve_tool(task(S2_OBJECT, S2_TARGET), rack_tool(), robot, "push", nsim=60, seed=0)


def test_l_tool_solves_a_table_s2_placement(robot: ToolUseRobot, s2_result) -> None:
    assert s2_result.feasible and s2_result.reason == ""
    plan = s2_result.plan
    assert plan.utility > 0.0 and len(plan.pushes) == 1
    # the grasp on the rack: FK of q_grasp puts the TCP there
    T = robot.tcp_pose(robot.full(plan.q_grasp))
    assert np.allclose(T.translation, plan.T_world_tcp_grasp.translation, atol=2e-3)
    assert np.allclose(T.rotation, plan.T_world_tcp_grasp.rotation, atol=2e-3)
    push = plan.pushes[0]
    direction = np.array([*(push.object_to - push.object_from), 0.0])
    for T_plane, q in (
        (push.T_world_plane_start, push.q_start),
        (push.T_world_plane_end, push.q_end),
    ):
        T_tcp = robot.tcp_pose(robot.full(q))
        expected = T_plane @ plan.T_tcp_plane.inverse()
        assert np.allclose(T_tcp.translation, expected.translation, atol=2e-3)
        assert np.allclose(T_tcp.rotation, expected.rotation, atol=2e-3)
        # the hand points down; the touching frame's rotation is the push controller's
        assert T_tcp.rotation[2, 2] < -0.99
        touch = (T_plane @ push.T_plane_touch).rotation
        assert np.allclose(touch, touch_rotation(direction), atol=1e-6)
    # the tool's underside clears the table (z = 0.72) by the clearance
    assert push.T_world_plane_start.translation[2] - 0.025 >= 0.72 + 0.02
    assert np.allclose(push.object_from, S2_OBJECT) and np.allclose(push.object_to, S2_TARGET)
    assert plan.to_dict()["pushes"][0]["q_start"] == [float(v) for v in push.q_start]


def test_same_seed_same_plan(robot: ToolUseRobot, s2_result) -> None:
    again = solve_tool(task(S2_OBJECT, S2_TARGET), rack_tool(), robot, "push", nsim=60, seed=0)
    assert again.plan is not None and s2_result.plan is not None
    assert again.plan.to_dict() == s2_result.plan.to_dict()
    assert again.utilities == s2_result.utilities


def test_unreachable_target_is_infeasible_with_a_reason(robot: ToolUseRobot) -> None:
    far = task((1.9, 0.0), (2.2, 0.0))
    result = solve_tool(far, rack_tool(), robot, "push", nsim=50)
    assert not result.feasible and result.plan is None
    assert "reach" in result.reason
    choice = choose_tool(far, [rack_tool("rack0"), rack_tool("rack1")], robot, "push", nsim=50)
    assert choice.best is None
    assert (
        choice.reason.startswith(NO_TOOL) and "rack0" in choice.reason and "rack1" in choice.reason
    )


def test_tool_without_the_motion_is_infeasible(robot: ToolUseRobot) -> None:
    result = solve_tool(task(S2_OBJECT, S2_TARGET), rack_tool(), robot, "pull", nsim=20)
    assert not result.feasible and "pull" in result.reason


def test_mcts_equals_exhaustive_on_a_small_case(robot: ToolUseRobot) -> None:
    tool2d = Tool2D.from_outline(L_OUTLINE, "small")
    mask = np.isin(tool2d.push_segment, [0, 1]) & (np.arange(tool2d.n_push) % 4 == 0)
    tool = rack_tool("small", mask)
    t = task((0.85, 0.10), (1.05, 0.10))
    exhaustive = solve_tool(t, tool, robot, "push", "exhaustive")
    assert exhaustive.feasible
    problem = RobotToolProblem(t, tool, robot, "push")
    n_actions = len(problem.actions())
    assert exhaustive.evaluations == n_actions
    search = solve_tool(t, tool, robot, "push", "mcts", nsim=n_actions + 50, seed=3)
    assert search.plan is not None and exhaustive.plan is not None
    assert search.plan.utility == pytest.approx(exhaustive.plan.utility)
    for action, u in search.utilities.items():
        assert u == pytest.approx(exhaustive.utilities[action])


def test_bounds_are_exact_for_zero(robot: ToolUseRobot) -> None:
    """Every action a bound prunes scores 0."""
    t = task(S2_OBJECT, S2_TARGET)
    problem = RobotToolProblem(t, rack_tool(), robot, "push")
    space = RobotToolSpace(problem)
    pruned = 0
    for g in range(problem.tool.tool2d.n_grasp):
        for o in (0, 1):
            for s in space.children((g, o)) if g in space.children(()) else ():
                for p in space.children((g, o, s)):
                    if space.bound((g, o, s, p)) == 0.0:
                        pruned += 1
                        assert problem.utility((2 * g + o, p)) == 0.0
    assert pruned > 0


def test_heat_map_figure_is_written(s2_result, tmp_path) -> None:
    from toolcog.tooluse.robot_figures import tool_figure, utility_matrices

    tool = rack_tool()
    (matrix,) = utility_matrices(s2_result, tool.tool2d)
    assert matrix.shape == (tool.tool2d.n_grasp, tool.tool2d.n_push)
    plan = s2_result.plan
    assert matrix[plan.grasp, plan.points[0]] == pytest.approx(plan.utility)
    path = tmp_path / "rack0.png"
    tool_figure(path, tool, s2_result, "S2-1")
    assert path.stat().st_size > 10_000


def small_tool() -> PerceivedTool:
    """The L with every fourth push point of its handle's long edge and end functional."""
    tool2d = Tool2D.from_outline(L_OUTLINE, "small")
    mask = np.isin(tool2d.push_segment, [0, 1]) & (np.arange(tool2d.n_push) % 4 == 0)
    return rack_tool("small", mask)


def test_first_sample_bound_is_admissible(robot: ToolUseRobot) -> None:
    problem = RobotToolProblem(task((0.85, 0.10), (1.05, 0.10)), small_tool(), robot, "push")
    feasible = 0
    for go, p in problem.actions():
        u = problem.utility((go, p))
        assert problem.start_bound(go, p, 0) >= u
        feasible += u > 0
    assert feasible > 0


def test_mcts_equals_exhaustive_round_an_obstacle(robot: ToolUseRobot) -> None:
    t = PlanarTask(
        "via",
        Circle(np.array([0.80, -0.25]), 0.04),
        np.array([1.05, 0.0]),
        (Circle(np.array([0.93, -0.125]), 0.02),),
    )
    held = robot.with_obstacles(t.obstacles)
    exhaustive = solve_tool(t, small_tool(), held, "push", "exhaustive")
    assert exhaustive.feasible and exhaustive.plan is not None
    assert exhaustive.plan.via is not None and len(exhaustive.plan.pushes) == 2
    first, second = exhaustive.plan.pushes
    assert np.allclose(first.object_to, second.object_from)
    for seed in range(3):
        search = solve_tool(t, small_tool(), held, "push", "mcts", nsim=400, seed=seed)
        assert search.plan is not None
        assert search.plan.utility == pytest.approx(exhaustive.plan.utility)
        assert search.evaluations < exhaustive.evaluations


def test_a_fixture_in_front_of_the_rack_blocks_every_grasp(robot: ToolUseRobot) -> None:
    from toolcog.motion.planning_scene import Box

    wall = Box("wall", (0.8, 0.1, 0.5), SE3.from_translation([0.15, -0.9, 1.2]))
    blocked = ToolUseRobot(robot.config, robot.layout, (), robot.params, (wall,))
    result = solve_tool(task(S2_OBJECT, S2_TARGET), small_tool(), blocked, "push", nsim=50)
    assert not result.feasible and "rack grasp" in result.reason


def test_the_pick_lifts_with_the_fingers_closed_on_the_tool(robot: ToolUseRobot) -> None:
    from toolcog.motion.planning_scene import Box

    # A peg-like box behind the blade's grasp (orientation 0 of grasp 7, the fingers
    # closing along x), 6 cm to its left and above it: the open fingers rising by the lift
    # would meet it, the fingers closed on the 3 cm blade clear it. (A peg, not a rack
    # object: no lower lift is tried.)
    problem = RobotToolProblem(task(S2_OBJECT, S2_TARGET), rack_tool(), robot, "push")
    go = 14
    T = problem._world_tcp(go)
    assert abs(T.rotation[0, 1]) > 0.9  # the fingers close along world x
    assert problem._held_width(go // 2) == pytest.approx(0.04, abs=0.002)
    centre = T.translation + np.array([-0.06, -0.03, 0.035])
    peg = Box("peg", (0.02, 0.06, 0.02), SE3.from_translation(centre))
    beside = ToolUseRobot(robot.config, robot.layout, (), robot.params, (peg,))
    assert (
        RobotToolProblem(task(S2_OBJECT, S2_TARGET), rack_tool(), beside, "push").rack_grasp(go).q
        is not None
    )
    wide_open = RobotToolProblem(task(S2_OBJECT, S2_TARGET), rack_tool(), beside, "push")
    wide_open._held_width = lambda g: robot.config.gripper.open_width  # type: ignore[method-assign]
    assert wide_open.rack_grasp(go).q is None


def slab_above(gap: float, label: str = "above") -> RackBody:
    """Another rack object as a cloud: a 1 cm slab along the whole board, its underside
    ``gap`` [m] above the L's top edge (z = 1.2 m), as deep as the L's seen face."""
    xs, ys = np.meshgrid(np.arange(-0.1, 0.4, 0.005), np.arange(-1.03, -1.0, 0.005))
    underside = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 1.2 + gap)])
    return RackBody(label, np.vstack([underside, underside + np.array([0.0, 0.0, 0.01])]))


def test_a_tool_hung_under_another_is_lifted_less_or_not_taken(robot: ToolUseRobot) -> None:
    lift, low = robot.params.grasp.lift, robot.params.grasp.min_lift
    t = task(S2_OBJECT, S2_TARGET)

    def picks(neighbours: list[RackBody]) -> tuple[dict[int, float], RobotToolProblem]:
        shapes = neighbour_shapes(neighbours, "rack0")
        problem = RobotToolProblem(t, rack_tool(), robot, "push", neighbours=shapes)
        grasps = {go: problem.rack_grasp(go) for go in range(problem.n_go)}
        return {go: g.lift for go, g in grasps.items() if g.q is not None}, problem

    free, _ = picks([])
    assert free and set(free.values()) == {lift}
    # 6 cm of room above: the same grasps, lifted only min_lift.
    roomy, _ = picks([slab_above(0.06)])
    assert set(roomy) == set(free) and set(roomy.values()) == {low}
    # 3 cm: the tool rising even min_lift (or the hand round it) meets the slab.
    tight, problem = picks([slab_above(0.03)])
    assert not tight and problem.failures[FAIL_NEIGHBOUR] == len(free)
    # A tool is never its own neighbour.
    same, _ = picks([slab_above(0.03, label="rack0")])
    assert same == free


def test_the_plan_carries_the_pick_lift(robot: ToolUseRobot) -> None:
    t = task(S2_OBJECT, S2_TARGET)
    roomy = solve_tool(t, rack_tool(), robot, "push", nsim=60, rack=[slab_above(0.06)])
    assert roomy.plan is not None and roomy.plan.lift == robot.params.grasp.min_lift
    tight = solve_tool(t, rack_tool(), robot, "push", nsim=60, rack=[slab_above(0.03)])
    assert not tight.feasible and FAIL_NEIGHBOUR in tight.reason


def test_a_held_grasp_is_not_taken_from_the_rack_again(robot: ToolUseRobot) -> None:
    from toolcog.tooluse.replan import HeldGraspSpace, held_problem

    tool = rack_tool()
    grasp, orientation = 3, 1
    go = 2 * grasp + orientation
    T_tcp_plane = SE3(np.eye(3), np.array([0.0, 0.0, 0.1]))
    problem = held_problem(
        task(S2_OBJECT, S2_TARGET), tool, robot, "push", go, T_tcp_plane, robot.config.home[:10]
    )
    space = HeldGraspSpace(problem, grasp, orientation)
    space.bound((grasp,))
    assert set(problem._rack) == {go}  # the other orientation's pick was never checked
    assert not problem.failures


def test_a_plan_with_a_lift_beyond_reason_is_refused(s2_result) -> None:
    import dataclasses

    from toolcog.errors import ToolcogError

    plan = s2_result.plan
    for bad in (-0.01, float("nan"), float("inf"), 1.0):
        with pytest.raises(ToolcogError, match="plan lift"):
            dataclasses.replace(plan, lift=bad)
