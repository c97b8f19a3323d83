"""Augmentation on the full robot: the best grasp and functionality of each perceived tool
(MCTS or exhaustive search), and the choice of the tool with the highest utility.

``solve_tool`` searches one tool; ``choose_tool`` evaluates every tool and keeps the best,
or says "no tool can do this" with each tool's reason. A failed search is a result with a
reason, never an exception. World frame, metres, radians.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolcog.augmentation.mcts import mcts
from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.planar.task import PlanarTask
from toolcog.tooluse.grasp_sequence import GraspParams
from toolcog.tooluse.perceived_tool import MOTIONS, Motion, PerceivedTool
from toolcog.tooluse.rack_bodies import RackBody, neighbour_shapes
from toolcog.tooluse.robot_params import ToolUseParams
from toolcog.tooluse.robot_problem import FAIL_2D, FAIL_REACH, PushOutcome, RobotToolProblem
from toolcog.tooluse.robot_space import DEFAULT_BOUNDS, RobotToolSpace
from toolcog.tooluse.tooluse_robot import ToolUseRobot

METHODS: tuple[str, ...] = ("mcts", "exhaustive")
#: ToolChoice.reason when no tool is feasible.
NO_TOOL = "no tool can do this"


@dataclass(frozen=True)
class ToolPush:
    """One straight push of the plan, world frame [m, rad].

    Fields:
        object_from / object_to: (2,) object centre at the start / end.
        T_world_plane_start / _end: the held tool's plane frame (z up) at the start / end.
        T_plane_touch: the touching frame on the tool, plane frame: origin at the contact
            point (tool mid-thickness), z the push point's outward normal (in-plane), x the
            plane's z (up in use); its world rotation equals
            ``task_controllers.touch_rotation(direction)``.
        q_start / q_end: (n,) planning joints [rad, m for a prismatic joint].
    """

    object_from: FloatArray
    object_to: FloatArray
    T_world_plane_start: SE3
    T_world_plane_end: SE3
    T_plane_touch: SE3
    q_start: FloatArray
    q_end: FloatArray

    def to_dict(self) -> dict[str, Any]:
        return {
            "object_from": _floats(self.object_from),
            "object_to": _floats(self.object_to),
            "T_world_plane_start": _pose(self.T_world_plane_start),
            "T_world_plane_end": _pose(self.T_world_plane_end),
            "T_plane_touch": _pose(self.T_plane_touch),
            "q_start": _floats(self.q_start),
            "q_end": _floats(self.q_end),
        }


#: The highest pick lift a plan may ask for [m]: a tool comes off its pegs by centimetres,
#: and the hand must stay in front of the rack board.
MAX_PICK_LIFT = 0.15


@dataclass(frozen=True)
class ToolPlan:
    """The chosen way to use one tool.

    Fields:
        tool: PerceivedTool.label; motion: "push" | "pull"; utility: its reward.
        grasp / orientation: the grasp candidate of tool2d and the TCP turned by pi (1)
            about its approach or not (0).
        points: tool2d push point per push; via: the via route's index or None.
        T_world_tcp_grasp: the TCP at the rack grasp.
        T_tcp_plane: the tool's plane frame in the TCP frame, as planned.
        q_grasp: (n,) planning joints at the rack grasp.
        pushes: the pushes in order.
        lift: how far the pick lifts the tool off the rack before it backs out [m].
    """

    tool: str
    motion: str
    utility: float
    grasp: int
    orientation: int
    points: tuple[int, ...]
    via: int | None
    T_world_tcp_grasp: SE3
    T_tcp_plane: SE3
    q_grasp: FloatArray
    pushes: tuple[ToolPush, ...]
    lift: float = GraspParams().lift

    def __post_init__(self) -> None:
        # A plan may come over the wire to an executor that moves a robot.
        if not 0.0 <= self.lift <= MAX_PICK_LIFT:
            raise ToolcogError(f"plan lift must lie in [0, {MAX_PICK_LIFT}] m, got {self.lift}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "tool": self.tool,
            "motion": self.motion,
            "utility": self.utility,
            "grasp": self.grasp,
            "orientation": self.orientation,
            "points": list(self.points),
            "via": self.via,
            "T_world_tcp_grasp": _pose(self.T_world_tcp_grasp),
            "T_tcp_plane": _pose(self.T_tcp_plane),
            "q_grasp": _floats(self.q_grasp),
            "pushes": [p.to_dict() for p in self.pushes],
            "lift": self.lift,
        }


@dataclass(frozen=True)
class ToolAugmentation:
    """One tool's search.

    Fields:
        tool, method, nsim and seed (None for the exhaustive search).
        feasible: a plan was found; plan: the best (None if none).
        n_solutions: feasible actions seen; evaluations: actions evaluated.
        elapsed_s: wall time [s]; reason: why infeasible ("" when feasible).
        utilities: every evaluated action's utility, keyed by (go, p) or (go, v, p1, p2).
        pushes_checked: pushes that reached the IK; failures: how often each check failed.
        bound_evaluations: prefixes MCTS bounded (0 for the exhaustive search).
        first_samples: first-sample IKs run (for bounds or sweeps; each one IK solve).
    """

    tool: str
    method: str
    nsim: int | None
    seed: int | None
    feasible: bool
    plan: ToolPlan | None
    n_solutions: int
    evaluations: int
    elapsed_s: float
    reason: str
    utilities: dict[tuple[int, ...], float] = field(repr=False, default_factory=dict)
    pushes_checked: int = 0
    failures: dict[str, int] = field(default_factory=dict)
    bound_evaluations: int = 0
    first_samples: int = 0

    @property
    def utility(self) -> float:
        return self.plan.utility if self.plan else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (without the per-action utilities)."""
        return {
            "tool": self.tool,
            "method": self.method,
            "nsim": self.nsim,
            "seed": self.seed,
            "feasible": self.feasible,
            "plan": self.plan.to_dict() if self.plan else None,
            "n_solutions": self.n_solutions,
            "evaluations": self.evaluations,
            "elapsed_s": self.elapsed_s,
            "reason": self.reason,
            "pushes_checked": self.pushes_checked,
            "failures": dict(self.failures),
            "bound_evaluations": self.bound_evaluations,
            "first_samples": self.first_samples,
        }


