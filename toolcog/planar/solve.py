"""Solve one planar augmentation problem with MCTS, exhaustive search or the template baseline.

``solve`` is the library entry point behind ``toolcog planar`` and the augmentation service.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from toolcog.augmentation.mcts import mcts
from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import wrap_angle
from toolcog.planar.arm import PlanarArm
from toolcog.planar.params import PlanarParams
from toolcog.planar.problem import PlanarProblem
from toolcog.planar.space import PlanarSpace
from toolcog.planar.task import PlanarTask
from toolcog.planar.template_baseline import template_push_mask
from toolcog.planar.tool2d import Tool2D

Method = Literal["mcts", "exhaustive", "template"]
METHODS: tuple[str, ...] = ("mcts", "exhaustive", "template")

_ARM: PlanarArm | None = None


def default_arm() -> PlanarArm:
    """The planar3 arm from its URDF, loaded once per process."""
    global _ARM
    if _ARM is None:
        _ARM = PlanarArm.from_urdf("planar3")
    return _ARM


@dataclass(frozen=True)
class PlanarResult:
    """The answer to one (task, tool) problem.

    best: the chosen action's indices and utility, with the tool poses and joint angles of each
    push (None if infeasible). utilities: every evaluated action's utility, keyed by the
    problem action (go, p) or (go, v, p1, p2) — for the heat maps.
    """

    task: str
    tool: str
    method: str
    nsim: int | None
    seed: int | None
    feasible: bool
    best: dict[str, Any] | None
    n_solutions: int
    evaluations: int
    elapsed_s: float
    pushes_checked: int = 0
    has_via: bool = False
    utilities: dict[tuple[int, ...], float] = field(repr=False, default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (without the per-action utilities)."""
        return {
            "task": self.task,
            "tool": self.tool,
            "method": self.method,
            "nsim": self.nsim,
            "seed": self.seed,
            "feasible": self.feasible,
            "best": self.best,
            "n_solutions": self.n_solutions,
            "evaluations": self.evaluations,
            "elapsed_s": self.elapsed_s,
            "pushes_checked": self.pushes_checked,
        }

    @property
    def best_utility(self) -> float:
        return float(self.best["utility"]) if self.best else 0.0


def solve(
    task: PlanarTask,
    tool: Tool2D,
    method: str = "mcts",
    nsim: int = 3200,
    seed: int = 0,
    params: PlanarParams | None = None,
    arm: PlanarArm | None = None,
    progress: Callable[[int], None] | None = None,
) -> PlanarResult:
    """Find the best grasp and functionality pair of ``tool`` for ``task``.

    ``progress``: called after each MCTS simulation with their count; it may block (to let
    other work run) or raise (to stop the search).
    """
    if method not in METHODS:
        raise ToolcogError(f"unknown method '{method}'; choose one of {', '.join(METHODS)}")
    if nsim < 1:
        raise ToolcogError(f"nsim must be a positive integer, got {nsim}")
    if seed < 0:
        raise ToolcogError(f"seed must be a non-negative integer, got {seed}")
    started = time.perf_counter()
    problem = PlanarProblem(task, tool, arm or default_arm(), params)
    if method == "mcts":
        utilities, evaluations = _search_mcts(problem, nsim, seed, progress)
    else:
        utilities, evaluations = _search_grid(problem, template=(method == "template"))
    feasible_actions = {a: u for a, u in utilities.items() if u > 0.0}
    best_action = max(
        feasible_actions, key=lambda a: (feasible_actions[a], [-i for i in a]), default=None
    )
    elapsed = time.perf_counter() - started
    return PlanarResult(
        task=task.name,
        tool=tool.name,
        method=method,
        nsim=nsim if method == "mcts" else None,
        seed=seed if method == "mcts" else None,
        feasible=best_action is not None,
        best=describe_action(problem, best_action, utilities[best_action]) if best_action else None,
        n_solutions=len(feasible_actions),
        evaluations=evaluations,
        elapsed_s=elapsed,
        pushes_checked=problem.pushes_checked,
        has_via=problem.has_via,
        utilities=utilities,
    )


