"""perceive_tool / perceive_table on synthetic clouds (ray-cast library meshes, no simulator)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.perception.test_segmentation import _table_scene
from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, rotation_x
from toolcog.objects.library import make_object
from toolcog.objects.sampling import cast_view, look_at_camera
from toolcog.perception.matching import FunctionalityCandidate
from toolcog.perception.template import example_template_sets
from toolcog.tooluse.perceive_tools import (
    BackingRule,
    NotATool,
    SeenObject,
    backed_push_points,
    facing_plane_frame,
    perceive_rack,
    perceive_table,
    perceive_tool,
    seen_thickness,
    widest_section,
    with_shared_faces,
)

#: An object hung with its flat side towards the robot (+y), as on the rack board.
T_WORLD_HUNG = SE3(rotation_x(-np.pi / 2), np.array([0.0, -0.9, 1.1]))


def hung_views(name: str, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, object]:
    """Two views from in front of (+y) an object hung like on the rack, as the rack
    cameras see it: points, normals, mean viewpoint, the model."""
    obj = make_object(name)
    centre = T_WORLD_HUNG.apply(obj.mesh.bounds.mean(axis=0))
    rng = np.random.default_rng(seed)
    # as the rack cameras: from the left above and from the right below
    cams = [
        look_at_camera(centre, 1.0, az, el, width=640, height=480)
        for az, el in ((2.36, 0.6), (0.9, -0.2))
    ]
    views = [cast_view(obj.mesh, T_WORLD_HUNG, c, rng) for c in cams]
    viewpoint = np.mean([c.position for c in cams], axis=0)
    return (
        np.vstack([v.points for v in views]),
        np.vstack([v.normals for v in views]),
        viewpoint,
        obj,
    )


@pytest.fixture(scope="module")
def templates() -> dict[str, list]:
    sets = example_template_sets()
    return {"push": sets["push-forward"], "pull": sets["pull-back"]}


@pytest.fixture(scope="module")
def l_tool(templates):
    points, normals, viewpoint, obj = hung_views("l_tool")
    return perceive_tool(points, normals, viewpoint, templates, "rack0", "l_tool"), obj


def functional_near(
    tool, motion: str, world_point: np.ndarray, world_normal: np.ndarray, angle: float = 45.0
) -> bool:
    """Whether a push point functional for ``motion`` lies within 3 cm of ``world_point``
    with its normal within ``angle`` [°] of ``world_normal``."""
    T_plane_world = tool.T_world_plane.inverse()
    p = T_plane_world.apply(world_point)[:2]
    n = T_plane_world.apply_direction(world_normal)[:2]
    t = tool.tool2d
    near = np.linalg.norm(t.push_points - p, axis=1) < 0.03
    aligned = t.push_normals @ n > np.cos(np.deg2rad(angle)) * np.linalg.norm(n)
    return bool(np.any(near & aligned & tool.usable(motion)))


def test_the_plane_faces_the_viewer_and_holds_the_outline(l_tool) -> None:
    tool, obj = l_tool
    z = tool.T_world_plane.rotation[:, 2]
    assert z @ np.array([0.0, 1.0, 0.0]) > 0.95
    # the outline, mapped to the world, covers the L's true footprint (≈ its area)
    from shapely.geometry import Polygon

    area = Polygon(tool.tool2d.outline).area
    p = obj.params
    true_area = p["long_length"] * p["width"] + p["short_length"] * p["width"]
    assert abs(area - true_area) < 0.25 * true_area
    # seen surface in front, the rest behind: every point at z <= ~0 in the plane frame
    local = tool.T_world_plane.inverse().apply(tool.points)
    assert np.percentile(local[:, 2], 98) == pytest.approx(0.0, abs=1e-6)
    assert 0.01 <= tool.thickness <= 0.08


@pytest.mark.parametrize("name", ["bottle", "umbrella", "l_tool"])
def test_thickness_is_no_more_than_the_widest_section(name: str, templates) -> None:
    """Two views round a section see more than its front half: twice the seen depth is
    1.8 times a bottle's here. Capped by the widest section, a round tool's thickness comes
    within 15% of the truth (held too high, it would tip the object over), and at most 3%
    under it (the tool's underside would come down onto the table)."""
    points, normals, viewpoint, obj = hung_views(name)
    tool = perceive_tool(points, normals, viewpoint, templates, "rack0")
    true_depth = float(obj.mesh.extents.min())
    doubled = seen_thickness(tool.points, tool.T_world_plane)
    assert tool.thickness == pytest.approx(min(doubled, widest_section(tool.tool2d)))
    assert tool.thickness >= 0.97 * true_depth
    if name != "l_tool":  # a flat bar is wider than deep: only the cap is checked there
        assert tool.thickness <= 1.15 * true_depth < doubled


def test_l_tool_pushes_at_its_end_and_pulls_at_its_hook(l_tool) -> None:
    tool, obj = l_tool
    # the long arm's end (the short arm's tip faces down, out of both cameras' sight)
    end = obj.regions_for("push")[0]
    assert end.normal @ [-1.0, 0.0, 0.0] > 0.99
    point, normal = T_WORLD_HUNG.apply(end.position), T_WORLD_HUNG.apply_direction(end.normal)
    assert functional_near(tool, "push", point, normal)
    hook = obj.regions_for("pull")[0]
    point, normal = T_WORLD_HUNG.apply(hook.position), T_WORLD_HUNG.apply_direction(hook.normal)
    assert functional_near(tool, "pull", point, normal)
    # candidates back some push points, not all: the hook's inside is no pushing face; the
    # pull's backing spreads over the bay's two faces (15 cm), not round the outside
    assert 0 < tool.usable("pull").sum() < 0.4 * tool.tool2d.n_push
    assert tool.usable("push").sum() < tool.tool2d.n_push


def test_a_viewpoint_behind_flips_the_frame_and_keeps_the_outline(l_tool) -> None:
    from shapely.geometry import Point, Polygon

    from toolcog.perception.outline2d import outline_in_plane

    tool, _ = l_tool
    behind = tool.points.mean(axis=0) - np.array([0.0, 1.0, 0.0])
    frame = facing_plane_frame(tool.points, behind)
    assert frame.rotation[:, 2] @ tool.T_world_plane.rotation[:, 2] < -0.95
    assert np.linalg.det(frame.rotation) == pytest.approx(1.0)
    # in either frame the traced outline is counter-clockwise and holds the points
    for T in (tool.T_world_plane, frame):
        outline = Polygon(outline_in_plane(tool.points, T))
        assert outline.exterior.is_ccw
        local = T.inverse().apply(tool.points[::25])[:, :2]
        grown = outline.buffer(0.004)
        assert np.mean([grown.contains(Point(*q)) for q in local]) > 0.97


def test_the_backing_rule() -> None:
    from toolcog.planar.tool2d import Tool2D

    square = Tool2D.from_outline([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]], "sq")
    frame = SE3(np.eye(3), np.zeros(3))

    def cand(position, direction) -> FunctionalityCandidate:
        return FunctionalityCandidate(
            np.array(position, float), np.array(direction, float), 1.0, frame
        )

    # at the middle of the +x side, pointing +x: backs the push points there
    mask = backed_push_points(square, frame, [cand([0.1, 0.05, -0.01], [1, 0, 0])])
    assert mask.any()
    assert np.all(square.push_normals[mask] @ [1, 0] > 0.99)
    assert np.all(np.abs(square.push_points[mask, 1] - 0.05) < 0.03)
    # pointing out of the plane (the face towards the camera): backs nothing
    assert not backed_push_points(square, frame, [cand([0.1, 0.05, 0], [0, 0, 1])]).any()
    # too far away
    assert not backed_push_points(square, frame, [cand([0.2, 0.05, 0], [1, 0, 0])]).any()
    assert not backed_push_points(square, frame, []).any()


