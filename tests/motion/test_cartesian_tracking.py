"""IK tracking of a controller's motion, for a hand frame and for an attached tool frame."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.functionality.limb import frame_in_limb, limb_geometry, surface_samples
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import load_robot
from toolcog.kinematics.tool_extension import attach_tool
from toolcog.motion.cartesian_tracking import lock_joints, track_motion
from toolcog.motion.task_controllers import MotionParams, plan_push, touch_rotation
from toolcog.sim.world import OLIVIA_HOME


@pytest.fixture(scope="module")
def robot():
    return load_robot("olivia")


def test_a_tool_frame_follows_the_same_controller(robot):
    # A stick 25 cm beyond the grasp frame whose tip pushes along its +z.
    T_tcp_tip = SE3.from_translation([0.0, 0.0, 0.25])
    with_tool = attach_tool(robot, "tcp", T_tcp_tip, name="stick_tip")
    tip_body = np.zeros((1, 3))  # only the tip matters for the table clearance here
    motion = plan_push(
        (1, 0, 0), (0.7, -0.2, 0.75), 0.02, 0.04, 0.72, tip_body, 0.1, MotionParams()
    )
    path = track_motion(
        with_tool,
        "stick_tip",
        motion,
        OLIVIA_HOME,
        rate=20,
        rng=np.random.default_rng(0),
        restarts=10,
    )
    assert path.success
    for t, q in zip(path.times, path.q, strict=True):
        T = forward_kinematics(with_tool, q, "stick_tip")
        np.testing.assert_allclose(T.translation, motion.pose_at(float(t)).translation, atol=1.5e-3)
        np.testing.assert_allclose(T.rotation[:, 2], touch_rotation((1, 0, 0))[:, 2], atol=2e-3)


def test_locked_joints_stay_put(robot):
    limb = limb_geometry(robot, 0.0)
    body = frame_in_limb(robot, "palm").inverse().apply(surface_samples(limb, 0.004)[0])
    motion = plan_push((1, 0, 0), (0.75, -0.2, 0.75), 0.025, 0.06, 0.72, body, 0.1, MotionParams())
    held = {"torso_lift_joint": 0.1, "torso_pitch_joint": 0.2}
    held |= {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    path = track_motion(robot, "palm", motion, OLIVIA_HOME, rate=50, fixed_joints=held)
    assert path.success
    np.testing.assert_allclose(path.q[:, [0, 2]], np.tile([0.1, 0.2], (len(path.q), 1)))
    assert np.ptp(path.q[:, 3:10], axis=0).max() > 0.01  # the arm did the work
    reduced, kept = lock_joints(robot, held)
    assert reduced.nq == robot.nq - 4 and list(kept) == [1, *range(3, 10)]
    with pytest.raises(ToolcogError, match="joints:"):
        lock_joints(robot, {"elbow": 0.0})


def test_locked_model_keeps_the_collision_geometry(robot):
    import pinocchio as pin

    held = {"torso_lift_joint": 0.1, "torso_pitch_joint": 0.2}
    reduced, kept = lock_joints(robot, held)
    full, red = robot.collision_model, reduced.collision_model
    assert red.ngeoms == full.ngeoms > 0
    assert len(red.collisionPairs) == len(full.collisionPairs) > 0
    assert reduced.ignored_pairs == robot.ignored_pairs
    q = OLIVIA_HOME.copy()
    q[0], q[2] = 0.1, 0.2
    q[4] -= 0.3
    full_data, red_data = full.createData(), red.createData()
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), full, full_data, q)
    pin.updateGeometryPlacements(reduced.model, reduced.model.createData(), red, red_data, q[kept])
    for k in range(full.ngeoms):
        assert full.geometryObjects[k].name == red.geometryObjects[k].name
        np.testing.assert_allclose(
            red_data.oMg[k].homogeneous, full_data.oMg[k].homogeneous, atol=1e-9
        )
