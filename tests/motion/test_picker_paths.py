"""The part of a tracked push the Picker does when its far end is out of reach."""

from __future__ import annotations

import numpy as np

from toolcog.motion.cartesian_tracking import JointPath
from toolcog.motion.picker import tracked_head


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
