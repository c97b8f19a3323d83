"""Free-space samples of a template: a pushing end must be an extremity, a lifting blade thin,
a hook open in front; box faces and slab tops are refused where stick ends and plates are not."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial import cKDTree

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.perception.free_space import free_space_clear, free_space_occupancy, occupancy_grid
from toolcog.perception.match_params import params_for_template
from toolcog.perception.matching import detect_functionality
from toolcog.perception.prepared_template import prepare_template
from toolcog.perception.surfels import compute_surfels
from toolcog.perception.template import (
    PUSH_DEEP_TOLERANCE,
    SurfaceTemplate,
    cylinder_samples,
    example_template_sets,
    example_templates,
    flat_patch_template,
    hook_template,
    scale_template,
    sectors,
    with_free_space,
)


def _box_surface(rng: np.random.Generator, size, spacing: float = 0.002):
    """Points and outward normals on the five faces of a box standing on z = 0 (the bottom
    lies on the table, unseen), centred on the z axis."""
    size = np.asarray(size, float)
    points, normals = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            if axis == 2 and sign < 0:
                continue
            others = [a for a in range(3) if a != axis]
            area = size[others[0]] * size[others[1]]
            n = int(area / spacing**2)
            p = (rng.random((n, 3)) - 0.5) * size
            p[:, axis] = sign * size[axis] / 2
            normal = np.zeros(3)
            normal[axis] = sign
            points.append(p)
            normals.append(np.tile(normal, (n, 1)))
    p = np.vstack(points) + np.array([0.0, 0.0, size[2] / 2])
    return p + rng.normal(0.0, 0.0003, p.shape), np.vstack(normals)


def _stick_surface(rng: np.random.Generator, radius: float, length: float, spacing=0.002):
    """A round stick along +x from x = 0, with its two flat end faces."""
    n_side = int(2 * np.pi * radius * length / spacing**2)
    t = rng.uniform(0, 2 * np.pi, n_side)
    x = rng.uniform(0, length, n_side)
    side_n = np.column_stack([np.zeros(n_side), np.cos(t), np.sin(t)])
    side = np.column_stack([x, radius * side_n[:, 1], radius * side_n[:, 2]])
    ends_p, ends_n = [side], [side_n]
    n_end = int(np.pi * radius**2 / spacing**2)
    for x0, nx in ((0.0, -1.0), (length, 1.0)):
        r = radius * np.sqrt(rng.random(n_end))
        a = rng.uniform(0, 2 * np.pi, n_end)
        ends_p.append(np.column_stack([np.full(n_end, x0), r * np.cos(a), r * np.sin(a)]))
        ends_n.append(np.tile([nx, 0.0, 0.0], (n_end, 1)))
    p = np.vstack(ends_p)
    return p + rng.normal(0.0, 0.0003, p.shape), np.vstack(ends_n)


def _without_free_space(t: SurfaceTemplate) -> SurfaceTemplate:
    return SurfaceTemplate(t.points, t.normals, t.direction, t.name, t.version)


def test_push_finds_a_stick_end_but_not_a_box_face() -> None:
    rng = np.random.default_rng(0)
    template = example_templates()["push-forward"]
    params = params_for_template("push-forward")
    points, normals = _stick_surface(rng, 0.015, 0.3)
    cands = detect_functionality(points, normals, template, params)
    near_end = [
        c
        for c in cands
        if np.linalg.norm(c.position) < 0.01 and c.direction @ [-1.0, 0.0, 0.0] > np.cos(0.3)
    ]
    assert near_end, "the stick's end face was not found"
    box_p, box_n = _box_surface(rng, [0.09, 0.07, 0.06])
    assert detect_functionality(box_p, box_n, template, params) == []
    # the flat disc alone fits the box's faces: the free space is what refuses them
    assert detect_functionality(box_p, box_n, _without_free_space(template), params)


def test_lift_finds_a_thin_plate_but_not_a_slab_top() -> None:
    rng = np.random.default_rng(1)
    template = example_templates()["lift"]
    params = params_for_template("lift")
    plate_p, plate_n = _box_surface(rng, [0.12, 0.10, 0.004], spacing=0.003)
    cands = detect_functionality(plate_p, plate_n, template, params)
    assert any(c.direction[2] > np.cos(0.3) for c in cands), "the plate's top was not found"
    slab_p, slab_n = _box_surface(rng, [0.09, 0.07, 0.06], spacing=0.003)
    assert detect_functionality(slab_p, slab_n, template, params) == []
    assert detect_functionality(slab_p, slab_n, _without_free_space(template), params)


def test_occupancy_counts_blocked_groups() -> None:
    # free samples in two groups: one a layer 1 cm above the template, one 3 cm above
    free = np.vstack(
        [
            cylinder_samples(0.0, 0.01, 0.01, 0.011, 0.003),
            cylinder_samples(0, 0.01, 0.03, 0.031, 0.003),
        ]
    )
    groups = (free[:, 2] > 0.02).astype(np.int64)
    template = with_free_space(flat_patch_template("push-x", 0.02, 0.02), free, groups)
    params = dataclasses.replace(params_for_template("other"), min_template_surfels=6)
    prepared = prepare_template(template, params)
    # a scene plane at z = 3 cm blocks the second group only
    u, v = np.meshgrid(np.linspace(-0.05, 0.05, 60), np.linspace(-0.05, 0.05, 60))
    plane = np.column_stack([u.ravel(), v.ravel(), np.full(u.size, 0.03)])
    scene = compute_surfels(
        plane, np.tile([0, 0, 1.0], (len(plane), 1)), prepared.surfels.voxel_size
    )
    eye, zero = np.eye(3)[None], np.zeros((1, 3))
    radius = 0.5 * scene.voxel_size
    assert free_space_occupancy(scene, prepared, eye, zero, radius)[0, 0] == pytest.approx(0.5)
    away = np.array([[0.0, 0.0, -0.2]])
    assert free_space_occupancy(scene, prepared, eye, away, radius)[0, 0] == 0.0


def test_free_space_travels_with_scaling_and_is_validated() -> None:
    t = example_templates()["push-forward"]
    assert len(t.free) == len(t.groups) > 0
    # 16 sectors near the end, 16 deeper behind it in a set of its own
    assert set(np.unique(t.groups)) == set(range(32))
    assert set(np.unique(t.sets[t.groups < 16])) == {0}
    assert set(np.unique(t.sets[t.groups >= 16])) == {1}
    assert t.free_tolerances == (None, PUSH_DEEP_TOLERANCE)
    big = scale_template(t, 4.0)
    np.testing.assert_allclose(big.free, 2.0 * t.free)
    np.testing.assert_array_equal(big.groups, t.groups)
    np.testing.assert_array_equal(big.sets, t.sets)
    assert big.free_tolerances == t.free_tolerances
    plain = flat_patch_template("push-forward")
    assert plain.free.shape == (0, 3) and plain.groups.shape == (0,)
    with pytest.raises(ToolcogError, match="free_groups"):
        SurfaceTemplate(plain.points, plain.normals, plain.direction, "x", 1, t.free, t.groups[:3])
    with pytest.raises(ToolcogError, match="finite"):
        SurfaceTemplate(
            plain.points, plain.normals, plain.direction, "x", 1, np.full((2, 3), np.nan)
        )
    with pytest.raises(ToolcogError, match="cylinder"):
        cylinder_samples(0.02, 0.01, 0.0, 0.01, 0.005)


def test_sectors_split_the_circle_evenly() -> None:
    a = np.linspace(-np.pi, np.pi, 1600, endpoint=False) + 1e-3
    labels = sectors(np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)]), 16)
    np.testing.assert_array_equal(np.bincount(labels, minlength=16), np.full(16, 100))


@pytest.mark.parametrize("degrees", [90.0, 105.0, 120.0])
def test_hook_wall_makes_the_asked_angle(degrees: float) -> None:
    t = hook_template(wall_angle=np.deg2rad(degrees), width=0.004)
    contact = np.array([0.0, 0.0, 1.0])
    wall = t.normals[-1]
    # the wall's normal leans from +x by the angle beyond 90°
    angle_between_faces = 180.0 - np.degrees(np.arccos(np.clip(wall @ contact, -1, 1)))
    assert angle_between_faces == pytest.approx(degrees, abs=0.5)
    # the wall rises in front of the contact strip, on the side opposite the strip
    assert t.points[-1, 2] > 0.02 and t.points[-1, 0] < 0.0
    with pytest.raises(ToolcogError, match="wall angle"):
        hook_template(wall_angle=np.deg2rad(20.0))


def test_a_planted_hook_is_refused_when_its_front_is_walled() -> None:
    rng = np.random.default_rng(3)
    template = example_templates()["pull-back"]
    params = params_for_template("pull-back")
    idx = rng.integers(0, len(template.points), 4 * len(template.points))
    hook_p = template.points[idx] + rng.normal(0.0, 0.0003, (len(idx), 3))
    hook_n = template.normals[idx]
    T = SE3(np.eye(3), np.array([0.1, 0.0, 0.0]))
    assert detect_functionality(T.apply(hook_p), hook_n, template, params)
    # a wall 3 cm in front of the contact strip (the body of a mug behind its handle)
    u, v = np.meshgrid(np.linspace(-0.03, 0.03, 50), np.linspace(-0.03, 0.03, 50))
    wall = np.column_stack([u.ravel() + 0.1, v.ravel(), np.full(u.size, 0.03)])
    points = np.vstack([T.apply(hook_p), wall])
    normals = np.vstack([hook_n, np.tile([0.0, 0.0, -1.0], (len(wall), 1))])
    cands = detect_functionality(points, normals, template, params)
    assert not [c for c in cands if np.linalg.norm(c.position - T.translation) < 0.01]


def test_occupancy_grid_agrees_with_distances() -> None:
    rng = np.random.default_rng(5)
    points = rng.uniform(-0.05, 0.05, (3000, 3))
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    scene = compute_surfels(points, normals, 0.01, min_points=1)
    radius = 0.006
    grid = occupancy_grid(scene, radius)
    queries = rng.uniform(-0.08, 0.08, (20000, 3))
    dist, _ = cKDTree(scene.centroids).query(queries)
    occupied = grid.lookup(queries)
    assert np.all(occupied[dist < 0.55 * radius])
    assert not np.any(occupied[dist > 1.45 * radius])
    assert abs(occupied.mean() - np.mean(dist < radius)) < 0.01


def test_template_sets_extend_the_single_examples() -> None:
    singles, sets = example_templates(), example_template_sets()
    assert set(sets) == set(singles)
    for name, templates in sets.items():
        np.testing.assert_array_equal(templates[0].points, singles[name].points)
        assert all(t.name.startswith(name.split("-")[0]) for t in templates)
    assert len(sets["pull-back"]) == 3


def _torus_inside(rng: np.random.Generator, bend: float, tube: float, arc: float, n: int):
    """Points and outward normals of the inner half of a bent tube (a crook): centre line of
    radius ``bend`` round the origin in the xz plane, ±``arc`` [rad] about -x, tube radius
    ``tube`` [m]."""
    phi = rng.uniform(-arc, arc, n)  # along the bend
    psi = rng.uniform(-np.pi / 2, np.pi / 2, n)  # round the tube, 0 facing the centre
    centre_line = np.column_stack([-bend * np.cos(phi), np.zeros(n), bend * np.sin(phi)])
    inward = -centre_line / bend
    across = np.array([0.0, 1.0, 0.0])
    normal = np.cos(psi)[:, None] * inward + np.sin(psi)[:, None] * across
    return centre_line + tube * normal, normal


def _cylinder_inside(rng: np.random.Generator, radius: float, height: float, n: int):
    """Points and inward normals of a cup's inner wall (axis z, from z = 0 to ``height``)."""
    a = rng.uniform(0, 2 * np.pi, n)
    z = rng.uniform(0.0, height, n)
    normal = -np.column_stack([np.cos(a), np.sin(a), np.zeros(n)])
    return np.column_stack([-radius * normal[:, 0], -radius * normal[:, 1], z]), normal


