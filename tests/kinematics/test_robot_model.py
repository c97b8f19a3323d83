"""Loading robots: URDF, package paths, collision pairs, errors naming what exists."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.robot_model import (
    RobotModel,
    load_robot,
    load_robot_from_urdf,
    read_disabled_pairs,
)

from .conftest import panda_paths


def test_planar3_model(planar3: RobotModel) -> None:
    assert planar3.name == "planar3" and planar3.nq == 3
    assert planar3.joint_names == ["joint1", "joint2", "joint3"]
    assert np.allclose(planar3.lower, [-2.6, -2.6, -2.0])
    assert np.allclose(planar3.upper, [2.6, 2.6, 2.0])
    assert {"ee", "link1", "link2", "link3", "base_link"} <= set(planar3.frame_names)
    assert planar3.ignored_pairs == (("link1", "link2"), ("link2", "link3"))
    pairs = [(p.first, p.second) for p in planar3.collision_model.collisionPairs]
    assert [(planar3.link_of_geometry(a), planar3.link_of_geometry(b)) for a, b in pairs] == [
        ("link1", "link3")
    ]


def test_missing_robot_names_existing() -> None:
    with pytest.raises(ToolcogError, match=r"no robot 'nope'.*planar3"):
        load_robot("nope")


def test_missing_frame_names_existing(planar3: RobotModel) -> None:
    with pytest.raises(ToolcogError, match=r"no frame 'hand'.*link3, ee_joint, ee"):
        planar3.frame_id("hand")


def test_missing_urdf(tmp_path: Path) -> None:
    with pytest.raises(ToolcogError, match="not found"):
        load_robot_from_urdf(tmp_path / "none.urdf")


def test_yaml_disables_pairs(tmp_path: Path) -> None:
    yaml_file = tmp_path / "pairs.yaml"
    yaml_file.write_text("disabled_collisions:\n  - [link3, link1]\n")
    assert read_disabled_pairs(yaml_file) == {("link1", "link3")}
    urdf = Path(load_robot("planar3").urdf_path)
    robot = load_robot_from_urdf(urdf, srdf=yaml_file)
    assert len(robot.collision_model.collisionPairs) == 0
    assert ("link1", "link3") in robot.ignored_pairs
    bad = tmp_path / "bad.yaml"
    bad.write_text("- [link1]\n")
    with pytest.raises(ToolcogError, match=r"bad\.yaml: missing field 'disabled_collisions\.0\.1'"):
        read_disabled_pairs(bad)
    bad.write_text("disabled_colisions: []\n")
    with pytest.raises(ToolcogError, match="did you mean 'disabled_collisions'"):
        read_disabled_pairs(bad)


def test_panda_from_example_robot_data(panda: RobotModel) -> None:
    urdf, _ = panda_paths()
    without_srdf = load_robot_from_urdf(urdf)
    assert panda.nq == 9 and "panda_hand" in panda.frame_names
    # Meshes resolved through package:// to the installed wheel.
    meshes = [o.meshPath for o in panda.collision_model.geometryObjects if "/" in o.meshPath]
    assert meshes and all(Path(m).is_file() for m in meshes), meshes
    n_srdf = len(panda.collision_model.collisionPairs)
    n_all = len(without_srdf.collision_model.collisionPairs)
    assert 0 < n_srdf < n_all
    assert ("panda_hand", "panda_link3") in panda.ignored_pairs
    assert ("panda_hand", "panda_link3") not in without_srdf.ignored_pairs