@dataclass(frozen=True)
class ToolChoice:
    """Every tool's search and the best (None with ``reason`` when none is feasible)."""

    results: tuple[ToolAugmentation, ...]
    best: ToolAugmentation | None
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "best": self.best.tool if self.best else None,
            "reason": self.reason,
            "results": [r.to_dict() for r in self.results],
        }


def solve_tool(
    task: PlanarTask,
    tool: PerceivedTool,
    robot: ToolUseRobot,
    motion: Motion,
    method: str = "mcts",
    nsim: int = 400,
    seed: int = 0,
    params: ToolUseParams | None = None,
    progress: Callable[[int], None] | None = None,
    bounds: Sequence[str] = DEFAULT_BOUNDS,
    prune_dominated: bool = True,
    greedy_rollouts: bool = True,
    rack: Sequence[RackBody] = (),
) -> ToolAugmentation:
    """The best grasp, orientation and push points of ``tool`` for ``task`` on ``robot``.

    ``robot`` must be built with the task's obstacles (``ToolUseRobot.with_obstacles``).
    ``rack``: every object seen on the rack (``tool`` among them or not); the pick keeps
    clear of all but ``tool`` (:mod:`toolcog.tooluse.rack_bodies`).
    ``progress``: called after each MCTS simulation with their count; it may raise to stop
    the search. ``bounds``: which MCTS bounds to use (see :mod:`toolcog.tooluse.robot_space`);
    ``prune_dominated`` / ``greedy_rollouts``: see :func:`toolcog.augmentation.mcts.mcts`.
    """
    if method not in METHODS:
        raise ToolcogError(f"unknown method '{method}'; choose one of {', '.join(METHODS)}")
    if motion not in MOTIONS:
        raise ToolcogError(f"unknown motion '{motion}'; choose one of {', '.join(MOTIONS)}")
    if nsim < 1:
        raise ToolcogError(f"nsim must be a positive integer, got {nsim}")
    if seed < 0:
        raise ToolcogError(f"seed must be a non-negative integer, got {seed}")
    started = time.perf_counter()
    neighbours = neighbour_shapes(rack, tool.label)
    problem = RobotToolProblem(task, tool, robot, motion, params, neighbours)
    if method == "mcts":
        utilities, evaluations, bounded = _search_mcts(
            problem, nsim, seed, progress, bounds, prune_dominated, greedy_rollouts
        )
    else:
        utilities = {a: problem.utility(a) for a in problem.actions()}
        evaluations, bounded = len(utilities), 0
    return augmentation_result(
        problem, method, nsim, seed, utilities, evaluations, bounded, started
    )