def test_a_pull_backs_the_whole_face_its_candidate_is_on() -> None:
    from toolcog.planar.tool2d import Tool2D

    # a 30 cm long side (+x normal) and the short ones round it
    bar = Tool2D.from_outline([[0, 0], [0.04, 0], [0.04, 0.3], [0, 0.3]], "bar")
    frame = SE3(np.eye(3), np.zeros(3))
    near_corner = FunctionalityCandidate(
        np.array([0.04, 0.01, 0.0]), np.array([1.0, 0.0, 0.0]), 1.0, frame
    )
    side = bar.push_normals @ [1, 0] > 0.99
    only_near = backed_push_points(bar, frame, [near_corner])
    assert only_near.any() and not np.all(only_near[side])
    whole = backed_push_points(bar, frame, [near_corner], BackingRule(along_face=0.4, face_reach=1))
    # the whole +x side and nothing round the corners
    assert np.array_equal(whole, side)
    # within the reach of the points the candidate backs
    near = backed_push_points(bar, frame, [near_corner], BackingRule(along_face=0.4))
    assert near[side].any() and not near[side].all()
    reach = BackingRule().face_reach
    assert bar.push_points[near, 1].max() <= bar.push_points[only_near, 1].max() + reach + 1e-9


def test_umbrella_crook_pulls(templates) -> None:
    points, normals, viewpoint, obj = hung_views("umbrella")
    tool = perceive_tool(points, normals, viewpoint, templates, "rack1")
    crook = obj.regions_for("pull")[0]
    point = T_WORLD_HUNG.apply(crook.position)
    normal = T_WORLD_HUNG.apply_direction(crook.normal)
    # push points lie every 2 cm on the outline's edges: round a 3 cm crook the nearest to
    # its deepest point can face 50° away from it
    assert functional_near(tool, "pull", point, normal, angle=60.0)
    # the crook's inside and the shaft's face beside it, within the backing's 15 cm
    assert tool.usable("pull").sum() <= 12