def test_the_crook_template_finds_a_bent_bar_but_not_a_cup() -> None:
    rng = np.random.default_rng(7)
    crook = next(t for t in example_template_sets()["pull-back"] if t.name == "pull-back-crook")
    points, normals = _torus_inside(rng, bend=0.05, tube=0.013, arc=np.deg2rad(80.0), n=6000)
    cands = detect_functionality(points, normals, crook)
    # the deepest point of the crook's inside lies at x = -(bend - tube), facing +x
    deepest = np.array([-(0.05 - 0.013), 0.0, 0.0])
    assert any(
        np.linalg.norm(c.position - deepest) < 0.015 and c.direction[0] > np.cos(np.deg2rad(20))
        for c in cands
    )
    assert all(c.template == "pull-back-crook" for c in cands)
    # a cup's inner wall of the same curvature goes on across the crook's width
    cup_p, cup_n = _cylinder_inside(rng, 0.037, 0.09, 12000)
    loose = dataclasses.replace(params_for_template(crook.name), acceptance=0.6)
    assert detect_functionality(cup_p, cup_n, crook, loose) == []
    bare = SurfaceTemplate(crook.points, crook.normals, crook.direction, crook.name)
    assert detect_functionality(cup_p, cup_n, bare, loose)


def test_a_hook_wall_may_be_narrower_than_its_contact() -> None:
    t = hook_template(width=0.03, wall_width=0.01, wall_angle=np.deg2rad(120.0))
    contact = np.isclose(t.normals @ np.array([0.0, 0.0, 1.0]), 1.0)
    assert np.ptp(t.points[contact, 1]) == pytest.approx(0.029, abs=1e-9)
    assert np.ptp(t.points[~contact, 1]) == pytest.approx(0.009, abs=1e-9)
    assert not t.is_flat() and flat_patch_template("x").is_flat()


