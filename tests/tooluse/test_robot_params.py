"""The full-robot augmentation's parameters refuse what they cannot mean."""

from __future__ import annotations

import pytest

from toolcog.errors import ToolcogError
from toolcog.tooluse.robot_params import ToolUseParams


def test_farther_via_pairs_must_lie_beyond_the_first_and_increase() -> None:
    assert ToolUseParams().farther_vias == (1.6, 2.0)
    assert ToolUseParams(farther_vias=()).farther_vias == ()
    for bad in ((1.2,), (1.3,), (2.0, 1.6)):
        with pytest.raises(ToolcogError, match="farther_vias"):
            ToolUseParams(farther_vias=bad)
    with pytest.raises(ToolcogError, match="via_distance"):
        ToolUseParams(via_distance=1.0)
