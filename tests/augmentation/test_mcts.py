"""UCT search over a layered action space (paper Alg. 3 and 5) on small synthetic spaces."""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pytest

from toolcog.augmentation.mcts import Action, mcts


class SyntheticSpace:
    """A layered space whose branching depends on the prefix, with a deterministic reward.

    Rewards are 0 (infeasible) on about a third of the leaves; elsewhere the mean of per-layer
    scores, in (0, 1] like the planar utilities, with one clear best leaf, ``optimum``. Every
    call of ``reward`` is counted.
    """

    def __init__(self, branching: Sequence[int], seed: int, infeasible: float = 0.35):
        self.depth = len(branching)
        self.branching = list(branching)
        gen = np.random.default_rng(seed)
        width = max(branching) + 3
        self.scores = gen.uniform(0.0, 1.0, (self.depth, width, width))
        self.infeasible = infeasible
        self.calls: Counter[Action] = Counter()
        self.leaves = list(self._all_leaves(()))
        values = {leaf: self._value(leaf) for leaf in self.leaves}
        ranked = sorted(values, key=values.__getitem__, reverse=True)
        self.optimum = ranked[0]
        self.optimum_value = values[self.optimum]
        assert values[ranked[1]] < self.optimum_value - 1e-6  # one known optimum

    def children(self, prefix: Action) -> Sequence[int]:
        layer = len(prefix)
        n = self.branching[layer] - (sum(prefix) % 2)  # uneven branching, as in the planar tree
        return list(range(n))

    def _all_leaves(self, prefix: Action) -> list[Action]:
        if len(prefix) == self.depth:
            return [prefix]
        return [leaf for c in self.children(prefix) for leaf in self._all_leaves((*prefix, c))]

    def _value(self, action: Action) -> float:
        if (hash_of(action) % 1000) / 1000 < self.infeasible:
            return 0.0
        previous = 0
        total = 0.0
        for layer, choice in enumerate(action):
            total += self.scores[layer, previous, choice]
            previous = choice
        return 0.01 + 0.99 * total / self.depth  # in (0, 1], as UCB1 assumes

    def reward(self, action: Action) -> float:
        assert len(action) == self.depth
        self.calls[action] += 1
        return self._value(action)


def hash_of(action: Action) -> int:
    """A fixed hash (Python's hash of tuples is fine, but spelt out for clarity)."""
    value = 17
    for a in action:
        value = (value * 1000003 + a * 7919 + 1) % 2_147_483_647
    return value


# A contiguous range of spaces, each searched with three generators: 120 runs of 400
# simulations over 519 leaves (a search never evaluates an action twice, so a budget above 519
# would enumerate the space). Measured (2026-12, this code): on spaces 100-139, 92 of 120 runs
# (76.7 %) find the exact optimum, 116 (96.7 %) come within 5 % of it, the worst reaches 0.869
# of it, and a run evaluates 61 % of the leaves (62 % at most); on spaces 0-199 (600 runs) the
# same figures are 81.7 %, 97.2 %, 0.869 and 61 %. UCT at this budget is a good search, not an
# exact one: the test claims the rates, with a little margin, not every run.
SPACE_SEEDS = range(100, 140)
SEARCH_SEEDS = (0, 1, 2)
BUDGET = 400


@dataclass(frozen=True)
class Run:
    space_seed: int
    seed: int
    exact: bool  # the known optimum, with its reward
    ratio: float  # best reward found / optimum reward
    evaluated: float  # fraction of the space's leaves evaluated


@pytest.fixture(scope="module")
def runs() -> list[Run]:
    found = []
    for space_seed in SPACE_SEEDS:
        space = SyntheticSpace([6, 5, 6, 4], seed=space_seed)
        assert len(space.leaves) == 519
        for seed in SEARCH_SEEDS:
            result = mcts(space, BUDGET, np.random.default_rng(seed))
            exact = result.best_action == space.optimum
            if exact:
                assert result.best_reward == pytest.approx(space.optimum_value)
            found.append(
                Run(
                    space_seed,
                    seed,
                    exact,
                    result.best_reward / space.optimum_value,
                    result.evaluations / len(space.leaves),
                )
            )
    return found


