"""The push-forward controller run by the whole robot in SAPIEN: IK tracking of the palm
frame (torso held) and the articulation's PD drives move the object 10 cm."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.functionality.limb import frame_in_limb, limb_geometry, surface_samples
from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import load_robot
from toolcog.layout import PlacedObject
from toolcog.motion.cartesian_tracking import track_motion
from toolcog.motion.task_controllers import MotionParams, plan_push
from toolcog.sim.world import OLIVIA_HOME, World


@pytest.mark.slow
def test_robot_pushes_an_object_forward_with_its_palm():
    robot = load_robot("olivia")
    limb = limb_geometry(robot, 0.0)
    T_touch_limb = frame_in_limb(robot, "palm").inverse()
    body = T_touch_limb.apply(surface_samples(limb, 0.004)[0])
    table_z = 0.72
    cylinder = ObjectSpec("cylinder", (0.05, 0.05, 0.06))
    center = np.array([0.55, -0.2, table_z + 0.03])  # within the palm's reach
    direction = np.array([1.0, 0.0, 0.0])
    motion = plan_push(direction, center, 0.025, 0.06, table_z, body, 0.1, MotionParams(settle=0.3))
    held = {"torso_lift_joint": 0.1, "torso_pitch_joint": 0.0}
    held |= {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    path = track_motion(robot, "palm", motion, OLIVIA_HOME, rate=50, fixed_joints=held)
    assert path.success
    np.testing.assert_allclose(path.q[:, 0], 0.1)  # the lift stayed where it was held
    world = World(cameras=())
    world.add_object(PlacedObject("object", cylinder, SE3.from_translation(center)))
    world.set_joint_positions(path.q[0])
    start = world.object_pose("object").translation
    lag = 0.0
    for k in range(int(np.ceil(motion.duration / world.layout.timestep))):
        t = (k + 1) * world.layout.timestep
        world.set_joint_targets(path.at(t))
        world.step()
        lag = max(
            lag,
            float(
                np.linalg.norm(world.link_pose("palm").translation - motion.pose_at(t).translation)
            ),
        )
    moved = world.object_pose("object").translation - start
    assert lag < 0.01
    assert np.linalg.norm(moved - 0.1 * direction) < 0.02
