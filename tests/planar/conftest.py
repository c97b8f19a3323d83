"""Shared fixtures of the planar tests: the configured tasks, tools, arm and parameters."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.planar.arm import PlanarArm
from toolcog.planar.params import PlanarParams, load_params
from toolcog.planar.task import PlanarTask, load_task
from toolcog.planar.tool2d import Tool2D, load_tool

CONFIG = Path(__file__).resolve().parents[2] / "config" / "planar"
TASK_NAMES = ("task1", "task2", "task3")
TOOL_NAMES = ("tool1", "tool2", "tool3")


@pytest.fixture(scope="session")
def tasks() -> dict[str, PlanarTask]:
    return {name: load_task(CONFIG / f"{name}.yaml") for name in TASK_NAMES}


@pytest.fixture(scope="session")
def tools() -> dict[str, Tool2D]:
    return {name: load_tool(CONFIG / "tools" / f"{name}.yaml") for name in TOOL_NAMES}


@pytest.fixture(scope="session")
def arm() -> PlanarArm:
    return PlanarArm.from_urdf("planar3")


@pytest.fixture(scope="session")
def params() -> PlanarParams:
    return load_params(CONFIG / "params.yaml")


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)
