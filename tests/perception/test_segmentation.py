"""Scene segmentation: table plane, object / goal / obstacles by colour, tool on the rack."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.perception.segmentation import segment_rack_tool, segment_table_scene

YELLOW, RED, GREY, BROWN = (1.0, 0.9, 0.1), (0.9, 0.1, 0.1), (0.5, 0.5, 0.5), (0.55, 0.4, 0.25)


def _cylinder(rng, centre_xy, radius, height, z0, n):
    """Points a camera at -x sees of an upright cylinder: the top disc and the near half."""
    a = rng.uniform(-np.pi / 2, np.pi / 2, n) + np.pi
    z = rng.uniform(z0, z0 + height, n)
    side = np.column_stack(
        [centre_xy[0] + radius * np.cos(a), centre_xy[1] + radius * np.sin(a), z]
    )
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    b = rng.uniform(0, 2 * np.pi, n)
    top = np.column_stack(
        [centre_xy[0] + r * np.cos(b), centre_xy[1] + r * np.sin(b), np.full(n, z0 + height)]
    )
    return np.vstack([side, top])


def _table(rng: np.random.Generator, table_z: float) -> np.ndarray:
    """The table top's points, 1 mm of noise in height."""
    xy = rng.uniform([0.3, -0.5], [1.3, 0.5], (30000, 2))
    return np.column_stack([xy, table_z + rng.normal(0, 0.001, len(xy))])


def _disc(rng: np.random.Generator, centre_xy, table_z: float, n: int = 500) -> np.ndarray:
    """A flat target disc of 2.5 cm radius lying on the table."""
    r = 0.025 * np.sqrt(rng.uniform(0, 1, n))
    b = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack(
        [centre_xy[0] + r * np.cos(b), centre_xy[1] + r * np.sin(b), np.full(n, table_z + 0.002)]
    )


def _segment(rng: np.random.Generator, parts):
    """segment_table_scene of the (colour, points) parts, colours with noise."""
    points = np.vstack([p for _, p in parts])
    colours = np.vstack([np.tile(c, (len(p), 1)) for c, p in parts])
    return segment_table_scene(points, colours + rng.normal(0, 0.03, colours.shape))


def _table_scene(rng: np.random.Generator):
    table_z = 0.75
    table = _table(rng, table_z)
    obj = _cylinder(rng, (0.7, 0.1), 0.04, 0.1, table_z, 800)
    obstacle = _cylinder(rng, (0.9, -0.2), 0.02, 0.15, table_z, 600)
    goal = _disc(rng, (1.1, 0.3), table_z)
    points = np.vstack([table, obj, obstacle, goal]) + rng.normal(
        0, 0.001, (len(table) + len(obj) + len(obstacle) + len(goal), 3)
    )
    colours = np.vstack(
        [
            np.tile(c, (len(p), 1))
            for c, p in ((BROWN, table), (YELLOW, obj), (GREY, obstacle), (RED, goal))
        ]
    )
    return points, colours + rng.normal(0, 0.03, colours.shape)


def test_table_scene_positions_within_a_centimetre() -> None:
    rng = np.random.default_rng(0)
    points, colours = _table_scene(rng)
    scene = segment_table_scene(points, colours)
    assert scene.table.normal @ [0, 0, 1] > 0.99
    assert scene.object is not None and scene.goal is not None
    assert np.linalg.norm(scene.object.position[:2] - [0.7, 0.1]) < 0.01
    assert np.linalg.norm(scene.goal.position[:2] - [1.1, 0.3]) < 0.01
    assert len(scene.obstacles) == 1
    assert np.linalg.norm(scene.obstacles[0].position[:2] - [0.9, -0.2]) < 0.01
    assert scene.object.height == pytest.approx(0.1, abs=0.01)
    assert scene.obstacles[0].height == pytest.approx(0.15, abs=0.01)


