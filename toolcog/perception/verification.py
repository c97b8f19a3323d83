"""The check of a hypothesis (paper Alg. 2, line 18): the fraction N*/N of template surfels
that land on a scene surfel with an agreeing normal. Cloud frame, metres."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from toolcog.perception.match_params import MatchParams
from toolcog.perception.prepared_template import PreparedTemplate
from toolcog.perception.surfels import Surfels

FloatArray = NDArray[np.float64]


def matched_surfels(
    scene: Surfels,
    prepared: PreparedTemplate,
    rot: FloatArray,
    trans: FloatArray,
    params: MatchParams,
    tree: cKDTree | None = None,
) -> NDArray[np.bool_]:
    """Whether each template surfel lands on a scene surfel with an agreeing normal under
    each hypothesis (H, M); its mean over a row is the hypothesis's matched fraction."""
    m = prepared.surfels
    if len(rot) == 0:
        return np.zeros((0, len(m)), dtype=bool)
    tree = tree or cKDTree(scene.centroids)
    placed = np.einsum("hab,nb->hna", rot, m.centroids) + trans[:, None, :]
    normals = np.einsum("hab,nb->hna", rot, m.normals)
    dist, idx = tree.query(
        placed.reshape(-1, 3), distance_upper_bound=params.inlier_distance_ratio * scene.voxel_size
    )
    found = np.isfinite(dist)
    agree = np.zeros_like(found)
    agree[found] = np.einsum(
        "ij,ij->i", normals.reshape(-1, 3)[found], scene.normals[idx[found]]
    ) > np.cos(params.inlier_angle)
    return agree.reshape(len(rot), len(m))