def augmentation_result(
    problem: RobotToolProblem,
    method: str,
    nsim: int,
    seed: int,
    utilities: dict[tuple[int, ...], float],
    evaluations: int,
    bounded: int,
    started: float,
    gos: Sequence[int] | None = None,
) -> ToolAugmentation:
    """The search's answer: the best evaluated action's plan (ties: the lowest indices), or
    infeasible with the reason its checks saw; ``started`` the search's perf_counter,
    ``gos`` the grasp-orientations it searched (default: all)."""
    feasible = {a: u for a, u in utilities.items() if u > 0.0}
    best = max(feasible, key=lambda a: (feasible[a], [-i for i in a]), default=None)
    plan = describe_plan(problem, best, feasible[best]) if best is not None else None
    return ToolAugmentation(
        tool=problem.tool.label,
        method=method,
        nsim=nsim if method == "mcts" else None,
        seed=seed if method == "mcts" else None,
        feasible=plan is not None,
        plan=plan,
        n_solutions=len(feasible),
        evaluations=evaluations,
        elapsed_s=time.perf_counter() - started,
        reason="" if plan is not None else infeasible_reason(problem, gos),
        utilities=utilities,
        pushes_checked=problem.pushes_checked,
        failures=dict(problem.failures),
        bound_evaluations=bounded,
        first_samples=problem.first_samples,
    )


def choose_tool(
    task: PlanarTask,
    tools: Sequence[PerceivedTool],
    robot: ToolUseRobot,
    motion: Motion,
    method: str = "mcts",
    nsim: int = 400,
    seed: int = 0,
    params: ToolUseParams | None = None,
    progress: Callable[[int], None] | None = None,
    rack: Sequence[RackBody] = (),
) -> ToolChoice:
    """Search every tool; the highest utility wins (ties: the first in ``tools``).
    ``rack``: every object seen on the rack, as in :func:`solve_tool`."""
    return choice_of(
        [
            solve_tool(task, t, robot, motion, method, nsim, seed, params, progress, rack=rack)
            for t in tools
        ]
    )


def choice_of(searches: Sequence[ToolAugmentation]) -> ToolChoice:
    """The choice among the tools' searches, in tool order (wherever each search ran):
    the highest utility wins (ties: the first), or "no tool can do this" with each
    tool's reason."""
    results = tuple(searches)
    feasible = [r for r in results if r.feasible]
    if not feasible:
        why = "; ".join(f"{r.tool}: {r.reason}" for r in results) or "no tool on the rack"
        return ToolChoice(results, None, f"{NO_TOOL} ({why})")
    best = max(feasible, key=lambda r: r.utility)
    return ToolChoice(results, best, "")


def _search_mcts(
    problem: RobotToolProblem,
    nsim: int,
    seed: int,
    progress: Callable[[int], None] | None,
    bounds: Sequence[str],
    prune_dominated: bool,
    greedy_rollouts: bool,
) -> tuple[dict[tuple[int, ...], float], int, int]:
    space = RobotToolSpace(problem, bounds)
    if space.empty:
        return {}, 0, 0
    result = mcts(
        space,
        nsim,
        np.random.default_rng(seed),
        problem.params.exploration,
        progress,
        prune_dominated=prune_dominated,
        greedy_rollouts=greedy_rollouts,
    )
    utilities = {space.to_problem_action(a): r for a, r in result.rewards.items()}
    return utilities, result.evaluations, result.bounds


