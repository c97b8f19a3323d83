"""Forward kinematics, Jacobians and manipulability against finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from toolcog.kinematics.kinematics import (
    clamp_to_limits,
    forward_kinematics,
    frame_jacobian,
    manipulability,
    within_limits,
)
from toolcog.kinematics.robot_model import RobotModel

from .conftest import PANDA_HOME


def finite_difference_jacobian(robot: RobotModel, q: np.ndarray, frame: str) -> np.ndarray:
    """(6, nq) central differences of the frame's position and world-axes rotation."""
    h = 1e-6
    J = np.zeros((6, robot.nq))
    for i in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[i] = h
        Tp = forward_kinematics(robot, q + dq, frame)
        Tm = forward_kinematics(robot, q - dq, frame)
        J[:3, i] = (Tp.translation - Tm.translation) / (2 * h)
        J[3:, i] = pin.log3(Tp.rotation @ Tm.rotation.T) / (2 * h)
    return J


@pytest.mark.parametrize("which", ["planar3", "panda"])
def test_jacobian_and_manipulability_match_finite_differences(
    which: str, request: pytest.FixtureRequest, rng: np.random.Generator
) -> None:
    robot: RobotModel = request.getfixturevalue(which)
    frame = "ee" if which == "planar3" else "panda_hand"
    for _ in range(5):
        q = rng.uniform(robot.lower, robot.upper)
        J = frame_jacobian(robot, q, frame)
        assert J.shape == (6, robot.nv)
        J_fd = finite_difference_jacobian(robot, q, frame)
        assert np.allclose(J, J_fd, atol=1e-6)
        rows = [0, 1, 5] if which == "planar3" else list(range(6))
        m = manipulability(J[rows])
        m_fd = manipulability(J_fd[rows])
        assert m > 0.0
        assert abs(m - m_fd) <= 1e-6 * max(1.0, abs(m))


def test_forward_kinematics_of_planar3_is_planar(planar3: RobotModel) -> None:
    T = forward_kinematics(planar3, np.zeros(3), "ee")
    assert np.allclose(T.translation, [0.75, 0.0, 0.0]) and np.allclose(T.rotation, np.eye(3))
    T = forward_kinematics(planar3, np.array([np.pi / 2, 0.0, 0.0]), "link3")
    assert np.allclose(T.translation, [0.0, 0.7, 0.0], atol=1e-12)


def test_manipulability_of_singular_and_tall_jacobians() -> None:
    assert manipulability(np.array([[1.0, 2.0], [2.0, 4.0]])) == pytest.approx(0.0, abs=1e-12)
    assert manipulability(np.eye(3)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="2-D"):
        manipulability(np.ones(3))


def test_limits(panda: RobotModel) -> None:
    assert within_limits(panda, PANDA_HOME)
    q = PANDA_HOME.copy()
    q[3] = 0.5  # joint4 upper limit is -0.0698
    assert not within_limits(panda, q)
    assert within_limits(panda, q, tol=0.6)
    clamped = clamp_to_limits(panda, q)
    assert within_limits(panda, clamped) and clamped[3] == pytest.approx(panda.upper[3])
    assert np.array_equal(clamped[[0, 1, 2, 4, 5, 6]], q[[0, 1, 2, 4, 5, 6]])


def test_bad_configuration_raises(planar3: RobotModel) -> None:
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        forward_kinematics(planar3, np.zeros(4), "ee")
    with pytest.raises(ValueError, match="finite"):
        frame_jacobian(planar3, np.array([0.0, np.nan, 0.0]), "ee")
    with pytest.raises(ValueError, match="out of range"):
        forward_kinematics(planar3, np.zeros(3), 999)
