"""The sim's and perception's messages: what they refuse, and frames to and from the bus."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, rotation_z
from toolcog.messages import MessageError, decode, encode
from toolcog.messages.perception import PerceptionRequest
from toolcog.messages.sensors import RgbdFrame
from toolcog.messages.sim import (
    CameraInfo,
    FixtureBox,
    JointStates,
    LoadScene,
    frame_message,
    message_frame,
)
from toolcog.perception.camera_frames import CameraFrame, with_depth_noise


def _frame() -> CameraFrame:
    depth = np.full((4, 6), 1.5, dtype=np.float32)
    depth[0, :2] = 0.0  # nothing seen there
    rgb = np.arange(4 * 6 * 3, dtype=np.uint8).reshape(4, 6, 3)
    K = np.array([[5.0, 0.0, 3.0], [0.0, 5.0, 2.0], [0.0, 0.0, 1.0]])
    return CameraFrame("table", rgb, depth, K, SE3(rotation_z(0.3), np.array([1.0, 0.0, 2.0])))


def test_a_frame_travels_with_nan_for_unseen_depth_and_comes_back_whole() -> None:
    frame = _frame()
    message = decode(encode(frame_message(frame, 7, 2.5)), RgbdFrame)
    assert (message.seq, message.stamp_s, message.camera) == (7, 2.5, "table")
    assert np.isnan(message.depth[0, :2]).all() and np.isfinite(message.depth[1:]).all()
    back = message_frame(message)
    assert np.array_equal(back.depth, frame.depth) and np.array_equal(back.rgb, frame.rgb)
    assert np.array_equal(back.K, frame.K)
    assert np.allclose(back.T_world_camera.as_matrix(), frame.T_world_camera.as_matrix())
    assert np.array_equal(back.point_cloud()[0], frame.point_cloud()[0])


def test_a_frame_whose_pose_is_no_rigid_transform_is_refused() -> None:
    message = frame_message(_frame(), 0, 0.0)
    bent = message.T_world_camera.copy()
    bent[0, 0] = 3.0
    with pytest.raises(ToolcogError, match="T_world_camera"):
        message_frame(message.model_copy(update={"T_world_camera": bent}))
    skewed = message.T_world_camera.copy()
    skewed[3, 0] = 1.0
    with pytest.raises(ToolcogError, match="last row"):
        message_frame(message.model_copy(update={"T_world_camera": skewed}))


def test_depth_noise_leaves_unseen_pixels_unseen() -> None:
    frame = _frame()
    noisy = with_depth_noise(frame, np.random.default_rng(0), 0.01)
    assert noisy.depth.dtype == np.float32
    assert np.array_equal(noisy.depth == 0, frame.depth == 0)
    assert with_depth_noise(frame, np.random.default_rng(0), 0.0) is frame


def test_the_messages_refuse_what_they_must() -> None:
    with pytest.raises(ValueError, match="half extents"):
        FixtureBox(centre=(0, 0, 1), half=(0.01, 0.0, 0.02))
    with pytest.raises(ValueError, match="3 values for 2 joints"):
        JointStates(
            scene_id="s", seq=0, stamp_s=0.0, names=["a", "b"],
            position=np.zeros(3), velocity=np.zeros(2), target=np.zeros(2),
        )  # fmt: skip
    with pytest.raises(ValueError):
        LoadScene(scene={}, depth_noise=0.5)
    with pytest.raises(ValueError):
        CameraInfo(
            name="c",
            width=4,
            height=4,
            K=[[1, 0, 0]] * 3,
            T_world_camera=[[1, 0, 0]] * 4,
            rate_hz=1,
        )
    with pytest.raises(ValueError):
        PerceptionRequest(timeout_s=0.0)
    with pytest.raises(MessageError, match="LoadScene"):
        decode(encode(PerceptionRequest()), LoadScene)


def test_a_rack_answer_whose_clouds_do_not_add_up_is_refused() -> None:
    from toolcog.messages.perception import RackSeen

    fields = dict(
        scene_id="s", frames={}, stamp_s=0.0, wait_s=0.0, work_s=0.0, labels=["rack0"],
        viewpoints=[(0.0, 0.0, 1.0)], points=np.zeros((5, 3)), normals=np.zeros((5, 3)),
        sizes=np.array([4]), rack={},
    )  # fmt: skip
    with pytest.raises(ValueError, match="do not add up"):
        RackSeen(**fields)
    with pytest.raises(ValueError, match="normals"):
        RackSeen(**{**fields, "sizes": np.array([5]), "normals": np.zeros((4, 3))})
