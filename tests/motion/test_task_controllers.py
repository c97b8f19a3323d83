"""The task controllers' Cartesian motions."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.motion.task_controllers import (
    TASK_DIRECTIONS,
    MotionParams,
    check_task,
    plan_lift,
    plan_push,
    touch_rotation,
)


@pytest.mark.parametrize("direction", list(TASK_DIRECTIONS.values()))
def test_touch_rotation_points_z_along_the_task(direction):
    r = touch_rotation(direction)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(r[:, 2], direction)


def test_push_meets_the_object_and_moves_it_the_distance():
    body = np.array([[0.0, 0.0, 0.0], [-0.05, 0.0, -0.01], [0.05, 0.0, -0.01]])  # touch frame
    params = MotionParams(speed=0.1, approach_clearance=0.02, table_clearance=0.003, settle=0.1)
    m = plan_push((1, 0, 0), (0.8, 0.1, 0.75), 0.03, 0.04, 0.72, body, 0.1, params)
    # At the object's heights only the low point (1 cm behind the origin along the push)
    # is on the body; it starts 2 cm before the face, the origin 1 cm ahead of it.
    np.testing.assert_allclose(m.start, [0.8 - 0.03 - 0.02 + 0.01, 0.1, m.start[2]])
    assert m.end[0] - m.start[0] == pytest.approx(0.12)
    # Lowest body point at x=-0.05 is 0.05 below the origin: origin >= 0.053 above the table.
    assert m.start[2] == pytest.approx(0.72 + 0.053)
    assert m.duration == pytest.approx(1.2 + 0.1)
    assert m.progress(0.0) == 0.0 and m.progress(m.duration) == 1.0
    mid = m.pose_at(m.hold + m.move / 2)
    np.testing.assert_allclose(mid.translation, (m.start + m.end) / 2, atol=1e-12)
    T_touch_body = SE3.from_translation([0, 0, -0.1])
    np.testing.assert_allclose(m.body_pose_at(0.0, T_touch_body).translation, m.start - [0.1, 0, 0])


def test_push_runs_at_the_height_asked_for_unless_the_body_would_touch_the_table():
    body = np.array([[0.0, 0.0, 0.0], [-0.01, 0.0, 0.0], [0.01, 0.0, 0.0]])  # a thin tool
    params = MotionParams(table_clearance=0.01)
    middle = plan_push((1, 0, 0), (0.8, 0.1, 0.75), 0.04, 0.1, 0.7, body, 0.1, params)
    assert middle.start[2] == pytest.approx(0.7 + 0.05)  # the object's mid-height
    low = plan_push((1, 0, 0), (0.8, 0.1, 0.75), 0.04, 0.1, 0.7, body, 0.1, params, height=0.03)
    assert low.start[2] == pytest.approx(0.7 + 0.03)
    floor = plan_push((1, 0, 0), (0.8, 0.1, 0.75), 0.04, 0.1, 0.7, body, 0.1, params, height=0.0)
    assert floor.start[2] == pytest.approx(0.7 + 0.02)  # 1 cm below the origin, 1 cm clear
    with pytest.raises(ToolcogError, match="height above the table must be finite"):
        plan_push((1, 0, 0), (0.8, 0.1, 0.75), 0.04, 0.1, 0.7, body, 0.1, params, height=np.nan)


def test_lift_goes_straight_up():
    m = plan_lift((0.7, -0.2, 1.0), 0.1, MotionParams(speed=0.2, hold=0.3))
    np.testing.assert_allclose(m.end - m.start, [0, 0, 0.1])
    np.testing.assert_allclose(m.rotation[:, 2], [0, 0, 1])
    np.testing.assert_allclose(m.pose_at(0.29).translation, m.start)


def test_bad_input():
    with pytest.raises(ToolcogError, match="tasks: push-forward"):
        check_task("push-up")
    with pytest.raises(ToolcogError, match="horizontal"):
        plan_push((0, 0, 1), (0, 0, 0), 0.01, 0.02, 0.7, np.zeros((1, 3)), 0.1, MotionParams())
    with pytest.raises(ToolcogError):
        touch_rotation((0, 0, 0))
    with pytest.raises(ToolcogError):
        MotionParams(speed=0.0)
    with pytest.raises(ToolcogError, match="points on the moving body"):
        plan_push(
            (1, 0, 0), (0.8, 0, 0.75), 0.02, 0.04, 0.72, np.zeros((0, 3)), 0.1, MotionParams()
        )
