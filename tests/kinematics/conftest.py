"""Shared fixtures: the planar arm of the repository and the Franka Panda of example-robot-data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.kinematics.robot_model import (
    RobotModel,
    example_robot_data_share,
    load_robot,
    load_robot_from_urdf,
)


def panda_paths() -> tuple[Path, Path]:
    root = example_robot_data_share() / "example-robot-data" / "robots" / "panda_description"
    return root / "urdf" / "panda.urdf", root / "srdf" / "panda.srdf"


@pytest.fixture(scope="session")
def planar3() -> RobotModel:
    return load_robot("planar3")


@pytest.fixture(scope="session")
def panda() -> RobotModel:
    urdf, srdf = panda_paths()
    return load_robot_from_urdf(urdf, srdf=srdf)


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


#: The Panda's "default" group state of its SRDF (fingers slightly open).
PANDA_HOME = np.array([0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398, 0.001, 0.001])
