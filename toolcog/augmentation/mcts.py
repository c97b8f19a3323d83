"""Monte Carlo Tree Search with UCT over a layered action space (paper Alg. 3 and 5).

The space is a tree of decisions (e.g. grasp, orientation, segment, point): ``children``
lists the options after a prefix and ``reward`` scores a complete action. Each simulation
descends by UCT while every child of a node has been tried, expands one untried child,
completes the action at random, evaluates it (once: rewards are cached, so revisits cost
nothing) and backs the reward up the visited path. The best complete action seen wins.

An addition to plain UCT, exact (it never drops an action that could win): *bounds*.
A space may also offer ``bound(prefix)``: an upper bound on the reward of every
completion of a prefix (or of a complete action), cheaper than a reward (e.g. the first push
of a two-push action checked alone). Children whose bound is 0 are pruned, the others are
expanded highest bound first, and rollouts only pick children with a positive bound.

A subtree is *closed* once nothing in it is left to learn: every action in it has been
evaluated, or bounds pruned it whole. Selection never descends into a closed subtree, so a
simulation never repeats an evaluated action while others are open, and the search stops
when the root is closed. With bounds, this is what lets 3200 simulations find the optimum
on sparse spaces (Task 2 of the planar experiment: 0.1% of actions feasible); max or mixed
backups and progressive widening did not (measured in ``docs/deviations.md``).

Opt-in, also exact: *dominance* (``prune_dominated``). A child whose bound is no higher
than the best reward found so far cannot hold a better action: it is closed as soon as
that is known, and rollouts leave it out. With tight bounds (the full-robot problem's
first-sample bound, :mod:`toolcog.tooluse.robot_space`) this turns the search into
branch and bound: it stops, its best proven optimal, once every subtree is evaluated or
dominated. ``greedy_rollouts`` completes a prefix by its highest-bound children instead
of uniformly at random (ties broken at random).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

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


@runtime_checkable
class BoundedSpace(LayeredSpace, Protocol):
    """A layered space that can bound the reward of a prefix's completions."""

    def bound(self, prefix: Action) -> float:
        """Upper bound (>= 0) on the reward of every completion of ``prefix``; 0 when none
        of them is feasible. Also asked of complete actions, before their reward: there a
        cheaper partial check (e.g. one push of two) that can skip the reward."""
        ...


@dataclass
class _Node:
    prefix: Action
    options: tuple[int, ...]
    untried: list[int]
    visits: NDArray[np.float64] = field(init=False)
    value: NDArray[np.float64] = field(init=False)
    closed: NDArray[np.bool_] = field(init=False)
    kids: list[_Node | None] = field(init=False)
    total: int = 0
    bounds: NDArray[np.float64] | None = None  # children's bounds, with dominance pruning

    def __post_init__(self) -> None:
        self.visits = np.zeros(len(self.options))
        self.value = np.zeros(len(self.options))
        self.closed = np.zeros(len(self.options), dtype=bool)
        self.kids = [None] * len(self.options)

    @property
    def is_closed(self) -> bool:
        """Every child closed: each action below was evaluated or pruned by its bound."""
        return not self.untried and bool(self.closed.all())


@dataclass(frozen=True)
class SearchResult:
    """Outcome of a search: the best action (None if nothing feasible) and what was seen.

    rewards: every distinct complete action evaluated and its reward; evaluations: their
    number (each costs one reward evaluation; revisits are free); simulations: those run
    (fewer than asked when the whole tree was closed); bounds: bound evaluations.
    """

    best_action: Action | None
    best_reward: float
    rewards: dict[Action, float]
    evaluations: int
    simulations: int
    bounds: int = 0

    @property
    def n_solutions(self) -> int:
        """Distinct feasible actions visited."""
        return sum(1 for r in self.rewards.values() if r > 0.0)


class _Tree:
    """The search state: the space, its caches and the random generator."""

    def __init__(
        self,
        space: LayeredSpace,
        rng: np.random.Generator,
        exploration: float,
        prune_dominated: bool = False,
        greedy_rollouts: bool = False,
    ):
        self.space = space
        self.rng = rng
        self.exploration = exploration
        self.bound_fn = space.bound if isinstance(space, BoundedSpace) else None
        self.prune = prune_dominated and self.bound_fn is not None
        self.greedy = greedy_rollouts and self.bound_fn is not None
        self.best = 0.0  # best reward so far: children bounded at or below it are dominated
        self.bounds: dict[Action, float] = {}
        self.rewards: dict[Action, float] = {}
        self._live: dict[Action, tuple[int, ...]] = {}

    def bound(self, prefix: Action) -> float:
        value = self.bounds.get(prefix)
        if value is None:
            assert self.bound_fn is not None
            value = float(self.bound_fn(prefix))
            self.bounds[prefix] = value
        return value

    def options(self, prefix: Action) -> list[int]:
        """The children worth trying after ``prefix``, in random order (bounded spaces:
        those with a positive bound, lowest bound first so that ``pop`` takes the highest)."""
        if len(prefix) >= self.space.depth:
            return []
        options = [int(o) for o in self.space.children(prefix)]
        order = self.rng.permutation(len(options))
        options = [options[i] for i in order]
        if self.bound_fn is None:
            return options
        scored = [(self.bound((*prefix, o)), o) for o in options]
        return [o for b, o in sorted(scored, key=lambda bo: bo[0]) if b > 0.0]

    def live_children(self, prefix: Action) -> tuple[int, ...]:
        """Children of ``prefix`` with a positive bound (bounded spaces), cached."""
        live = self._live.get(prefix)
        if live is None:
            live = tuple(
                int(o) for o in self.space.children(prefix) if self.bound((*prefix, int(o))) > 0.0
            )
            self._live[prefix] = live
        return live

    def new_node(self, prefix: Action) -> _Node:
        options = self.options(prefix)
        node = _Node(prefix, tuple(options), list(range(len(options))))
        if self.prune:
            node.bounds = np.array([self.bound((*prefix, o)) for o in options])
        return node

    def close_dominated(self, node: _Node) -> None:
        """Close the children of ``node`` that cannot beat the best reward so far (and
        drop them from its untried list)."""
        if not self.prune or node.bounds is None:
            return
        dominated = node.bounds <= self.best
        node.closed |= dominated
        node.untried = [i for i in node.untried if not dominated[i]]

    def reward(self, action: Action) -> float:
        reward = self.rewards.get(action)
        if reward is None:
            reward = float(self.space.reward(action))
            self.rewards[action] = reward
        return reward


