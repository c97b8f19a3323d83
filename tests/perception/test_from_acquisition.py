"""Learnt functionality templates as the matcher's surface templates."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.functionality.config import load_acquisition_config
from toolcog.functionality.learn import acquire
from toolcog.functionality.template import save_template, template_path
from toolcog.perception.from_acquisition import (
    BEND_PATCH,
    PATCH_RADIUS,
    contact_origin,
    find_bend,
    load_surface_template,
    rotation_z_to,
    splat,
    surface_template,
)
from toolcog.sim.contact_trial import sapien_trial_scene


@pytest.fixture(scope="module")
def learnt():
    return acquire(
        "push-forward", load_acquisition_config(), seed=1, trials=3, scenes=sapien_trial_scene
    ).template


@pytest.fixture()
def cache(learnt, tmp_path, monkeypatch):
    monkeypatch.setenv("TOOLCOG_CACHE", str(tmp_path))
    save_template(learnt, template_path("push-forward"))
    return tmp_path


def test_converted_template_is_consistent(learnt):
    t = surface_template(learnt)
    assert t.name == "push-forward" and len(t.points) > 3 * 9
    np.testing.assert_allclose(np.linalg.norm(t.normals, axis=1), 1.0, atol=1e-9)
    assert abs(np.linalg.norm(t.direction) - 1.0) < 1e-9
    # same frame axes: the direction is the learnt one
    np.testing.assert_allclose(t.direction, learnt.direction / np.linalg.norm(learnt.direction))
    # the origin lies on the contact surface: a template point sits at it ...
    assert np.min(np.linalg.norm(t.points, axis=1)) < 1e-9
    # ... and it is the outermost along the direction near the line through it
    lateral = np.linalg.norm(t.points - np.outer(t.points @ t.direction, t.direction), axis=1)
    near = lateral < 0.5 * learnt.voxel_size
    assert np.max(t.points[near] @ t.direction) < learnt.voxel_size
    # the patch: every point within the radius (plus a splat) of the origin
    assert np.max(np.linalg.norm(t.points, axis=1)) <= PATCH_RADIUS["push-forward"] + 0.003


def test_whole_feature_keeps_every_voxel(learnt):
    whole = surface_template(learnt, patch_radius=math.inf)
    patch = surface_template(learnt)
    assert len(whole.points) > len(patch.points)
    per_voxel = len(whole.points) // len(learnt.points)
    assert len(whole.points) == per_voxel * len(learnt.points)
    with pytest.raises(ToolcogError, match="patch radius"):
        surface_template(learnt, patch_radius=0.0)


def test_splat_and_origin_geometry():
    points = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0]])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    p, n = splat(points, normals, 0.0025, 0.001)
    assert np.allclose(p[:, 2], 0.0) and np.allclose(n, [0.0, 0.0, 1.0])
    assert np.max(np.linalg.norm(p[: len(p) // 2] - points[0], axis=1)) <= 0.0025 + 1e-12
    # a cap seen from +z: of the points near the axis, the outermost is on the surface
    cap = np.array([[-0.01, 0.0, 0.0], [0.0, 0.0, 0.002], [0.01, 0.0, 0.0], [0.0, 0.0, -0.01]])
    np.testing.assert_allclose(contact_origin(cap, np.array([0.0, 0.0, 1.0]), 0.005), cap[1])


def test_load_by_name_from_the_cache(cache, learnt):
    t = load_surface_template("push-forward")
    np.testing.assert_allclose(t.points, surface_template(learnt).points, atol=1e-6)
    with pytest.raises(ToolcogError, match="toolcog learn lift"):
        load_surface_template("lift")  # not learnt in this cache: no silent fallback


def test_examples_names_files_and_bad_input(cache, learnt, tmp_path):
    assert load_surface_template("example:push-forward").name == "push-forward"
    with pytest.raises(ToolcogError, match="example"):
        load_surface_template("example:juggle")
    with pytest.raises(ToolcogError, match="unknown template"):
        load_surface_template("juggle")
    old = tmp_path / "old.json"
    old.write_text(json.dumps({**learnt.to_json(), "version": 0}))
    with pytest.raises(ToolcogError, match="version"):
        load_surface_template(str(old))
    with pytest.raises(ToolcogError, match="FunctionalityTemplate"):
        surface_template(object())


def test_task_free_space_follows_the_learnt_direction(learnt):
    t = surface_template(learnt)
    bare = surface_template(learnt, free_space=False)
    assert len(t.free) > 0 and len(bare.free) == 0
    np.testing.assert_allclose(t.points, bare.points)
    example = load_surface_template("example:push-forward")
    # the same samples, turned: heights along the direction are the example's along +z
    np.testing.assert_allclose(
        np.sort(t.free @ t.direction), np.sort(example.free[:, 2]), atol=1e-9
    )
    rng = np.random.default_rng(0)
    for d in [*rng.normal(size=(5, 3)), np.array([0.0, 0.0, -1.0])]:
        d = d / np.linalg.norm(d)
        r = rotation_z_to(d)
        np.testing.assert_allclose(r @ [0.0, 0.0, 1.0], d, atol=1e-9)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-9)
        assert np.linalg.det(r) > 0


@pytest.fixture(scope="module")
def learnt_pull():
    return acquire(
        "pull-back", load_acquisition_config(), seed=2, trials=20, scenes=sapien_trial_scene
    ).template


def test_the_learnt_pull_hooks_round_the_object(learnt_pull):
    assert learnt_pull.trials["successful"] == 20
    # the hand touched the object with the underside's face and with the finger beside it
    d = learnt_pull.direction / np.linalg.norm(learnt_pull.direction)
    touched = np.asarray(learnt_pull.counts) > 0
    along = np.asarray(learnt_pull.normals)[touched] @ d
    assert np.sum(along > 0.9) >= 10 and np.sum(np.abs(along) < 0.6) >= 3
    t = surface_template(learnt_pull)
    assert t.learnt and not t.is_flat()
    np.testing.assert_allclose(t.direction, d, atol=1e-9)  # the learnt template's axes
    # in the bend's frame: the face at the origin faces +z, the wall stands on its -x side
    bend = find_bend(
        np.asarray(learnt_pull.points)[touched],
        np.asarray(learnt_pull.normals)[touched],
        d,
        BEND_PATCH["pull-back"],
    )
    assert bend is not None
    local, local_n = t.points @ bend.rotation, t.normals @ bend.rotation
    face = local_n[:, 2] > 0.9
    wall = local_n[:, 0] > 0.7
    assert np.mean(np.abs(local[face, 2]) < 0.004) > 0.8
    assert np.sum(wall) > 20 and np.all(local[wall, 0] < -0.012)
    assert np.all(np.abs(local[:, 1]) <= 0.0051)  # a cross-section 1 cm wide
    assert len(t.free) > 0


def test_the_learnt_pull_finds_a_hook_and_not_a_box(learnt_pull):
    from toolcog.kinematics.poses import SE3
    from toolcog.objects.library import make_object
    from toolcog.objects.sampling import cast_view, look_at_camera
    from toolcog.perception.cloud import fuse_views
    from toolcog.perception.matching import detect_functionality

    t = surface_template(learnt_pull)
    rng = np.random.default_rng(0)
    found = {}
    for name in ("l_tool", "box"):
        obj = make_object(name)
        centre = obj.mesh.bounds.mean(axis=0)
        cams = [look_at_camera(centre, 0.7, az, 0.8, width=640, height=480) for az in (2, 3.5, 5)]
        views = [(cast_view(obj.mesh, SE3.identity(), c, rng).points, c.position) for c in cams]
        points, normals = fuse_views(views)
        regions = obj.regions_for("pull")
        cands = detect_functionality(points, normals, t)
        found[name] = (cands, regions)
    cands, regions = found["l_tool"]
    assert any(
        regions[0].distance(c.position[None])[0] < 0.015
        and c.direction @ regions[0].normal > np.cos(np.deg2rad(20))
        for c in cands
    )
    assert found["box"][0] == []
