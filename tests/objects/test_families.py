"""Randomised object families: watertight meshes whose true regions lie on their surface."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.objects.families import DISTRACTOR_FAMILIES, FAMILIES, draw_family
from toolcog.objects.sampling import surface_distance


def _signed_distance(mesh, point: np.ndarray) -> float:
    """Signed distance [m] of ``point`` (3,) to the closed ``mesh`` (negative inside)."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.asarray(mesh.vertices, dtype=np.float32)),
        o3d.core.Tensor(np.asarray(mesh.faces, dtype=np.uint32)),
    )
    query = o3d.core.Tensor(point[None].astype(np.float32))
    return float(scene.compute_signed_distance(query).numpy()[0])


@pytest.mark.parametrize("family", list(FAMILIES))
def test_members_are_solids_with_their_regions_on_the_surface(family: str) -> None:
    rng = np.random.default_rng(1)
    for _ in range(4):
        obj = draw_family(family, rng)
        assert obj.mesh.is_watertight and obj.mesh.bounds[0, 2] > -1e-9
        assert (family in DISTRACTOR_FAMILIES) == (not obj.regions)
        for r in obj.regions:
            assert surface_distance(obj.mesh, r.position[None])[0] < 2e-3
            # the region faces free space: a point 1 cm out along its normal is off the solid
            out = r.position + 0.005 * r.normal
            assert _signed_distance(obj.mesh, out) > 0.004


def test_hook_ranges() -> None:
    rng = np.random.default_rng(2)
    hooks = [draw_family("hook", rng).params for _ in range(40)]
    angles = np.degrees([h["angle"] for h in hooks])
    assert angles.min() >= 60 and angles.max() <= 120 and np.ptp(angles) > 40
    assert {h["round"] for h in hooks} == {0.0, 1.0}
    bends = [draw_family("crook", rng).params["bend"] for _ in range(20)]
    assert min(bends) >= 0.02 and max(bends) <= 0.08


def test_unknown_family() -> None:
    with pytest.raises(ToolcogError, match="families"):
        draw_family("hammer", np.random.default_rng(0))
