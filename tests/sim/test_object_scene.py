"""Library objects on the rack and on the table in SAPIEN, seen by the world's cameras."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.layout import WorldLayout
from toolcog.objects.library import make_object
from toolcog.perception.cloud import fuse_views
from toolcog.perception.segmentation import segment_rack_tool, segment_table_scene
from toolcog.sim.object_scene import (
    add_mesh_object,
    board_front_y,
    rack_cameras,
    rack_pose,
    render_cloud,
    render_rack_object,
    table_cameras,
    table_scene,
)
from toolcog.sim.world import World

LAYOUT = WorldLayout()


def test_rack_pose_is_seeded_and_in_front_of_the_board():
    model = make_object("l_tool")
    a = rack_pose(model, LAYOUT, np.random.default_rng(4))
    b = rack_pose(model, LAYOUT, np.random.default_rng(4))
    c = rack_pose(model, LAYOUT, np.random.default_rng(5))
    np.testing.assert_allclose(a.as_matrix(), b.as_matrix())
    assert not np.allclose(a.as_matrix(), c.as_matrix())
    v = a.apply(np.asarray(model.mesh.vertices))
    assert v[:, 1].min() > board_front_y(LAYOUT) + 0.01  # clear of the board
    assert v[:, 2].min() > LAYOUT.rack_z + 0.02  # clear of the shelf


def test_tool_on_the_rack_is_segmented_where_it_was_put():
    cameras = rack_cameras(LAYOUT, width=640, height=480, views=1)
    views, placed = render_rack_object(
        make_object("l_tool"), np.random.default_rng(2), 0.001, LAYOUT, cameras
    )
    (cloud,) = views
    assert np.all(np.isfinite(cloud.points)) and cloud.colours.shape == cloud.points.shape
    rack = segment_rack_tool(cloud.points, cloud.colours, viewpoint=cloud.viewpoint)
    assert abs(rack.rack.normal[1]) > 0.99  # the board faces +y
    centre = placed.center
    # the footprint centre in the board plane (x, z) is the placed mesh's centre
    np.testing.assert_allclose(rack.tool.position[[0, 2]], centre[[0, 2]], atol=0.01)
    # what was seen lies on the tool: its front within noise of the mesh's front face
    v = placed.T_world_object.apply(np.asarray(placed.model.mesh.vertices))
    assert abs(np.percentile(rack.tool.points[:, 1], 95) - v[:, 1].max()) < 0.01
    assert len(rack.tool.points) > 300


# the spatula's blade is 4 mm thin: found by its colour, in a 640x480 image
@pytest.mark.parametrize(
    ("obstacle", "width", "height"), [("box", 320, 240), ("spatula", 640, 480)]
)
def test_table_scene_positions_within_a_centimetre(obstacle: str, width: int, height: int):
    world = World(LAYOUT, table_cameras(LAYOUT, width, height))
    rng = np.random.default_rng(7)
    truth = table_scene(world, rng, obstacle_models=(make_object(obstacle),))
    cloud = render_cloud(world, "table", rng, 0.001)
    scene = segment_table_scene(cloud.points, cloud.colours)
    assert scene.object is not None and scene.goal is not None
    np.testing.assert_allclose(scene.object.position[:2], truth.object[:2], atol=0.01)
    np.testing.assert_allclose(scene.goal.position[:2], truth.goal[:2], atol=0.01)
    near = [
        k for k in scene.obstacles if np.linalg.norm(k.position[:2] - truth.obstacles[0][:2]) < 0.01
    ]
    assert len(near) == 1
    with pytest.raises(ToolcogError, match="already"):
        add_mesh_object(world, "object", make_object("ball").mesh, world.object_pose("object"))


def test_the_low_rack_view_sees_what_the_high_one_cannot():
    model = make_object("hockey_stick")
    views, placed = render_rack_object(model, np.random.default_rng(3), 0.0, LAYOUT)
    assert [len(v.points) > 300 for v in views] == [True, True]
    high, low = (v.viewpoint for v in views)
    assert low[2] < placed.center[2] < high[2]
    points, normals = fuse_views([(v.points, v.viewpoint) for v in views])
    assert len(points) == sum(len(v.points) for v in views)
    # every normal faces the camera that saw its point
    split = len(views[0].points)
    for part, eye in ((slice(0, split), high), (slice(split, None), low)):
        towards = eye - points[part]
        assert np.all(np.einsum("ij,ij->i", normals[part], towards) >= 0)
    # on the stick, surface facing down (the undersides of its shaft and blade) is seen
    # from below only
    v = placed.T_world_object.apply(np.asarray(model.mesh.vertices))
    on_tool = np.all((points > v.min(axis=0) - 0.005) & (points < v.max(axis=0) + 0.005), axis=1)
    down = normals[:, 2] < -0.9
    assert np.count_nonzero(down[split:] & on_tool[split:]) > 100
    assert np.count_nonzero(down[:split] & on_tool[:split]) == 0
    with pytest.raises(ToolcogError, match="1, 2 or 3"):
        rack_cameras(LAYOUT, views=4)
    names = [c.name for c in rack_cameras(LAYOUT, views=3)]
    assert names == ["rack", "rack-low", "rack-low-left"]
