"""PPF voting (paper Alg. 2; Drost et al. 2010) and the hypotheses it gives.

For each scene reference surfel s_r and each scene surfel s_i within the template's
diameter, the pair's key looks up template pairs (m_r, m_i) in the hash table of Alg. 1;
each match votes for the local coordinate (m_r, α = α_s − α_m) of s_r. The peak of s_r
gives a hypothesis T_cloud_template = T_g(s_r)⁻¹ R_x(α) T_g(m_r). Cloud frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from toolcog.kinematics.poses import rotations_about
from toolcog.perception.match_params import MatchParams
from toolcog.perception.ppf import (
    Quantisation,
    RealArray,
    local_alpha,
    point_pair_features,
    quantise,
    rotations_to_x,
)
from toolcog.perception.prepared_template import PreparedTemplate
from toolcog.perception.surfels import Surfels

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ScenePairs:
    """Ordered scene surfel pairs (ref, other) closer than ``radius`` [m], references every
    ``stride``-th surfel, with their lengths ``dist`` (P,) [m] and PPF keys (P,) under
    ``quantisation``: computed once and shared by the templates matched at one voxel size."""

    ref: NDArray[np.int64]
    other: NDArray[np.int64]
    dist: RealArray
    keys: NDArray[np.int64]
    radius: float
    stride: int
    quantisation: Quantisation

    def serves(self, radius: float, stride: int, quantisation: Quantisation) -> bool:
        """Whether these pairs hold every pair a template with these needs looks at."""
        return (
            self.radius >= radius
            and stride % self.stride == 0
            and self.quantisation == quantisation
        )

    def select(self, radius: float, stride: int) -> NDArray[np.int64]:
        """Indices of the pairs closer than ``radius`` whose reference is every ``stride``-th."""
        keep = self.dist < radius
        if stride > self.stride:
            keep &= self.ref % stride == 0
        return np.flatnonzero(keep)


def scene_pairs(scene: Surfels, radius: float, stride: int, q: Quantisation) -> ScenePairs:
    """The :class:`ScenePairs` of ``scene`` closer than ``radius`` [m] (see there)."""
    pairs = cKDTree(scene.centroids).query_pairs(radius, output_type="ndarray")
    both = np.vstack([pairs, pairs[:, ::-1]]).astype(np.int64)
    if stride > 1:
        both = both[both[:, 0] % stride == 0]
    ref, other = both[:, 0], both[:, 1]
    # single precision is ample for 12° / voxel-sized cells and halves the memory traffic
    c, n = scene.centroids.astype(np.float32), scene.normals.astype(np.float32)
    features = point_pair_features(c[ref], n[ref], c[other], n[other])
    return ScenePairs(ref, other, features[:, 0], quantise(features, q), radius, stride, q)


def pair_radius(prepared: PreparedTemplate) -> float:
    """Scene pairs a template can match are at most its diameter and a distance cell long."""
    return prepared.diameter + prepared.table.quantisation.distance_step


def vote(
    scene: Surfels,
    prepared: PreparedTemplate,
    params: MatchParams,
    pairs: ScenePairs | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray, NDArray[np.int64]]:
    """Vote over (template reference surfel, α) for each scene reference surfel.

    ``pairs``: scene pairs computed for another template at this voxel size, used when they
    serve this one (see :meth:`ScenePairs.serves`). Returns, per scene reference with
    enough votes: its index, the winning template reference, the winning α [rad] (cell
    centre) and the vote count.
    """
    table = prepared.table
    radius, stride = pair_radius(prepared), params.reference_stride
    if pairs is None or not pairs.serves(radius, stride, table.quantisation):
        pairs = scene_pairs(scene, radius, stride, table.quantisation)
    chosen = pairs.select(radius, stride)
    ref, other, keys = pairs.ref[chosen], pairs.other[chosen], pairs.keys[chosen]
    empty = np.zeros(0, dtype=np.int64)
    if len(ref) == 0:
        return empty, empty, np.zeros(0), empty
    c = scene.centroids.astype(np.float32)
    start, stop = table.lookup(keys)
    count = stop - start
    hit = count > 0
    total = int(count.sum())
    if total > params.max_votes:
        hit &= (ref // stride) % int(np.ceil(total / params.max_votes)) == 0
    ref, other, start, count = ref[hit], other[hit], start[hit], count[hit]
    if len(ref) == 0:
        return empty, empty, np.zeros(0), empty
    # α only for the pairs that matched something
    alpha_s = local_alpha(rotations_to_x(scene.normals)[ref], c[ref], c[other])
    n_alpha = params.alpha_bins
    n_model = len(table.surfels)
    cells = n_model * n_alpha
    uref, ref_local = np.unique(ref, return_inverse=True)
    # expand each scene pair into its matching table entries; α in units of α cells
    first = np.cumsum(count) - count
    entry = np.arange(int(count.sum()), dtype=np.int64) + np.repeat(start - first, count)
    to_cells = np.float32(n_alpha / (2 * np.pi))
    a_scene = np.repeat(((alpha_s + np.pi) * to_cells).astype(np.float32), count)
    a_model = (table.alpha * to_cells).astype(np.float32)
    a_bin = np.floor(a_scene - a_model[entry]).astype(np.int64) % n_alpha
    code = np.repeat(ref_local.astype(np.int64) * cells, count)
    code += (table.ref * n_alpha)[entry] + a_bin
    acc = np.bincount(code, minlength=len(uref) * cells)
    acc = acc.reshape(len(uref), cells)
    # ties (a flat template fits a plane from any of its surfels) go to the template surfel
    # nearest the template origin, so the candidate lands where the scene reference is
    radius = np.linalg.norm(table.surfels.centroids, axis=1)
    tie_break = 0.5 * (1.0 - radius / max(float(radius.max()), 1e-12))
    best = np.argmax(acc + np.repeat(tie_break, n_alpha)[None, :], axis=1)
    votes = acc[np.arange(len(uref)), best]
    ok = votes >= params.min_votes
    best = best[ok]
    alpha_best = (best % n_alpha + 0.5) / n_alpha * 2 * np.pi - np.pi
    return uref[ok], best // n_alpha, alpha_best, votes[ok]


def hypotheses(
    scene: Surfels,
    prepared: PreparedTemplate,
    scene_ref: NDArray[np.int64],
    model_ref: NDArray[np.int64],
    alpha: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Rotations (H, 3, 3) and translations (H, 3) of T_cloud_template (eq. 9)."""
    m = prepared.surfels
    r_s = rotations_to_x(scene.normals[scene_ref])
    r_m = rotations_to_x(m.normals[model_ref])
    rot = np.transpose(r_s, (0, 2, 1)) @ rotations_about((1.0, 0.0, 0.0), alpha) @ r_m
    trans = scene.centroids[scene_ref] - np.einsum("hab,hb->ha", rot, m.centroids[model_ref])
    return rot, trans