def infeasible_reason(problem: RobotToolProblem, gos: Sequence[int] | None = None) -> str:
    """Why no action of ``problem`` scored above 0, from what its checks saw of the
    grasp-orientations ``gos`` (default: all; a re-plan searches the held one only)."""
    searched = range(problem.n_go) if gos is None else gos
    if not problem.routes:
        return "no route to the target clear of the obstacles"
    if not problem.usable.any():
        return f"no {problem.motion} functionality detected on the tool"
    if problem.n_go == 0:
        return "no grasp candidate on the tool"
    seen = problem.failures + _cheap_exclusions(problem, searched)
    if not seen:
        if any(problem.candidates(go).any() for go in searched):
            return "every candidate push fails at its first pose (out of reach or in collision)"
        return "no candidate push point outside the hand"
    counts = ", ".join(f"{why} ({n})" for why, n in seen.most_common())
    return f"no feasible push: {counts}"


def _cheap_exclusions(problem: RobotToolProblem, gos: Sequence[int]) -> Counter[str]:
    """How many candidate pushes (point, leg) of the grasp-orientations ``gos`` the checks
    without IK ruled out: the tool's outline hitting the object or an obstacle in 2D, then
    the hand beyond the arm's reach (the search never looks at them, so
    ``problem.failures`` does not count them)."""
    counts: Counter[str] = Counter()
    for leg in range(len(problem.legs)):
        _, clear = problem.leg_sweep(leg)
        for go in gos:
            candidates = problem.candidates(go)
            counts[FAIL_2D] += int(np.count_nonzero(candidates & ~clear))
            reach = problem.reachable(go, leg)
            counts[FAIL_REACH] += int(np.count_nonzero(candidates & clear & ~reach))
    return +counts


def describe_plan(problem: RobotToolProblem, action: tuple[int, ...], utility: float) -> ToolPlan:
    """The plan of a feasible action: rack grasp, tool frame in the hand, each push."""
    go = action[0]
    if problem.has_via:
        _, v, p1, p2 = action
        legs = problem.routes[v].legs
        pushes = [(p1, legs[0]), (p2, legs[1])]
        via: int | None = v
    else:
        pushes = [(action[1], problem.routes[0].legs[0])]
        via = None
    rack = problem.rack_grasp(go)
    assert rack.q is not None
    return ToolPlan(
        tool=problem.tool.label,
        motion=problem.motion,
        utility=utility,
        grasp=go // 2,
        orientation=go % 2,
        points=tuple(int(p) for p, _ in pushes),
        via=via,
        T_world_tcp_grasp=rack.T_world_tcp,
        T_tcp_plane=rack.T_plane_tcp.inverse(),
        q_grasp=rack.q,
        pushes=tuple(
            _describe_push(problem, problem.push(go, p, leg), p, leg) for p, leg in pushes
        ),
        lift=rack.lift,
    )


def _describe_push(problem: RobotToolProblem, out: PushOutcome, p: int, leg: int) -> ToolPush:
    path = problem.legs[leg]
    tool2d = problem.tool.tool2d
    point, normal = tool2d.push_points[p], tool2d.push_normals[p]
    z = np.array([normal[0], normal[1], 0.0])
    x = np.array([0.0, 0.0, 1.0])
    T_plane_touch = SE3(
        np.column_stack([x, np.cross(z, x), z]), np.array([point[0], point[1], problem.contact_z])
    )
    return ToolPush(
        object_from=np.array(path.start, dtype=float),
        object_to=np.array(path.end, dtype=float),
        T_world_plane_start=out.T_world_plane_start,
        T_world_plane_end=out.T_world_plane_end,
        T_plane_touch=T_plane_touch,
        q_start=out.q[0],
        q_end=out.q[-1],
    )


def _floats(values: FloatArray) -> list[float]:
    return [float(v) for v in np.asarray(values).reshape(-1)]


def _pose(T: SE3) -> dict[str, list[float]]:
    return {"rotation": _floats(T.rotation), "translation": _floats(T.translation)}
