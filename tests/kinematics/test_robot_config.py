"""Robot configuration files: both robots load, the base pose moves FK and collision geometry
into the world frame, and bad files give one-line errors naming the field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from toolcog.errors import ConfigError
from toolcog.kinematics.collision import CollisionChecker, with_convex_hulls
from toolcog.kinematics.kinematics import forward_kinematics, within_limits
from toolcog.kinematics.robot_config import ROBOT_CONFIG_DIR, load_robot_config
from toolcog.kinematics.robot_model import load_robot_from_urdf


@pytest.mark.parametrize(("name", "n"), [("olivia", 10), ("panda", 7)])
def test_robot_files_load(name: str, n: int) -> None:
    config = load_robot_config(name)
    assert config.n_planning == n == len(config.planning_q) == len(config.velocity)
    assert within_limits(config.robot, config.home)
    assert CollisionChecker(with_convex_hulls(config.robot)).min_distance(config.home) > 0.01
    assert np.all(config.lower < config.upper)
    assert np.all(config.velocity > 0) and np.all(config.acceleration > 0)
    assert np.all(config.jerk > 0)
    for frame in (config.end_effector, config.tcp, config.palm, *config.cameras.values()):
        assert frame in config.robot.frame_names
    q_open = config.gripper.joint_positions(config.gripper.open_width)
    np.testing.assert_allclose(config.home[config.gripper.q_indices], q_open)
    q = config.full_from_planning(np.zeros(n))
    np.testing.assert_array_equal(config.planning_from_full(q), np.zeros(n))


def test_base_pose_puts_fk_and_geometry_in_the_world(rng: np.random.Generator) -> None:
    config = load_robot_config("panda")
    raw = load_robot_from_urdf(config.robot.urdf_path)
    T_world_base = config.T_world_base
    assert np.linalg.norm(T_world_base.translation) > 0.5
    data, geom_data = config.robot.model.createData(), config.robot.collision_model.createData()
    raw_data, raw_geom = raw.model.createData(), raw.collision_model.createData()
    for _ in range(5):
        q = rng.uniform(raw.lower, raw.upper)
        for frame in ("panda_link0", "panda_link4", "panda_hand"):
            expected = T_world_base @ forward_kinematics(raw, q, frame)
            got = forward_kinematics(config.robot, q, frame)
            np.testing.assert_allclose(got.as_matrix(), expected.as_matrix(), atol=1e-12)
        pin.framesForwardKinematics(config.robot.model, data, q)
        pin.updateGeometryPlacements(
            config.robot.model, data, config.robot.collision_model, geom_data
        )
        pin.framesForwardKinematics(raw.model, raw_data, q)
        pin.updateGeometryPlacements(raw.model, raw_data, raw.collision_model, raw_geom)
        T = pin.SE3(np.array(T_world_base.rotation), np.array(T_world_base.translation))
        for placed, unplaced in zip(geom_data.oMg, raw_geom.oMg, strict=True):
            np.testing.assert_allclose(placed.homogeneous, (T * unplaced).homogeneous, atol=1e-12)


def test_panda_extra_frames_match_olivias_hand(rng: np.random.Generator) -> None:
    olivia, panda = load_robot_config("olivia"), load_robot_config("panda")
    qo = rng.uniform(olivia.robot.lower, olivia.robot.upper)
    qp = qo[olivia.planning_q[3:]]
    qp = np.concatenate([qp, qo[olivia.gripper.q_indices]])
    for frame in ("tcp", "palm", "palm_side", "hand_flat", "palm_hook"):
        in_olivia = forward_kinematics(olivia.robot, qo, "panda_hand").inverse() @ (
            forward_kinematics(olivia.robot, qo, frame)
        )
        in_panda = forward_kinematics(panda.robot, qp, "panda_hand").inverse() @ (
            forward_kinematics(panda.robot, qp, frame)
        )
        np.testing.assert_allclose(in_panda.as_matrix(), in_olivia.as_matrix(), atol=1e-6)


def _panda_file(
    tmp_path: Path, edit: dict[str, object] | None = None, text: str | None = None
) -> Path:
    path = tmp_path / "robot.yaml"
    if text is not None:
        path.write_text(text)
        return path
    data = yaml.safe_load((ROBOT_CONFIG_DIR / "panda.yaml").read_text())
    for dotted, value in (edit or {}).items():
        node = data
        *parents, last = dotted.split(".")
        for key in parents:
            node = node[int(key)] if isinstance(node, list) else node[key]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    path.write_text(yaml.safe_dump(data))
    return path


def test_unmodified_copy_loads(tmp_path: Path) -> None:
    assert load_robot_config(_panda_file(tmp_path)).n_planning == 7


@pytest.mark.parametrize(
    ("edit", "text", "expected"),
    [
        (None, "name: [unclosed\n", "malformed YAML"),
        ({"gripperr": {}}, None, "unknown field 'gripperr'; did you mean 'gripper'?"),
        ({"gripper.forse": 3.0}, None, "unknown field 'gripper.forse'; did you mean 'force'?"),
        ({"gripper.force": "strong"}, None, "field 'gripper.force'"),
        ({"base_pose.xyz": [0.0, 1.0]}, None, "field 'base_pose.xyz'"),
        ({"limits.acceleration": -1.0}, None, "field 'limits.acceleration"),
        (
            {"planning_joints.2": "panda_joint33"},
            None,
            "field 'planning_joints.2': no joint 'panda_joint33'",
        ),
        ({"gripper.joints.0": "finger"}, None, "field 'gripper.joints.0': no joint 'finger'"),
        ({"frames.tcp": "tcpp"}, None, "field 'frames.tcp': no frame 'tcpp'"),
        ({"home.panda_joint4": 1.0}, None, "field 'home.panda_joint4'"),
        ({"limits.velocity": {"panda_joint9": 1.0}}, None, "field 'limits.velocity.panda_joint9'"),
        ({"urdf": "missing.urdf"}, None, "field 'urdf': no such file"),
        ({"gripper.open_width": 0.2}, None, "field 'gripper.open_width'"),
    ],
)
def test_bad_files_name_the_field(
    tmp_path: Path, edit: dict[str, object] | None, text: str | None, expected: str
) -> None:
    path = _panda_file(tmp_path, edit, text)
    with pytest.raises(ConfigError) as info:
        load_robot_config(path)
    message = str(info.value)
    assert expected in message and str(path) in message
    assert "\n" not in message


def test_unknown_robot_lists_the_known_ones() -> None:
    with pytest.raises(ConfigError, match="olivia, panda"):
        load_robot_config("pandaa")
