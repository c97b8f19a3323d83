"""Templates on disk, the acquisition config, and a short acquisition run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from toolcog.errors import ConfigError, ToolcogError
from toolcog.functionality.config import config_digest, load_acquisition_config
from toolcog.functionality.learn import TaskWorld, acquire, build_template
from toolcog.functionality.template import load_template, save_template, template_path
from toolcog.sim.contact_trial import PhysicsParams, sapien_trial_scene


@pytest.fixture(scope="module")
def acquisition():
    return acquire(
        "push-sideways", load_acquisition_config(), seed=5, trials=4, scenes=sapien_trial_scene
    )


def test_short_acquisition(acquisition):
    t = acquisition.template
    assert t.trials["attempted"] == 4
    assert 1 <= t.trials["successful"] <= 4
    assert 1 in acquisition.snapshots
    assert len(t.points) == len(t.normals) == len(t.counts) > 0
    np.testing.assert_allclose(t.points.mean(axis=0), 0.0, atol=1e-9)  # origin at F̄c
    # Side push: the object moves along the touching surface's outward normal (+z).
    assert t.direction[2] > 0.9
    assert t.history[1]["voxels"] >= len(t.points)


def test_template_round_trip(acquisition, tmp_path):
    t = acquisition.template
    path = save_template(t, tmp_path / "push-sideways.json")
    back = load_template(path)
    np.testing.assert_allclose(back.points, t.points, atol=1e-6)
    np.testing.assert_allclose(back.normals, t.normals, atol=1e-6)
    np.testing.assert_array_equal(back.counts, t.counts)
    np.testing.assert_allclose(back.direction, t.direction)
    np.testing.assert_allclose(back.T_limb_template.as_matrix(), t.T_limb_template.as_matrix())
    assert back.seed == 5 and back.trials == t.trials and back.history == t.history
    np.testing.assert_array_equal(back.voxel_indices(), t.voxel_indices())
    assert (
        back.request
        == t.request
        == {
            "trials": 4,
            "seed": 5,
            "config_sha256": config_digest(load_acquisition_config()),
        }
    )


def test_corrupt_templates_are_rejected(acquisition, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ConfigError, match=r"bad\.json"):
        load_template(bad)
    raw = acquisition.template.to_json()
    for change, message in (
        ({"format": "other"}, "not a toolcog"),
        ({"version": 99}, "version"),
        ({"task": "juggle"}, "unknown task"),
        ({"points": [[0, 0]]}, "points"),
        ({"direction": [0, 0, 2]}, "unit"),
    ):
        bad.write_text(json.dumps({**raw, **change}))
        with pytest.raises(ConfigError, match=message):
            load_template(bad)
    with pytest.raises(ConfigError, match="cannot read"):
        load_template(tmp_path / "missing.json")


def test_empty_templates_are_rejected(acquisition, tmp_path):
    raw = acquisition.template.to_json()
    bad = tmp_path / "empty.json"
    empty: dict[str, list[float]] = {"points": [], "normals": [], "voxels": [], "counts": []}
    bad.write_text(json.dumps({**raw, **empty}))
    with pytest.raises(ConfigError, match=r"empty\.json: the template has no points"):
        load_template(bad)
    bad.write_text(json.dumps({**raw, "trials": {**raw["trials"], "successful": 0}}))
    with pytest.raises(ConfigError, match=r"empty\.json: .*0 successful trials"):
        load_template(bad)


@pytest.fixture(scope="module")
def side_world():
    return TaskWorld("push-sideways", load_acquisition_config())


def test_drawn_objects_are_cubes_and_upright_cylinders(side_world):
    rng = np.random.default_rng(0)
    objects = [side_world.draw(rng).obj for _ in range(40)]
    o = side_world.config.objects
    assert {obj.shape for obj in objects} == {"box", "cylinder"}
    for obj in objects:
        assert all(o.min_size <= s <= o.max_size for s in obj.size)
        if obj.shape == "box":
            assert obj.size[0] == obj.size[1] == obj.size[2]
    assert any(c.size[2] != c.size[0] for c in objects if c.shape == "cylinder")


def test_an_empty_contact_feature_names_the_task(acquisition, side_world):
    world = side_world
    nothing = np.zeros(len(world.voxels), dtype=bool)
    with pytest.raises(ToolcogError, match=r"'push-sideways'.*contact feature is empty"):
        build_template(
            world,
            nothing,
            nothing.astype(int),
            0.01,
            np.array([0.0, 1.0, 0.0]),
            [1e-3],
            0,
            acquisition.outcomes,
            0,
            {},
        )


def test_bad_seeds_are_rejected():
    for seed in (-1, 1.5, True):
        with pytest.raises(ToolcogError, match="seed"):
            acquire("lift", load_acquisition_config(), seed, 1, scenes=sapien_trial_scene)  # type: ignore[arg-type]


def test_config_digest_and_contact_rate(tmp_path):
    default = load_acquisition_config()
    text = load_acquisition_config.__globals__["DEFAULT_CONFIG"].read_text()
    cfg = tmp_path / "acq.yaml"
    cfg.write_text("# a comment\n" + text)
    assert config_digest(load_acquisition_config(cfg)) == config_digest(default)
    cfg.write_text(text.replace("friction: 0.5", "friction: 0.6"))
    assert config_digest(load_acquisition_config(cfg)) != config_digest(default)
    # 1 / (100 Hz * 0.003 s) = 3.33 physics steps per contact sample: refused, not rounded.
    cfg.write_text(text.replace("timestep: 0.002", "timestep: 0.003"))
    with pytest.raises(ConfigError, match="whole number"):
        load_acquisition_config(cfg)
    assert PhysicsParams(timestep=0.0025, contact_rate=100.0).steps_per_sample == 4
    with pytest.raises(ToolcogError, match="whole number"):
        PhysicsParams(timestep=0.003, contact_rate=100.0)


def test_unknown_task_and_bad_config(tmp_path):
    with pytest.raises(ToolcogError, match="tasks:"):
        template_path("juggle")
    with pytest.raises(ToolcogError, match="tasks:"):
        acquire("juggle", load_acquisition_config(), 0, 1, scenes=sapien_trial_scene)
    cfg = tmp_path / "acq.yaml"
    text = (load_acquisition_config.__globals__["DEFAULT_CONFIG"]).read_text()
    cfg.write_text(text.replace("voxel_size:", "voxel_sise:"))
    with pytest.raises(ConfigError, match="voxel_size"):
        load_acquisition_config(cfg)


def test_same_seed_same_template():
    config = load_acquisition_config()
    a = acquire("pull-back", config, seed=9, trials=2, scenes=sapien_trial_scene).template
    b = acquire("pull-back", config, seed=9, trials=2, scenes=sapien_trial_scene).template
    np.testing.assert_array_equal(a.voxels, b.voxels)
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_allclose(a.direction, b.direction)
