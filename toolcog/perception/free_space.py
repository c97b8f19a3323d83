"""The free-space check of a hypothesis: the template's free-space samples, placed on the
cloud, must keep clear of scene surface (each set within its tolerance). Cloud frame, metres."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.perception.prepared_template import PreparedTemplate
from toolcog.perception.surfels import Surfels

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class OccupancyGrid:
    """Cells (cubes of edge ``cell`` [m] from ``origin`` (3,) [m]) within about ``radius`` of
    a scene surfel centroid; ``occupied`` (X, Y, Z) bool. Points outside the grid are free."""

    origin: FloatArray
    cell: float
    occupied: NDArray[np.bool_]

    def lookup(self, points: FloatArray) -> NDArray[np.bool_]:
        """Whether each point (K, 3) [m] lies in an occupied cell."""
        idx = np.floor((points - self.origin) / self.cell).astype(np.int64)
        shape = np.asarray(self.occupied.shape)
        inside = np.all((idx >= 0) & (idx < shape), axis=1)
        out = np.zeros(len(points), dtype=bool)
        i = idx[inside]
        out[inside] = self.occupied[i[:, 0], i[:, 1], i[:, 2]]
        return out


def occupancy_grid(scene: Surfels, radius: float) -> OccupancyGrid:
    """The cells whose centre lies within ``radius`` [m] of a scene surfel centroid, at a
    cell of radius / 2: a point is then taken as occupied when within radius ± 0.43 radius."""
    cell = radius / 2.0
    reach = int(np.ceil(radius / cell)) + 1
    origin = scene.centroids.min(axis=0) - (reach + 1) * cell
    shape = np.floor((scene.centroids.max(axis=0) - origin) / cell).astype(np.int64) + reach + 2
    grid = np.zeros(tuple(shape), dtype=bool)
    base = np.floor((scene.centroids - origin) / cell).astype(np.int64)
    r = np.arange(-reach, reach + 1)
    offsets = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
    # only offsets whose cell centre can be within the radius of some point of the base cell
    gap = np.maximum(np.abs(offsets + 0.5) - 0.5, 0.0) * cell
    offsets = offsets[np.einsum("ij,ij->i", gap, gap) <= radius**2]
    cells = base[:, None, :] + offsets[None]
    centres = (origin + (cells + 0.5) * cell).astype(np.float32)
    rel = centres - scene.centroids.astype(np.float32)[:, None, :]
    near = np.einsum("ijk,ijk->ij", rel, rel) <= np.float32(radius**2)
    cells = cells[near]
    grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    return OccupancyGrid(origin, cell, grid)


def _blocked_fraction(
    grid: OccupancyGrid,
    prepared: PreparedTemplate,
    take: slice | NDArray[np.int64],
    rot: FloatArray,
    trans: FloatArray,
) -> FloatArray:
    """Per hypothesis and free-space set, the fraction (H, S) of the set's groups that the
    samples ``take`` of the template block."""
    free, groups = prepared.free[take], prepared.free_groups[take]
    n_groups = len(prepared.group_sets)
    placed = free @ np.transpose(rot, (0, 2, 1)) + trans[:, None, :]
    hit = grid.lookup(placed.reshape(-1, 3)).reshape(len(rot), len(free))
    rows, cols = np.nonzero(hit)
    blocked = np.zeros((len(rot), n_groups), dtype=bool)
    blocked[rows, groups[cols]] = True
    n_sets = len(prepared.set_tolerances)
    per_set = np.zeros((len(rot), n_sets))
    sizes = np.bincount(prepared.group_sets, minlength=n_sets)
    for k in range(n_sets):
        if sizes[k]:
            per_set[:, k] = blocked[:, prepared.group_sets == k].mean(axis=1)
    return per_set


def free_space_occupancy(
    scene: Surfels,
    prepared: PreparedTemplate,
    rot: FloatArray,
    trans: FloatArray,
    radius: float,
    grid: OccupancyGrid | None = None,
    coarse: bool = False,
) -> FloatArray:
    """Fraction (H, S) of the groups of each of the template's free-space sets that each
    hypothesis blocks: puts a sample of within about ``radius`` [m] of a scene surfel (see
    :func:`occupancy_grid`); zeros for a template without free space.

    With ``coarse``, every 6th sample is tried first and hypotheses already blocking more
    than a set's tolerance keep that (lower-bound) figure without the full test.
    """
    n_sets = len(prepared.set_tolerances)
    if len(rot) == 0 or len(prepared.free) == 0:
        return np.zeros((len(rot), n_sets))
    grid = grid or occupancy_grid(scene, radius)
    out = np.zeros((len(rot), n_sets))
    todo = np.arange(len(rot))
    if coarse and len(prepared.free) >= 60:
        out = _blocked_fraction(grid, prepared, slice(0, None, 6), rot, trans)
        todo = np.flatnonzero(free_space_clear(prepared, out))
    out[todo] = _blocked_fraction(grid, prepared, slice(None), rot[todo], trans[todo])
    return out


def free_space_clear(prepared: PreparedTemplate, blocked: FloatArray) -> NDArray[np.bool_]:
    """Whether each hypothesis's blocked fractions (H, S) stay within every set's tolerance."""
    return np.all(blocked <= prepared.set_tolerances[None, :] + 1e-12, axis=1)