def test_free_space_sets_are_checked_each_against_its_tolerance() -> None:
    base = flat_patch_template("push-x", 0.02, 0.02)
    near = np.array([[0.0, 0.0, 0.01], [0.0, 0.0, 0.02]])
    deep = np.array([[0.0, 0.0, -0.05], [0.0, 0.0, -0.06]])
    t = with_free_space(with_free_space(base, near), deep, None, 0.5, new_set=True)
    assert list(t.sets) == [0, 0, 1, 1]
    assert t.free_tolerances == (None, 0.5)
    prepared = prepare_template(
        t, dataclasses.replace(params_for_template("x"), free_tolerance=0.0)
    )
    np.testing.assert_allclose(prepared.set_tolerances, [0.0, 0.5])
    # one deep sample blocked is within its set's tolerance, one near sample is not
    assert free_space_clear(prepared, np.array([[0.0, 0.5]]))[0]
    assert not free_space_clear(prepared, np.array([[0.5, 0.0]]))[0]
    with pytest.raises(ToolcogError, match="free_tolerances"):
        SurfaceTemplate(
            base.points, base.normals, base.direction, "x", 1, deep, None, np.array([0, 1]), (None,)
        )
    with pytest.raises(ToolcogError, match="tolerances must be in"):
        SurfaceTemplate(base.points, base.normals, base.direction, "x", 1, deep, None, None, (1.5,))
