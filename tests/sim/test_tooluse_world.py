"""The Sec. 4.6 world in SAPIEN: a rack of several objects, and what the robot sees of it.

One world for the module (building and the first render take seconds on two cores): the
L tool and the umbrella on the pegs, a mug and a bottle on the shelf, one obstacle.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.tooluse.test_perceive_tools import functional_near
from toolcog.errors import ToolcogError
from toolcog.messages import decode, encode
from toolcog.messages.sensors import RgbdFrame
from toolcog.messages.sim import frame_message, message_frame
from toolcog.objects.fixtures import outside_boxes
from toolcog.perception.camera_frames import CameraFrame, ViewCloud, with_depth_noise
from toolcog.perception.rack import SeenObject, perceive_rack_objects
from toolcog.perception.regions import rack_camera_names, rack_region, table_region
from toolcog.perception.template import example_template_sets
from toolcog.sim.object_scene import board_front_y, capture_frame, capture_rack_frames
from toolcog.sim.rack_views import see_rack_objects, see_table, truth_names
from toolcog.sim.tooluse_world import TooluseWorld, tooluse_world
from toolcog.tooluse.camera_views import object_in, rack_objects_in, table_in
from toolcog.tooluse.perceive_tools import perceive_object, perceive_table, perceive_tool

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


# --- frames and clouds apart: the frames over the bus are seen as in one process --------


def _over_the_bus(frame: CameraFrame) -> CameraFrame:
    return message_frame(decode(encode(frame_message(frame, 3, 1.5)), RgbdFrame))


def _pre_split_view(frame: CameraFrame, rng: np.random.Generator) -> ViewCloud:
    """The cloud as the simulator made it before frames and clouds were split: the noise
    put on each back-projected point along its ray, in float64."""
    points, rgb = frame.point_cloud(rng, 0.001)
    return ViewCloud(points, rgb / 255.0, frame.T_world_camera.translation)


def _alike(a: list[SeenObject], b: list[SeenObject]) -> None:
    """The same objects, up to the few border points open3d's parallel DBSCAN assigns
    differently from run to run (even on the same cloud)."""
    assert [o.label for o in a] == [o.label for o in b]
    for x, y in zip(a, b, strict=True):
        assert abs(len(x.points) - len(y.points)) <= 0.002 * len(y.points), x.label
        assert np.allclose(x.points.mean(axis=0), y.points.mean(axis=0), atol=1e-4), x.label
        assert np.array_equal(x.viewpoint, y.viewpoint)


def test_rack_frames_over_the_bus_give_the_in_process_objects(tw, seen) -> None:
    layout = tw.world.layout
    frames = [_over_the_bus(f) for f in capture_rack_frames(tw.world, np.random.default_rng(1))]
    assert [f.name for f in frames] == rack_camera_names(list(tw.world.cameras))
    split = rack_objects_in(frames, tw.fixtures, layout)
    _alike(split, seen)
    # against the pre-split arithmetic on the same rendered frames
    clean = [tw.world.capture(f.name) for f in frames]
    rng = np.random.default_rng(1)
    views = [rack_region(_pre_split_view(f, rng), layout) for f in clean]
    _alike(split, perceive_rack_objects(views, tw.fixtures, shelf_z=layout.rack_z))


def test_a_table_frame_over_the_bus_gives_the_in_process_table(tw) -> None:
    layout = tw.world.layout
    frame = capture_frame(tw.world, "table", np.random.default_rng(2))
    assert np.array_equal(_over_the_bus(frame).depth, frame.depth)
    split = table_in(_over_the_bus(frame), layout)
    here = see_table(tw, np.random.default_rng(2))
    cloud = table_region(
        _pre_split_view(tw.world.capture("table"), np.random.default_rng(2)), layout
    )
    before = perceive_table(cloud.points, cloud.colours)
    for other in (here, before):
        for field in ("object_xy", "target_xy", "obstacles_xy", "obstacle_radii"):
            assert np.allclose(getattr(split, field), getattr(other, field), atol=1e-4), field
    xy = object_in(_over_the_bus(frame), layout)
    assert np.allclose(xy, perceive_object(cloud.points, cloud.colours), atol=1e-4)


def test_depth_noise_is_drawn_like_the_pre_split_cloud(tw) -> None:
    frame = tw.world.capture("table")
    noisy = with_depth_noise(frame, np.random.default_rng(4), 0.002)
    assert noisy.depth.dtype == np.float32 and np.array_equal(noisy.depth > 0, frame.depth > 0)
    moved = (noisy.depth - frame.depth)[frame.depth > 0]
    assert 0.0015 < float(np.std(moved)) < 0.0025
    points, _ = frame.point_cloud(np.random.default_rng(4), 0.002)
    assert np.allclose(noisy.point_cloud()[0], points, atol=1e-5)
    with pytest.raises(ToolcogError, match="sigma"):
        with_depth_noise(frame, np.random.default_rng(4), -1.0)
