"""Convex pieces of a mesh, for a physics engine's collision shapes (which must be convex).

A connected part that is convex (a box, a cylinder) is one piece: its convex hull. A bent
part (an umbrella's crook, a cane's handle) is not: its hull would fill the crook, so that
nothing could be hooked by it. Such a part is split across its longest axis, recursively,
until every piece's hull lies within a tolerance of the part's surface. Pieces are vertex
sets of the part; the two halves of a split share the vertices within ``overlap`` of the
cut, so that the pieces leave no gap. Object frame [m].
"""

from __future__ import annotations

import hashlib

import numpy as np
import trimesh

from toolcog.kinematics.poses import FloatArray
from toolcog.objects.sampling import surface_distance

#: Pieces already computed, by the mesh's content and the parameters (a world is rebuilt
#: for every scene, with the same library objects).
_CACHE: dict[tuple[str, float, float, int, int], list[FloatArray]] = {}


def convex_pieces(
    mesh: trimesh.Trimesh,
    tolerance: float = 0.003,
    overlap: float = 0.005,
    max_depth: int = 5,
    samples: int = 300,
) -> list[FloatArray]:
    """Vertex arrays (k_i, 3) [m], one convex piece each, covering ``mesh``: each connected
    part's hull, split (at most ``max_depth`` times) while ``samples`` points on the hull's
    surface stray more than ``tolerance`` [m] from the part's."""
    digest = hashlib.sha1(np.asarray(mesh.vertices, dtype=np.float64).tobytes())
    digest.update(np.asarray(mesh.faces, dtype=np.int64).tobytes())
    key = (digest.hexdigest(), tolerance, overlap, max_depth, samples)
    if key not in _CACHE:
        _CACHE[key] = _pieces(mesh, tolerance, overlap, max_depth, samples)
    return [p.copy() for p in _CACHE[key]]


def _pieces(
    mesh: trimesh.Trimesh, tolerance: float, overlap: float, max_depth: int, samples: int
) -> list[FloatArray]:
    parts = mesh.split(only_watertight=False) or [mesh]
    pieces: list[FloatArray] = []
    for part in parts:
        if len(part.vertices) < 4 or _flat(np.asarray(part.vertices, dtype=float)):
            continue
        stack = [(np.asarray(part.vertices, dtype=float), 0)]
        while stack:
            v, depth = stack.pop()
            hull = trimesh.convex.convex_hull(v)
            halves = _halves(v, overlap)
            if (
                depth >= max_depth
                or any(_flat(h) for h in halves)  # a single ring of vertices: split no more
                or _fits(hull, part, tolerance, samples)
            ):
                pieces.append(np.asarray(hull.vertices, dtype=float))
                continue
            stack += [(half, depth + 1) for half in halves]
    return pieces


def _flat(v: FloatArray, thinnest: float = 1e-5) -> bool:
    """Whether the vertices ``v`` (k, 3) are fewer than 4 or span less than ``thinnest``
    [m] along some axis (no volume to make a hull of)."""
    if len(v) < 4:
        return True
    centred = v - v.mean(axis=0)
    return bool(np.linalg.svd(centred, compute_uv=False)[-1] / np.sqrt(len(v)) < thinnest)


def _fits(hull: trimesh.Trimesh, part: trimesh.Trimesh, tolerance: float, n: int) -> bool:
    points, _ = trimesh.sample.sample_surface(hull, n, seed=0)
    return bool(np.max(surface_distance(part, np.asarray(points, dtype=float))) <= tolerance)


def _halves(v: FloatArray, overlap: float) -> list[FloatArray]:
    """``v`` split across its longest principal axis at the middle of its extent there,
    each half with the vertices within ``overlap`` [m] beyond the cut."""
    centred = v - v.mean(axis=0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    along = centred @ vecs[:, -1]
    cut = 0.5 * (along.min() + along.max())
    return [v[along <= cut + overlap], v[along >= cut - overlap]]