def _search_mcts(
    problem: PlanarProblem, nsim: int, seed: int, progress: Callable[[int], None] | None
) -> tuple[dict[tuple[int, ...], float], int]:
    space = PlanarSpace(problem)
    if space.empty:
        return {}, 0
    result = mcts(space, nsim, np.random.default_rng(seed), problem.params.exploration, progress)
    utilities = {space.to_problem_action(a): r for a, r in result.rewards.items()}
    return utilities, result.evaluations


def _search_grid(
    problem: PlanarProblem, template: bool
) -> tuple[dict[tuple[int, ...], float], int]:
    """Every combination (exhaustive), or those on template-matching push points only."""
    grid = problem.utility_grid()
    allowed = np.ones(problem.tool.n_push, dtype=bool)
    if template:
        prm = problem.params
        allowed = template_push_mask(problem.tool, prm.template_face_min, prm.template_face_max)
    valid = _valid_mask(problem, allowed)
    utilities = {
        tuple(int(i) for i in idx): float(grid[idx])
        for idx in zip(*np.nonzero(valid & (grid > 0)), strict=True)
    }
    return utilities, int(valid.sum())


def _valid_mask(problem: PlanarProblem, allowed: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Actions whose push points are usable for their grasp (and allowed), grid-shaped."""
    usable = ~problem.tool.covered[np.arange(problem.n_go) // 2] & allowed  # (GO, P)
    if not problem.routes:
        return np.zeros((problem.n_go, problem.tool.n_push), dtype=bool)
    if not problem.has_via:
        return usable
    per_route = usable[:, :, None] & usable[:, None, :]
    return np.repeat(per_route[:, None], len(problem.routes), axis=1)


def describe_action(
    problem: PlanarProblem, action: tuple[int, ...], utility: float
) -> dict[str, Any]:
    """The action's indices, utility and, per push, tool poses (x, y, theta) and joint angles."""
    tool = problem.tool
    go = action[0]
    if problem.has_via:
        _, v, p1, p2 = action
        route = problem.routes[v]
        pushes = [(p1, route.legs[0]), (p2, route.legs[1])]
    else:
        pushes = [(action[1], problem.routes[0].legs[0])]
    p_first = pushes[0][0]
    described: dict[str, Any] = {
        "grasp": go // 2,
        "orientation": go % 2,
        "segment": int(tool.push_segment[p_first]),
        "point": int(p_first),
        "utility": utility,
    }
    if problem.has_via:
        p_second = pushes[1][0]
        via = problem.routes[action[1]].via
        described.update(
            via=int(action[1]),
            via_point=[float(c) for c in via] if via is not None else None,
            segment2=int(tool.push_segment[p_second]),
            point2=int(p_second),
        )
    described["pushes"] = [_describe_push(problem, go, p, leg) for p, leg in pushes]
    return described


def _describe_push(problem: PlanarProblem, go: int, p: int, leg: int) -> dict[str, Any]:
    """One push of the chosen action: where the object goes, the tool's world poses
    (x [m], y [m], theta [rad]) at both ends, and the joint angles of the best feasible branch."""
    grasp, point = np.array([go]), np.array([p])
    out = problem.evaluate_legs(grasp, point, leg)
    branch = int(np.argmax(np.where(out.feasible[0], out.lmin[0], -1.0)))
    poses = problem.push_poses(grasp, point, leg)
    theta = float(wrap_angle(poses.heading[0]))
    path = problem.legs[leg]
    return {
        "object_from": [float(v) for v in path.start],
        "object_to": [float(v) for v in path.end],
        "T_world_tool_start": [*map(float, poses.tool_origin[0, 0]), theta],
        "T_world_tool_end": [*map(float, poses.tool_origin[0, -1]), theta],
        "q_start": [float(v) for v in out.q_start[0, branch]],
        "q_end": [float(v) for v in out.q_end[0, branch]],
        "elbow_branch": branch,
    }
