"""Parameter checks name the owner, the field and the value."""

from __future__ import annotations

import math

import pytest

from toolcog.errors import ToolcogError
from toolcog.motion.task_controllers import MotionParams
from toolcog.perception.match_params import MatchParams
from toolcog.validation import (
    require_at_least,
    require_fraction,
    require_non_negative,
    require_positive,
)


def test_good_values_pass() -> None:
    require_positive("x", a=1e-9, b=3.0)
    require_non_negative("x", a=0.0, b=math.inf)
    require_at_least("x", 1, n=1)
    require_fraction("x", "f", 0.0)
    require_fraction("x", "f", 1.0, open_at_zero=True)


@pytest.mark.parametrize(
    ("check", "message"),
    [
        (lambda: require_positive("motion", speed=0.0), "motion speed must be positive, got 0.0"),
        (lambda: require_positive("m", a=1.0, b=math.nan), "m b must be positive, got nan"),
        (lambda: require_positive("m", a=math.inf), "m a must be positive"),
        (lambda: require_non_negative("m", hold=-1.0), "m hold must be >= 0, got -1.0"),
        (lambda: require_non_negative("m", hold=math.nan), "m hold must be >= 0"),
        (lambda: require_at_least("d", 1, bins=0), "d bins must be at least 1, got 0"),
        (lambda: require_fraction("d", "f", 1.5), r"d f must be in \[0, 1\], got 1.5"),
        (lambda: require_fraction("d", "f", 0.0, open_at_zero=True), r"d f must be in \(0, 1\]"),
    ],
)
def test_bad_values_are_named(check, message: str) -> None:
    with pytest.raises(ToolcogError, match=message):
        check()


def test_parameter_classes_use_them() -> None:
    with pytest.raises(ToolcogError, match="detection parameter alpha_bins must be at least 1"):
        MatchParams(alpha_bins=0)
    with pytest.raises(ToolcogError, match="detection parameter acceptance must be in"):
        MatchParams(acceptance=0.0)
    with pytest.raises(ToolcogError, match="motion settle must be >= 0"):
        MotionParams(settle=-0.1)
