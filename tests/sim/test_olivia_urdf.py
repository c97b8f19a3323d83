"""olivia's URDF: Pinocchio and SAPIEN agree on joints, limits and forward kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.functionality.limb import frame_in_limb, limb_geometry
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.robot_model import load_robot
from toolcog.sim.world import World

TOUCH_FRAMES = ("palm", "palm_side", "hand_flat", "palm_hook")


@pytest.fixture(scope="module")
def robot():
    return load_robot("olivia")


@pytest.fixture(scope="module")
def world():
    return World(cameras=())


def test_same_joints_and_limits(robot, world):
    assert world.joint_names == robot.joint_names
    limits = np.array(world.robot.get_qlimits(), dtype=float)
    np.testing.assert_allclose(limits[:, 0], robot.lower, atol=1e-6)
    np.testing.assert_allclose(limits[:, 1], robot.upper, atol=1e-6)


def test_forward_kinematics_agree(robot, world):
    rng = np.random.default_rng(7)
    worst_p, worst_r = 0.0, 0.0
    for _ in range(5):
        q = rng.uniform(robot.lower, robot.upper)
        world.set_joint_positions(q)
        q_sim = world.joint_positions()  # float32 inside SAPIEN
        for link in world.robot.get_links():
            T_pin = forward_kinematics(robot, q_sim, link.name)
            T_sim = world.link_pose(link.name)
            worst_p = max(worst_p, float(np.abs(T_pin.translation - T_sim.translation).max()))
            worst_r = max(worst_r, float(np.abs(T_pin.rotation - T_sim.rotation).max()))
    assert worst_p < 1e-5
    assert worst_r < 1e-5


def test_named_frames_exist(robot):
    for name in ("tcp", "head_camera", *TOUCH_FRAMES):
        robot.frame_id(name)


@pytest.mark.parametrize("frame", TOUCH_FRAMES)
def test_touch_frames_sit_on_the_hand_surface(robot, frame):
    limb = limb_geometry(robot, 0.0)
    T = frame_in_limb(robot, frame)
    origin, normal = T.translation, T.rotation[:, 2]
    assert abs(limb.signed_distance_bound(origin)[0]) < 1e-3
    # +z of a touching frame is the outward normal: just outside above, inside below.
    assert limb.signed_distance_bound(origin + 2e-3 * normal)[0] > 1e-3
    assert limb.signed_distance_bound(origin - 2e-3 * normal)[0] < -1e-3
