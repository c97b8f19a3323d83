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
- ``"first"``: with a via point, once p1 is chosen, the first push's utility
  (:meth:`RobotToolProblem.first_push_bound`), as the planar space does.

Everything else has bound infinity (nothing cheaper than the reward is known).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from toolcog.augmentation.mcts import Action
from toolcog.tooluse.robot_problem import RobotToolProblem

#: The bounds a space can use.
BOUNDS: tuple[str, ...] = ("rack", "cheap", "first")


class RobotToolSpace:
    """Adapter from a RobotToolProblem to the layered space MCTS searches."""

    def __init__(self, problem: RobotToolProblem, bounds: Sequence[str] = BOUNDS):
        unknown = sorted(set(bounds) - set(BOUNDS))
        if unknown:
            raise ValueError(f"unknown bounds {unknown}; bounds: {', '.join(BOUNDS)}")
        self.problem = problem
        self.bounds = frozenset(bounds)
        tool = problem.tool.tool2d
        self.depth = 7 if problem.has_via else 4
        self._points: dict[tuple[int, int], list[int]] = {}
        self._segments: dict[int, list[int]] = {}
        for g in range(tool.n_grasp):
            usable = np.nonzero(problem.candidates(2 * g))[0]
            segments = sorted({int(tool.push_segment[p]) for p in usable})
            if segments:
                self._segments[g] = segments
            for s in segments:
                self._points[(g, s)] = [int(p) for p in usable if tool.push_segment[p] == s]
        self._grasps = sorted(self._segments) if problem.routes else []

    @property
    def empty(self) -> bool:
        """No action at all (no candidate push point, or no route to the target)."""
        return not self._grasps

    def children(self, prefix: Action) -> Sequence[int]:
        layer = len(prefix)
        if layer == 0:
            return self._grasps
        g = prefix[0]
        if layer == 1:
            return (0, 1)
        if layer in (2, 5):
            return self._segments[g]
        if layer in (3, 6):
            return self._points[(g, prefix[layer - 1])]
        return range(len(self.problem.routes))  # layer 4: the via point

    def bound(self, prefix: Action) -> float:
        """Upper bound on the reward of any completion of ``prefix`` (see the module doc)."""
        problem = self.problem
        layer = len(prefix)
        if layer < 2:
            return math.inf
        go = 2 * prefix[0] + prefix[1]
        if "rack" in self.bounds and problem.rack_grasp(go).q is None:
            return 0.0
        if layer < 4:
            return math.inf
        routes = problem.routes
        if "cheap" in self.bounds:
            p1 = prefix[3]
            if layer == 4 and not any(problem.cheap_ok(go, p1, r.legs[0]) for r in routes):
                return 0.0
            if layer >= 5 and not problem.cheap_ok(go, p1, routes[prefix[4]].legs[0]):
                return 0.0
            if layer == 7 and not problem.cheap_ok(go, prefix[6], routes[prefix[4]].legs[1]):
                return 0.0
        if self.depth == 4 or "first" not in self.bounds:
            return math.inf
        vias = range(len(routes)) if layer == 4 else (prefix[4],)
        return max(problem.first_push_bound(go, v, prefix[3]) for v in vias)

    def reward(self, action: Action) -> float:
        return self.problem.utility(self.to_problem_action(action))

    def to_problem_action(self, action: Action) -> tuple[int, ...]:
        """Tree path -> (go, p) or (go, v, p1, p2) as RobotToolProblem.utility takes it."""
        go = 2 * action[0] + action[1]
        if self.depth == 4:
            return (go, action[3])
        return (go, action[4], action[3], action[6])
