"""Damped-least-squares IK: round trips on planar3 and the Panda, unreachable targets."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from toolcog.kinematics.ik import solve_ik
from toolcog.kinematics.kinematics import forward_kinematics, within_limits
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import RobotModel

from .conftest import PANDA_HOME


def pose_errors(T: SE3, target: SE3) -> tuple[float, float]:
    position = float(np.linalg.norm(T.translation - target.translation))
    rotation = float(np.linalg.norm(pin.log3(target.rotation @ T.rotation.T)))
    return position, rotation


@pytest.mark.parametrize(("which", "frame"), [("planar3", "ee"), ("panda", "panda_hand")])
def test_round_trip(
    which: str, frame: str, request: pytest.FixtureRequest, rng: np.random.Generator
) -> None:
    robot: RobotModel = request.getfixturevalue(which)
    q_start = PANDA_HOME if which == "panda" else np.zeros(3)
    for _ in range(10):
        q_true = rng.uniform(robot.lower, robot.upper)
        target = forward_kinematics(robot, q_true, frame)
        result = solve_ik(robot, frame, target, q_start, rng=rng, restarts=10)
        assert result.success
        assert within_limits(robot, result.q)
        position, rotation = pose_errors(forward_kinematics(robot, result.q, frame), target)
        assert position < 1e-4 and rotation < 1e-4
        assert result.position_error == pytest.approx(position, abs=1e-12)
        assert result.iterations >= 1


def test_position_only_ignores_orientation(panda: RobotModel) -> None:
    target = SE3.from_translation([0.45, 0.1, 0.4])  # reachable position, arbitrary rotation
    result = solve_ik(panda, "panda_hand", target, PANDA_HOME, position_only=True)
    assert result.success and result.position_error < 1e-4
    # The hand stays roughly as at home (pointing down), far from the identity rotation.
    assert result.rotation_error > 1.0


def test_unreachable_target_fails_gracefully(
    planar3: RobotModel, panda: RobotModel, rng: np.random.Generator
) -> None:
    far = SE3.from_translation([2.0, 0.0, 0.0])
    result = solve_ik(planar3, "ee", far, np.zeros(3), rng=rng, restarts=2)
    assert not result.success
    assert result.position_error == pytest.approx(2.0 - 0.75, abs=1e-3)  # stretched towards it
    assert within_limits(planar3, result.q)
    up = SE3.from_translation([0.0, 0.0, 3.0])
    assert not solve_ik(panda, "panda_hand", up, PANDA_HOME).success
    # Out of the plane: unreachable for the planar arm whatever its joints.
    lifted = SE3.from_translation([0.5, 0.0, 0.1])
    assert not solve_ik(planar3, "ee", lifted, np.zeros(3), position_only=True).success


def test_arguments_checked(planar3: RobotModel) -> None:
    target = SE3.identity()
    with pytest.raises(ValueError, match="rng"):
        solve_ik(planar3, "ee", target, np.zeros(3), restarts=3)
    with pytest.raises(ValueError, match="tol"):
        solve_ik(planar3, "ee", target, np.zeros(3), tol=0.0)
    with pytest.raises(ValueError, match="shape"):
        solve_ik(planar3, "ee", target, np.zeros(2))
