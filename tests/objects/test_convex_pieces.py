"""convex_pieces: convex collision pieces that keep a crook open."""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from toolcog.objects.convex_pieces import convex_pieces
from toolcog.objects.library import make_object
from toolcog.objects.sampling import surface_distance


def _inside(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Which points (N, 3) lie inside the convex hull of ``vertices`` (half-spaces)."""
    eq = ConvexHull(vertices).equations
    return np.all(points @ eq[:, :3].T + eq[:, 3] <= 1e-9, axis=1)


def test_convex_parts_stay_whole() -> None:
    l_tool = make_object("l_tool")
    pieces = convex_pieces(l_tool.mesh)
    assert len(pieces) == 2  # its two boxes
    volume = sum(trimesh.convex.convex_hull(p).volume for p in pieces)
    assert abs(volume - l_tool.mesh.volume) < 1e-6


def test_the_umbrella_crook_stays_open_and_covered() -> None:
    umbrella = make_object("umbrella")
    pieces = convex_pieces(umbrella.mesh)
    (crook,) = umbrella.regions_for("pull")
    # the middle of the crook's opening: inside the handle's single hull, in no piece
    middle = crook.position + 0.02 * crook.normal
    handle = max(umbrella.mesh.split(only_watertight=False), key=lambda m: m.bounds[1][0])
    assert _inside(np.asarray(handle.vertices), middle[None])[0]
    assert not any(_inside(p, middle[None])[0] for p in pieces)
    # the pieces still cover the mesh: its surface lies in or within 3 mm of a piece
    surface, _ = trimesh.sample.sample_surface(umbrella.mesh, 300, seed=1)
    surface = np.asarray(surface, dtype=float)
    covered = np.zeros(len(surface), dtype=bool)
    for p in pieces:
        hull = trimesh.convex.convex_hull(p)
        covered |= _inside(p, surface) | (surface_distance(hull, surface) < 0.003)
    assert covered.all()
