"""The part of a tracked push the Picker does when its far end is out of reach."""

from __future__ import annotations

import numpy as np

from toolcog.motion.cartesian_tracking import JointPath
from toolcog.motion.picker import LIFT_CLEAR_STEPS, Picker, tracked_head


def _path(errors: list[float]) -> JointPath:
    n = len(errors)
    e = np.array(errors)
    return JointPath(np.linspace(0.0, 1.0, n), np.zeros((n, 3)), e, np.zeros(n), False)


def test_the_tracked_head_stops_before_the_first_sample_beyond_the_tolerance() -> None:
    head = tracked_head(_path([0.0, 1e-4, 5e-4, 2e-3, 1e-4]), 1e-3)
    assert head is not None and head.success
    assert len(head.times) == 3  # the sample back within tolerance after a bad one is cut
    np.testing.assert_allclose(head.times, [0.0, 0.25, 0.5])


def test_no_head_when_the_start_is_already_out_of_reach() -> None:
    assert tracked_head(_path([0.0, 2e-3, 0.0]), 1e-3) is None
    assert tracked_head(_path([2e-3, 0.0]), 1e-3) is None
    whole = tracked_head(_path([0.0, 0.0]), 1e-3)
    assert whole is not None and len(whole.times) == 2


class _Planner:
    """Says the start collides until the hand has risen ``clear_after`` times."""

    def __init__(self, picker: Picker, clear_after: int) -> None:
        self.picker, self.clear_after = picker, clear_after

    def is_valid(self, q: np.ndarray) -> bool:
        return len(self.picker.rises) >= self.clear_after


def _picker(move_error: str = "") -> Picker:
    picker = object.__new__(Picker)
    picker.rises = []  # type: ignore[attr-defined]
    picker._measured_in_limits = lambda tolerance=0.02: np.zeros(3)  # type: ignore[method-assign]

    def move_by(offset: np.ndarray, allowed: object = (), speed: float = 0.08) -> str:
        picker.rises.append(offset)  # type: ignore[attr-defined]
        return move_error

    picker.move_by = move_by  # type: ignore[method-assign]
    return picker


def test_a_tool_reaching_into_the_table_is_raised_until_the_planner_can_start() -> None:
    picker = _picker()
    assert picker._lift_clear(_Planner(picker, 1), "tool") == ""  # type: ignore[arg-type]
    assert len(picker.rises) == 1  # type: ignore[attr-defined]
    np.testing.assert_allclose(picker.rises[0], [0.0, 0.0, 0.1])  # type: ignore[attr-defined]
    clear = _picker()
    assert clear._lift_clear(_Planner(clear, 0), "tool") == ""  # type: ignore[arg-type]
    assert clear.rises == []  # type: ignore[attr-defined]
    stuck = _picker()
    assert stuck._lift_clear(_Planner(stuck, 9), "tool") == ""  # type: ignore[arg-type]
    assert len(stuck.rises) == LIFT_CLEAR_STEPS  # type: ignore[attr-defined]
    blocked = _picker("no IK path for a straight move")
    why = blocked._lift_clear(_Planner(blocked, 9), "tool")  # type: ignore[arg-type]
    assert why.startswith("lifting the tool clear: no IK path")
