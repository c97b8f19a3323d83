"""Tool extension (eq. 20): the tool frame is FK of the parent composed with the offset."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from toolcog.errors import GeometryError, ToolcogError
from toolcog.kinematics.collision import CollisionChecker
from toolcog.kinematics.kinematics import forward_kinematics, frame_jacobian
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import RobotModel
from toolcog.kinematics.tool_extension import attach_tool


@pytest.mark.parametrize(("which", "parent"), [("planar3", "ee"), ("panda", "panda_hand_tcp")])
def test_tool_frame_is_composed_fk(
    which: str, parent: str, request: pytest.FixtureRequest, rng: np.random.Generator
) -> None:
    robot: RobotModel = request.getfixturevalue(which)
    T_parent_tool = SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.2, 0.2, 3))
    with_tool = attach_tool(robot, parent, T_parent_tool)
    assert "tool" in with_tool.frame_names and "tool" not in robot.frame_names
    for q in rng.uniform(robot.lower, robot.upper, size=(10, robot.nq)):
        expected = forward_kinematics(robot, q, parent) @ T_parent_tool
        got = forward_kinematics(with_tool, q, "tool")
        assert np.allclose(got.as_matrix(), expected.as_matrix(), atol=1e-12)
        # Same joints: the parent frame itself is unchanged.
        assert np.allclose(
            forward_kinematics(with_tool, q, parent).as_matrix(),
            forward_kinematics(robot, q, parent).as_matrix(),
        )
    J = frame_jacobian(with_tool, rng.uniform(robot.lower, robot.upper), "tool")
    assert J.shape == (6, robot.nv)


def test_tool_collisions(planar3: RobotModel) -> None:
    # A 0.3 m stick held along the gripper, its frame at the stick's far end.
    T_ee_tool = SE3.from_translation([0.3, 0.0, 0.0])
    stick = coal.Box(0.3, 0.02, 0.02)
    with_tool = attach_tool(
        planar3, "ee", T_ee_tool, stick, T_tool_geometry=SE3.from_translation([-0.15, 0, 0])
    )
    assert ("link3", "tool") in with_tool.ignored_pairs  # the gripper holds it
    checker = CollisionChecker(with_tool)
    checker.add_obstacle("post", coal.Cylinder(0.05, 0.3), SE3.from_translation([0.9, 0.0, 0.0]))
    q = np.zeros(3)  # stick spans x in [0.75, 1.05]: through the post, the arm itself clear
    assert set(checker.colliding_pairs(q)) == {("tool", "post")}
    bare = CollisionChecker(planar3)
    bare.add_obstacle("post", coal.Cylinder(0.05, 0.3), SE3.from_translation([0.9, 0.0, 0.0]))
    assert not bare.in_collision(q)
    # The stick swung back onto link 1 (beyond the limits) is a self-collision.
    assert ("link1", "tool") in checker.colliding_pairs(np.array([0.0, 2.6, 2.6]))


def test_attach_errors(planar3: RobotModel) -> None:
    with pytest.raises(ToolcogError, match=r"frames: .*ee"):
        attach_tool(planar3, "hand", SE3.identity())
    with pytest.raises(GeometryError, match="already has a frame"):
        attach_tool(planar3, "ee", SE3.identity(), name="link2")
    with pytest.raises(GeometryError, match="coal shape"):
        attach_tool(planar3, "ee", SE3.identity(), tool_geometry=0.3)  # type: ignore[arg-type]
