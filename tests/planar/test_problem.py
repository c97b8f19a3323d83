"""The reward of planar actions (paper Alg. 4 and 6, eqs. 10, 12, 16, 23), checked from outside.

Utilities are recomputed with Pinocchio on the URDF from the joint angles the problem returns;
constraints are checked by changing the scene; the cached single-action path is compared
with the vectorised grid.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely

from toolcog.kinematics.kinematics import forward_kinematics, frame_jacobian
from toolcog.kinematics.robot_model import RobotModel, load_robot
from toolcog.planar.arm import PlanarArm
from toolcog.planar.params import PlanarParams
from toolcog.planar.problem import PlanarProblem
from toolcog.planar.solve import describe_action
from toolcog.planar.task import Circle, PlanarTask
from toolcog.planar.tool2d import Tool2D

PLANAR_ROWS = [0, 1, 5]  # x, y, yaw of the LOCAL_WORLD_ALIGNED frame Jacobian


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return load_robot("planar3")


def pin_manipulability(robot: RobotModel, q: list[float] | np.ndarray) -> float:
    """det(J J^T) of the planar (x, y, yaw) Jacobian of frame ee, with Pinocchio."""
    jac = frame_jacobian(robot, np.asarray(q, dtype=float), "ee")[PLANAR_ROWS]
    return float(np.linalg.det(jac @ jac.T))


def c1_from_pinocchio(robot: RobotModel, rng: np.random.Generator) -> float:
    """1 / max_q det(J J^T): the maximum is at q2 = pi/2; random configurations never beat it."""
    best = pin_manipulability(robot, [0.0, np.pi / 2, 0.0])
    samples = rng.uniform(robot.lower, robot.upper, (200, 3))
    assert max(pin_manipulability(robot, q) for q in samples) <= best * (1 + 1e-12)
    return 1.0 / best


def rotation(theta: float) -> np.ndarray:
    return np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])


def wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def feasible_actions(
    grid: np.ndarray, count: int, rng: np.random.Generator
) -> list[tuple[int, ...]]:
    found = np.argwhere(grid > 0)
    assert len(found) > 0
    pick = rng.choice(len(found), size=min(count, len(found)), replace=False)
    return [tuple(int(i) for i in found[k]) for k in pick]


@pytest.fixture(scope="module")
def problem_t1_tool2(
    tasks: dict[str, PlanarTask], tools: dict[str, Tool2D], arm: PlanarArm, params: PlanarParams
) -> PlanarProblem:
    return PlanarProblem(tasks["task1"], tools["tool2"], arm, params)


def test_arm_matches_the_urdf(arm: PlanarArm, robot: RobotModel) -> None:
    np.testing.assert_allclose(arm.lengths, [0.35, 0.35, 0.05])
    np.testing.assert_allclose(arm.lower, robot.lower)
    np.testing.assert_allclose(arm.upper, robot.upper)


def test_utility_of_feasible_pushes_is_c1_lmin_plus_c2_by_pinocchio(
    problem_t1_tool2: PlanarProblem, robot: RobotModel, rng: np.random.Generator
) -> None:
    problem = problem_t1_tool2
    tool, task = problem.tool, problem.task
    c1 = c1_from_pinocchio(robot, rng)
    grid = problem.utility_grid()
    e_hat = (task.target - task.object.centre) / np.linalg.norm(task.target - task.object.centre)
    p_task = [
        task.object.centre - task.object.radius * e_hat,
        task.target - task.object.radius * e_hat,
    ]
    for action in feasible_actions(grid, 6, rng):
        go, p = action
        described = describe_action(problem, action, float(grid[action]))
        (push,) = described["pushes"]
        q_start, q_end = push["q_start"], push["q_end"]
        expected = c1 * min(pin_manipulability(robot, q_start), pin_manipulability(robot, q_end))
        expected += problem.params.c2
        assert grid[action] == pytest.approx(expected, rel=1e-9)
        assert problem.utility(action) == pytest.approx(expected, rel=1e-9)
        for key, q, contact in (
            ("T_world_tool_start", q_start, p_task[0]),
            ("T_world_tool_end", q_end, p_task[1]),
        ):
            x, y, theta = push[key]
            rot = rotation(theta)
            # C1 (eq. 12): the push point sits on the desired contact, its normal along e.
            np.testing.assert_allclose(
                np.array([x, y]) + rot @ tool.push_points[p], contact, atol=1e-9
            )
            np.testing.assert_allclose(rot @ tool.push_normals[p], e_hat, atol=1e-9)
            # C2 (eq. 13): the returned joints put the hand on the grasp point (Pinocchio FK) ...
            T_world_ee = forward_kinematics(robot, q, "ee")
            grasp_world = np.array([x, y]) + rot @ tool.grasp_points[go // 2]
            np.testing.assert_allclose(T_world_ee.translation[:2], grasp_world, atol=1e-9)
            # ... approaching across the tool's axis, in the plane ...
            approach = np.asarray(T_world_ee.rotation)[:2, 0]
            assert abs(approach @ (rot @ tool.grasp_axes[go // 2])) < 1e-9
            # ... and C4: within the URDF's joint limits.
            assert np.all(np.asarray(q) >= robot.lower) and np.all(np.asarray(q) <= robot.upper)
        # C3 at the start: the tool touches the object but does not cut into it.
        x, y, theta = push["T_world_tool_start"]
        outline = np.array([x, y]) + tool.outline @ rotation(theta).T
        gap = shapely.Polygon(outline).distance(shapely.Point(task.object.centre))
        assert gap >= task.object.radius - problem.params.contact_tolerance - 1e-9


def _place_obstacle(task: PlanarTask, centre: np.ndarray, radius: float) -> PlanarTask:
    return PlanarTask(
        task.name, task.object, task.target, (Circle(np.asarray(centre, dtype=float), radius),)
    )


def _interior_point_far_from_path(
    outline: np.ndarray, task: PlanarTask
) -> tuple[np.ndarray, float]:
    """A point inside ``outline`` as far as possible from the object's path, and that distance."""
    poly = shapely.Polygon(outline)
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    xs, ys = np.meshgrid(np.linspace(lo[0], hi[0], 60), np.linspace(lo[1], hi[1], 60))
    grid = np.stack([xs.ravel(), ys.ravel()], axis=1)
    inside = grid[shapely.contains(poly, shapely.points(grid))]
    inside = inside[shapely.distance(poly.exterior, shapely.points(inside)) > 0.008]
    path = shapely.LineString([task.object.centre, task.target])
    dist = shapely.distance(path, shapely.points(inside))
    k = int(np.argmax(dist))
    return inside[k], float(dist[k])


