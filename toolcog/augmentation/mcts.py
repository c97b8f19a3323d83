"""Monte Carlo Tree Search with UCT over a layered action space (paper Alg. 3 and 5).

The space is a tree of decisions (e.g. grasp, orientation, segment, point): ``children``
lists the options after a prefix and ``reward`` scores a complete action. Each simulation
descends by UCT while every child of a node has been tried, expands one untried child,
completes the action at random, evaluates it (once: rewards are cached, so revisits cost
nothing) and backs the reward up the visited path. The best complete action seen wins.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

Action = tuple[int, ...]


class LayeredSpace(Protocol):
    """A tree-structured action space of fixed ``depth``."""

    depth: int

    def children(self, prefix: Action) -> Sequence[int]:
        """Options at layer ``len(prefix)``; never empty for a prefix the space produced."""
        ...

    def reward(self, action: Action) -> float:
        """Reward (>= 0, 0 = infeasible) of a complete action of length ``depth``."""
        ...


@dataclass
class _Node:
    prefix: Action
    options: tuple[int, ...]
    untried: list[int]
    visits: NDArray[np.float64] = field(init=False)
    value: NDArray[np.float64] = field(init=False)
    kids: list[_Node | None] = field(init=False)
    total: int = 0

    def __post_init__(self) -> None:
        self.visits = np.zeros(len(self.options))
        self.value = np.zeros(len(self.options))
        self.kids = [None] * len(self.options)


@dataclass(frozen=True)
class SearchResult:
    """Outcome of a search: the best action (None if nothing feasible) and what was seen.

    rewards: every distinct complete action evaluated and its reward; evaluations: their
    number (each costs one reward evaluation; revisits are free).
    """

    best_action: Action | None
    best_reward: float
    rewards: dict[Action, float]
    evaluations: int
    simulations: int

    @property
    def n_solutions(self) -> int:
        """Distinct feasible actions visited."""
        return sum(1 for r in self.rewards.values() if r > 0.0)


def mcts(
    space: LayeredSpace,
    n_simulations: int,
    rng: np.random.Generator,
    exploration: float = math.sqrt(2.0),
    progress: Callable[[int], None] | None = None,
) -> SearchResult:
    """Run ``n_simulations`` of UCT search over ``space``; randomness only from ``rng``."""
    if n_simulations < 1:
        raise ValueError(f"n_simulations must be >= 1, got {n_simulations}")
    cache: dict[Action, float] = {}
    root = _new_node(space, (), rng)
    best_action: Action | None = None
    best_reward = 0.0
    for sim in range(n_simulations):
        path, leaf_prefix = _select_and_expand(space, root, rng, exploration)
        action = _rollout(space, leaf_prefix, rng)
        reward = cache.get(action)
        if reward is None:
            reward = float(space.reward(action))
            cache[action] = reward
        if reward > best_reward:
            best_reward, best_action = reward, action
        for node, index in path:
            node.visits[index] += 1.0
            node.value[index] += reward
            node.total += 1
        if progress is not None:
            progress(sim + 1)
    return SearchResult(best_action, best_reward, cache, len(cache), n_simulations)


def _new_node(space: LayeredSpace, prefix: Action, rng: np.random.Generator) -> _Node:
    options = tuple(int(o) for o in space.children(prefix)) if len(prefix) < space.depth else ()
    untried = rng.permutation(len(options)).tolist()
    return _Node(prefix, options, untried)


def _select_and_expand(
    space: LayeredSpace, root: _Node, rng: np.random.Generator, exploration: float
) -> tuple[list[tuple[_Node, int]], Action]:
    """Descend by UCT to a node with an untried child, expand it; return the path and prefix."""
    node = root
    path: list[tuple[_Node, int]] = []
    while len(node.prefix) < space.depth:
        if node.untried:
            index = node.untried.pop()
        else:
            mean = node.value / node.visits
            bonus = exploration * np.sqrt(math.log(node.total) / node.visits)
            index = int(np.argmax(mean + bonus))
        path.append((node, index))
        child = node.kids[index]
        expanded = child is None
        if child is None:
            child = _new_node(space, (*node.prefix, node.options[index]), rng)
            node.kids[index] = child
        node = child
        if expanded:
            break
    return path, node.prefix


def _rollout(space: LayeredSpace, prefix: Action, rng: np.random.Generator) -> Action:
    """Complete ``prefix`` with uniformly random choices."""
    action = prefix
    while len(action) < space.depth:
        options = space.children(action)
        # rng.random() is several times cheaper than rng.integers() per call
        action = (*action, int(options[int(rng.random() * len(options))]))
    return action
