"""A tool known from its cloud (eq. 20): convex pieces of voxel cells, attached at the grasp,
re-attached after a slip, and moved by the same controller as the hand."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
import trimesh

from toolcog.errors import GeometryError
from toolcog.kinematics.collision import CollisionChecker, shapes_distance
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import RobotModel, load_robot
from toolcog.kinematics.tool_extension import (
    attach_perceived_tool,
    corrected_tool_pose,
    perceived_tool_pieces,
)
from toolcog.kinematics.tool_geometry import convex_hull, convex_pieces
from toolcog.motion.cartesian_tracking import track_motion
from toolcog.motion.task_controllers import MotionParams, plan_push
from toolcog.objects.library import make_object
from toolcog.sim.world import OLIVIA_HOME

_DOT = coal.Sphere(1e-4)


def l_cloud(n: int = 3000) -> np.ndarray:
    """Points on the L tool's surface (its own frame): a stand-in for a perceived cloud."""
    mesh = make_object("l_tool").mesh
    points, _ = trimesh.sample.sample_surface(mesh, n, seed=1)
    return np.asarray(points, dtype=float)


def covered(pieces, point: np.ndarray) -> bool:
    at = SE3.from_translation(point)
    return any(shapes_distance(p, SE3.identity(), _DOT, at) <= 0.0 for p in pieces)


@pytest.fixture(scope="module")
def olivia() -> RobotModel:
    return load_robot("olivia")


def test_pieces_cover_the_cloud_and_follow_its_bend() -> None:
    cloud = l_cloud()
    pieces = convex_pieces(cloud, cell=0.04, margin=0.004)
    assert 10 <= len(pieces) <= 40
    rng = np.random.default_rng(0)
    for p in cloud[rng.choice(len(cloud), 200, replace=False)]:
        assert covered(pieces, p)
    # the inside of the L's bend is free, but one hull of the cloud fills it
    inside_bend = np.array([0.3, 0.08, 0.0125])
    assert not covered(pieces, inside_bend)
    assert covered([convex_hull(cloud)], inside_bend)
    # the margin: 3 mm beyond the handle's end face is covered, 8 mm is not
    assert covered(pieces, np.array([-0.003, 0.0, 0.0125]))
    assert not covered(pieces, np.array([-0.008, 0.0, 0.0125]))


def test_piece_errors() -> None:
    with pytest.raises(GeometryError, match="finite points"):
        convex_pieces(np.zeros((3, 3)))
    with pytest.raises(GeometryError, match="margin"):
        convex_pieces(l_cloud(100), margin=0.0)
    with pytest.raises(GeometryError, match="no voxel cell"):
        convex_pieces(np.random.default_rng(0).uniform(0, 10, (50, 3)), cell=0.01)


def test_tool_frame_is_ee_fk_composed_with_the_grasp(olivia: RobotModel) -> None:
    rng = np.random.default_rng(3)
    T_tcp_tool = SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.1, 0.1, 3))
    T_tool_tip = SE3.from_translation([0.0, 0.0, 0.0125])
    held = attach_perceived_tool(olivia, "tcp", T_tcp_tool, l_cloud(), frames={"tip": T_tool_tip})
    for q in rng.uniform(olivia.lower, olivia.upper, size=(10, olivia.nq)):
        T_world_tcp = forward_kinematics(olivia, q, "tcp")
        np.testing.assert_allclose(
            forward_kinematics(held, q, "tool").as_matrix(),
            (T_world_tcp @ T_tcp_tool).as_matrix(),
            atol=1e-12,
        )
        np.testing.assert_allclose(
            forward_kinematics(held, q, "tip").as_matrix(),
            (T_world_tcp @ T_tcp_tool @ T_tool_tip).as_matrix(),
            atol=1e-12,
        )


