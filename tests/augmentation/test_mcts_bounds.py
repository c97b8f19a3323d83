"""MCTS on spaces that bound their prefixes: pruning is exact and finds sparse optima."""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Sequence

import numpy as np
import pytest

from toolcog.augmentation.mcts import Action, BoundedSpace, mcts


class SparseSpace:
    """Depth-4 space (branching 12) where a leaf is feasible only if its first two choices
    are "good" (about 4% of the pairs) and its last two are too (about 4%): ~0.2% feasible,
    like the planar Task 2. ``bound`` knows the first half; the reward knows everything."""

    depth = 4

    def __init__(self, seed: int, with_bound: bool = True):
        gen = np.random.default_rng(seed)
        self.good_first = gen.random((12, 12)) < 0.04
        self.good_second = gen.random((12, 12)) < 0.04
        self.good_first[gen.integers(12), gen.integers(12)] = True  # at least one each
        self.good_second[gen.integers(12), gen.integers(12)] = True
        self.value_first = gen.uniform(0.2, 1.0, (12, 12))
        self.value_second = gen.uniform(0.2, 1.0, (12, 12))
        self.with_bound = with_bound
        self.calls: Counter[Action] = Counter()
        values = {a: self._value(a) for a in itertools.product(range(12), repeat=4)}
        self.optimum_value = max(values.values())

    def children(self, prefix: Action) -> Sequence[int]:
        return range(12)

    def _value(self, a: Action) -> float:
        if not (self.good_first[a[0], a[1]] and self.good_second[a[2], a[3]]):
            return 0.0
        return float(self.value_first[a[0], a[1]] * self.value_second[a[2], a[3]])

    def reward(self, action: Action) -> float:
        self.calls[action] += 1
        return self._value(action)

    def bound(self, prefix: Action) -> float:
        if len(prefix) < 2:
            return float("inf")
        return float(self.value_first[prefix[0], prefix[1]] * self.good_first[prefix[0], prefix[1]])


class UnboundedSparse:
    """The same space without ``bound`` (plain UCT)."""

    def __init__(self, inner: SparseSpace):
        self.inner = inner
        self.depth = inner.depth

    def children(self, prefix: Action) -> Sequence[int]:
        return self.inner.children(prefix)

    def reward(self, action: Action) -> float:
        return self.inner.reward(action)


def test_a_space_with_bound_is_recognised() -> None:
    space = SparseSpace(0)
    assert isinstance(space, BoundedSpace)
    assert not isinstance(UnboundedSparse(space), BoundedSpace)


@pytest.mark.parametrize("space_seed", range(10))
def test_bounds_find_the_sparse_optimum(space_seed: int) -> None:
    space = SparseSpace(space_seed)
    result = mcts(space, 1500, np.random.default_rng(space_seed))
    assert result.best_reward == pytest.approx(space.optimum_value)
    assert result.bounds > 0


def test_pruned_prefixes_are_never_evaluated() -> None:
    space = SparseSpace(3)
    mcts(space, 1500, np.random.default_rng(0))
    assert space.calls, "the search evaluated nothing"
    for action in space.calls:
        assert space.good_first[action[0], action[1]], f"{action} starts with a pruned prefix"


def test_plain_uct_misses_what_the_bound_finds() -> None:
    # The reason bounds exist: the same budget without them rarely hits the 0.2% feasible.
    hits_plain = 0
    hits_bound = 0
    for seed in range(10):
        space = SparseSpace(seed)
        plain = mcts(UnboundedSparse(space), 1500, np.random.default_rng(seed))
        bound = mcts(space, 1500, np.random.default_rng(seed))
        hits_plain += plain.best_reward >= 0.99 * space.optimum_value
        hits_bound += bound.best_reward >= 0.99 * space.optimum_value
    assert hits_bound == 10
    assert hits_plain < hits_bound


def test_a_space_pruned_whole_stops_early_with_nothing() -> None:
    space = SparseSpace(1)
    space.good_first[:] = False
    result = mcts(space, 500, np.random.default_rng(0))
    assert result.best_action is None
    assert result.evaluations == 0
    assert result.simulations < 500
