"""A tool taken from the rack and put back: after the pick, the held tool goes back onto its
pegs where it hung, the hand lets go and backs out, and the tool stays there (SAPIEN)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.commands.task import motion_templates
from toolcog.layout import WorldLayout
from toolcog.sim.tooluse_task import SapienTaskWorld
from toolcog.tooluse.pipeline import task_from_view
from toolcog.tooluse.planner import LocalPlanner
from toolcog.tooluse.scene import load_scene
from toolcog.tooluse.tooluse_robot import ToolUseRobot

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_a_tool_hung_back_stays_on_its_pegs_and_the_hand_is_free() -> None:
    scene = load_scene(ROOT / "config/scenes/s2_trial1.yaml", layout=WorldLayout())
    world = SapienTaskWorld.build(scene, np.random.default_rng(3))
    robot = ToolUseRobot(world.world.robot_config, world.layout, fixtures=world.fixtures())
    planner = LocalPlanner(robot, motion_templates("example"))
    task = task_from_view(world.see_table())
    tools = planner.rack_tools(world.see_rack()).tools
    choice = planner.choose(task, tools, "push", 200, 3)
    assert choice.best is not None and choice.best.plan is not None, choice.reason
    plan = choice.best.plan
    tool = next(t for t in tools if t.label == plan.tool)
    body = world.truth_name(tool.label)
    assert body is not None
    hung = world.world.object_pose(body)

    assert world.put_back(tool, task.object.centre, task.obstacles).ok is False  # none held
    taken = world.grasp(tool, plan)
    assert taken.ok, taken.reason
    assert world.world.object_pose(body).translation[2] - hung.translation[2] > 0.03  # lifted

    back = world.put_back(tool, task.object.centre, task.obstacles)
    assert back.ok and back.reason == "", back.reason
    there = world.world.object_pose(body)
    assert np.linalg.norm(there.translation - hung.translation) < 0.02
    turned = np.arccos(np.clip((np.trace(hung.rotation.T @ there.rotation) - 1) / 2, -1, 1))
    assert turned < np.radians(5.0)
    # the hand is free: it rises and the tool stays on its pegs
    assert world.actions.rise(0.05).ok
    world.world.step(60)
    still = world.world.object_pose(body)
    assert np.linalg.norm(still.translation - there.translation) < 0.005
    assert world.actions.held is None
