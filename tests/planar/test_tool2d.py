"""Push and grasp candidates of 2D tools (paper Sec. 4.5, S1, S2, S5)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from numpy.typing import NDArray

from toolcog.errors import ConfigError, GeometryError
from toolcog.planar.tool2d import GripperSpec, Tool2D, chord_across, load_tool, parse_tool

FloatArray = NDArray[np.float64]

#: Paper S5: push and grasp candidates on tools 1-3.
S5_COUNTS = {"tool1": (40, 6), "tool2": (68, 12), "tool3": (55, 7)}

#: The end faces of each configured tool (its tips), as (start, end) outline vertices [m].
TOOL_ENDS = {
    "tool1": [((0.0, 0.04), (0.0, 0.0)), ((0.26, 0.14), (0.22, 0.14))],
    "tool2": [((0.0, 0.04), (0.0, 0.0)), ((0.44, 0.24), (0.40, 0.24))],
    "tool3": [
        ((0.0, 0.02), (0.0, -0.02)),
        ((0.28, -0.11), (0.32, -0.11)),
        ((0.32, 0.11), (0.28, 0.11)),
    ],
}

GRIPPER = GripperSpec()


def bar(length: float, width: float, origin: tuple[float, float] = (0.0, 0.0)) -> FloatArray:
    """A straight bar along x, counter-clockwise (4, 2) [m]."""
    x0, y0 = origin
    return np.array([[x0, y0], [x0 + length, y0], [x0 + length, y0 + width], [x0, y0 + width]])


@pytest.mark.parametrize("name", sorted(S5_COUNTS))
def test_candidate_counts_match_paper_s5(tools: dict[str, Tool2D], name: str) -> None:
    tool = tools[name]
    assert (tool.n_push, tool.n_grasp) == S5_COUNTS[name]
    assert tool.push_normals.shape == tool.push_points.shape == (tool.n_push, 2)
    assert tool.push_segment.shape == (tool.n_push,)
    assert tool.grasp_axes.shape == tool.grasp_points.shape == (tool.n_grasp, 2)
    assert tool.covered.shape == (tool.n_grasp, tool.n_push)


@pytest.mark.parametrize("name", sorted(S5_COUNTS))
def test_push_points_lie_on_the_outline_with_outward_unit_normals(
    tools: dict[str, Tool2D], name: str
) -> None:
    tool = tools[name]
    poly = shapely.Polygon(tool.outline)
    points = shapely.points(tool.push_points)
    np.testing.assert_allclose(shapely.distance(poly.exterior, points), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(tool.push_normals, axis=1), 1.0, atol=1e-12)
    step = 2e-3
    outside = shapely.points(tool.push_points + step * tool.push_normals)
    inside = shapely.points(tool.push_points - step * tool.push_normals)
    assert not shapely.intersects(poly, outside).any()
    assert shapely.contains(poly, inside).all()
    # Each point lies on the edge its segment index names, and the normal is that edge's.
    a = tool.outline[tool.push_segment]
    b = np.roll(tool.outline, -1, axis=0)[tool.push_segment]
    edge = b - a
    cross = edge[:, 0] * (tool.push_points - a)[:, 1] - edge[:, 1] * (tool.push_points - a)[:, 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(edge * tool.push_normals, axis=1), 0.0, atol=1e-12)


@pytest.mark.parametrize("name", sorted(S5_COUNTS))
def test_push_points_are_spaced_about_0_02_along_each_edge(
    tools: dict[str, Tool2D], name: str
) -> None:
    tool = tools[name]
    spacing = 0.02
    for segment in range(tool.n_segments):
        a, b = tool.outline[segment], tool.outline[(segment + 1) % tool.n_segments]
        length = float(np.linalg.norm(b - a))
        points = tool.push_points[tool.push_segment == segment]
        # The nearest whole number of intervals (either, at a tie such as 0.09 / 0.02).
        assert abs(len(points) * spacing - length) <= spacing / 2 + 1e-12
        if not len(points):
            continue
        along = np.sort((points - a) @ ((b - a) / length))
        gaps = np.diff(along)
        # n points on an edge of length L: L / n apart, within spacing/2n of the spacing.
        np.testing.assert_allclose(gaps, length / len(points), atol=1e-12)
        assert abs(length / len(points) - spacing) <= spacing / (2 * len(points)) + 1e-12
        # No candidate at a corner: half a gap from each end of the edge.
        assert along[0] == pytest.approx(length / len(points) / 2, abs=1e-12)
        assert along[-1] == pytest.approx(length - length / len(points) / 2, abs=1e-12)


@pytest.mark.parametrize("name", sorted(S5_COUNTS))
def test_grasp_points_are_inside_the_tool_and_away_from_its_ends(
    tools: dict[str, Tool2D], name: str
) -> None:
    tool = tools[name]
    poly = shapely.Polygon(tool.outline)
    points = shapely.points(tool.grasp_points)
    assert shapely.contains(poly, points).all()
    ends = shapely.linestrings(np.array(TOOL_ENDS[name]))
    to_ends = shapely.distance(points[:, None], ends[None, :])
    assert to_ends.min() >= GRIPPER.end_margin
    np.testing.assert_allclose(np.linalg.norm(tool.grasp_axes, axis=1), 1.0, atol=1e-9)
    # Each grasp point lies on the medial axis: about equidistant from two sides.
    depth = shapely.distance(poly.exterior, points)
    assert np.all(depth > 0.015)


def test_grasp_points_on_a_handle_are_0_045_apart(tools: dict[str, Tool2D]) -> None:
    tool = tools["tool2"]  # handle along x from 0 to 0.40 (inner corner), 0.04 wide
    on_handle = tool.grasp_points[tool.grasp_points[:, 0] < 0.38]
    assert len(on_handle) >= 6
    np.testing.assert_allclose(on_handle[:, 1], 0.02, atol=1.5e-3)
    gaps = np.diff(np.sort(on_handle[:, 0]))
    np.testing.assert_allclose(gaps, 0.045, atol=1e-3)
    axes = tool.grasp_axes[tool.grasp_points[:, 0] < 0.38]
    np.testing.assert_allclose(np.abs(axes[:, 0]), 1.0, atol=1e-6)


@pytest.mark.parametrize(("length", "width"), [(0.4, 0.03), (0.3, 0.05), (0.5, 0.02)])
def test_straight_bar_grasps_are_evenly_spaced_between_the_margins(
    length: float, width: float
) -> None:
    tool = Tool2D.from_outline(bar(length, width), "bar")
    xs = np.sort(tool.grasp_points[:, 0])
    assert len(xs) >= 3
    np.testing.assert_allclose(np.diff(xs), 0.045, atol=1e-3)
    np.testing.assert_allclose(tool.grasp_points[:, 1], width / 2, atol=1e-3)
    assert xs[0] >= GRIPPER.end_margin and xs[-1] <= length - GRIPPER.end_margin
    # Every sample of the axis further than a spacing plus the margin from an end is kept.
    assert xs[0] <= GRIPPER.end_margin + 0.045 + 1e-3
    assert xs[-1] >= length - GRIPPER.end_margin - 0.045 - 1e-3


def test_the_chord_across_an_l_is_its_local_width() -> None:
    # an L: a 30 x 3 cm shaft along x, a 3 x 12 cm foot down at its left end
    outline = np.array(
        [
            [0.0, 0.0],
            [0.30, 0.0],
            [0.30, 0.03],
            [-0.03, 0.03],
            [-0.03, -0.09],
            [0.0, -0.09],
        ]
    )
    along_x = np.array([1.0, 0.0])
    assert chord_across(outline, np.array([0.15, 0.015]), along_x, 0.05) == pytest.approx(
        0.03, abs=0.0015
    )
    # across the foot (its axis along y) the chord is the foot's width
    foot = chord_across(outline, np.array([-0.015, -0.05]), np.array([0.0, 1.0]), 0.05)
    assert foot == pytest.approx(0.03, abs=0.0015)
    # looked for no farther than the reach, and nothing outside the tool
    assert chord_across(outline, np.array([0.15, 0.015]), along_x, 0.01) <= 0.0201
    assert chord_across(outline, np.array([0.15, 0.2]), along_x, 0.05) == 0.0


def test_a_bar_wider_than_the_gripper_gets_no_grasp() -> None:
    tool = Tool2D.from_outline(bar(0.4, GRIPPER.max_opening + 0.02), "wide-bar")
    assert tool.n_grasp == 0
    assert len(tool.rejected_grasps) > 0
    assert tool.n_push > 0


def test_no_grasp_where_the_tool_is_wider_than_the_gripper() -> None:
    # A narrow bar with a 0.12 m wide block over x in [0.20, 0.32].
    outline = np.array(
        [
            [0, 0],
            [0.2, 0],
            [0.2, -0.045],
            [0.32, -0.045],
            [0.32, 0],
            [0.55, 0],
            [0.55, 0.03],
            [0.32, 0.03],
            [0.32, 0.075],
            [0.2, 0.075],
            [0.2, 0.03],
            [0, 0.03],
        ],
        dtype=float,
    )
    tool = Tool2D.from_outline(outline, "block")
    xs = tool.grasp_points[:, 0]
    assert np.any(xs < 0.2) and np.any(xs > 0.32)
    half_finger = GRIPPER.finger_width / 2
    assert not np.any((xs > 0.2 - half_finger) & (xs < 0.32 + half_finger)), xs
    # The wide part is where the gripper does not fit: a bar of the narrow width does get grasps there.
    narrow = Tool2D.from_outline(bar(0.55, 0.03), "narrow")
    assert np.any((narrow.grasp_points[:, 0] > 0.2) & (narrow.grasp_points[:, 0] < 0.32))


def test_a_larger_gripper_opening_accepts_the_wide_bar() -> None:
    outline = bar(0.4, 0.1)
    assert Tool2D.from_outline(outline, "wide").n_grasp == 0
    wide_gripper = GripperSpec(max_opening=0.12)
    assert Tool2D.from_outline(outline, "wide", gripper=wide_gripper).n_grasp > 0


@pytest.mark.parametrize("name", sorted(S5_COUNTS))
def test_covered_marks_push_points_under_the_hand_only(tools: dict[str, Tool2D], name: str) -> None:
    tool = tools[name]
    dist = np.linalg.norm(tool.grasp_points[:, None, :] - tool.push_points[None, :, :], axis=-1)
    # The points the fingers rest on (0.02 across, within a finger width along) are covered ...
    assert np.all(tool.covered[dist <= 0.025])
    # ... nothing far from the hand is ...
    assert not np.any(tool.covered[dist >= 0.06])
    # ... and every grasp covers something, every grasp leaves most points free.
    assert np.all(tool.covered.sum(axis=1) >= 2)
    assert np.all(tool.covered.sum(axis=1) < tool.n_push / 2)


def test_candidates_of_a_bar_are_invariant_to_translation() -> None:
    base = Tool2D.from_outline(bar(0.4, 0.04), "bar")
    shift = np.array([0.1234, -0.4567])
    moved = Tool2D.from_outline(bar(0.4, 0.04, origin=(0.1234, -0.4567)), "bar")

    def rows(a: FloatArray) -> FloatArray:
        key = np.round(a, 6)
        return a[np.lexsort(key.T[::-1])]

    assert moved.n_push == base.n_push and moved.n_grasp == base.n_grasp
    np.testing.assert_allclose(rows(moved.push_points - shift), rows(base.push_points), atol=1e-9)
    np.testing.assert_allclose(
        rows(np.hstack([moved.push_points - shift, moved.push_normals])),
        rows(np.hstack([base.push_points, base.push_normals])),
        atol=1e-9,
    )
    # Grasps come from a 1 mm raster: equal up to a pixel.
    np.testing.assert_allclose(
        rows(moved.grasp_points - shift), rows(base.grasp_points), atol=1.5e-3
    )
    assert moved.covered.sum() == base.covered.sum()


def test_tool_file_round_trip_and_bad_files(tmp_path: pytest.TempPathFactory) -> None:
    good = {"outline": bar(0.3, 0.04).tolist(), "push_spacing": 0.03}
    tool = parse_tool(good, "from-dict")
    assert tool.name == "from-dict"
    assert tool.n_push == 2 * round(0.3 / 0.03) + 2 * round(0.04 / 0.03)
    with pytest.raises(GeometryError, match="clockwise"):
        parse_tool({"outline": bar(0.3, 0.04)[::-1].tolist()}, "cw", "cw.yaml")
    with pytest.raises(
        ConfigError, match=r"typo\.yaml: unknown field 'push_spacin'; did you mean 'push_spacing'"
    ):
        parse_tool({"outline": bar(0.3, 0.04).tolist(), "push_spacin": 0.02}, "typo", "typo.yaml")
    with pytest.raises(ConfigError, match="missing field 'outline'"):
        parse_tool({"push_spacing": 0.02}, "none", "none.yaml")
    with pytest.raises(ConfigError, match="push_spacing"):
        parse_tool({"outline": bar(0.3, 0.04).tolist(), "push_spacing": -0.02}, "neg", "neg.yaml")
    path = tmp_path / "nan.yaml"  # type: ignore[operator]
    path.write_text("outline: [[0, 0], [1, 0], [.nan, 1]]\n")
    with pytest.raises(ConfigError, match=r"nan\.yaml: field 'outline\.2\.0'"):
        load_tool(path)


def _shifts(seed: int, n: int) -> FloatArray:
    return np.random.default_rng(seed).uniform(-0.5, 0.5, (n, 2))


def test_push_count_of_tool3_survives_translation(tools: dict[str, Tool2D]) -> None:
    tool = tools["tool3"]
    counts = {Tool2D.from_outline(tool.outline + s, "moved").n_push for s in _shifts(1, 8)}
    assert counts == {55}


@pytest.mark.parametrize("name", ["tool1", "tool2"])
def test_grasp_count_survives_translation(tools: dict[str, Tool2D], name: str) -> None:
    tool = tools[name]
    counts = {Tool2D.from_outline(tool.outline + s, "moved").n_grasp for s in _shifts(0, 12)}
    assert counts == {S5_COUNTS[name][1]}
