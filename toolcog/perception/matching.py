"""Functionality detection by PPF voting (paper Alg. 2, Drost et al. 2010).

For each scene reference surfel s_r and each scene surfel s_i within the template's
diameter, the pair's key looks up template pairs (m_r, m_i) in the hash table of Alg. 1;
each match votes for the local coordinate (m_r, α = α_s − α_m) of s_r. The peak of s_r
gives a hypothesis T_cloud_template = T_g(s_r)⁻¹ R_x(α) T_g(m_r), which is checked by the
fraction of template surfels that land on a scene surfel with an agreeing normal
(N*/N of Alg. 2, line 18), and, for a template with free-space samples, by the fraction of
those that land in a voxel holding scene surface (it must stay within ``free_tolerance``).
Accepted hypotheses go through non-maximum suppression.
All positions in the cloud's frame [m].
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, rotations_about
from toolcog.perception.ppf import (
    PairTable,
    Quantisation,
    RealArray,
    build_pair_table,
    local_alpha,
    point_pair_features,
    quantise,
    rotations_to_x,
)
from toolcog.perception.surfels import (
    INITIAL_VOXEL_SIZE,
    Surfels,
    compute_surfels,
    surfels_in_count_range,
)
from toolcog.perception.template import SurfaceTemplate, check_version, scale_template

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class MatchParams:
    """Parameters of detection (lengths [m], angles [rad]).

    initial_voxel_size: first voxel edge; shrunk (x0.75) until the template has at least
        ``min_template_surfels`` surfels, or grown while it has more than
        ``max_template_surfels``; the cloud is cut with the same size.
    angle_step: PPF angle cell; distance_step_ratio: PPF distance cell / voxel size.
    alpha_bins: cells of the α accumulator over [−π, π).
    reference_stride: every k-th scene surfel is a reference (1 = all).
    min_votes: a reference's peak must hold at least this many votes to be checked.
    inlier_distance_ratio: a template surfel is matched when a scene surfel lies within
        this many voxel sizes; inlier_angle: and their normals agree within this angle.
    acceptance: minimum fraction of matched template surfels (the Alg. 2 threshold).
    nms_radius, nms_angle: a candidate suppresses weaker ones this close in position and
        direction. max_candidates: at most this many are returned, best first.
    max_votes: vote budget; beyond it, scene references are thinned evenly (bounds the time
        on large flat objects, whose every coplanar pair matches a flat template).
    k_s: template scale of eq. 5-6 (an area ratio; 1 = as learnt).
    free_tolerance: largest fraction of the template's free-space groups that may be
        blocked (a group is blocked when a scene surfel lies within free_radius_ratio voxel
        sizes of one of its samples), in each free-space set that names no tolerance of
        its own; templates without free-space samples skip this check.
    """

    initial_voxel_size: float = INITIAL_VOXEL_SIZE
    min_template_surfels: int = 12
    max_template_surfels: int = 30
    angle_step: float = float(np.deg2rad(12.0))
    distance_step_ratio: float = 1.0
    alpha_bins: int = 30
    reference_stride: int = 2
    min_votes: int = 5
    inlier_distance_ratio: float = 1.0
    inlier_angle: float = float(np.deg2rad(15.0))
    acceptance: float = 0.75
    nms_radius: float = 0.01
    nms_angle: float = float(np.deg2rad(30.0))
    max_candidates: int = 400
    max_votes: int = 2_000_000
    k_s: float = 1.0
    free_tolerance: float = 0.02
    free_radius_ratio: float = 0.75

    def __post_init__(self) -> None:
        positive = {
            "initial_voxel_size": self.initial_voxel_size,
            "angle_step": self.angle_step,
            "distance_step_ratio": self.distance_step_ratio,
            "inlier_distance_ratio": self.inlier_distance_ratio,
            "inlier_angle": self.inlier_angle,
            "nms_radius": self.nms_radius,
            "k_s": self.k_s,
            "free_radius_ratio": self.free_radius_ratio,
        }
        for key, value in positive.items():
            if not (np.isfinite(value) and value > 0):
                raise ToolcogError(f"detection parameter {key} must be positive, got {value}")
        if not 0.0 < self.acceptance <= 1.0:
            raise ToolcogError(
                f"detection parameter acceptance must be in (0, 1], got {self.acceptance}"
            )
        if not 0.0 <= self.free_tolerance <= 1.0:
            raise ToolcogError(
                f"detection parameter free_tolerance must be in [0, 1], got {self.free_tolerance}"
            )
        for key, ivalue in {
            "min_template_surfels": self.min_template_surfels,
            "max_template_surfels": self.max_template_surfels,
            "alpha_bins": self.alpha_bins,
            "reference_stride": self.reference_stride,
            "max_candidates": self.max_candidates,
            "max_votes": self.max_votes,
        }.items():
            if ivalue < 1:
                raise ToolcogError(f"detection parameter {key} must be at least 1, got {ivalue}")


@dataclass(frozen=True)
class FunctionalityCandidate:
    """A place on the cloud where the template fits, in the cloud's frame.

    position (3,) [m]: the template origin placed on the cloud; direction (3,): the task
    direction there (unit); score: fraction of template surfels matched, in [0, 1];
    T_cloud_template: the template's pose in the cloud; template: the matched template's
    name (one of a task's template set).
    """

    position: FloatArray
    direction: FloatArray
    score: float
    T_cloud_template: SE3
    template: str = ""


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


def _pair_radius(prepared: PreparedTemplate) -> float:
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
    radius, stride = _pair_radius(prepared), params.reference_stride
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


def verify(
    scene: Surfels,
    prepared: PreparedTemplate,
    rot: FloatArray,
    trans: FloatArray,
    params: MatchParams,
    tree: cKDTree | None = None,
) -> FloatArray:
    """Fraction (H,) of template surfels landing on a scene surfel under each hypothesis."""
    m = prepared.surfels
    if len(rot) == 0:
        return np.zeros(0)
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
    return agree.reshape(len(rot), len(m)).mean(axis=1)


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
        if kept:
            k = np.asarray(kept)
            near = np.linalg.norm(positions[k] - positions[i], axis=1) < radius
            same = directions[k] @ directions[i] > cos_angle
            if np.any(near & same):
                continue
        kept.append(int(i))
        if len(kept) >= limit:
            break
    return kept


def _checked_suppression(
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
            k = np.asarray(kept)
            near = np.linalg.norm(trans[idx][:, None] - trans[k][None], axis=2) < params.nms_radius
            same = direction[idx] @ direction[k].T > cos_angle
            idx = idx[~np.any(near & same, axis=1)]
        if len(idx) == 0:
            continue
        blocked = free_space_occupancy(scene, prepared, rot[idx], trans[idx], radius, grid, True)
        for i in idx[free_space_clear(prepared, blocked)]:
            if kept:
                k = np.asarray(kept)
                near = np.linalg.norm(trans[k] - trans[i], axis=1) < params.nms_radius
                if np.any(near & (direction[k] @ direction[i] > cos_angle)):
                    continue
            kept.append(int(i))
            if len(kept) >= params.max_candidates:
                return kept
    return kept


def match(
    scene: Surfels,
    prepared: PreparedTemplate,
    params: MatchParams,
    pairs: ScenePairs | None = None,
    grids: dict[float, OccupancyGrid] | None = None,
) -> list[FunctionalityCandidate]:
    """Alg. 2 on scene surfels cut at the template's voxel size: candidates, best first
    (``pairs``, ``grids``: scene pairs and occupancy grids to share between templates, see
    :func:`vote` and :func:`_checked_suppression`)."""
    if not np.isclose(scene.voxel_size, prepared.surfels.voxel_size):
        raise ToolcogError(
            f"scene surfels ({scene.voxel_size} m) and template surfels "
            f"({prepared.surfels.voxel_size} m) must share one voxel size"
        )
    scene_ref, model_ref, alpha, votes = vote(scene, prepared, params, pairs)
    rot, trans = hypotheses(scene, prepared, scene_ref, model_ref, alpha)
    score = verify(scene, prepared, rot, trans, params)
    ok = score >= params.acceptance
    rot, trans, score, votes = rot[ok], trans[ok], score[ok], votes[ok]
    direction = rot @ prepared.template.direction
    # ties in the matched fraction are broken by the votes
    rank = score + 1e-6 * votes / max(1, int(votes.max(initial=1)))
    if len(prepared.free):
        keep = _checked_suppression(scene, prepared, rot, trans, direction, rank, params, grids)
    else:
        keep = non_maximum_suppression(
            trans, direction, rank, params.nms_radius, params.nms_angle, params.max_candidates
        )
    name = prepared.template.name
    return [
        FunctionalityCandidate(
            trans[i].copy(), direction[i].copy(), float(score[i]), SE3(rot[i], trans[i]), name
        )
        for i in keep
    ]


def detect_functionality(
    points: FloatArray,
    normals: FloatArray | None,
    templates: SurfaceTemplate | Sequence[SurfaceTemplate],
    params: MatchParams | None = None,
    viewpoint: FloatArray | None = None,
) -> list[FunctionalityCandidate]:
    """Functionality candidates of a template, or of a task's template set (the union of
    each one's candidates, best score first), on a cloud (N, 3) [m], normals optional
    (estimated ones face ``viewpoint`` (3,) [m] when it is given).

    ``params`` applies to every template; None: :func:`params_for_template` of each.
    """
    if isinstance(templates, SurfaceTemplate):
        templates = [templates]
    if not templates:
        raise ToolcogError("detection needs at least one template")
    chosen = [params or params_for_template(t.name) for t in templates]
    prepared = [prepare_template(t, p) for t, p in zip(templates, chosen, strict=True)]
    return match_templates(points, normals, prepared, chosen, viewpoint)


def match_templates(
    points: FloatArray,
    normals: FloatArray | None,
    prepared: Sequence[PreparedTemplate],
    params: Sequence[MatchParams],
    viewpoint: FloatArray | None = None,
) -> list[FunctionalityCandidate]:
    """The union of the candidates of prepared templates (with their ``params``) on a cloud
    (N, 3) [m], best score first. The cloud is cut into surfels once per voxel size, and
    templates of one voxel size and quantisation share its scene pairs (computed out to the
    largest of their radii) and occupancy grids."""
    scenes: dict[float, Surfels] = {}
    shared: dict[tuple[float, Quantisation], ScenePairs] = {}
    for prep in prepared:
        size = prep.surfels.voxel_size
        if size not in scenes:
            scenes[size] = compute_surfels(points, normals, size, viewpoint=viewpoint)
        q = prep.table.quantisation
        if (size, q) not in shared:
            group = [
                (p, m)
                for p, m in zip(prepared, params, strict=True)
                if p.surfels.voxel_size == size and p.table.quantisation == q
            ]
            stride = int(np.gcd.reduce([m.reference_stride for _, m in group]))
            radius = max(_pair_radius(p) for p, _ in group)
            shared[(size, q)] = scene_pairs(scenes[size], radius, stride, q)
    grids: dict[float, dict[float, OccupancyGrid]] = {size: {} for size in scenes}
    found: list[FunctionalityCandidate] = []
    for prep, par in zip(prepared, params, strict=True):
        size, q = prep.surfels.voxel_size, prep.table.quantisation
        found += match(scenes[size], prep, par, shared[(size, q)], grids[size])
    return sorted(found, key=lambda c: -c.score)


def params_for_template(name: str) -> MatchParams:
    """Detection parameters tuned on the object library (benchmarks/perception_ppf.py) for
    a template name: flat push patches check normals within 12°; the hooks get finer voxels
    (≥ 20 template surfels; ≥ 14 for the smooth crook) and a 20° normal check, and accept
    70% (right-angled hook), 80% (open hook) or 85% (crook) of their surfels matched; flat
    lift patches and the right-angled hook and crook use every scene surfel as a reference,
    the open hook every other one. Push templates tolerate 5 of the 16 angular free-space
    sectors of :func:`~toolcog.perception.template.example_templates` blocked near the end
    (the deep ring has its own tolerance), others one blocked sample in 50. Unknown names
    get the defaults.
    """
    if name.startswith("push"):
        return MatchParams(inlier_angle=float(np.deg2rad(12.0)), free_tolerance=5 / 16)
    if name.startswith("pull-back-open"):
        # every other scene reference finds the open hook's long legs; a bottle's neck on
        # its shoulder fits up to 75% of it
        return _hook_params(acceptance=0.8, stride=2, max_votes=500_000)
    if name.startswith("pull-back-crook"):
        # the round crook is smooth: 1 cm voxels hold its 20 surfels; a bottle's neck on
        # its shoulder fits 70-80% of them, a crook 85-100%
        return _hook_params(acceptance=0.85, min_surfels=14)
    if name.startswith("pull"):
        return _hook_params(acceptance=0.7)
    if name.startswith("lift"):
        return MatchParams(reference_stride=1)
    return MatchParams()


def _hook_params(
    acceptance: float, min_surfels: int = 20, stride: int = 1, max_votes: int = 1_000_000
) -> MatchParams:
    """A hook's parameters: voxels fine enough for ``min_surfels`` template surfels on its
    curve, normals within 20°, every ``stride``-th scene surfel a reference."""
    return MatchParams(
        min_template_surfels=min_surfels,
        inlier_angle=float(np.deg2rad(20.0)),
        acceptance=acceptance,
        reference_stride=stride,
        max_votes=max_votes,
    )