def test_an_obstacle_on_the_tools_sweep_makes_a_push_infeasible(
    problem_t1_tool2: PlanarProblem, arm: PlanarArm, params: PlanarParams, rng: np.random.Generator
) -> None:
    problem = problem_t1_tool2
    task, tool = problem.task, problem.tool
    grid = problem.utility_grid()
    radius = 0.006
    tested = 0
    for action in feasible_actions(grid, 12, rng):
        push = describe_action(problem, action, float(grid[action]))["pushes"][0]
        x0, y0, theta = push["T_world_tool_start"]
        x1, y1, _ = push["T_world_tool_end"]
        middle = np.array([(x0 + x1) / 2, (y0 + y1) / 2])  # the tool half-way along the push
        outline = middle + tool.outline @ rotation(theta).T
        centre, clearance = _interior_point_far_from_path(outline, task)
        if clearance < task.object.radius + radius + 0.01:
            continue  # the obstacle would block the object itself: not this test's case
        blocked = PlanarProblem(_place_obstacle(task, centre, radius), tool, arm, params)
        assert not blocked.has_via  # the object's own path stays clear
        assert blocked.utility(action) == 0.0
        assert blocked.utility_grid()[action] == 0.0
        # The same obstacle far out of reach changes nothing.
        far = PlanarProblem(
            _place_obstacle(task, np.array([-1.5, -1.5]), radius), tool, arm, params
        )
        assert far.utility(action) == pytest.approx(float(grid[action]), rel=1e-12)
        tested += 1
        if tested == 3:
            break
    assert tested >= 1


def test_an_obstacle_on_the_hand_makes_a_push_infeasible(
    problem_t1_tool2: PlanarProblem,
    arm: PlanarArm,
    params: PlanarParams,
    robot: RobotModel,
    rng: np.random.Generator,
) -> None:
    problem = problem_t1_tool2
    task = problem.task
    grid = problem.utility_grid()
    radius = 0.005
    tested = 0
    for action in feasible_actions(grid, 12, rng):
        push = describe_action(problem, action, float(grid[action]))["pushes"][0]
        # The middle of link 3 (the hand) at the start pose: the same for both elbow branches.
        T_world_ee = forward_kinematics(robot, push["q_start"], "ee")
        centre = (
            T_world_ee.translation[:2]
            - 0.5 * arm.lengths[2] * np.asarray(T_world_ee.rotation)[:2, 0]
        )
        path = shapely.LineString([task.object.centre, task.target])
        if path.distance(shapely.Point(centre)) < task.object.radius + radius + 0.01:
            continue
        blocked = PlanarProblem(_place_obstacle(task, centre, radius), problem.tool, arm, params)
        assert blocked.utility(action) == 0.0
        tested += 1
    assert tested >= 1


