"""The Sec. 4.6 world in SAPIEN: a rack of several objects, and what the robot sees of it.

One world for the module (building and the first render take seconds on two cores): the
L tool and the umbrella on the pegs, a mug and a bottle on the shelf, one obstacle.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.tooluse.test_perceive_tools import functional_near
from toolcog.errors import ToolcogError
from toolcog.objects.fixtures import outside_boxes
from toolcog.perception.template import example_template_sets
from toolcog.sim.object_scene import board_front_y
from toolcog.sim.rack_views import see_rack_objects, see_table, truth_names
from toolcog.sim.tooluse_world import TooluseWorld, tooluse_world
from toolcog.tooluse.perceive_tools import perceive_tool

pytestmark = pytest.mark.slow

RACK = ["l_tool", "umbrella", "mug", "bottle"]
OBJECT_XY, TARGET_XY, OBSTACLES_XY = (0.8, 0.1), (1.05, -0.25), [(0.95, -0.05)]


@pytest.fixture(scope="module")
def tw() -> TooluseWorld:
    return tooluse_world(OBJECT_XY, TARGET_XY, OBSTACLES_XY, RACK, np.random.default_rng(0))


@pytest.fixture(scope="module")
def seen(tw):
    return see_rack_objects(tw, np.random.default_rng(1))


@pytest.fixture(scope="module")
def templates() -> dict[str, list]:
    sets = example_template_sets()
    return {"push": sets["push-forward"], "pull": sets["pull-back"]}


def test_every_object_settles_on_the_rack(tw) -> None:
    layout = tw.world.layout
    assert [s.name for s in tw.truth.rack] == RACK
    assert [s.place for s in tw.truth.rack] == ["peg", "peg", "shelf", "shelf"]
    front = board_front_y(layout)
    for slot in tw.truth.rack:
        v = slot.T_world_object.apply(tw.models[slot.name].mesh.vertices)
        assert v[:, 2].min() > layout.rack_z - 0.005, slot.name
        assert front - 0.005 < v[:, 1].min() and v[:, 1].max() < front + 0.25, slot.name
        assert abs(slot.centre[0] - layout.rack_center[0]) < 0.5 * layout.rack_size[0], slot.name
        if slot.place == "peg":
            assert v[:, 2].min() > 0.95 and v[:, 2].max() < layout.rack_z + 0.7, slot.name
    # still: a second more of physics moves nothing
    state = tw.world.get_state()
    tw.world.step(250)
    for slot in tw.truth.rack:
        moved = tw.world.object_pose(slot.name).translation - slot.T_world_object.translation
        assert np.linalg.norm(moved) < 0.003, slot.name
    tw.world.set_state(state)


def test_one_cluster_per_rack_object_near_its_truth(tw, seen) -> None:
    assert [o.label for o in seen] == ["rack0", "rack1", "rack2", "rack3"]
    for obj, slot in zip(seen, tw.truth.rack, strict=True):
        centre = 0.5 * (obj.points.min(axis=0) + obj.points.max(axis=0))
        assert np.linalg.norm(centre - slot.centre) < 0.03, slot.name
        assert tw.truth.nearest_slot(obj.points.mean(axis=0)).name == slot.name
        assert np.all(outside_boxes(obj.points, tw.fixtures, margin=0.0))
        assert obj.normals is not None and len(obj.normals) == len(obj.points)
    assert truth_names(tw, seen) == {f"rack{i}": name for i, name in enumerate(RACK)}


def _world_region(tw, name: str, task: str):
    slot = next(s for s in tw.truth.rack if s.name == name)
    T = slot.T_world_object
    return [r.transformed(T.rotation, T.translation) for r in tw.models[name].regions_for(task)]


def test_the_l_tool_pushes_at_its_ends_and_the_umbrella_pulls(tw, seen, templates) -> None:
    l_tool = perceive_tool(seen[0].points, seen[0].normals, seen[0].viewpoint, templates, "rack0")
    assert l_tool.T_world_plane.rotation[:, 2] @ [0.0, 1.0, 0.0] > 0.9
    for region in _world_region(tw, "l_tool", "push"):
        assert functional_near(l_tool, "push", region.position, region.normal), region
    umbrella = perceive_tool(seen[1].points, seen[1].normals, seen[1].viewpoint, templates, "rack1")
    (crook,) = _world_region(tw, "umbrella", "pull")
    assert functional_near(umbrella, "pull", crook.position, crook.normal, angle=60.0)
    assert not umbrella.usable("push")[: umbrella.tool2d.n_push].all()


def test_the_table_is_seen_within_two_centimetres(tw) -> None:
    table = see_table(tw, np.random.default_rng(2))
    assert np.linalg.norm(table.object_xy - OBJECT_XY) < 0.02
    assert np.linalg.norm(table.target_xy - TARGET_XY) < 0.02
    assert table.obstacles_xy.shape == (1, 2)
    assert np.linalg.norm(table.obstacles_xy[0] - OBSTACLES_XY[0]) < 0.02
    assert table.table_z == pytest.approx(tw.world.layout.table_z, abs=0.005)


def test_bad_rack_lists_are_refused_before_building() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ToolcogError, match="unknown"):
        tooluse_world(OBJECT_XY, TARGET_XY, [], ["l_tool", "spoon"], rng)
    with pytest.raises(ToolcogError, match="repeated"):
        tooluse_world(OBJECT_XY, TARGET_XY, [], ["mug", "mug"], rng)
    with pytest.raises(ToolcogError, match="off the table"):
        tooluse_world((3.0, 0.0), TARGET_XY, [], ["mug"], rng)
    with pytest.raises(ToolcogError, match="do not fit"):
        tooluse_world(OBJECT_XY, TARGET_XY, [], ["rake", "umbrella", "cane", "bottle"], rng)
