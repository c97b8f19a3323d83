"""PPF voting (Alg. 2): a planted template is found at its pose; distractors and bad
templates are refused; NMS and k_s scaling behave."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.perception.match_params import MatchParams, params_for_template
from toolcog.perception.matching import detect_functionality
from toolcog.perception.ppf import Quantisation
from toolcog.perception.prepared_template import prepare_template
from toolcog.perception.suppression import non_maximum_suppression
from toolcog.perception.surfels import compute_surfels
from toolcog.perception.template import (
    SurfaceTemplate,
    example_template_sets,
    flat_patch_template,
    hook_template,
    projected_area,
    scale_factor,
    scale_template,
)
from toolcog.perception.voting import scene_pairs


def _dense(template: SurfaceTemplate, rng: np.random.Generator, noise: float = 0.0003):
    """A noisy, denser resampling of a template's surface (what a sensor would give)."""
    idx = rng.integers(0, len(template.points), 4 * len(template.points))
    jitter = rng.normal(0.0, 0.0007, (len(idx), 3))
    jitter -= np.einsum("ij,ij->i", jitter, template.normals[idx])[:, None] * template.normals[idx]
    points = template.points[idx] + jitter + rng.normal(0.0, noise, (len(idx), 3))
    return points, template.normals[idx]


def _sphere(rng: np.random.Generator, centre, radius: float, n: int):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.asarray(centre) + radius * d, d


def _planted_scene(template: SurfaceTemplate, T: SE3, rng: np.random.Generator):
    p, n = _dense(template, rng)
    clutter_p, clutter_n = _sphere(rng, T.translation + np.array([0.0, 0.0, 0.12]), 0.04, 3000)
    points = np.vstack([T.apply(p), clutter_p])
    normals = np.vstack([T.apply_direction(n), clutter_n])
    return points, normals


def _rotation_error_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(Rotation.from_matrix(a.T @ b).magnitude()))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_voting_recovers_a_planted_hook(seed: int) -> None:
    rng = np.random.default_rng(seed)
    template = hook_template(width=0.02)
    T = SE3(Rotation.random(random_state=seed).as_matrix(), rng.uniform(-0.3, 0.3, 3))
    points, normals = _planted_scene(template, T, rng)
    cands = detect_functionality(points, normals, template, MatchParams())
    assert cands, "the planted hook was not found"
    best = cands[0]
    assert np.linalg.norm(best.position - T.translation) < 0.01
    assert np.degrees(np.arccos(np.clip(best.direction @ T.rotation[:, 2], -1, 1))) < 15.0
    assert _rotation_error_deg(best.T_cloud_template.rotation, T.rotation) < 20.0
    assert best.score >= MatchParams().acceptance
    # the clutter ball holds no hook
    assert all(
        np.linalg.norm(c.position - (T.translation + np.array([0, 0, 0.12]))) > 0.035 for c in cands
    )


def test_a_ball_holds_no_hook_and_no_flat_patch() -> None:
    rng = np.random.default_rng(4)
    points, normals = _sphere(rng, [0.0, 0.0, 0.0], 0.045, 6000)
    assert detect_functionality(points, normals, hook_template(), MatchParams()) == []
    flat = flat_patch_template("push-forward", 0.03, 0.03, disc=True)
    strict = MatchParams(inlier_angle=float(np.deg2rad(12.0)), min_template_surfels=9)
    assert detect_functionality(points, normals, flat, strict) == []


def test_flat_patch_found_on_a_plane_with_its_normal() -> None:
    rng = np.random.default_rng(5)
    u = rng.uniform(-0.05, 0.05, (5000, 2))
    points = np.column_stack([u, np.zeros(len(u))])
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    cands = detect_functionality(
        points, normals, flat_patch_template("lift", 0.03, 0.03), MatchParams()
    )
    assert len(cands) > 3
    for c in cands:
        assert c.direction @ [0.0, 0.0, 1.0] > np.cos(np.deg2rad(5.0))
        assert abs(c.position[2]) < 0.003
        # the whole patch must fit: no candidate hangs over the plane's border
        assert np.all(np.abs(c.position[:2]) < 0.05 - 0.01)


def test_template_of_another_version_is_refused() -> None:
    template = dataclasses.replace(flat_patch_template("push-forward"), version=99)
    with pytest.raises(ToolcogError, match="version 99"):
        prepare_template(template, MatchParams())


def test_bad_template_and_parameters_are_refused() -> None:
    with pytest.raises(ToolcogError, match="direction"):
        SurfaceTemplate(np.zeros((5, 3)), np.tile([0, 0, 1.0], (5, 1)), np.zeros(3), "x")
    with pytest.raises(ToolcogError, match="NaN"):
        SurfaceTemplate(np.full((5, 3), np.nan), np.tile([0, 0, 1.0], (5, 1)), np.ones(3), "x")
    with pytest.raises(ToolcogError, match="acceptance"):
        MatchParams(acceptance=1.5)
    with pytest.raises(ToolcogError, match="k_s"):
        MatchParams(k_s=0.0)


