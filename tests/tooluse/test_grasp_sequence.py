"""The grasp as plain poses: gripper frame from a candidate, the key poses, slip."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.motion.slip import in_hand_pose, slip_between
from toolcog.motion.task_controllers import straight_move
from toolcog.perception.detect import GraspCandidate
from toolcog.tooluse.grasp_sequence import (
    GraspParams,
    choose_candidate,
    grasp_pose,
    grasp_rotation,
    plan_grasp_sequence,
    plan_tool_grasp,
)


def bar_cloud(rng: np.random.Generator) -> np.ndarray:
    """The top face of a 40 x 3 cm bar lying on z = 0 (2.5 cm thick), along x, as seen
    from above: points at z = 0.025."""
    x = rng.uniform(0.0, 0.4, 4000)
    y = rng.uniform(-0.015, 0.015, 4000)
    return np.column_stack([x, y, np.full(4000, 0.025)])


def test_grasp_rotation_axes() -> None:
    R = grasp_rotation((0, 0, -1), (1, 0.0, 0))
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) > 0
    np.testing.assert_allclose(R[:, 2], [0, 0, -1])  # z: the approach
    assert abs(R[:, 1] @ [1, 0, 0]) < 1e-12  # y: across the tool
    with pytest.raises(ToolcogError, match="along the tool"):
        grasp_rotation((1, 0, 0), (1, 0, 0))


def test_grasp_pose_sinks_into_the_seen_surface_across_the_bar() -> None:
    rng = np.random.default_rng(0)
    cloud = bar_cloud(rng)
    # a noisy medial-axis tangent: the axis is re-estimated from the cloud
    candidate = GraspCandidate(np.array([0.2, 0.0, 0.0125]), np.array([0.97, 0.24, 0.0]))
    params = GraspParams(depth=0.01)
    T = grasp_pose(candidate, cloud, (0, 0, -1), params)
    np.testing.assert_allclose(T.translation, [0.2, 0.0, 0.015], atol=1e-3)
    assert abs(T.rotation[:, 1] @ [1.0, 0.0, 0.0]) < 0.02  # fingers close across y
    seq = plan_grasp_sequence(T, params)
    np.testing.assert_allclose(
        seq.pre_grasp.translation, T.translation + np.array([0, 0, params.pre_grasp])
    )
    np.testing.assert_allclose(
        seq.lifted.translation, T.translation + np.array([0, 0, params.lift])
    )
    # the retreat goes back against the approach, from the lifted pose
    np.testing.assert_allclose(
        seq.retreated.translation, seq.lifted.translation + np.array([0, 0, params.retreat])
    )
    for pose in (seq.pre_grasp, seq.lifted, seq.retreated):
        np.testing.assert_allclose(pose.rotation, T.rotation)


def test_the_chosen_candidate_is_nearest_the_centroid_slid_towards_it() -> None:
    cands = [
        GraspCandidate(np.array([x, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
        for x in (0.1, 0.13, 0.25)
    ]
    points = np.array([[0.14, 0.01, 0.0], [0.16, -0.01, 0.0]])  # centroid (0.15, 0, 0)
    chosen = choose_candidate(cands, points)
    np.testing.assert_allclose(chosen.position, [0.145, 0.0, 0.0])  # 0.13 + at most 1.5 cm
    with pytest.raises(ToolcogError, match="no grasp candidate"):
        choose_candidate([], points)


def test_a_tool_grasp_from_a_cloud_alone() -> None:
    rng = np.random.default_rng(1)
    cloud = bar_cloud(rng)
    table = SE3.identity()  # the bar lies on z = 0
    seq = plan_tool_grasp(cloud, (0, 0, -1), GraspParams(), T_cloud_plane=table)
    # near the middle of the bar (its centroid), 12 mm under its top face, closing across it
    assert abs(seq.grasp.translation[0] - 0.2) < 0.02
    assert abs(seq.grasp.translation[1]) < 0.003
    assert abs(seq.grasp.translation[2] - 0.013) < 0.002
    assert abs(seq.grasp.rotation[:, 1] @ [1.0, 0.0, 0.0]) < 0.05


def test_straight_move() -> None:
    a = SE3.from_translation([0.0, 0.0, 0.0])
    b = SE3.from_translation([0.1, 0.0, 0.0])
    motion = straight_move(a, b, speed=0.05)
    assert motion.duration == pytest.approx(2.0)
    np.testing.assert_allclose(motion.pose_at(1.0).translation, [0.05, 0.0, 0.0])
    with pytest.raises(ToolcogError, match="orientation"):
        straight_move(a, SE3(pin.exp3(np.array([0.0, 0.0, 0.1])), [0.1, 0, 0]), 0.05)


def test_slip_in_the_hand_frame() -> None:
    T_world_hand = SE3(pin.exp3(np.array([0.3, -0.2, 1.0])), [0.4, 0.1, 1.0])
    T_hand_tool = SE3.from_translation([0.2, 0.0, 0.0])
    ref = in_hand_pose(T_world_hand, T_world_hand @ T_hand_tool)
    np.testing.assert_allclose(ref.as_matrix(), T_hand_tool.as_matrix(), atol=1e-12)
    # the tool turned by 2 degrees about the hand's y axis at the grasp point (hand origin)
    turn = SE3(pin.exp3(np.array([0.0, np.radians(2.0), 0.0])), np.zeros(3))
    now = turn @ T_hand_tool
    at_grasp = slip_between(ref, now, ref.inverse().translation)
    assert at_grasp.mm == pytest.approx(0.0, abs=1e-9)
    assert at_grasp.deg == pytest.approx(2.0)
    at_origin = slip_between(ref, now)
    assert at_origin.mm == pytest.approx(200.0 * np.radians(2.0), rel=1e-3)


def test_the_push_frame_sits_on_the_far_end_face_with_the_hand_above() -> None:
    from toolcog.motion.tool_frames import cloud_in_tool_frame, end_push_frame

    rng = np.random.default_rng(2)
    # a bar from x = -0.1 to 0.3 in the grasp frame, 3 cm across (y), 2.5 cm deep (z)
    points = np.column_stack(
        [
            rng.uniform(-0.1, 0.3, 3000),
            rng.uniform(-0.015, 0.015, 3000),
            rng.uniform(-0.0125, 0.0125, 3000),
        ]
    )
    T_world_grasp = SE3(pin.exp3(np.array([0.2, -0.4, 1.0])), [0.5, -0.2, 0.9])
    tool = cloud_in_tool_frame(T_world_grasp.apply(points), T_world_grasp)
    np.testing.assert_allclose(tool, points, atol=1e-12)
    T = end_push_frame(tool)
    np.testing.assert_allclose(T.translation, [0.3, 0.0, 0.0], atol=2e-3)
    np.testing.assert_allclose(T.rotation[:, 2], [1.0, 0.0, 0.0])  # out of the far end
    np.testing.assert_allclose(T.rotation[:, 0], [0.0, 0.0, -1.0])  # back towards the hand


def test_the_grasp_is_centred_across_the_tool_whatever_the_candidate() -> None:
    rng = np.random.default_rng(4)
    cloud = bar_cloud(rng)
    # the candidate 8 mm off the bar's middle line: the fingers would meet one side first
    candidate = GraspCandidate(np.array([0.2, 0.008, 0.0125]), np.array([1.0, 0.0, 0.0]))
    T = grasp_pose(candidate, cloud, (0, 0, -1), GraspParams())
    assert abs(T.translation[1]) < 1e-3


def test_the_grasp_sinks_half_a_thick_tool_in() -> None:
    from toolcog.tooluse.grasp_sequence import GraspParams, depth_for_thickness

    params = GraspParams()
    assert depth_for_thickness(0.01, params).depth == params.depth  # thin: as configured
    assert depth_for_thickness(0.05, params).depth == pytest.approx(0.025)
    assert depth_for_thickness(0.2, params).depth == pytest.approx(0.03)  # at most 3 cm
    assert depth_for_thickness(0.05, params).pre_grasp == params.pre_grasp
    # a flat tool 3 cm from the board behind it: the fingertips stay 1.5 cm short of it
    assert depth_for_thickness(0.05, params, room=0.03).depth == pytest.approx(0.015)
    assert depth_for_thickness(0.05, params, room=0.02).depth == params.depth


def test_a_round_tool_is_grasped_at_its_widest_chord_short_of_what_is_behind_it() -> None:
    """The seen front half of a 6 cm tube lying along x on z = 0 (its axis at z = 0.03):
    the fitted grasp sinks 3 cm (half its thickness) past the seen top; with the table
    only 4 cm below the seen top the TCP stops 2.5 cm short of it."""
    from toolcog.tooluse.grasp_sequence import fitted_grasp_pose, room_behind

    rng = np.random.default_rng(0)
    angle = rng.uniform(0.0, np.pi, 6000)  # the upper half of the section
    x = rng.uniform(0.0, 0.4, 6000)
    cloud = np.column_stack([x, 0.03 * np.cos(angle), 0.03 + 0.03 * np.sin(angle)])
    candidate = GraspCandidate(np.array([0.2, 0.0, 0.06]), np.array([1.0, 0.0, 0.0]))
    params = GraspParams()
    table = [(np.zeros(3), np.array([0.0, 0.0, 1.0]))]
    shallow = grasp_pose(candidate, cloud, (0, 0, -1), params)
    assert shallow.translation[2] == pytest.approx(0.06 - params.depth, abs=2e-3)
    free = fitted_grasp_pose(candidate, cloud, (0, 0, -1), params)  # nothing behind it
    assert free.translation[2] == pytest.approx(0.03, abs=3e-3)
    assert room_behind([0.2, 0.0, 0.06], (0, 0, -1), table) == pytest.approx(0.06)
    assert room_behind([0.2, 0.0, 0.06], (1, 0, 0), table) == np.inf  # parallel to it
    raised = [(np.array([0.0, 0.0, 0.02]), np.array([0.0, 0.0, 1.0]))]
    short = fitted_grasp_pose(candidate, cloud, (0, 0, -1), params, raised)
    assert short.translation[2] == pytest.approx(0.02 + 0.025, abs=3e-3)


def test_a_pick_tries_the_full_lift_then_the_least() -> None:
    assert GraspParams().lifts == (0.05, 0.02)
    assert GraspParams(lift=0.03, min_lift=0.03).lifts == (0.03,)
    with pytest.raises(ToolcogError, match="min_lift"):
        GraspParams(lift=0.02, min_lift=0.03)
