"""Templates on disk, the acquisition config, and a short acquisition run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from toolcog.errors import ConfigError, ToolcogError
from toolcog.functionality.config import load_acquisition_config
from toolcog.functionality.learn import acquire
from toolcog.functionality.template import load_template, save_template, template_path


@pytest.fixture(scope="module")
def acquisition():
    return acquire("push-sideways", load_acquisition_config(), seed=5, trials=4)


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
    np.testing.assert_allclose(back.scaled(2.0).points, 2.0 * back.points)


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


def test_unknown_task_and_bad_config(tmp_path):
    with pytest.raises(ToolcogError, match="tasks:"):
        template_path("juggle")
    with pytest.raises(ToolcogError, match="tasks:"):
        acquire("juggle", load_acquisition_config(), 0, 1)
    cfg = tmp_path / "acq.yaml"
    text = (load_acquisition_config.__globals__["DEFAULT_CONFIG"]).read_text()
    cfg.write_text(text.replace("voxel_size:", "voxel_sise:"))
    with pytest.raises(ConfigError, match="voxel_size"):
        load_acquisition_config(cfg)


def test_same_seed_same_template():
    config = load_acquisition_config()
    a = acquire("pull-back", config, seed=9, trials=2).template
    b = acquire("pull-back", config, seed=9, trials=2).template
    np.testing.assert_array_equal(a.voxels, b.voxels)
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_allclose(a.direction, b.direction)
