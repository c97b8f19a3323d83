"""detect(): functionality and grasp candidates on a tool cloud, as `toolcog detect` prints them."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.objects.library import make_object
from toolcog.objects.sampling import cast_view, look_at_camera
from toolcog.perception.detect import DetectParams, detect
from toolcog.perception.match_params import MatchParams
from toolcog.perception.outline2d import plane_frame
from toolcog.perception.template import example_templates


@pytest.fixture(scope="module")
def l_tool_views() -> tuple[np.ndarray, np.ndarray]:
    obj = make_object("l_tool")
    rng = np.random.default_rng(0)
    centre = obj.mesh.bounds.mean(axis=0)
    views = [
        cast_view(
            obj.mesh,
            SE3.identity(),
            look_at_camera(centre, 0.7, az, 0.8, width=640, height=480),
            rng,
        )
        for az in (2.0, 3.5, 5.0)
    ]
    return np.vstack([v.points for v in views]), np.vstack([v.normals for v in views])


def test_detect_finds_the_hook_and_grasps(l_tool_views) -> None:
    points, normals = l_tool_views
    region = make_object("l_tool").regions_for("pull")[0]
    params = DetectParams(T_cloud_plane=plane_frame([0.0, 0.0, 1.0], [0.0, 0.0, 0.0]))
    result = detect(points, normals, example_templates()["pull-back"], params)
    near = [
        c
        for c in result.candidates
        if region.distance(c.position[None])[0] < 0.015
        and c.direction @ region.normal > np.cos(np.deg2rad(20))
    ]
    assert near, "the hook's inner face was not found"
    assert len(result.grasps) >= 5
    for g in result.grasps:
        assert 0.0 <= g.position[2] <= 0.025
        assert abs(np.linalg.norm(g.axis) - 1.0) < 1e-9
    # grasps sit on the tool: within its arms' footprint
    for g in result.grasps:
        on_long = -0.016 < g.position[1] < 0.016 and 0.0 < g.position[0] < 0.40
        on_short = 0.37 < g.position[0] < 0.40
        assert on_long or on_short
    data = json.loads(json.dumps(result.to_json()))
    assert set(data) == {"candidates", "grasps"}
    assert set(data["candidates"][0]) == {"position", "direction", "score", "template"}
    assert set(data["grasps"][0]) == {"position", "axis"}


def test_detect_without_normals(l_tool_views) -> None:
    points, _ = l_tool_views
    result = detect(
        points,
        None,
        example_templates()["push-forward"],
        DetectParams(match=MatchParams(min_template_surfels=9)),
    )
    assert result.candidates
    assert all(0.0 <= c.score <= 1.0 for c in result.candidates)


def test_detect_refuses_bad_input(l_tool_views) -> None:
    points, _ = l_tool_views
    template = example_templates()["push-forward"]
    with pytest.raises(ToolcogError, match="at least"):
        detect(np.zeros((0, 3)), None, template)
    bad = points.copy()
    bad[10] = np.nan
    with pytest.raises(ToolcogError, match="NaN"):
        detect(bad, None, template)
    with pytest.raises(ToolcogError, match="version"):
        detect(points, None, dataclasses.replace(template, version=0))


def test_single_view_without_normals_uses_the_viewpoint() -> None:
    obj = make_object("frying_pan")
    cam = look_at_camera(np.zeros(3), 0.7, 0.5, 1.0, width=640, height=480)
    view = cast_view(obj.mesh, SE3.identity(), cam, np.random.default_rng(3))
    result = detect(
        view.points, None, example_templates()["lift"], DetectParams(viewpoint=cam.position)
    )
    centre = obj.regions_for("lift")[0]
    assert any(
        centre.distance(c.position[None])[0] < 0.015
        and c.direction @ centre.normal > np.cos(np.deg2rad(20))
        for c in result.candidates
    )


def test_the_perceived_2d_tool_feeds_the_planar_search_unchanged() -> None:
    from shapely.geometry import Polygon

    from toolcog.planar.solve import solve
    from toolcog.planar.task import load_task
    from toolcog.planar.tool2d import Tool2D

    # an L tool of the planar tool 1's size, seen by three cameras, lying on the table
    obj = make_object("l_tool", {"long_length": 0.26, "short_length": 0.12, "width": 0.04})
    rng = np.random.default_rng(0)
    centre = obj.mesh.bounds.mean(axis=0)
    cams = [look_at_camera(centre, 0.7, az, 1.2, width=640, height=480) for az in (0.3, 2.4, 4.5)]
    points = np.vstack([cast_view(obj.mesh, SE3.identity(), c, rng).points for c in cams])
    table = plane_frame([0.0, 0.0, 1.0], [0.0, 0.0, 0.0])
    result = detect(
        points, None, example_templates()["pull-back"], DetectParams(T_cloud_plane=table)
    )
    # task 1 draws the object back towards the arm: every solution pushes with the hook's
    # inner face, so only an outline that kept the hook solves it
    for name in ("task1", "task3"):
        planar = solve(load_task(f"config/planar/{name}.yaml"), result.tool2d, "exhaustive")
        assert planar.feasible and planar.n_solutions > 0, name
    # the paper's convex hull of the same points fills the hook in: task 1 has no solution
    hull = np.asarray(Polygon(result.outline).convex_hull.exterior.coords)[:-1][::-1]
    hull_tool = Tool2D.from_outline(hull, "hull")
    assert solve(load_task("config/planar/task1.yaml"), hull_tool, "exhaustive").n_solutions == 0
