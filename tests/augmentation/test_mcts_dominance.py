"""MCTS with dominance pruning (branch and bound): exact, and it stops once proven."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import pytest

from toolcog.augmentation.mcts import Action, mcts


class TightSpace:
    """Depth-3 space (branching 8) with a bound that is exact on complete actions and the
    best completion's reward (times ``slack`` >= 1) on prefixes."""

    depth = 3

    def __init__(self, seed: int, slack: float = 1.0):
        gen = np.random.default_rng(seed)
        self.values = gen.uniform(0.0, 1.0, (8, 8, 8)) * (gen.random((8, 8, 8)) < 0.5)
        self.slack = slack
        self.calls = 0
        self.optimum = float(self.values.max())

    def children(self, prefix: Action) -> Sequence[int]:
        return range(8)

    def reward(self, action: Action) -> float:
        self.calls += 1
        return float(self.values[action])

    def bound(self, prefix: Action) -> float:
        best = float(self.values[prefix].max())
        return best if len(prefix) == self.depth else best * self.slack


@pytest.mark.parametrize("seed", range(5))
def test_dominance_finds_the_optimum_with_few_evaluations(seed: int) -> None:
    plain = TightSpace(seed, slack=1.2)
    pruned = TightSpace(seed, slack=1.2)
    base = mcts(plain, 200, np.random.default_rng(seed))
    result = mcts(pruned, 200, np.random.default_rng(seed), prune_dominated=True)
    assert result.best_reward == pytest.approx(pruned.optimum)
    assert result.evaluations < base.evaluations


def test_exact_bounds_and_greedy_rollouts_close_after_one_evaluation() -> None:
    space = TightSpace(7)
    result = mcts(space, 500, np.random.default_rng(0), prune_dominated=True, greedy_rollouts=True)
    assert result.best_reward == pytest.approx(space.optimum)
    assert result.evaluations == 1
    assert result.simulations < 500  # the root closed: nothing left could beat the best


def test_dominance_never_drops_a_better_action() -> None:
    # Every action beating the reported best would have had a bound above it.
    for seed, slack in itertools.product(range(3), (1.0, 1.5)):
        space = TightSpace(seed, slack)
        result = mcts(space, 50, np.random.default_rng(seed), prune_dominated=True)
        assert result.best_reward == pytest.approx(space.optimum)
