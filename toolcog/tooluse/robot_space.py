"""The MCTS decision tree of one tool on the full robot (the tool is chosen outside: one
search per tool).

Layers as :class:`~toolcog.planar.space.PlanarSpace`: grasp g, orientation o, segment s,
point p — or, with a via point, g, o, s1, p1, v, s2, p2. Only grasps with a candidate push
point (usable for the motion, not under the hand), segments with a candidate and those
points are offered.

Bounds (:class:`~toolcog.augmentation.mcts.BoundedSpace`), each exact for 0, chosen by
``bounds``:

- ``"rack"``: after (g, o), 0 when the robot cannot take that grasp from the rack (two
  IK solutions and collision checks, once per grasp; every push of it then scores 0).
- ``"cheap"``: on a push point, 0 when it fails the checks without IK (its outline hits
  the object or an obstacle in 2D, or the hand leaves the reach bound at some sample).
- ``"start"``: on a push point, the push's first sample alone
  (:meth:`RobotToolProblem.start_bound`: one IK, no sweep): 0 when it fails, else
  ``min(1, c1 det(JJ^T)) + c2`` there, which bounds L_min along the whole sweep.
- ``"lookahead"``: on a grasp, orientation or segment, the largest point bound below it
  (so MCTS expands the most promising grasp first; costs the point bounds of the subtree).
- ``"first"``: with a via point, once p1 is chosen, the first push's utility
  (:meth:`RobotToolProblem.first_push_bound`), as the planar space does.

With "start", a complete via action's bound is the smaller of its pushes' bounds times
eq. 23's penalty factor at a lower bound of the penalty: the TCP's pose change at the via
point (no IK needed), plus with "first" the joints' change (both exact,
:meth:`RobotToolProblem.via_penalty_bound`).

Without a bound a prefix has bound infinity (nothing cheaper than the reward is known).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from toolcog.augmentation.mcts import Action
from toolcog.planar.space import candidate_layers, layered_children
from toolcog.tooluse.robot_problem import RobotToolProblem

#: The bounds a space can use.
BOUNDS: tuple[str, ...] = ("rack", "cheap", "start", "lookahead", "first")
#: Those used by default: "first" costs a full first push per candidate (for via routes),
#: more than it saves once "start" bounds both pushes (measured in
#: benchmarks/tooluse_augmentation.py --ablation).
DEFAULT_BOUNDS: tuple[str, ...] = ("rack", "cheap", "start", "lookahead")


class RobotToolSpace:
    """Adapter from a RobotToolProblem to the layered space MCTS searches."""

    def __init__(self, problem: RobotToolProblem, bounds: Sequence[str] = DEFAULT_BOUNDS):
        unknown = sorted(set(bounds) - set(BOUNDS))
        if unknown:
            raise ValueError(f"unknown bounds {unknown}; bounds: {', '.join(BOUNDS)}")
        self.problem = problem
        self.bounds = frozenset(bounds)
        self._bounds: dict[Action, float] = {}
        tool = problem.tool.tool2d
        self.depth = 7 if problem.has_via else 4
        candidates = np.array([problem.candidates(2 * g) for g in range(tool.n_grasp)])
        self._segments, self._points = candidate_layers(
            tool, candidates.reshape(tool.n_grasp, tool.n_push)
        )
        self._grasps = sorted(self._segments) if problem.routes else []

    @property
    def empty(self) -> bool:
        """No action at all (no candidate push point, or no route to the target)."""
        return not self._grasps

    def children(self, prefix: Action) -> Sequence[int]:
        return layered_children(
            prefix, self._grasps, self._segments, self._points, len(self.problem.routes)
        )

    def bound(self, prefix: Action) -> float:
        """Upper bound on the reward of any completion of ``prefix`` (see the module doc)."""
        value = self._bounds.get(prefix)
        if value is None:
            value = self._bound(prefix)
            self._bounds[prefix] = value
        return value

    def _bound(self, prefix: Action) -> float:
        problem, layer = self.problem, len(prefix)
        lookahead = "lookahead" in self.bounds
        if layer == 0:
            return math.inf
        if layer < 4 and not lookahead and not (layer >= 2 and "rack" in self.bounds):
            return math.inf
        g = prefix[0]
        if layer == 1:
            return max(self.bound((g, o)) for o in (0, 1))
        go = 2 * g + prefix[1]
        if "rack" in self.bounds and problem.rack_grasp(go).q is None:
            return 0.0
        if not lookahead and layer < 4:
            return math.inf
        if layer < 4:
            return max(self.bound((*prefix, c)) for c in self.children(prefix))
        p1, routes = prefix[3], problem.routes
        if self.depth == 4:
            return self._point(go, p1, routes[0].legs[0])
        if layer < 7 and lookahead:
            vias = range(len(routes)) if layer == 4 else (prefix[4],)
            if all(self._first_push(go, p1, v) == 0.0 for v in vias):
                return 0.0
            return max((self.bound((*prefix, c)) for c in self.children(prefix)), default=0.0)
        if layer == 4:
            return max(self._first_push(go, p1, v) for v in range(len(routes)))
        v = prefix[4]
        first = self._first_push(go, p1, v)
        if layer < 7 or first == 0.0:
            return first
        p2 = prefix[6]
        bound = min(first, self._point(go, p2, routes[v].legs[1]))
        if bound == 0.0 or "start" not in self.bounds:
            return bound
        penalty = problem.via_penalty_bound(go, v, p1, p2, joints="first" in self.bounds)
        return bound * math.exp(-problem.params.beta * penalty)

    def _point(self, go: int, p: int, leg: int) -> float:
        """Bound on one push's utility: its first sample ("start"), or 0 / infinity from
        the checks without IK ("cheap")."""
        problem = self.problem
        if "start" in self.bounds:
            return problem.start_bound(go, p, leg)
        if "cheap" in self.bounds and not problem.cheap_ok(go, p, leg):
            return 0.0
        return math.inf

    def _first_push(self, go: int, p1: int, v: int) -> float:
        """Bound on a via action from its first push: the point bound, and with "first"
        the first push's own utility."""
        bound = self._point(go, p1, self.problem.routes[v].legs[0])
        if bound > 0.0 and "first" in self.bounds:
            bound = min(bound, self.problem.first_push_bound(go, v, p1))
        return bound

    def reward(self, action: Action) -> float:
        return self.problem.utility(self.to_problem_action(action))

    def to_problem_action(self, action: Action) -> tuple[int, ...]:
        """Tree path -> (go, p) or (go, v, p1, p2) as RobotToolProblem.utility takes it."""
        go = 2 * action[0] + action[1]
        if self.depth == 4:
            return (go, action[3])
        return (go, action[4], action[3], action[6])