def mcts(
    space: LayeredSpace,
    n_simulations: int,
    rng: np.random.Generator,
    exploration: float = math.sqrt(2.0),
    progress: Callable[[int], None] | None = None,
    *,
    prune_dominated: bool = False,
    greedy_rollouts: bool = False,
) -> SearchResult:
    """Run up to ``n_simulations`` of UCT search over ``space``; randomness only from ``rng``.

    ``prune_dominated`` and ``greedy_rollouts`` (bounded spaces only): see the module doc.
    """
    if n_simulations < 1:
        raise ValueError(f"n_simulations must be >= 1, got {n_simulations}")
    tree = _Tree(space, rng, exploration, prune_dominated, greedy_rollouts)
    root = tree.new_node(())
    best_action: Action | None = None
    best_reward = 0.0
    simulations = 0
    while simulations < n_simulations and not root.is_closed:
        path, leaf = _select_and_expand(tree, root)
        if not path and root.is_closed:
            break  # dominance closed the last open subtree
        action = _rollout(tree, leaf.prefix)
        reward = tree.reward(action) if action is not None else 0.0
        if reward > best_reward:
            best_reward, best_action = reward, action
            tree.best = reward
        _backup(path, reward, leaf, space.depth)
        simulations += 1
        if progress is not None:
            progress(simulations)
    return SearchResult(
        best_action, best_reward, tree.rewards, len(tree.rewards), simulations, len(tree.bounds)
    )


def _select_and_expand(tree: _Tree, root: _Node) -> tuple[list[tuple[_Node, int]], _Node]:
    """Descend by UCT (over open children) to a node with an untried child, expand it;
    return the path and the node reached. With dominance pruning a node whose children
    all turn out closed is closed in its parent and the descent starts again."""
    while True:
        node = root
        path: list[tuple[_Node, int]] = []
        tree.close_dominated(node)
        while len(node.prefix) < tree.space.depth and node.options and not node.is_closed:
            if node.untried:
                index = node.untried.pop()
            else:
                mean = node.value / np.maximum(node.visits, 1.0)
                bonus = tree.exploration * np.sqrt(
                    math.log(max(node.total, 1)) / np.maximum(node.visits, 1.0)
                )
                index = int(np.argmax(np.where(node.closed, -np.inf, mean + bonus)))
            path.append((node, index))
            child = node.kids[index]
            expanded = child is None
            if child is None:
                child = tree.new_node((*node.prefix, node.options[index]))
                node.kids[index] = child
            node = child
            if expanded:
                return path, node
            tree.close_dominated(node)
        if not tree.prune or not path or not node.is_closed or len(node.prefix) == tree.space.depth:
            return path, node
        _close_path(path)
        if root.is_closed:
            return [], root


def _close_path(path: list[tuple[_Node, int]]) -> None:
    """Close the last step of ``path`` and every ancestor left with nothing open."""
    for node, index in reversed(path):
        node.closed[index] = True
        if not node.is_closed:
            return


def _rollout(tree: _Tree, prefix: Action) -> Action | None:
    """Complete ``prefix`` with uniformly random choices (among children with a positive
    bound, on a bounded space); None when a prefix has no such child."""
    space = tree.space
    action = prefix
    while len(action) < space.depth:
        if tree.bound_fn is not None:
            options: Sequence[int] = tree.live_children(action)
            if tree.prune:
                options = [o for o in options if tree.bound((*action, o)) > tree.best]
            if not options:
                return None
            if tree.greedy:
                scores = np.array([tree.bound((*action, o)) for o in options])
                top = np.flatnonzero(scores == scores.max())
                action = (*action, int(options[int(top[int(tree.rng.random() * len(top))])]))
                continue
        else:
            options = space.children(action)
        # rng.random() is several times cheaper than rng.integers() per call
        action = (*action, int(options[int(tree.rng.random() * len(options))]))
    return action


def _backup(path: list[tuple[_Node, int]], reward: float, leaf: _Node, depth: int) -> None:
    """Add the reward to the visited path and close the subtrees with nothing left open.

    A complete action reached by selection is closed (its reward is known); a node expanded
    at the leaf is closed only if bounds pruned all its children (the rollout below it was
    one sample of an open subtree)."""
    closed = len(leaf.prefix) == depth or leaf.is_closed
    for node, index in reversed(path):
        node.visits[index] += 1.0
        node.value[index] += reward
        node.total += 1
        if closed:
            node.closed[index] = True
            closed = node.is_closed