def test_finds_the_known_optimum_in_most_runs(runs: list[Run]) -> None:
    missed = [(r.space_seed, r.seed, round(r.ratio, 3)) for r in runs if not r.exact]
    assert len(runs) == 120
    assert sum(r.exact for r in runs) >= 0.72 * len(runs), f"missed: {missed}"


def test_comes_close_to_the_optimum_when_it_misses(runs: list[Run]) -> None:
    assert sum(r.ratio >= 0.95 for r in runs) >= 0.93 * len(runs)
    assert min(r.ratio for r in runs) >= 0.85
    assert max(r.ratio for r in runs) <= 1.0 + 1e-12  # never better than the optimum


def test_searches_without_enumerating_the_space(runs: list[Run]) -> None:
    # About 315 of 519 leaves evaluated per run (400 simulations; some rollouts end on an
    # action already evaluated); never all of them.
    assert np.mean([r.evaluated for r in runs]) < 0.7
    assert max(r.evaluated for r in runs) < BUDGET / 519


def test_depth_three_space() -> None:
    space = SyntheticSpace([8, 7, 6], seed=7)
    result = mcts(space, 500, np.random.default_rng(1))
    assert result.best_action == space.optimum


def test_same_seed_same_result_and_different_seed_different_search() -> None:
    space = SyntheticSpace([6, 5, 6, 4], seed=11)
    first = mcts(space, 300, np.random.default_rng(42))
    again = mcts(space, 300, np.random.default_rng(42))
    other = mcts(space, 300, np.random.default_rng(43))
    assert first.best_action == again.best_action
    assert first.rewards == again.rewards
    assert list(first.rewards) == list(again.rewards)  # same visiting order
    assert first.evaluations == again.evaluations
    assert list(other.rewards) != list(first.rewards)


def test_revisits_are_cached_and_counted() -> None:
    space = SyntheticSpace([3, 3, 3, 2], seed=5)  # a few dozen leaves, far fewer than simulations
    n_leaves = len(space.leaves)
    result = mcts(space, 400, np.random.default_rng(0))
    # Every subtree closes once evaluated, so the search stops when the whole space is known.
    assert result.simulations < 400
    assert result.evaluations == n_leaves
    assert sum(space.calls.values()) == result.evaluations == len(result.rewards)
    assert max(space.calls.values()) == 1  # never the same leaf twice
    assert result.evaluations <= n_leaves
    assert set(result.rewards) <= set(space.leaves)
    for action, reward in result.rewards.items():
        assert reward == space._value(action)
    assert result.best_reward == max(result.rewards.values())
    assert result.n_solutions == sum(1 for r in result.rewards.values() if r > 0)
    # With far more simulations than leaves, the small space is covered and solved.
    assert result.best_action == space.optimum


def test_every_visited_action_is_a_leaf_of_the_space() -> None:
    space = SyntheticSpace([4, 3, 5], seed=3)
    result = mcts(space, 200, np.random.default_rng(9))
    leaves = set(space.leaves)
    assert all(action in leaves for action in result.rewards)


def test_nothing_feasible_gives_no_best_action() -> None:
    space = SyntheticSpace([3, 3, 3], seed=1)
    space.infeasible = 1.0  # every leaf scores 0
    result = mcts(space, 50, np.random.default_rng(0))
    assert result.best_action is None
    assert result.best_reward == 0.0
    assert result.n_solutions == 0
    assert result.evaluations > 0


def test_progress_is_reported_per_simulation() -> None:
    space = SyntheticSpace([3, 3], seed=2)
    seen: list[int] = []
    result = mcts(space, 25, np.random.default_rng(0), progress=seen.append)
    assert seen == list(range(1, result.simulations + 1))
    assert result.simulations >= result.evaluations == len(space.leaves)


@pytest.mark.parametrize("n", [0, -1, -100])
def test_non_positive_simulation_count_raises(n: int) -> None:
    space = SyntheticSpace([3, 3], seed=2)
    with pytest.raises(ValueError, match="n_simulations"):
        mcts(space, n, np.random.default_rng(0))


def test_all_leaves_enumeration_matches_children() -> None:
    # Guards the test space itself: enumerate() and children() agree.
    space = SyntheticSpace([3, 4, 2], seed=0)
    brute = [
        (a, b, c)
        for a, b, c in itertools.product(range(3), range(4), range(2))
        if b < len(space.children((a,))) and c < len(space.children((a, b)))
    ]
    assert sorted(space.leaves) == sorted(brute)
