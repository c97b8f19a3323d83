"""The SAPIEN world: seeded scenes, state round trip, world-frame point clouds."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.layout import WorldLayout
from toolcog.sim.cameras import CameraSpec, look_at
from toolcog.sim.scenes import reset_tabletop, tabletop_scene

LAYOUT = WorldLayout()
SMALL = (
    CameraSpec(
        "table",
        width=96,
        height=72,
        pose=look_at((0.85, 0.0, 2.0), (0.85, 0.0, LAYOUT.table_z), up=(1, 0, 0)),
    ),
    CameraSpec("head", width=96, height=72, mount_link="head_camera"),
)


@pytest.fixture(scope="module")
def world():
    return tabletop_scene(np.random.default_rng(3), 2, cameras=SMALL)


def test_seeded_scenes_reproduce_the_observation(world):
    other = tabletop_scene(np.random.default_rng(3), 2, cameras=SMALL)
    a, b = world.capture("table"), other.capture("table")
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    different = tabletop_scene(np.random.default_rng(4), 2, cameras=SMALL)
    assert not np.array_equal(a.depth, different.capture("table").depth)


def test_state_round_trip_restores_the_scene(world):
    state = world.get_state()
    before = world.capture("head")
    q = world.joint_positions()
    q[1] -= 0.3  # turn the waist (right, as olivia turns): the head camera moves
    world.set_joint_targets(q)
    world.step(60)
    assert not np.allclose(world.joint_positions(), state.qpos, atol=1e-3)
    world.set_state(state)
    np.testing.assert_allclose(world.joint_positions(), state.qpos, atol=1e-6)
    for name in world.objects:
        np.testing.assert_allclose(
            world.get_state().object_poses[name], state.object_poses[name], atol=1e-6
        )
    after = world.capture("head")
    np.testing.assert_allclose(after.depth, before.depth, atol=1e-4)


def test_point_cloud_is_in_the_world_frame(world):
    frame = world.capture("table")
    # one pinhole model: the renderer's intrinsics are the spec's (to float32 precision)
    np.testing.assert_allclose(frame.K, SMALL[0].pinhole.K, rtol=1e-6)
    points, colors = frame.point_cloud()
    assert points.shape[1] == 3 and colors.shape == points.shape
    # every point projects back into the image, at its depth
    T_optical_world = frame.T_world_camera.inverse()
    in_camera = T_optical_world.apply(points)
    assert frame.pinhole.in_image(frame.pinhole.project(in_camera)).all()
    on_table = points[(np.abs(points[:, 2] - LAYOUT.table_z) < 0.01)]
    assert len(on_table) > 0.3 * len(points)
    assert abs(np.median(on_table[:, 2]) - LAYOUT.table_z) < 1e-3
    # An object's top face is seen at its true height.
    name = next(iter(world.objects))
    center = world.object_pose(name).translation
    height = 2 * (center[2] - LAYOUT.table_z)
    near = points[np.linalg.norm(points[:, :2] - center[:2], axis=1) < 0.008]
    assert abs(near[:, 2].max() - (LAYOUT.table_z + height)) < 3e-3


def test_depth_noise(world):
    frame = world.capture("table")
    clean, _ = frame.point_cloud()
    noisy, _ = frame.point_cloud(np.random.default_rng(0), depth_noise=0.005)
    along = np.linalg.norm(noisy - clean, axis=1)
    assert 0.002 < np.mean(along) < 0.01
    with pytest.raises(ToolcogError):
        frame.point_cloud(depth_noise=0.005)


def test_bad_input_is_rejected(world):
    with pytest.raises(ToolcogError, match="cameras"):
        world.capture("nope")
    with pytest.raises(ToolcogError, match="finite"):
        world.set_joint_targets(np.full(world.robot.dof, np.nan))
    with pytest.raises(ToolcogError, match="links"):
        world.link("no_such_link")


def test_reset_of_one_world_reproduces_the_observation(world):
    reset_tabletop(world, np.random.default_rng(11), 3)
    first = world.capture("table")
    q = world.joint_positions()
    q[1] -= 0.4
    world.set_joint_targets(q)
    world.step(30)
    reset_tabletop(world, np.random.default_rng(11), 3)
    again = world.capture("table")
    np.testing.assert_array_equal(first.depth, again.depth)
    np.testing.assert_array_equal(first.rgb, again.rgb)
    assert sorted(world.objects) == ["object0", "object1", "object2"]


def test_a_convex_part_tool_rests_on_the_rack():
    from toolcog.kinematics.poses import SE3
    from toolcog.sim.world import World

    w = World(cameras=SMALL[:1])
    handle = np.array([[x, y, z] for x in (0, 0.3) for y in (-0.015, 0.015) for z in (0, 0.02)])
    hook = np.array([[x, y, z] for x in (0.27, 0.3) for y in (-0.015, 0.1) for z in (0, 0.02)])
    rack = w.layout
    pose = SE3.from_translation(
        [rack.rack_center[0] - 0.15, rack.rack_center[1] - 0.05, rack.rack_z + 0.001]
    )
    w.add_convex_object("tool", [handle, hook], pose)
    w.step(100)
    settled = w.object_pose("tool").translation
    assert abs(settled[2] - rack.rack_z) < 3e-3  # resting on the shelf, not fallen through
    with pytest.raises(ToolcogError, match="already"):
        w.add_convex_object("tool", [handle], pose)
    w.remove_object("tool")
    with pytest.raises(ToolcogError, match="no object"):
        w.object_pose("tool")


def test_a_goal_marker_is_seen_but_not_felt():
    from toolcog.sim.world import World

    w = World(cameras=SMALL[:1])
    goal = np.array([0.85, 0.0, LAYOUT.table_z])
    w.add_marker("goal", goal, 0.05)
    points, colors = w.capture("table").point_cloud()
    on_disc = np.linalg.norm(points[:, :2] - goal[:2], axis=1) < 0.03
    assert on_disc.any() and np.all(np.abs(points[on_disc, 2] - (LAYOUT.table_z + 0.002)) < 1e-3)
    assert np.all(colors[on_disc, 0] > 2 * colors[on_disc, 2])  # red
    assert not any(
        c.bodies[0].entity.name == "goal" or c.bodies[1].entity.name == "goal"
        for c in w.scene.get_contacts()
    )


def test_random_table_objects_are_cubes_and_cylinders_of_the_configured_sizes():
    from toolcog.functionality.config import load_acquisition_config
    from toolcog.sim.scenes import random_table_objects

    o = load_acquisition_config().objects
    objects = random_table_objects(np.random.default_rng(2), WorldLayout(), 30)
    assert {p.spec.shape for p in objects} == {"box", "cylinder"}
    for p in objects:
        assert all(o.min_size <= s <= o.max_size for s in p.spec.size)
        if p.spec.shape == "box":
            assert p.spec.size[0] == p.spec.size[1] == p.spec.size[2]
    small = random_table_objects(np.random.default_rng(2), WorldLayout(), 10, (0.01, 0.015))
    assert all(max(p.spec.size) <= 0.015 for p in small)
    with pytest.raises(ToolcogError, match="size range"):
        random_table_objects(np.random.default_rng(2), WorldLayout(), 1, (0.05, 0.02))
