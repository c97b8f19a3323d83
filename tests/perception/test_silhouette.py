"""A bent template's wall held by the tool's outline when the cameras do not see it."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.kinematics.poses import SE3
from toolcog.perception.detect import DetectParams, detect
from toolcog.perception.match_params import MatchParams
from toolcog.perception.matching import detect_functionality
from toolcog.perception.silhouette import Silhouette, bend_width_axis
from toolcog.perception.template import SurfaceTemplate, hook_template

SPACING = 0.0015
#: a right-angled hook with a sharp corner whose wall counts (cf. the learnt pull)
PARAMS = MatchParams(
    min_template_surfels=20,
    inlier_angle=float(np.deg2rad(20.0)),
    acceptance=0.5,
    wall_acceptance=0.5,
    reference_stride=1,
)


def _grid(xs: tuple[float, float], ys: tuple[float, float]) -> np.ndarray:
    x, y = np.meshgrid(np.arange(*xs, SPACING), np.arange(*ys, SPACING))
    return np.column_stack([x.ravel(), y.ravel()])


def _l_tool(with_wall: bool, foot: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """An L in the plane z = 0 seen from +z [m]: a 30 x 3 cm shaft (y in [0, 0.03]) and,
    with ``foot``, an 8 cm foot down from its left end (x in [0, 0.03]); the foot's inner
    face (x = 0.03, normal +x, 2.5 cm deep) is seen, the shaft's lower edge (the hook's wall,
    y = 0, normal -y) only ``with_wall``. Points (N, 3) and normals (N, 3)."""
    front = [_grid((0.0, 0.3), (0.0, 0.03))]
    if foot:
        front.append(_grid((0.0, 0.03), (-0.08, 0.0)))
    xy = np.vstack(front)
    points = [np.column_stack([xy, np.zeros(len(xy))])]
    normals = [np.tile([0.0, 0.0, 1.0], (len(xy), 1))]
    depth = np.arange(-0.025, 0.0, SPACING)
    if foot:
        y, z = np.meshgrid(np.arange(-0.08, 0.0, SPACING), depth)
        points.append(np.column_stack([np.full(y.size, 0.03), y.ravel(), z.ravel()]))
        normals.append(np.tile([1.0, 0.0, 0.0], (y.size, 1)))
    if with_wall or not foot:
        x, z = np.meshgrid(np.arange(0.03 if foot else 0.0, 0.3, SPACING), depth)
        points.append(np.column_stack([x.ravel(), np.zeros(x.size), z.ravel()]))
        normals.append(np.tile([0.0, -1.0, 0.0], (x.size, 1)))
    if not foot:  # the bar's left end face, normal -x
        y, z = np.meshgrid(np.arange(0.0, 0.03, SPACING), depth)
        points.append(np.column_stack([np.zeros(y.size), y.ravel(), z.ravel()]))
        normals.append(np.tile([-1.0, 0.0, 0.0], (y.size, 1)))
    return np.vstack(points), np.vstack(normals)


def _hook() -> SurfaceTemplate:
    return hook_template(
        "pull-back", contact_length=0.02, wall_length=0.015, fillet_radius=0.001, width=0.01
    )


def _at_the_bay(candidates: list, tolerance: float = 0.015) -> list:
    """Candidates on the foot's inner face near the corner, pulling along +x."""
    return [
        c
        for c in candidates
        if abs(c.position[0] - 0.03) < 0.005
        and -0.03 < c.position[1] < 0.0
        and c.direction[0] > np.cos(np.deg2rad(20.0))
    ]


def test_an_unseen_wall_is_held_by_the_outline() -> None:
    points, normals = _l_tool(with_wall=False)
    params = DetectParams(match=PARAMS, T_cloud_plane=SE3.identity())
    found = detect(points, normals, [_hook()], params).candidates
    bay = _at_the_bay(list(found))
    assert bay, [(c.position.round(3), c.direction.round(2)) for c in found]
    # its origin lies the template's 1.1 cm from the wall, on the foot's face
    best = max(bay, key=lambda c: c.score)
    assert best.position[1] == pytest.approx(-0.011, abs=0.004)


