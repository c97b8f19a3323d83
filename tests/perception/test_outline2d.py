"""2D tool outlines keep concavities (the hook pulling needs) and feed the planar Tool2D."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Polygon

from toolcog.errors import GeometryError
from toolcog.kinematics.poses import SE3
from toolcog.objects.library import make_object
from toolcog.objects.sampling import cast_view, look_at_camera
from toolcog.perception.outline2d import dominant_plane_frame, outline_in_plane, plane_frame
from toolcog.planar.tool2d import Tool2D


def _l_tool_cloud(seed: int = 0) -> np.ndarray:
    obj = make_object("l_tool")
    cam = look_at_camera(obj.mesh.bounds.mean(axis=0), 0.7, 3.4, 1.3, width=640, height=480)
    return cast_view(obj.mesh, SE3.identity(), cam, np.random.default_rng(seed)).points


def test_outline_keeps_the_hook() -> None:
    points = _l_tool_cloud()
    outline = outline_in_plane(points, plane_frame([0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0, 0]))
    poly = Polygon(outline)
    assert poly.is_valid and poly.exterior.is_ccw
    true_area = 0.40 * 0.03 + 0.12 * 0.03
    assert poly.area == pytest.approx(true_area, rel=0.1)
    # the convex hull fills the hook's inside: the outline must be far smaller
    assert poly.area < 0.5 * poly.convex_hull.area
    # the hook's inside (between the arms) is outside the outline
    assert not poly.contains(Polygon([(0.30, 0.04), (0.36, 0.04), (0.36, 0.10), (0.30, 0.10)]))
    assert len(outline) < 60


def test_outline_in_the_tool_own_plane_and_grasps_every_3_cm() -> None:
    points = _l_tool_cloud(1)
    frame = dominant_plane_frame(points)
    assert abs(frame.rotation[:, 2] @ [0.0, 0.0, 1.0]) > 0.95
    outline = outline_in_plane(points, frame)
    tool = Tool2D.from_outline(outline, "l_tool", grasp_spacing=0.03)
    assert tool.n_grasp >= 5
    gaps = np.linalg.norm(np.diff(tool.grasp_points, axis=0), axis=1)
    assert np.median(gaps) == pytest.approx(0.03, abs=0.005)


def test_slab_and_degenerate_input() -> None:
    points = _l_tool_cloud(2)
    frame = plane_frame([0.0, 0.0, 1.0], [0.0, 0.0, 0.0])
    with pytest.raises(GeometryError, match="fewer than 3 points"):
        outline_in_plane(points, frame, height_range=(0.5, 0.6))
    line = np.column_stack([np.linspace(0, 0.1, 50), np.zeros(50), np.zeros(50)])
    outline = outline_in_plane(line, frame)
    assert Polygon(outline).area < 0.001