def test_the_perceived_tool_collides_with_all_but_the_gripper(olivia: RobotModel) -> None:
    cloud = l_cloud()
    # held at the middle of its handle, handle across the fingers' closing direction
    T_tcp_tool = SE3(
        np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]), [-0.2, 0.0125, 0.0]
    )
    held = attach_perceived_tool(olivia, "tcp", T_tcp_tool, cloud)
    pieces = [o.name for o in held.collision_model.geometryObjects if o.name.startswith("tool")]
    assert len(pieces) == len(perceived_tool_pieces(cloud))
    checker = CollisionChecker(held)
    q = OLIVIA_HOME.copy()
    # the handle passes between the fingers and through the hand: allowed
    assert not any("tool" in pair for pair in map(str, checker.colliding_pairs(q)))
    T_world_tip = forward_kinematics(held, q, "tool")  # the handle's end
    checker.add_obstacle("post", coal.Box(0.02, 0.02, 0.02), T_world_tip)
    assert {pair for pair in checker.colliding_pairs(q) if "post" in pair} == {("tool", "post")}


def test_a_slip_moves_the_attached_tool_with_the_measured_pose(olivia: RobotModel) -> None:
    T_tcp_tool = SE3.from_translation([-0.2, 0.0, 0.0])
    T_tcp_seen = SE3.from_translation([0.0, 0.01, 0.0])  # a frame on the tool as planned
    slipped = SE3(pin.exp3(np.array([0.0, 0.05, 0.0])), [0.0, 0.01, -0.004])  # as measured
    T_corrected = corrected_tool_pose(T_tcp_tool, T_tcp_seen, slipped)
    # the tool frame keeps its pose relative to the seen frame
    np.testing.assert_allclose(
        (slipped.inverse() @ T_corrected).as_matrix(),
        (T_tcp_seen.inverse() @ T_tcp_tool).as_matrix(),
        atol=1e-12,
    )
    again = attach_perceived_tool(olivia, "tcp", T_corrected, l_cloud(500))
    q = OLIVIA_HOME
    np.testing.assert_allclose(
        forward_kinematics(again, q, "tool").as_matrix(),
        (forward_kinematics(olivia, q, "tcp") @ T_corrected).as_matrix(),
        atol=1e-12,
    )


def test_the_controller_moves_a_tool_frame_as_it_moves_the_palm(olivia: RobotModel) -> None:
    # The same controller, the same call: only the touching frame and its body differ.
    cloud = l_cloud(1500)
    T_tcp_tool = SE3(
        np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]), [-0.2, 0.0125, 0.0]
    )
    # the handle's end face, its outward normal (-x of the tool) as the frame's z
    T_tool_push = SE3(
        np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]), [0.0, 0.0, 0.0125]
    )
    held = attach_perceived_tool(olivia, "tcp", T_tcp_tool, cloud, frames={"push": T_tool_push})
    body_push = T_tool_push.inverse().apply(cloud)
    params = MotionParams()
    # in front of the arm, within the palm's reach (olivia's reach: docs/deviations.md)
    centre, table_z = np.array([0.55, -0.2, 0.75]), 0.72
    hold = {"torso_lift_joint": 0.1, "panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    paths = {}
    for robot, frame, body in (
        (olivia, "palm", np.zeros((1, 3))),
        (held, "push", body_push),
    ):
        motion = plan_push((1, 0, 0), centre, 0.02, 0.04, table_z, body, 0.1, params)
        path = track_motion(
            robot,
            frame,
            motion,
            OLIVIA_HOME,
            rate=20,
            fixed_joints=hold,
            rng=np.random.default_rng(0),
            restarts=10,
        )
        assert path.success
        got = [forward_kinematics(robot, q, frame) for q in path.q]
        for t, T in zip(path.times, got, strict=True):
            want = motion.pose_at(float(t))
            np.testing.assert_allclose(T.translation, want.translation, atol=1.5e-3)
            np.testing.assert_allclose(T.rotation, want.rotation, atol=3e-3)
        paths[frame] = np.array([T.translation for T in got])
    # both frames make the same straight push along +x, the same length
    for moved in paths.values():
        np.testing.assert_allclose(moved[-1] - moved[0], [0.12, 0.0, 0.0], atol=2e-3)
