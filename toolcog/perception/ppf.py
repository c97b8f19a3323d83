"""Point-pair features (paper eq. 8) and their quantised hash table (Alg. 1).

For surfels i, j with centroids ω and normals η, d = ω_j − ω_i and
P_ij = [‖d‖, ∠(η_i, d), ∠(η_j, d), ∠(η_i, η_j)]  ([m], [rad] in [0, π]).
Keys quantise the distance by ``distance_step`` and each angle by ``angle_step``.

The local transformation of Drost et al. (2010) (paper eq. 9): R_g(η_i) turns η_i onto +x;
α_ij is the angle about +x of R_g(η_i)(ω_j − ω_i) measured from +y towards +z.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import rotations_between, unit_vectors
from toolcog.perception.surfels import Surfels

FloatArray = NDArray[np.float64]
RealArray = NDArray[np.floating[Any]]  # float32 or float64
IntArray = NDArray[np.int64]

_X, _Z = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Quantisation:
    """PPF hash cells: ``distance_step`` [m] and ``angle_step`` [rad]."""

    distance_step: float
    angle_step: float = np.deg2rad(12.0)

    def __post_init__(self) -> None:
        if not (self.distance_step > 0 and 0 < self.angle_step <= np.pi):
            raise ToolcogError(f"bad PPF quantisation {self}")

    @property
    def n_angle(self) -> int:
        return int(np.ceil(np.pi / self.angle_step)) + 1


def point_pair_features(
    p_i: RealArray, n_i: RealArray, p_j: RealArray, n_j: RealArray
) -> RealArray:
    """PPF vectors (M, 4) of eq. 8 for pairs given as rows of centroids and unit normals (M, 3)."""
    d = p_j - p_i
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    u = d / np.maximum(dist, 1e-12)[:, None]
    cosines = np.column_stack(
        [
            np.einsum("ij,ij->i", n_i, u),
            np.einsum("ij,ij->i", n_j, u),
            np.einsum("ij,ij->i", n_i, n_j),
        ]
    )
    return np.column_stack([dist, np.arccos(np.clip(cosines, -1.0, 1.0))])


def quantise(features: RealArray, q: Quantisation) -> IntArray:
    """Hash keys (M,) of PPF vectors (M, 4); similar features share a key."""
    na = q.n_angle
    i_d = np.maximum(np.floor(features[:, 0] / q.distance_step).astype(np.int64), 0)
    i_a = np.clip(np.floor(features[:, 1:] / q.angle_step).astype(np.int64), 0, na - 1)
    return ((i_d * na + i_a[:, 0]) * na + i_a[:, 1]) * na + i_a[:, 2]


def rotations_to_x(normals: FloatArray) -> FloatArray:
    """Rotations (M, 3, 3) that take each normal (M, 3) onto +x (shortest arc; half a turn
    about z for a normal along -x)."""
    return rotations_between(unit_vectors(normals, "normal"), _X, half_turn_axis=_Z)


def local_alpha(r_i: RealArray, p_i: RealArray, p_j: RealArray) -> FloatArray:
    """α (M,) [rad] of the second surfel about +x after R_g(η_i) (``r_i`` (M, 3, 3))."""
    v = np.einsum("mab,mb->ma", r_i, p_j - p_i)
    return np.arctan2(v[:, 2], v[:, 1])


@dataclass(frozen=True)
class PairTable:
    """The hash table of Alg. 1: every ordered surfel pair (i ≠ j) sorted by key.

    keys (P,), ref (P,) reference surfel i, alpha (P,) [rad]; surfels: the template's surfels.
    """

    keys: IntArray
    ref: IntArray
    alpha: FloatArray
    surfels: Surfels
    quantisation: Quantisation
    # keys are small integers (distance cell x 16^3 angle cells), so a dense table of the
    # entries' [start, stop) per key answers a lookup in one indexing step
    _start: IntArray = field(init=False, repr=False, compare=False)
    _stop: IntArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        size = int(self.keys.max(initial=-1)) + 2  # the last key has no entries
        bounds = np.searchsorted(self.keys, np.arange(size + 1))
        object.__setattr__(self, "_start", bounds[:-1])
        object.__setattr__(self, "_stop", bounds[1:])

    def lookup(self, keys: IntArray) -> tuple[IntArray, IntArray]:
        """For each query key (Q,), the [start, stop) range of entries sharing it (empty
        when none does)."""
        idx = np.clip(keys, 0, len(self._start) - 1)
        return self._start[idx], self._stop[idx]


def build_pair_table(surfels: Surfels, q: Quantisation, spread: bool = True) -> PairTable:
    """Alg. 1: PPFs of all ordered pairs of ``surfels`` in a hash table.

    With ``spread``, each pair is also entered under the keys of its neighbouring
    distance/angle cells, so that features near a cell border still meet (Drost's
    remedy against quantisation noise, done once on the small template side).
    """
    m = len(surfels)
    if m < 2:
        raise ToolcogError("a template needs at least 2 surfels to form point pairs")
    i, j = np.nonzero(~np.eye(m, dtype=bool))
    c, n = surfels.centroids, surfels.normals
    feats = point_pair_features(c[i], n[i], c[j], n[j])
    alpha = local_alpha(rotations_to_x(n)[i], c[i], c[j])
    if spread:
        offsets = _spread_offsets(feats, q)
        keys = np.concatenate([quantise(feats + o, q) for o in offsets])
        ref = np.tile(i, len(offsets))
        alpha = np.tile(alpha, len(offsets))
        # a pair entered twice under one key would vote twice: keep one entry per key
        uniq = np.unique(
            np.column_stack([keys, np.tile(np.arange(len(i)), len(offsets))]),
            axis=0,
            return_index=True,
        )[1]
        keys, ref, alpha = keys[uniq], ref[uniq], alpha[uniq]
    else:
        keys, ref = quantise(feats, q), i
    order = np.argsort(keys, kind="stable")
    return PairTable(keys[order], ref[order].astype(np.int64), alpha[order], surfels, q)


def _spread_offsets(feats: RealArray, q: Quantisation) -> list[RealArray]:
    """Offsets (each (P, 4)) moving a feature into the nearer neighbouring cell per dimension."""
    steps = np.array([q.distance_step, q.angle_step, q.angle_step, q.angle_step])
    frac = feats / steps - np.floor(feats / steps)
    toward = np.where(frac < 0.5, -1.0, 1.0) * steps
    out = [np.zeros_like(feats)]
    for dim in range(4):
        o = np.zeros_like(feats)
        o[:, dim] = toward[:, dim]
        out.append(o)
    return out
