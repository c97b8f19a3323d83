"""The MCTS decision tree of a planar problem (paper eq. 14, and eq. 25 with a via point).

Layers: grasp g, orientation o, segment s, point p — or, with a via point,
g, o, s1, p1, v, s2, p2. Only grasps with a usable push point, segments with a usable
point and points not under the hand are offered.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from toolcog.augmentation.mcts import Action
from toolcog.planar.problem import PlanarProblem
from toolcog.planar.tool2d import Tool2D


def candidate_layers(
    tool: Tool2D, candidates: NDArray[np.bool_]
) -> tuple[dict[int, list[int]], dict[tuple[int, int], list[int]]]:
    """The segments per grasp and the points per (grasp, segment) offered by a layered
    space, from the (G, P) candidate push points of each grasp; grasps without one left out."""
    segments: dict[int, list[int]] = {}
    points: dict[tuple[int, int], list[int]] = {}
    for g in range(tool.n_grasp):
        usable = np.nonzero(candidates[g])[0]
        found = sorted({int(tool.push_segment[p]) for p in usable})
        if found:
            segments[g] = found
        for s in found:
            points[(g, s)] = [int(p) for p in usable if tool.push_segment[p] == s]
    return segments, points


def layered_children(
    prefix: Action,
    grasps: Sequence[int],
    segments: dict[int, list[int]],
    points: dict[tuple[int, int], list[int]],
    n_routes: int,
) -> Sequence[int]:
    """Options at layer ``len(prefix)``: g, o, s, p — or g, o, s1, p1, v, s2, p2."""
    layer = len(prefix)
    if layer == 0:
        return grasps
    g = prefix[0]
    if layer == 1:
        return (0, 1)
    if layer in (2, 5):
        return segments[g]
    if layer in (3, 6):
        return points[(g, prefix[layer - 1])]
    return range(n_routes)  # layer 4: the via point


class PlanarSpace:
    """Adapter from a PlanarProblem to the layered space MCTS searches."""

    def __init__(self, problem: PlanarProblem):
        self.problem = problem
        tool = problem.tool
        self.depth = 7 if problem.has_via else 4
        self._segments, self._points = candidate_layers(tool, ~tool.covered)
        self._grasps = sorted(self._segments) if problem.routes else []

    @property
    def empty(self) -> bool:
        """No action at all (no usable grasp, or no route to the target)."""
        return not self._grasps

    def children(self, prefix: Action) -> Sequence[int]:
        return layered_children(
            prefix, self._grasps, self._segments, self._points, len(self.problem.routes)
        )

    def bound(self, prefix: Action) -> float:
        """Upper bound on the reward of any completion of ``prefix`` (MCTS pruning).

        With a via point, once the first push point is chosen (layer 3), the first push alone
        bounds the action (``PlanarProblem.first_push_utility``; the best over via points
        until ``v`` is chosen). Before that, and for direct routes, nothing cheaper than the
        reward itself is known: the bound is infinite.
        """
        if self.depth == 4 or len(prefix) < 4:
            return math.inf
        go, p1 = 2 * prefix[0] + prefix[1], prefix[3]
        routes = range(len(self.problem.routes)) if len(prefix) == 4 else (prefix[4],)
        first = max(float(self.problem.first_push_utility(go, v)[p1]) for v in routes)
        if len(prefix) < self.depth:
            return first
        second = float(self.problem.push_utility(go, prefix[4], 1)[prefix[6]])
        return min(first, second)

    def reward(self, action: Action) -> float:
        return self.problem.utility(self.to_problem_action(action))

    def to_problem_action(self, action: Action) -> tuple[int, ...]:
        """Tree path -> (go, p) or (go, v, p1, p2) as PlanarProblem.utility takes it."""
        go = 2 * action[0] + action[1]
        if self.depth == 4:
            return (go, action[3])
        return (go, action[4], action[3], action[6])