def test_an_obstacle_touching_the_object_is_told_apart_by_colour() -> None:
    rng = np.random.default_rng(1)
    table_z = 0.75
    table = _table(rng, table_z)
    obj = _cylinder(rng, (0.7, 0.1), 0.04, 0.1, table_z, 1200)
    obstacle = _cylinder(rng, (0.7, 0.161), 0.02, 0.15, table_z, 600)  # 1 mm gap
    rim = obj[obj[:, 2] > table_z + 0.099][:60]  # shaded rim points, not yellow
    goal = _disc(rng, (1.1, 0.1), table_z)
    parts = ((BROWN, table), (YELLOW, obj), (GREY, obstacle), (GREY, rim), (RED, goal))
    scene = _segment(rng, parts)
    assert scene.object is not None
    assert np.linalg.norm(scene.object.position[:2] - [0.7, 0.1]) < 0.01
    assert len(scene.obstacles) == 1  # the rim is no obstacle
    assert np.linalg.norm(scene.obstacles[0].position[:2] - [0.7, 0.161]) < 0.01


def test_a_target_beside_the_object_is_told_apart_by_colour() -> None:
    rng = np.random.default_rng(2)
    table_z = 0.75
    table = _table(rng, table_z)
    obj = _cylinder(rng, (0.7, 0.1), 0.04, 0.1, table_z, 1200)
    goal = _disc(rng, (0.62, 0.1), table_z)  # 1.5 cm from the object's seen side
    scene = _segment(rng, ((BROWN, table), (YELLOW, obj), (RED, goal)))
    assert scene.goal is not None and scene.object is not None
    assert np.linalg.norm(scene.goal.position[:2] - [0.62, 0.1]) < 0.01
    assert np.linalg.norm(scene.object.position[:2] - [0.7, 0.1]) < 0.01
    assert scene.obstacles == ()


def test_table_scene_accepts_8_bit_colours_and_reports_missing_ones() -> None:
    rng = np.random.default_rng(1)
    points, colours = _table_scene(rng)
    scene = segment_table_scene(points, np.clip(colours, 0, 1) * 255)
    assert scene.object is not None
    no_goal = segment_table_scene(points, colours, goal_colour=(0.0, 0.0, 1.0))
    assert no_goal.goal is None


def test_bad_colours_are_refused() -> None:
    rng = np.random.default_rng(2)
    points, colours = _table_scene(rng)
    with pytest.raises(ToolcogError, match="colours"):
        segment_table_scene(points, colours[:-1])
    colours[0, 0] = np.nan
    with pytest.raises(ToolcogError, match="NaN"):
        segment_table_scene(points, colours)


def test_tool_in_front_of_the_rack_plane() -> None:
    rng = np.random.default_rng(3)
    # rack board: the plane x = 1.0, seen from the origin; a floor below it
    yz = rng.uniform([-0.4, 0.0], [0.4, 1.2], (20000, 2))
    board = np.column_stack([np.full(len(yz), 1.0), yz]) + rng.normal(0, 0.001, (len(yz), 3))
    floor_xy = rng.uniform([0.3, -0.4], [1.0, 0.4], (8000, 2))
    floor = np.column_stack([floor_xy, np.zeros(len(floor_xy))])
    # an L-shaped tool hanging 4 cm in front of the board
    shaft = np.column_stack(
        [np.full(3000, 0.96), rng.uniform(-0.015, 0.015, 3000), rng.uniform(0.3, 0.7, 3000)]
    )
    hook = np.column_stack(
        [np.full(800, 0.96), rng.uniform(0.015, 0.12, 800), rng.uniform(0.3, 0.33, 800)]
    )
    points = np.vstack([board, floor, shaft, hook])
    result = segment_rack_tool(points, viewpoint=(0.0, 0.0, 0.8))
    assert result.rack.normal @ [-1.0, 0.0, 0.0] > 0.99
    assert len(result.tool.indices) == len(shaft) + len(hook)
    assert set(result.tool.indices.tolist()) == set(range(len(board) + len(floor), len(points)))


def test_rack_without_a_tool_is_an_error() -> None:
    rng = np.random.default_rng(4)
    yz = rng.uniform([-0.4, 0.0], [0.4, 1.2], (5000, 2))
    board = np.column_stack([np.full(len(yz), 1.0), yz])
    with pytest.raises(ToolcogError, match="no tool"):
        segment_rack_tool(board, viewpoint=(0.0, 0.0, 0.8))