def test_non_maximum_suppression() -> None:
    positions = np.array([[0.0, 0, 0], [0.005, 0, 0], [0.05, 0, 0], [0.005, 0, 0]])
    directions = np.array([[0, 0, 1.0], [0, 0, 1.0], [0, 0, 1.0], [1.0, 0, 0]])
    scores = np.array([0.9, 1.0, 0.8, 0.7])
    kept = non_maximum_suppression(positions, directions, scores, 0.015, np.deg2rad(30), 10)
    assert kept == [1, 2, 3]
    assert non_maximum_suppression(positions, directions, scores, 0.015, np.deg2rad(30), 2) == [
        1,
        2,
    ]


def test_scaling_by_k_s_finds_a_larger_hook() -> None:
    rng = np.random.default_rng(6)
    template = hook_template(width=0.02)
    big = scale_template(template, 2.25)  # area x2.25, lengths x1.5
    np.testing.assert_allclose(big.points, template.points * 1.5)
    T = SE3(Rotation.random(random_state=9).as_matrix(), np.array([0.1, 0.2, 0.3]))
    points, normals = _planted_scene(big, T, rng)
    found = detect_functionality(
        points, normals, template, MatchParams(k_s=2.25, max_template_surfels=60)
    )
    assert found and np.linalg.norm(found[0].position - T.translation) < 0.012
    unscaled = detect_functionality(points, normals, template, MatchParams(max_template_surfels=60))
    assert not unscaled or np.linalg.norm(unscaled[0].position - T.translation) > 0.004


def test_scale_factor_is_the_projected_area_ratio() -> None:
    u, v = np.meshgrid(np.arange(0, 0.1, 0.001), np.arange(0, 0.05, 0.001))
    points = np.column_stack([u.ravel(), v.ravel(), np.zeros(u.size)])
    area = projected_area(points, np.array([0.0, 0.0, 1.0]))
    assert area == pytest.approx(0.005, rel=0.15)
    assert scale_factor(points, np.array([0.0, 0.0, 1.0]), area / 2) == pytest.approx(2.0)
    with pytest.raises(ToolcogError, match="positive"):
        scale_factor(points, np.array([0.0, 0.0, 1.0]), 0.0)


def test_params_for_template_names() -> None:
    assert params_for_template("push-sideways").inlier_angle == pytest.approx(np.deg2rad(12.0))
    assert params_for_template("pull-back").min_template_surfels == 20
    assert params_for_template("lift").reference_stride == 1
    assert params_for_template("other") == MatchParams()


def test_a_template_set_shares_scene_pairs_and_unites_candidates() -> None:
    rng = np.random.default_rng(11)
    hooks = example_template_sets()["pull-back"]
    T = SE3(Rotation.from_euler("xyz", [0.3, -0.5, 1.1]).as_matrix(), np.array([0.2, 0.1, 0.0]))
    points, normals = _planted_scene(hooks[0], T, rng)
    alone = [detect_functionality(points, normals, t) for t in hooks]
    together = detect_functionality(points, normals, hooks)
    # the same candidates, whether the set's templates share scene pairs or not
    assert sorted((c.template, round(c.score, 9)) for c in together) == sorted(
        (c.template, round(c.score, 9)) for cands in alone for c in cands
    )
    assert [c.score for c in together] == sorted((c.score for c in together), reverse=True)
    assert any(
        c.template == "pull-back" and np.linalg.norm(c.position - T.translation) < 0.01
        for c in together
    )
    with pytest.raises(ToolcogError, match="at least one template"):
        detect_functionality(points, normals, [])


def test_scene_pairs_serve_templates_that_need_no_more() -> None:
    rng = np.random.default_rng(12)
    points, normals = _sphere(rng, [0.0, 0.0, 0.0], 0.05, 4000)
    scene = compute_surfels(points, normals, 0.01)
    q = Quantisation(distance_step=0.01, angle_step=np.deg2rad(12.0))
    pairs = scene_pairs(scene, 0.04, 1, q)
    assert pairs.serves(0.03, 2, q) and not pairs.serves(0.05, 1, q)
    assert not pairs.serves(0.03, 1, Quantisation(distance_step=0.02, angle_step=q.angle_step))
    near = pairs.select(0.03, 2)
    assert np.all(pairs.dist[near] < 0.03) and np.all(pairs.ref[near] % 2 == 0)
    direct = scene_pairs(scene, 0.03, 2, q)
    assert len(near) == len(direct.ref)
