"""Closed-form planar3 kinematics: round trips, branches, and agreement with Pinocchio."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.kinematics import forward_kinematics, frame_jacobian
from toolcog.kinematics.planar_ik import (
    planar3_fk,
    planar3_ik,
    planar3_lengths,
    planar3_manipulability,
)
from toolcog.kinematics.poses import wrap_angle
from toolcog.kinematics.robot_model import RobotModel

LENGTHS = np.array([0.35, 0.35, 0.05])


def test_lengths_from_urdf(planar3: RobotModel) -> None:
    assert np.allclose(planar3_lengths(planar3), LENGTHS, atol=1e-12)


def test_lengths_reject_other_robot(panda: RobotModel) -> None:
    with pytest.raises(ToolcogError, match="planar 3R"):
        planar3_lengths(panda)


def test_ik_round_trip_contains_original(planar3: RobotModel, rng: np.random.Generator) -> None:
    q = rng.uniform(planar3.lower, planar3.upper, size=(2000, 3))
    x, y, phi = planar3_fk(q, LENGTHS)
    q_ik, ok = planar3_ik(x, y, phi, LENGTHS)
    assert q_ik.shape == (2000, 2, 3) and ok.shape == (2000, 2)
    assert ok.all()
    # The original lies on the branch with the sign of its q2.
    branch = np.where(q[:, 1] >= 0.0, 0, 1)
    picked = q_ik[np.arange(len(q)), branch]
    assert np.max(np.abs(wrap_angle(picked - q))) < 1e-9


def test_ik_both_branches_reach_the_pose(rng: np.random.Generator) -> None:
    q = rng.uniform(-np.pi, np.pi, size=(500, 3))
    x, y, phi = planar3_fk(q, LENGTHS)
    q_ik, ok = planar3_ik(x, y, phi, LENGTHS)
    assert ok.all()
    xb, yb, phib = planar3_fk(q_ik, LENGTHS)
    assert np.allclose(xb, x[:, None], atol=1e-10) and np.allclose(yb, y[:, None], atol=1e-10)
    assert np.max(np.abs(wrap_angle(phib - phi[:, None]))) < 1e-10
    assert np.all(q_ik[:, 0, 1] >= 0.0) and np.all(q_ik[:, 1, 1] <= 0.0)
    assert np.all(q_ik[..., [0, 2]] >= -np.pi) and np.all(q_ik[..., [0, 2]] < np.pi)


def test_ik_broadcasts() -> None:
    x = np.linspace(0.2, 0.6, 4)[:, None]
    y = np.linspace(-0.3, 0.3, 5)[None, :]
    q, ok = planar3_ik(x, y, 0.1, LENGTHS)
    assert q.shape == (4, 5, 2, 3) and ok.shape == (4, 5, 2)
    q1, ok1 = planar3_ik(0.5, 0.1, -0.2, LENGTHS)
    assert q1.shape == (2, 3) and ok1.shape == (2,)


def test_ik_unreachable_is_flagged() -> None:
    # Wrist 1.0 m and 0.0 m from the base: outside the annulus [0, 0.7] and at its
    # inner edge (l1 = l2 makes the base itself reachable, fully folded).
    q, ok = planar3_ik(np.array([1.05, 0.05]), np.array([0.0, 0.0]), 0.0, LENGTHS)
    assert not ok[0].any() and ok[1].all()
    assert np.all(np.isfinite(q))
    _, ok_short = planar3_ik(0.1, 0.0, 0.0, np.array([0.5, 0.2, 0.05]))
    assert not ok_short.any()  # wrist 0.05 m from the base, inner radius 0.3 m


def test_ik_rejects_bad_lengths() -> None:
    with pytest.raises(ValueError, match="lengths"):
        planar3_ik(0.5, 0.0, 0.0, [0.35, 0.35])
    with pytest.raises(ValueError, match="lengths"):
        planar3_fk(np.zeros(3), [0.35, -0.35, 0.05])
    with pytest.raises(ValueError, match="shape"):
        planar3_fk(np.zeros(2), LENGTHS)


def test_fk_matches_pinocchio(planar3: RobotModel, rng: np.random.Generator) -> None:
    lengths = planar3_lengths(planar3)
    for q in rng.uniform(planar3.lower, planar3.upper, size=(50, 3)):
        T = forward_kinematics(planar3, q, "ee")
        x, y, phi = planar3_fk(q, lengths)
        assert abs(T.translation[0] - x) < 1e-9 and abs(T.translation[1] - y) < 1e-9
        assert abs(T.translation[2]) < 1e-12
        yaw = np.arctan2(T.rotation[1, 0], T.rotation[0, 0])
        assert abs(wrap_angle(yaw - phi)) < 1e-9
        assert np.allclose(T.rotation[:, 2], [0.0, 0.0, 1.0])


def test_manipulability_matches_pinocchio(planar3: RobotModel, rng: np.random.Generator) -> None:
    lengths = planar3_lengths(planar3)
    qs = rng.uniform(planar3.lower, planar3.upper, size=(50, 3))
    closed = planar3_manipulability(qs, lengths)
    assert closed.shape == (50,)
    for q, m in zip(qs, closed, strict=True):
        J = frame_jacobian(planar3, q, "ee")[[0, 1, 5]]  # (x, y, yaw) rows
        assert abs(np.linalg.det(J @ J.T) - m) < 1e-12
    # Stretched and folded arms are singular.
    assert planar3_manipulability(np.array([0.3, 0.0, 1.0]), lengths) < 1e-30