def test_covered_push_points_give_zero(
    tasks: dict[str, PlanarTask], tools: dict[str, Tool2D], arm: PlanarArm, params: PlanarParams
) -> None:
    tool = tools["tool1"]
    problem = PlanarProblem(tasks["task1"], tool, arm, params)
    grid = problem.utility_grid()
    covered = tool.covered[np.arange(problem.n_go) // 2]  # (GO, P)
    assert covered.any()
    assert np.all(grid[covered] == 0.0)
    for go, p in np.argwhere(covered)[:20]:
        assert problem.utility((int(go), int(p))) == 0.0


@pytest.mark.parametrize("task_name", ["task1", "task2"])
def test_covering_a_feasible_push_point_makes_it_score_zero(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    task_name: str,
    rng: np.random.Generator,
) -> None:
    """The same tool with one more push point under the hand: only actions using it change."""
    tool = tools["tool3"]
    grid = PlanarProblem(tasks[task_name], tool, arm, params).utility_grid()
    action = feasible_actions(grid, 1, rng)[0]
    go, p = action[0], action[-1]  # the (last) push point of the action
    covered = tool.covered.copy()
    covered[go // 2, p] = True
    hidden = PlanarProblem(
        tasks[task_name], dataclasses.replace(tool, covered=covered), arm, params
    )
    assert hidden.utility(action) == 0.0
    changed = hidden.utility_grid() != grid
    assert changed[action]
    # Only actions of that grasp that use that point lose their reward.
    uses = np.zeros_like(changed)
    if grid.ndim == 2:
        uses[2 * (go // 2) : 2 * (go // 2) + 2, p] = True
    else:
        uses[2 * (go // 2) : 2 * (go // 2) + 2, :, p, :] = True
        uses[2 * (go // 2) : 2 * (go // 2) + 2, :, :, p] = True
    assert not np.any(changed & ~uses)


@pytest.mark.parametrize("task_name", ["task1", "task3"])
@pytest.mark.parametrize("tool_name", ["tool1", "tool2", "tool3"])
def test_utility_equals_the_grid_on_direct_tasks(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    task_name: str,
    tool_name: str,
    rng: np.random.Generator,
) -> None:
    grid = PlanarProblem(tasks[task_name], tools[tool_name], arm, params).utility_grid()
    problem = PlanarProblem(tasks[task_name], tools[tool_name], arm, params)
    assert not problem.has_via and grid.shape == (problem.n_go, problem.tool.n_push)
    actions = feasible_actions(grid, 15, rng)
    actions += [
        (int(rng.integers(grid.shape[0])), int(rng.integers(grid.shape[1]))) for _ in range(40)
    ]
    for action in actions:
        assert problem.utility(action) == pytest.approx(float(grid[action]), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("tool_name", ["tool1", "tool2", "tool3"])
def test_utility_equals_the_grid_on_the_via_task(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    tool_name: str,
    rng: np.random.Generator,
) -> None:
    grid = PlanarProblem(tasks["task2"], tools[tool_name], arm, params).utility_grid()
    problem = PlanarProblem(tasks["task2"], tools[tool_name], arm, params)
    assert problem.has_via and grid.shape == (
        problem.n_go,
        2,
        problem.tool.n_push,
        problem.tool.n_push,
    )
    actions = feasible_actions(grid, 15, rng)
    actions += [tuple(int(rng.integers(n)) for n in grid.shape) for _ in range(60)]
    for action in actions:
        assert problem.utility(action) == pytest.approx(float(grid[action]), rel=1e-12, abs=1e-15)


def test_via_utility_is_recomputed_from_the_joint_angles(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    robot: RobotModel,
    rng: np.random.Generator,
) -> None:
    """Alg. 6 with the eq. 23 penalty as implemented: (c1 L_min + c2) exp(-beta (|dX|^2 + |dq|^2))."""
    problem = PlanarProblem(tasks["task2"], tools["tool3"], arm, params)
    c1 = c1_from_pinocchio(robot, rng)
    grid = problem.utility_grid()
    for action in feasible_actions(grid, 5, rng):
        go, v, p1, p2 = action
        leg1, leg2 = problem.routes[v].legs
        out1 = problem.evaluate_legs(np.array([go]), np.array([p1]), leg1)
        out2 = problem.evaluate_legs(np.array([go]), np.array([p2]), leg2)
        best = 0.0
        for b1 in range(2):
            for b2 in range(2):
                if not (out1.feasible[0, b1] and out2.feasible[0, b2]):
                    continue
                qs = [
                    out1.q_start[0, b1],
                    out1.q_end[0, b1],
                    out2.q_start[0, b2],
                    out2.q_end[0, b2],
                ]
                lmin = min(pin_manipulability(robot, q) for q in qs)
                x_before = forward_kinematics(robot, qs[1], "ee").translation[:2]
                x_after = forward_kinematics(robot, qs[2], "ee").translation[:2]
                dq = wrap(np.asarray(qs[1]) - np.asarray(qs[2]))
                penalty = float(np.sum((x_before - x_after) ** 2) + np.sum(dq**2))
                best = max(best, (c1 * lmin + params.c2) * math.exp(-params.beta * penalty))
        assert best > 0.0
        assert grid[action] == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("task_name", ["task1", "task2", "task3"])
def test_one_push_at_a_time_agrees_with_the_batch(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    task_name: str,
    rng: np.random.Generator,
) -> None:
    """The staged, vectorised sweep checks give the same answer whatever the batch holds."""
    tool = tools["tool2"]
    problem = PlanarProblem(tasks[task_name], tool, arm, params)
    go = np.repeat(np.arange(problem.n_go), tool.n_push)
    p = np.tile(np.arange(tool.n_push), problem.n_go)
    for leg in range(len(problem.legs)):
        batch = problem.evaluate_legs(go, p, leg)
        feasible = np.nonzero(batch.feasible.any(axis=1))[0]
        picks = np.concatenate([feasible[:10], rng.choice(len(go), 30, replace=False)])
        for i in picks:
            one = problem.evaluate_legs(go[i : i + 1], p[i : i + 1], leg)
            np.testing.assert_array_equal(one.feasible[0], batch.feasible[i])
            np.testing.assert_allclose(one.lmin[0], batch.lmin[i], rtol=1e-12)
            np.testing.assert_allclose(one.q_start[0], batch.q_start[i], atol=1e-12)
            np.testing.assert_allclose(one.q_end[0], batch.q_end[i], atol=1e-12)


def _rotated(task: PlanarTask, angle: float) -> PlanarTask:
    """The whole scene turned by ``angle`` [rad] about the arm's base."""
    rot = rotation(angle)
    walls = task.walls.copy()
    if len(walls):
        walls = np.hstack([walls[:, :2] @ rot.T, walls[:, 2:] @ rot.T])
    return PlanarTask(
        task.name,
        Circle(rot @ task.object.centre, task.object.radius),
        rot @ task.target,
        tuple(Circle(rot @ o.centre, o.radius) for o in task.obstacles),
        walls,
    )


@pytest.mark.parametrize("angle", [0.2, -0.3])
@pytest.mark.parametrize(
    ("task_name", "tool_name"),
    [
        ("task1", "tool2"),
        ("task1", "tool3"),
        ("task2", "tool1"),
        ("task3", "tool2"),
        ("task3", "tool3"),
    ],
)
def test_turning_the_scene_about_the_base_keeps_the_utilities(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    task_name: str,
    tool_name: str,
    angle: float,
) -> None:
    """Only q1 changes when object, target, obstacles and walls turn about the base: away from
    q1's limits and from exact touching, every action keeps its utility."""
    task, tool = tasks[task_name], tools[tool_name]
    before = PlanarProblem(task, tool, arm, params).utility_grid()
    after = PlanarProblem(_rotated(task, angle), tool, arm, params).utility_grid()
    both = (before > 0) & (after > 0)
    assert both.sum() > 0
    np.testing.assert_allclose(after[both], before[both], rtol=1e-12)
    assert after.max() == pytest.approx(before.max(), rel=1e-12)
    # Rare flips at exact tangency (the hand grazing a channel wall) are allowed.
    assert np.count_nonzero((before > 0) != (after > 0)) <= 1


def test_via_penalty_weight_only_lowers_utilities(
    tasks: dict[str, PlanarTask], tools: dict[str, Tool2D], arm: PlanarArm
) -> None:
    """Eq. 23: beta = 0 leaves c1 L_min + c2; a larger beta lowers every feasible utility."""
    grids = [
        PlanarProblem(tasks["task2"], tools["tool1"], arm, PlanarParams(beta=beta)).utility_grid()
        for beta in (0.0, 0.05, 1.0)
    ]
    feasible = grids[0] > 0
    assert feasible.any()
    for grid in grids[1:]:
        np.testing.assert_array_equal(grid > 0, feasible)
    assert np.all(grids[1][feasible] < grids[0][feasible])
    assert np.all(grids[2][feasible] < grids[1][feasible])
    assert grids[0].max() <= 1.0 + PlanarParams().c2
