"""A bare-hand trial in SAPIEN: the object moves as asked; contacts lie on the hand."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from toolcog.functionality.config import load_acquisition_config
from toolcog.functionality.learn import TaskWorld
from toolcog.functionality.limb import surface_samples
from toolcog.sim.contact_trial import sapien_trial_scene


def _distance_to_limb(limb, points):
    # Distance to a sampling of the hand's outer surface at 2 mm: an upper bound of the true
    # distance (within about 1.4 mm of it), so a point passing the check is that close.
    samples, _ = surface_samples(limb, 0.002)
    dist, _ = cKDTree(samples).query(points)
    return dist


@pytest.mark.parametrize("task", ["push-forward", "lift"])
def test_trial_moves_the_object_and_contacts_lie_on_the_hand(task):
    config = load_acquisition_config()
    world = TaskWorld(task, config)
    setup = world.draw(np.random.default_rng(1))
    outcome = world.run(setup, sapien_trial_scene)
    assert outcome.success, f"error {outcome.error:.3f} m, tilt {outcome.tilt:.2f} rad"
    moved = outcome.displacement_world
    assert np.linalg.norm(moved - 0.1 * world.direction) < config.tasks[task].tolerance
    points = np.concatenate([p for p in outcome.contact_points if len(p)])
    assert len(points) > 20
    dist = _distance_to_limb(world.limb, points)
    assert np.max(dist) < 2.5e-3, f"a contact point is {np.max(dist) * 1000:.1f} mm off the hand"
    assert outcome.contact_masks and all(m.any() for m in outcome.contact_masks)
