"""The rack's tools as they truly are, and the random placements a tool can do."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.layout import WorldLayout
from toolcog.sim.true_tools import ToolReach, true_rack_tools
from toolcog.tooluse.placements import DEFAULT_RACK, random_scenes
from toolcog.tooluse.scene import Scene, load_scene, parse_scene

SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes"
LAYOUT = WorldLayout()


@pytest.fixture(scope="module")
def olivia() -> RobotConfig:
    return load_robot_config("olivia")


@pytest.fixture(scope="module")
def reach(olivia: RobotConfig) -> ToolReach:
    return ToolReach(olivia, LAYOUT, DEFAULT_RACK, nsim=200)


def test_the_hung_tools_are_seen_whole_and_usable_anywhere(olivia: RobotConfig) -> None:
    tools = true_rack_tools(DEFAULT_RACK, LAYOUT, olivia.gripper.force)
    assert sorted(t.truth_name or "" for t in tools) == ["l_tool", "umbrella"]  # mug, bottle stand
    for tool in tools:
        assert tool.tool2d.n_push > 10 and tool.tool2d.n_grasp > 0
        for motion in ("push", "pull"):
            assert tool.usable(motion).all()
        # the rack's tools hang in front of the board: the plane faces the room (+y)
        assert tool.T_world_plane.rotation[1, 2] > 0.9


def test_a_table_s2_placement_is_within_a_tool_and_a_far_one_is_not(reach: ToolReach) -> None:
    assert reach(load_scene(SCENES / "s2_trial1.yaml", layout=LAYOUT))
    far = parse_scene(
        {"object": [1.25, 0.5], "target": [1.3, 0.7], "rack": list(DEFAULT_RACK)},
        "far",
        "far",
        layout=LAYOUT,
    )
    assert not reach(far)


def test_a_placement_only_a_grasp_the_pegs_block_could_do_is_not_within_a_tool(
    olivia: RobotConfig, reach: ToolReach
) -> None:
    # random_17_5: a far push the L does only held at its foot, over a peg on the rack
    scene = parse_scene(
        {
            "object": [1.057, -0.01],
            "target": [0.923, -0.212],
            "rack": list(DEFAULT_RACK),
            "seed": 5,
        },
        "random_17_5",
        "random_17_5",
        layout=LAYOUT,
    )
    assert [f.name for f in reach.robot.fixtures] == ["peg0", "peg1", "peg2", "peg3"]
    assert not reach(scene)
    assert ToolReach(olivia, LAYOUT, DEFAULT_RACK, nsim=200, pegs=False)(scene)


def test_random_placements_keep_only_what_the_check_accepts(olivia: RobotConfig) -> None:
    asked: list[Scene] = []

    def every_other(scene: Scene) -> bool:
        asked.append(scene)
        return len(asked) % 2 == 0

    scenes = random_scenes(2, 3, olivia, LAYOUT, tool_can_do=every_other)
    assert len(asked) == 4
    for kept in scenes:
        assert any(np.array_equal(kept.object_xy, s.object_xy) for s in asked[1::2])
