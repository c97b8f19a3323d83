"""Functionality detection (paper Alg. 2): vote, verify, check free space, suppress.

A template is prepared once (:mod:`~toolcog.perception.prepared_template`); on a cloud cut
into surfels at its voxel size, PPF voting (:mod:`~toolcog.perception.voting`) gives
hypotheses T_cloud_template, each checked by the fraction of template surfels that land on a
scene surfel with an agreeing normal (:mod:`~toolcog.perception.verification`) and, for a
template with free-space samples, by the fraction of those that land near scene surface
(:mod:`~toolcog.perception.free_space`). Accepted hypotheses go through non-maximum
suppression (:mod:`~toolcog.perception.suppression`); the parameters and their values tuned
per template are in :mod:`~toolcog.perception.match_params`. All positions in the cloud's
frame [m].
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.perception.free_space import OccupancyGrid
from toolcog.perception.match_params import MatchParams, params_for_template
from toolcog.perception.ppf import Quantisation
from toolcog.perception.prepared_template import PreparedTemplate, prepare_template
from toolcog.perception.silhouette import Silhouette, bend_width_axis
from toolcog.perception.suppression import checked_suppression, non_maximum_suppression
from toolcog.perception.surfels import Surfels, compute_surfels
from toolcog.perception.template import SurfaceTemplate
from toolcog.perception.verification import matched_surfels
from toolcog.perception.voting import ScenePairs, hypotheses, pair_radius, scene_pairs, vote

FloatArray = NDArray[np.float64]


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


def wall_surfels(prepared: PreparedTemplate) -> NDArray[np.bool_]:
    """The template's surfels (M,) whose normal is more than 45° from the task direction:
    the wall of a hook, which a flat face alone cannot stand in for."""
    normals = prepared.surfels.normals
    return np.asarray(normals @ prepared.template.direction < np.cos(np.pi / 4))


def match(
    scene: Surfels,
    prepared: PreparedTemplate,
    params: MatchParams,
    pairs: ScenePairs | None = None,
    grids: dict[float, OccupancyGrid] | None = None,
    silhouette: Silhouette | None = None,
) -> list[FunctionalityCandidate]:
    """Alg. 2 on scene surfels cut at the template's voxel size: candidates, best first
    (``pairs``, ``grids``: scene pairs and occupancy grids to share between templates, see
    :func:`vote` and :func:`checked_suppression`). With a ``silhouette``, a wall the seen
    surfels do not hold may be held by the tool's cloud projected into its plane instead
    (:class:`~toolcog.perception.silhouette.Silhouette`)."""
    if not np.isclose(scene.voxel_size, prepared.surfels.voxel_size):
        raise ToolcogError(
            f"scene surfels ({scene.voxel_size} m) and template surfels "
            f"({prepared.surfels.voxel_size} m) must share one voxel size"
        )
    scene_ref, model_ref, alpha, votes = vote(scene, prepared, params, pairs)
    rot, trans = hypotheses(scene, prepared, scene_ref, model_ref, alpha)
    matched = matched_surfels(scene, prepared, rot, trans, params)
    score = matched.mean(axis=1) if len(rot) else np.zeros(0)
    ok = score >= params.acceptance
    wall = wall_surfels(prepared)
    if params.wall_acceptance > 0 and wall.any():
        held = matched[:, wall].mean(axis=1) >= params.wall_acceptance
        if silhouette is not None:
            rot, trans, score, held = _walls_on_silhouette(
                scene, prepared, params, silhouette, wall, rot, trans, score, ok & ~held, held
            )
            ok = score >= params.acceptance
        ok &= held
    rot, trans, score, votes = rot[ok], trans[ok], score[ok], votes[ok]
    direction = rot @ prepared.template.direction
    # ties in the matched fraction are broken by the votes
    rank = score + 1e-6 * votes / max(1, int(votes.max(initial=1)))
    if len(prepared.free):
        keep = checked_suppression(scene, prepared, rot, trans, direction, rank, params, grids)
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


def _walls_on_silhouette(
    scene: Surfels,
    prepared: PreparedTemplate,
    params: MatchParams,
    silhouette: Silhouette,
    wall: NDArray[np.bool_],
    rot: FloatArray,
    trans: FloatArray,
    score: FloatArray,
    unseen: NDArray[np.bool_],
    held: NDArray[np.bool_],
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]:
    """The hypotheses with each ``unseen`` one (matched, wall not seen, its direction along
    the tool's plane) replaced by the best of its turns into the plane and slides along its
    face (:meth:`Silhouette.in_plane_turns`, :meth:`Silhouette.slid`), scored again on the
    seen surface, whose wall the silhouette holds (the nearest slide among equal scores; the
    hypothesis as it was, not held, when none is); ``wall``: the template's wall surfels
    (:func:`wall_surfels`). Returns rotations, translations, scores and the wall-held mask."""
    direction = prepared.template.direction
    idx = np.flatnonzero(unseen & silhouette.along_plane(rot @ direction))
    if len(idx) == 0:
        return rot, trans, score, held
    walls = prepared.surfels
    across = bend_width_axis(walls.normals[wall], direction)
    h = len(idx)
    turned = silhouette.in_plane_turns(rot[idx], direction, across)  # (2h, 3, 3)
    moved = silhouette.slid(turned, np.concatenate([trans[idx], trans[idx]]), direction)
    n_slides = len(moved)
    all_rot = np.broadcast_to(turned, (n_slides, *turned.shape)).reshape(-1, 3, 3)
    all_trans = moved.reshape(-1, 3)
    tried = matched_surfels(scene, prepared, all_rot, all_trans, params).mean(axis=1)
    ok = tried >= params.acceptance
    ok[ok] = silhouette.holds_walls(
        all_rot[ok], all_trans[ok], walls.centroids[wall], walls.normals[wall], across
    )
    # (slide, turn, hypothesis) -> per hypothesis the best held try, the nearest slide first
    slide_cost = np.abs(np.asarray(silhouette.slides))[:, None, None] * 1e-3
    rank = np.where(ok, tried, -1.0).reshape(n_slides, 2, h) - slide_cost
    best = rank.reshape(n_slides * 2, h).argmax(axis=0)
    pick = best * h + np.arange(h)  # index into the (slide, turn) x h tries
    found = ok[pick]
    rot, trans, score, held = rot.copy(), trans.copy(), score.copy(), held.copy()
    rot[idx[found]] = all_rot[pick[found]]
    trans[idx[found]] = all_trans[pick[found]]
    score[idx[found]] = tried[pick[found]]
    held[idx] = found
    return rot, trans, score, held


def detect_functionality(
    points: FloatArray,
    normals: FloatArray | None,
    templates: SurfaceTemplate | Sequence[SurfaceTemplate],
    params: MatchParams | None = None,
    viewpoint: FloatArray | None = None,
    silhouette: Silhouette | None = None,
) -> list[FunctionalityCandidate]:
    """Functionality candidates of a template, or of a task's template set (the union of
    each one's candidates, best score first), on a cloud (N, 3) [m], normals optional
    (estimated ones face ``viewpoint`` (3,) [m] when it is given); ``silhouette``: the
    tool's cloud in its plane, which may hold a bent template's wall (see :func:`match`).

    ``params`` applies to every template; None: :func:`params_for_template` of each.
    """
    if isinstance(templates, SurfaceTemplate):
        templates = [templates]
    if not templates:
        raise ToolcogError("detection needs at least one template")
    chosen = [params or params_for_template(t.name, t.learnt) for t in templates]
    prepared = [prepare_template(t, p) for t, p in zip(templates, chosen, strict=True)]
    return match_templates(points, normals, prepared, chosen, viewpoint, silhouette)


def match_templates(
    points: FloatArray,
    normals: FloatArray | None,
    prepared: Sequence[PreparedTemplate],
    params: Sequence[MatchParams],
    viewpoint: FloatArray | None = None,
    silhouette: Silhouette | None = None,
) -> list[FunctionalityCandidate]:
    """The union of the candidates of prepared templates (with their ``params``) on a cloud
    (N, 3) [m], best score first. The cloud is cut into surfels once per voxel size, and
    templates of one voxel size and quantisation share its scene pairs (computed out to the
    largest of their radii) and occupancy grids."""
    if normals is None and viewpoint is None:
        return _match_either_side(points, prepared, params, silhouette)
    return _match_oriented(points, normals, prepared, params, viewpoint, silhouette)


def _match_either_side(
    points: FloatArray,
    prepared: Sequence[PreparedTemplate],
    params: Sequence[MatchParams],
    silhouette: Silhouette | None = None,
) -> list[FunctionalityCandidate]:
    """Candidates on a cloud whose normals' signs nothing tells (no normals, no camera).

    The estimated normals are made to agree along the surface, but which side of the
    surface is out is a guess; so the templates are matched against the surfels as
    oriented and against them all turned round, and each hypothesis of either keeps its
    side only where the template's free space is clear there (a flat patch on a thin
    plate fits from both sides, and both are kept)."""
    scenes: dict[float, Surfels] = {}
    for prep in prepared:
        size = prep.surfels.voxel_size
        if size not in scenes:
            scenes[size] = compute_surfels(points, None, size)
    found: list[FunctionalityCandidate] = []
    for sign in (1.0, -1.0):
        turned = {
            size: dataclasses.replace(s, normals=sign * s.normals) for size, s in scenes.items()
        }
        found += _match_surfels(turned, prepared, params, silhouette)
    return sorted(found, key=lambda c: -c.score)


def _match_oriented(
    points: FloatArray,
    normals: FloatArray | None,
    prepared: Sequence[PreparedTemplate],
    params: Sequence[MatchParams],
    viewpoint: FloatArray | None,
    silhouette: Silhouette | None = None,
) -> list[FunctionalityCandidate]:
    """Candidates on a cloud with normals, or whose camera ``viewpoint`` orients them."""
    scenes: dict[float, Surfels] = {}
    for prep in prepared:
        size = prep.surfels.voxel_size
        if size not in scenes:
            scenes[size] = compute_surfels(points, normals, size, viewpoint=viewpoint)
    return _match_surfels(scenes, prepared, params, silhouette)


def _match_surfels(
    scenes: dict[float, Surfels],
    prepared: Sequence[PreparedTemplate],
    params: Sequence[MatchParams],
    silhouette: Silhouette | None = None,
) -> list[FunctionalityCandidate]:
    """The union of the templates' candidates on scene surfels cut at each voxel size."""
    shared: dict[tuple[float, Quantisation], ScenePairs] = {}
    for prep in prepared:
        size = prep.surfels.voxel_size
        q = prep.table.quantisation
        if (size, q) not in shared:
            group = [
                (p, m)
                for p, m in zip(prepared, params, strict=True)
                if p.surfels.voxel_size == size and p.table.quantisation == q
            ]
            stride = int(np.gcd.reduce([m.reference_stride for _, m in group]))
            radius = max(pair_radius(p) for p, _ in group)
            shared[(size, q)] = scene_pairs(scenes[size], radius, stride, q)
    grids: dict[float, dict[float, OccupancyGrid]] = {size: {} for size in scenes}
    found: list[FunctionalityCandidate] = []
    for prep, par in zip(prepared, params, strict=True):
        size, q = prep.surfels.voxel_size, prep.table.quantisation
        found += match(scenes[size], prep, par, shared[(size, q)], grids[size], silhouette)
    return sorted(found, key=lambda c: -c.score)
