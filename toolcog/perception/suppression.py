"""Non-maximum suppression of candidates: a candidate suppresses weaker ones close to it in
position [m] and direction [rad]; with free space, only hypotheses whose free space is clear
are kept (checked lazily). Cloud frame, metres."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from toolcog.perception.free_space import (
    OccupancyGrid,
    free_space_clear,
    free_space_occupancy,
    occupancy_grid,
)
from toolcog.perception.match_params import MatchParams
from toolcog.perception.prepared_template import PreparedTemplate
from toolcog.perception.surfels import Surfels

FloatArray = NDArray[np.float64]


def _alike(
    positions: FloatArray,
    directions: FloatArray,
    kept_positions: FloatArray,
    kept_directions: FloatArray,
    radius: float,
    cos_angle: float,
) -> NDArray[np.bool_]:
    """(A, K): whether each of A candidates lies within ``radius`` [m] of each of K kept ones
    with directions within the angle whose cosine is ``cos_angle``."""
    gap = np.linalg.norm(positions[:, None] - kept_positions[None], axis=2)
    return (gap < radius) & (directions @ kept_directions.T > cos_angle)


def non_maximum_suppression(
    positions: FloatArray,
    directions: FloatArray,
    scores: FloatArray,
    radius: float,
    angle: float,
    limit: int,
) -> list[int]:
    """Indices kept, best score first: each suppresses weaker ones within ``radius`` and ``angle``."""
    order = np.argsort(-scores, kind="stable")
    kept: list[int] = []
    cos_angle = np.cos(angle)
    for i in order:
        if (
            kept
            and _alike(
                positions[[i]],
                directions[[i]],
                positions[kept],
                directions[kept],
                radius,
                cos_angle,
            ).any()
        ):
            continue
        kept.append(int(i))
        if len(kept) >= limit:
            break
    return kept


def checked_suppression(
    scene: Surfels,
    prepared: PreparedTemplate,
    rot: FloatArray,
    trans: FloatArray,
    direction: FloatArray,
    rank: FloatArray,
    params: MatchParams,
    grids: dict[float, OccupancyGrid] | None = None,
    chunk: int = 96,
) -> list[int]:
    """Non-maximum suppression among the hypotheses whose free space is clear, best first.

    Equivalent to checking every hypothesis's free space and then suppressing, but a
    hypothesis already suppressed by a kept, better one is never checked (on a large flat
    object most are), so the check runs on chunks of the survivors in rank order.
    ``grids``: occupancy grids of this scene by radius, shared between templates (filled
    here when the one needed is missing).
    """
    if len(rank) == 0:
        return []
    order = np.argsort(-rank, kind="stable")
    radius = params.free_radius_ratio * scene.voxel_size
    cos_angle = np.cos(params.nms_angle)
    grids = {} if grids is None else grids
    if radius not in grids:
        grids[radius] = occupancy_grid(scene, radius)
    grid = grids[radius]
    kept: list[int] = []
    for start in range(0, len(order), chunk):
        idx = order[start : start + chunk]
        if kept:
            alike = _alike(
                trans[idx],
                direction[idx],
                trans[kept],
                direction[kept],
                params.nms_radius,
                cos_angle,
            )
            idx = idx[~alike.any(axis=1)]
        if len(idx) == 0:
            continue
        blocked = free_space_occupancy(scene, prepared, rot[idx], trans[idx], radius, grid, True)
        for i in idx[free_space_clear(prepared, blocked)]:
            if (
                kept
                and _alike(
                    trans[[i]],
                    direction[[i]],
                    trans[kept],
                    direction[kept],
                    params.nms_radius,
                    cos_angle,
                ).any()
            ):
                continue
            kept.append(int(i))
            if len(kept) >= params.max_candidates:
                return kept
    return kept