def test_a_crook_pulls_with_its_tip_when_its_own_faces_cannot(templates) -> None:
    """An object too wide for the crook's mouth is dragged by the tip, bent back towards
    the handle: its end face, which the push template finds, is a pull's second choice;
    the hook templates do not put a candidate there."""
    points, normals, viewpoint, obj = hung_views("umbrella")
    p = obj.params
    tip = [p["shaft_length"] - p["handle_tip"], 2 * p["handle_bend_radius"], p["canopy_radius"]]
    point = T_WORLD_HUNG.apply(np.array(tip))
    normal = T_WORLD_HUNG.apply_direction([-1.0, 0.0, 0.0])
    tool = perceive_tool(points, normals, viewpoint, templates, "rack1")
    assert functional_near(tool, "push", point, normal, angle=30.0)
    assert not functional_near(tool, "pull", point, normal, angle=30.0)
    wider = with_shared_faces(tool, "pull")
    assert wider is not None
    assert functional_near(wider, "pull", point, normal, angle=30.0)
    assert np.all(wider.usable("pull") == (tool.usable("pull") | tool.usable("push")))
    assert np.array_equal(wider.usable("push"), tool.usable("push"))
    # nothing to add: no second choice
    assert with_shared_faces(wider, "pull") is None
    assert with_shared_faces(tool, "push") is None


def test_a_ball_is_no_pushing_tool_and_nothing_crashes(templates) -> None:
    points, normals, viewpoint, _ = hung_views("ball")
    seen = [SeenObject("rack0", points, normals, viewpoint)]
    rack = perceive_rack(seen, templates, {"rack0": "ball"})
    if rack.tools:
        (ball,) = rack.tools
        assert ball.truth_name == "ball"
        assert not ball.usable("pull").any()
    else:
        assert "not a tool" in rack.rejected["rack0"]


def test_a_flat_cloud_is_not_a_tool(templates) -> None:
    rng = np.random.default_rng(1)
    flat = np.column_stack([rng.uniform(0, 0.1, (200, 2)), np.zeros(200)])
    with pytest.raises(ToolcogError):
        perceive_tool(flat, None, [0, 0, 1], templates, "rack0")
    with pytest.raises(ToolcogError, match="unknown motion"):
        perceive_tool(flat, None, [0, 0, 1], {"lift": []}, "rack0")
    assert issubclass(NotATool, ToolcogError)


def test_perceive_table_finds_object_target_and_obstacle() -> None:
    points, colours = _table_scene(np.random.default_rng(0))
    table = perceive_table(points, colours)
    assert np.linalg.norm(table.object_xy - [0.7, 0.1]) < 0.01
    assert np.linalg.norm(table.target_xy - [1.1, 0.3]) < 0.01
    assert table.obstacles_xy.shape == (1, 2)
    assert np.linalg.norm(table.obstacles_xy[0] - [0.9, -0.2]) < 0.01
    assert table.table_z == pytest.approx(0.75, abs=0.003)
    assert 0.015 < table.obstacle_radii[0] < 0.03


def test_perceive_table_says_what_is_missing() -> None:
    points, colours = _table_scene(np.random.default_rng(0))
    red = np.linalg.norm(colours - [0.9, 0.1, 0.1], axis=1) < 0.3
    with pytest.raises(ToolcogError, match="no target"):
        perceive_table(points[~red], colours[~red])
    yellow = np.linalg.norm(colours - [1.0, 0.9, 0.1], axis=1) < 0.3
    with pytest.raises(ToolcogError, match="no object"):
        perceive_table(points[~yellow], colours[~yellow])


def test_fragments_and_specks_are_no_obstacles() -> None:
    rng = np.random.default_rng(0)
    points, colours = _table_scene(rng)
    # a yellow fragment split off the object, and a grey speck: 25 points each
    fragment = np.array([0.76, 0.1, 0.79]) + rng.normal(0, 0.002, (25, 3))
    speck = np.array([0.5, -0.4, 0.76]) + rng.normal(0, 0.002, (25, 3))
    points = np.vstack([points, fragment, speck])
    colours = np.vstack([colours, np.tile([1.0, 0.9, 0.1], (25, 1)), np.tile([0.5] * 3, (25, 1))])
    table = perceive_table(points, colours)
    assert table.obstacles_xy.shape == (1, 2)
