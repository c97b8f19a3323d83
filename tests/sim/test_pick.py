"""The physical pick: each robot (by its configuration alone) grasps the L tool from what its
cameras saw, lifts it off its support, holds it up for 2 s and pushes a box with it, the
tool carried by friction only."""

from __future__ import annotations

import numpy as np
import pytest
import sapien

from toolcog.sim.grasp import world_picker
from toolcog.sim.pick_trial import pick_trial, push_with_held_tool

#: Slip bounds while carrying [mm at the grasp point, degrees].
MAX_SLIP_MM, MAX_SLIP_DEG = 5.0, 3.0


@pytest.mark.slow
@pytest.mark.parametrize(("robot", "place"), [("olivia", "rack"), ("panda", "table")])
def test_robot_picks_the_tool_and_holds_it_up(robot: str, place: str) -> None:
    rng = np.random.default_rng(11)
    trial = pick_trial(robot, place, rng)  # type: ignore[arg-type]
    world, name = trial.world, trial.tool.name
    body = world.objects[name].find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    assert not body.kinematic and not body.disable_gravity  # a free body: gravity, contact
    rest = world.object_pose(name).translation
    picker = world_picker(world)
    report = picker.pick(name, trial.sequence, rng, trial.obstacles(), hold=2.0)
    assert report.lifted, report.reason
    assert world.object_pose(name).translation[2] - rest[2] > 0.04  # up off its support
    assert report.slip_carry.mm < MAX_SLIP_MM and report.slip_carry.deg < MAX_SLIP_DEG
    assert report.slip_hold.mm < 0.5 and report.slip_hold.deg < 0.5
    # the held tool, attached to the kinematics (eq. 20), pushes a box with its end
    pushed, moved = push_with_held_tool(trial, picker, rng)
    assert pushed.done, pushed.reason
    assert moved > 0.06  # of 8 cm asked
    assert pushed.slip.mm < MAX_SLIP_MM and pushed.slip.deg < MAX_SLIP_DEG
    # only the fingers hold it: opened, they let it drop
    in_hand = picker.in_hand(name)
    picker.io.open_gripper()
    picker.io.wait(0.4)
    assert picker.slip(name, in_hand).mm > 15.0  # fell out of the hand (onto the table)
