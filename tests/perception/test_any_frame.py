"""Detection on a cloud without normals in an unknown frame finds what it finds with the camera known.

Single views of library objects from random viewpoints (2 mm depth noise), their points only,
moved into a random rigid frame: matched from both sides of the surface (the free space
decides the side), they give as many true candidates as the same clouds with the camera's
position given. The tolerance is one region fewer in the six tried.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from toolcog.kinematics.poses import SE3
from toolcog.objects.library import make_object
from toolcog.objects.sampling import cast_view, look_at_camera, region_visible
from toolcog.perception.detect import DetectParams, detect
from toolcog.perception.template import example_template_sets

#: (object, task, its template set)
CASES = (
    ("frying_pan", "lift", "lift"),
    ("dustpan_a", "lift", "lift"),
    ("spatula", "lift", "lift"),
    ("t_tool", "push", "push-forward"),
    ("hockey_stick", "pull", "pull-back"),
    ("l_tool", "pull", "pull-back"),
)
NOISE_M = 0.002


def _found(regions, candidates, T_frame_world: SE3) -> int:
    """Regions (world frame) with a candidate (cloud frame) within 1.5 cm and 20°."""
    if not candidates:
        return 0
    T_world_frame = T_frame_world.inverse()
    pos = T_world_frame.apply(np.array([c.position for c in candidates]))
    dirs = T_world_frame.apply_direction(np.array([c.direction for c in candidates]))
    return sum(
        bool(np.any((r.distance(pos) < 0.015) & (dirs @ r.normal > np.cos(np.deg2rad(20)))))
        for r in regions
    )


def _single_view(name: str, task: str, rng: np.random.Generator):
    """A view with a region of ``task`` in sight: (points, camera position, visible regions)."""
    obj = make_object(name)
    centre = obj.mesh.bounds.mean(axis=0)
    for _ in range(20):
        distance = rng.uniform(0.6, 0.9)
        cam = look_at_camera(
            centre,
            distance,
            rng.uniform(0.0, 2 * np.pi),
            rng.uniform(np.deg2rad(25), np.deg2rad(70)),
            width=640,
            height=480,
            noise_sigma=NOISE_M / distance**2,
        )
        seen = [
            r
            for r in obj.regions_for(task)  # type: ignore[arg-type]
            if region_visible(obj.mesh, SE3.identity(), cam, r.position, r.normal)
        ]
        if seen:
            view = cast_view(obj.mesh, SE3.identity(), cam, rng)
            return view.points, cam.position, seen
    raise AssertionError(f"no view of {name} sees a {task} region")


@pytest.mark.parametrize("seed", [0])
def test_no_normals_in_a_random_frame_finds_what_the_viewpoint_finds(seed: int) -> None:
    rng = np.random.default_rng(seed)
    sets = example_template_sets()
    known = unknown = total = 0
    for name, task, template in CASES:
        points, camera, regions = _single_view(name, task, rng)
        total += len(regions)
        with_camera = detect(points, None, sets[template], DetectParams(viewpoint=camera))
        known += _found(regions, with_camera.candidates, SE3.identity())
        T_frame_world = SE3(
            Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix(),
            rng.uniform(-2.0, 2.0, 3),
        )
        moved = detect(T_frame_world.apply(points), None, sets[template])
        unknown += _found(regions, moved.candidates, T_frame_world)
    assert known >= total - 2, f"with the camera known: {known} of {total} regions"
    assert unknown >= known - 1, f"unknown frame: {unknown}, camera known: {known} of {total}"
