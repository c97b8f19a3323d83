"""Damped-least-squares IK: round trips on planar3, the Panda and olivia's planning joints,
unreachable targets, time limits."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from toolcog.kinematics.ik import IKSolver, solve_ik
from toolcog.kinematics.kinematics import forward_kinematics, within_limits
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_config import load_robot_config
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


def test_planning_joints_only_keep_the_others(rng: np.random.Generator) -> None:
    """olivia's 10 planning joints move; its fingers stay where q0 put them."""
    config = load_robot_config("olivia")
    robot = config.robot
    solver = IKSolver(robot, config.tcp, config.planning_joints, tol=1e-5)
    assert solver.n_joints == 10
    q0 = config.home.copy()
    q0[config.gripper.q_indices] = 0.013
    solved = 0
    for _ in range(20):
        q_true = config.full_from_planning(rng.uniform(config.lower, config.upper))
        target = forward_kinematics(robot, q_true, config.tcp)
        result = solver.solve(target, q0, rng=rng, restarts=50, max_iters=100)
        solved += result.success
        assert within_limits(robot, result.q)
        np.testing.assert_array_equal(result.q[config.gripper.q_indices], 0.013)
        if result.success:
            position, rotation = pose_errors(
                forward_kinematics(robot, result.q, config.tcp), target
            )
            assert position < 1e-5 and rotation < 1e-5
            assert result.attempts >= 1 and result.iterations >= 1
    assert solved == 20


def test_panda_flange_round_trips(rng: np.random.Generator) -> None:
    config = load_robot_config("panda")
    solver = IKSolver(config.robot, "panda_link8", config.planning_joints, tol=1e-5)
    for _ in range(30):
        q_true = config.full_from_planning(rng.uniform(config.lower, config.upper))
        target = forward_kinematics(config.robot, q_true, "panda_link8")
        result = solver.solve(target, config.home, rng=rng, restarts=100, max_iters=100)
        assert result.success
        position, rotation = pose_errors(
            forward_kinematics(config.robot, result.q, "panda_link8"), target
        )
        assert position < 1e-5 and rotation < 1e-5
        assert result.position_error == pytest.approx(position, abs=1e-9)
        assert result.rotation_error == pytest.approx(rotation, abs=1e-9)


def test_time_limit_stops_restarts(panda: RobotModel, rng: np.random.Generator) -> None:
    up = SE3.from_translation([0.0, 0.0, 3.0])
    result = solve_ik(panda, "panda_hand", up, PANDA_HOME, rng=rng, restarts=10**6, time_limit=0.05)
    assert not result.success and 1 < result.attempts < 10**6


def test_unknown_joint_is_named(panda: RobotModel) -> None:
    with pytest.raises(ValueError, match="panda_joint9"):
        IKSolver(panda, "panda_hand", ["panda_joint1", "panda_joint9"])
