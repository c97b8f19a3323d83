"""solve(): the three methods on every task x tool (paper Sec. 4.5, Table S1, Fig. 4)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.planar.arm import PlanarArm
from toolcog.planar.experiment import WITHIN, ExperimentSettings
from toolcog.planar.params import PlanarParams
from toolcog.planar.routes import via_points
from toolcog.planar.solve import PlanarResult, solve
from toolcog.planar.task import Circle, PlanarTask
from toolcog.planar.tool2d import Tool2D

PAIRS = [
    (task, tool) for task in ("task1", "task2", "task3") for tool in ("tool1", "tool2", "tool3")
]


@pytest.fixture(scope="module")
def exhaustive(
    tasks: dict[str, PlanarTask], tools: dict[str, Tool2D], arm: PlanarArm, params: PlanarParams
) -> dict[tuple[str, str], PlanarResult]:
    """The exhaustive answer of each pair, computed once for this module."""
    return {
        (task, tool): solve(tasks[task], tools[tool], "exhaustive", params=params, arm=arm)
        for task, tool in PAIRS
    }


@pytest.mark.parametrize(("task_name", "tool_name"), PAIRS)
def test_exhaustive_is_the_ground_truth_for_template_and_mcts(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    exhaustive: dict[tuple[str, str], PlanarResult],
    task_name: str,
    tool_name: str,
) -> None:
    task, tool = tasks[task_name], tools[tool_name]
    full = exhaustive[(task_name, tool_name)]
    assert full.feasible, "every pair of the paper has a solution"
    assert full.n_solutions == len(full.utilities) > 0
    assert all(u > 0 for u in full.utilities.values())
    assert full.best_utility == pytest.approx(max(full.utilities.values()), rel=0, abs=0)
    assert 0 < full.best_utility <= 1 + params.c2

    template = solve(task, tool, "template", params=params, arm=arm)
    assert full.n_solutions >= template.n_solutions
    assert template.best_utility <= full.best_utility
    # The template baseline only keeps some of the same solutions, with the same utilities.
    for action, utility in template.utilities.items():
        assert full.utilities[action] == utility

    searched = solve(task, tool, "mcts", nsim=400, seed=1, params=params, arm=arm)
    assert searched.best_utility <= full.best_utility + 1e-12
    assert searched.n_solutions <= full.n_solutions
    assert searched.evaluations >= len([u for u in searched.utilities.values() if u > 0])
    for action, utility in searched.utilities.items():
        assert full.utilities.get(action, 0.0) == pytest.approx(utility, rel=1e-12, abs=0)
    assert searched.nsim == 400 and searched.seed == 1
    assert full.nsim is None and full.seed is None


# MCTS at the experiment's Nsim on every pair, against the exhaustive optimum. The experiment
# runs 20 seeds per pair; the test runs the first five (a few seconds). Measured on seeds 0-19
# (2026-12, MCTS with bounds on both pushes of a via action and closed subtrees): all 180 runs
# reach the exact optimum (before the bounds, Task 2 reached it on 90/20/30 % of seeds).
SEARCH_SEEDS = range(5)
NOT_EXACT: dict[tuple[str, str], int] = {}  # pair: runs of SEARCH_SEEDS short of the exact optimum


@pytest.fixture(scope="module")
def ratios_at_experiment_nsim(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    arm: PlanarArm,
    params: PlanarParams,
    exhaustive: dict[tuple[str, str], PlanarResult],
) -> Callable[[str, str], list[float]]:
    """best utility / exhaustive optimum of each search seed, per pair, computed once."""
    nsim = ExperimentSettings().nsim

    @functools.cache
    def ratios(task_name: str, tool_name: str) -> list[float]:
        optimum = exhaustive[(task_name, tool_name)].best_utility
        found = []
        for seed in SEARCH_SEEDS:
            result = solve(
                tasks[task_name], tools[tool_name], "mcts", nsim, seed, params=params, arm=arm
            )
            assert result.nsim == nsim == 3200  # the paper's and the experiment's budget
            found.append(result.best_utility / optimum)
        return found

    return ratios


@pytest.mark.parametrize(("task_name", "tool_name"), PAIRS)
def test_mcts_at_the_experiment_nsim_reaches_the_optimum(
    ratios_at_experiment_nsim: Callable[[str, str], list[float]], task_name: str, tool_name: str
) -> None:
    ratios = ratios_at_experiment_nsim(task_name, tool_name)
    assert max(ratios) <= 1 + 1e-12  # never above the optimum
    assert min(ratios) >= WITHIN, ratios  # the experiment's "reaches the optimum"
    short = sum(r < 1 - 1e-12 for r in ratios)
    assert short <= NOT_EXACT.get((task_name, tool_name), 0), ratios


def test_mcts_is_reproducible_per_seed(
    tasks: dict[str, PlanarTask], tools: dict[str, Tool2D], arm: PlanarArm, params: PlanarParams
) -> None:
    a = solve(tasks["task1"], tools["tool2"], "mcts", nsim=300, seed=5, params=params, arm=arm)
    b = solve(tasks["task1"], tools["tool2"], "mcts", nsim=300, seed=5, params=params, arm=arm)
    assert a.best == b.best and a.utilities == b.utilities and a.evaluations == b.evaluations


def test_best_action_is_described_consistently(
    tasks: dict[str, PlanarTask],
    tools: dict[str, Tool2D],
    exhaustive: dict[tuple[str, str], PlanarResult],
) -> None:
    for (task_name, tool_name), result in exhaustive.items():
        tool, task = tools[tool_name], tasks[task_name]
        best = result.best
        assert best is not None
        point = best["point"]
        assert best["segment"] == int(tool.push_segment[point])
        assert 0 <= best["grasp"] < tool.n_grasp and best["orientation"] in (0, 1)
        assert not tool.covered[best["grasp"], point]
        pushes = best["pushes"]
        assert len(pushes) == (2 if task.obstacles else 1)
        np.testing.assert_allclose(pushes[0]["object_from"], task.object.centre)
        np.testing.assert_allclose(pushes[-1]["object_to"], task.target)
        if task.obstacles:
            assert best["via"] in (0, 1)
            np.testing.assert_allclose(pushes[0]["object_to"], best["via_point"])
            assert best["segment2"] == int(tool.push_segment[best["point2"]])
        summary = result.to_dict()
        for key in ("feasible", "best", "n_solutions", "evaluations", "elapsed_s"):
            assert key in summary
        assert math.isfinite(summary["elapsed_s"]) and summary["elapsed_s"] >= 0


def test_bad_method_and_nsim_raise(tasks: dict[str, PlanarTask], tools: dict[str, Tool2D]) -> None:
    with pytest.raises(ToolcogError, match="unknown method 'random'"):
        solve(tasks["task1"], tools["tool1"], "random")
    with pytest.raises(ToolcogError, match="nsim"):
        solve(tasks["task1"], tools["tool1"], "mcts", nsim=0)


def _no_route_task(task: PlanarTask) -> PlanarTask:
    """Task 2 with a small post on each via point: neither way round the obstacle is open."""
    posts = tuple(Circle(v, 0.02) for v in via_points(task, 0, PlanarParams().via_distance))
    return PlanarTask("no-route", task.object, task.target, task.obstacles + posts)


@pytest.mark.parametrize("method", ["mcts", "exhaustive", "template"])
def test_a_task_with_no_route_is_infeasible_not_an_error(
    tasks: dict[str, PlanarTask], tools: dict[str, Tool2D], arm: PlanarArm, method: str
) -> None:
    task = _no_route_task(tasks["task2"])
    result = solve(task, tools["tool1"], method, nsim=50, arm=arm)
    assert not result.feasible and result.best is None
    assert result.n_solutions == 0 and result.best_utility == 0.0


@pytest.mark.parametrize("method", ["mcts", "exhaustive", "template"])
@pytest.mark.parametrize("task_name", ["task1", "task2"])
def test_a_tool_without_grasp_candidates_is_infeasible_not_an_error(
    tasks: dict[str, PlanarTask], arm: PlanarArm, method: str, task_name: str
) -> None:
    wide = Tool2D.from_outline(np.array([[0, 0], [0.4, 0], [0.4, 0.1], [0, 0.1]], float), "wide")
    assert wide.n_grasp == 0  # 0.1 m across: wider than the gripper opens
    result = solve(tasks[task_name], wide, method, nsim=50, arm=arm)
    assert not result.feasible and result.best is None and result.n_solutions == 0