def test_without_the_outline_an_unseen_wall_holds_nothing() -> None:
    points, normals = _l_tool(with_wall=False)
    found = detect_functionality(points, normals, [_hook()], PARAMS, np.array([0.1, 0, 1.0]))
    assert not _at_the_bay(found)


def test_a_seen_wall_is_found_as_before() -> None:
    points, normals = _l_tool(with_wall=True)
    found = detect_functionality(points, normals, [_hook()], PARAMS, np.array([0.1, 0, 1.0]))
    assert _at_the_bay(found)


def test_a_straight_bar_end_is_no_hook() -> None:
    points, normals = _l_tool(with_wall=False, foot=False)
    params = DetectParams(match=PARAMS, T_cloud_plane=SE3.identity())
    found = detect(points, normals, [_hook()], params).candidates
    # the end face (normal -x) fits the contact strip, but the wall lands in the air
    assert not [c for c in found if c.direction[0] < -np.cos(np.deg2rad(30.0))]


#: the hook template's frame on the L's corner: its wall normal (x) along -y, its width (y)
#: along -z, its pull (z) along +x
AT_CORNER = np.column_stack([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
WALL = np.array([[-0.011, 0.0, z] for z in (0.004, 0.008, 0.012)])
WALL_N = np.tile([1.0, 0.0, 0.0], (3, 1))
ACROSS = bend_width_axis(WALL_N, np.array([0.0, 0.0, 1.0]))


def _holds(points: np.ndarray, rot: np.ndarray, origin: list[float]) -> bool:
    sil = Silhouette(points, SE3.identity())
    return bool(sil.holds_walls(rot[None], np.array([origin]), WALL, WALL_N, ACROSS)[0])


def test_holds_walls_needs_the_wall_on_the_tools_edge_in_its_plane() -> None:
    points, _ = _l_tool(with_wall=False)
    assert pytest.approx([0.0, 1.0, 0.0]) == ACROSS
    assert _holds(points, AT_CORNER, [0.03, -0.011, -0.01])
    # slid 3 cm down the foot's face: the wall lands in the bay, in the air
    assert not _holds(points, AT_CORNER, [0.03, -0.041, -0.01])
    # turned a quarter about the pull: the bend's width lies in the plane
    turned = AT_CORNER @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    assert not _holds(points, turned, [0.03, -0.011, -0.01])
    # a solid body's projection: the wall lands on it with no edge ahead of it
    flat = _grid((-0.05, 0.3), (-0.1, 0.05))
    solid = np.column_stack([flat, np.zeros(len(flat))])
    assert not _holds(solid, AT_CORNER, [0.03, -0.011, -0.01])


def test_in_plane_turns_lay_the_width_along_the_normal_and_keep_the_pull() -> None:
    sil = Silhouette(np.zeros((3, 3)), SE3.identity())
    turned = AT_CORNER @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    both = sil.in_plane_turns(turned[None], np.array([0.0, 0.0, 1.0]), ACROSS)
    assert both.shape == (2, 3, 3)
    for rot, sign in zip(both, (1.0, -1.0), strict=True):
        assert rot @ ACROSS == pytest.approx([0.0, 0.0, sign], abs=1e-9)
        assert rot @ [0.0, 0.0, 1.0] == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)
        assert np.linalg.det(rot) == pytest.approx(1.0)


def test_slides_run_along_the_face_in_the_plane() -> None:
    sil = Silhouette(np.zeros((3, 3)), SE3.identity(), slides=(-0.01, 0.0, 0.02))
    moved = sil.slid(AT_CORNER[None], np.array([[0.03, -0.011, -0.01]]), np.array([0, 0, 1.0]))
    assert moved.shape == (3, 1, 3)
    assert moved[:, 0, 0] == pytest.approx([0.03] * 3)
    assert moved[:, 0, 2] == pytest.approx([-0.01] * 3)
    assert sorted(np.abs(moved[:, 0, 1] + 0.011)) == pytest.approx([0.0, 0.01, 0.02])
