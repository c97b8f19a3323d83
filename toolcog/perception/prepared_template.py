"""A template made ready for matching: scaled, cut into surfels, its pair features hashed
(Alg. 1) and its free-space samples thinned. Template frame, metres."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.perception.match_params import MatchParams
from toolcog.perception.ppf import PairTable, Quantisation, build_pair_table
from toolcog.perception.surfels import Surfels, surfels_in_count_range
from toolcog.perception.template import SurfaceTemplate, check_version, scale_template

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PreparedTemplate:
    """A template's global descriptors (Alg. 1) at the voxel size chosen for it, and its
    free-space samples thinned to one per voxel (F, 3) [m], their groups (F,) numbered
    0..G-1, the set of each group (G,) and each set's tolerance (S,)."""

    template: SurfaceTemplate
    table: PairTable
    diameter: float
    free: FloatArray = dataclasses.field(default_factory=lambda: np.zeros((0, 3)))
    free_groups: NDArray[np.int64] = dataclasses.field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )
    group_sets: NDArray[np.int64] = dataclasses.field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )
    set_tolerances: FloatArray = dataclasses.field(default_factory=lambda: np.zeros(1))

    @property
    def surfels(self) -> Surfels:
        return self.table.surfels


def prepare_template(template: SurfaceTemplate, params: MatchParams) -> PreparedTemplate:
    """Scale the template by k_s, cut it into surfels (dynamic voxel size) and hash its PPFs."""
    check_version(template)
    scaled = scale_template(template, params.k_s) if params.k_s != 1.0 else template
    surfels = surfels_in_count_range(
        scaled.points,
        scaled.normals,
        params.min_template_surfels,
        params.max_template_surfels,
        params.initial_voxel_size,
    )
    diameter = float(
        np.max(np.linalg.norm(surfels.centroids[:, None] - surfels.centroids[None], axis=-1))
    )
    q = Quantisation(
        distance_step=params.distance_step_ratio * surfels.voxel_size,
        angle_step=params.angle_step,
    )
    # free-space samples closer than the occupancy radius tell the test little more
    cell = params.free_radius_ratio * surfels.voxel_size
    cells = np.floor(scaled.free / cell).astype(np.int64)
    keep = np.unique(cells, axis=0, return_index=True)[1]
    keep = np.sort(keep)
    _, first, groups = np.unique(scaled.groups[keep], return_index=True, return_inverse=True)
    group_sets = scaled.sets[keep][first]
    tolerances = np.array(
        [params.free_tolerance if t is None else t for t in scaled.free_tolerances or (None,)]
    )
    table = build_pair_table(surfels, q)
    return PreparedTemplate(
        scaled,
        table,
        diameter,
        scaled.free[keep],
        groups.astype(np.int64),
        group_sets.astype(np.int64),
        tolerances,
    )
