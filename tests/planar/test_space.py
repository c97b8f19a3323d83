"""The MCTS tree of a planar problem (eq. 14, eq. 25) covers exactly the exhaustive space."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.augmentation.mcts import Action
from toolcog.planar.arm import PlanarArm
from toolcog.planar.params import PlanarParams
from toolcog.planar.problem import PlanarProblem
from toolcog.planar.solve import solve
from toolcog.planar.space import PlanarSpace
from toolcog.planar.task import PlanarTask
from toolcog.planar.tool2d import Tool2D


def leaves(space: PlanarSpace, prefix: Action = ()) -> list[Action]:
    if len(prefix) == space.depth:
        return [prefix]
    out: list[Action] = []
    for child in space.children(prefix):
        out += leaves(space, (*prefix, int(child)))
    return out


@pytest.mark.parametrize(
    ("task_name", "tool_name"), [("task1", "tool1"), ("task3", "tool3"), ("task2", "tool1")]
)
def test_tree_leaves_are_the_valid_actions_of_the_exhaustive_search(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    task_name: str,
    tool_name: str,
) -> None:
    task, tool = tasks[task_name], tools[tool_name]
    problem = PlanarProblem(task, tool, arm, params)
    space = PlanarSpace(problem)
    assert space.depth == (7 if task.obstacles else 4)
    tree = leaves(space)
    actions = [space.to_problem_action(leaf) for leaf in tree]
    assert len(set(actions)) == len(actions)  # the mapping is one to one
    for leaf, action in zip(tree, actions, strict=True):
        g, o = leaf[0], leaf[1]
        assert action[0] == 2 * g + o
        points = [(leaf[2], leaf[3])] + ([(leaf[5], leaf[6])] if space.depth == 7 else [])
        for segment, point in points:
            assert tool.push_segment[point] == segment
            assert not tool.covered[g, point]
    # The exhaustive search counts every valid action once: the same set as the tree.
    exhaustive = solve(task, tool, "exhaustive", params=params, arm=arm)
    assert exhaustive.evaluations == len(tree)
    # Every feasible action of the exhaustive search is a leaf, with the same reward.
    grid = problem.utility_grid()
    assert set(exhaustive.utilities) <= set(actions)
    rewards = np.array([space.reward(leaf) for leaf in tree])
    np.testing.assert_array_equal(rewards, [grid[a] for a in actions])
    assert int(np.count_nonzero(rewards)) == exhaustive.n_solutions
