"""Parameters of functionality detection, and the values tuned per template.

Lengths in metres, angles in radians. :func:`params_for_template` is the table of values
tuned on the object library (``benchmarks/perception_ppf.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from toolcog.perception.surfels import INITIAL_VOXEL_SIZE
from toolcog.validation import require_at_least, require_fraction, require_positive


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
    wall_acceptance: minimum fraction matched of the template's wall surfels (normals more
        than 45° from the task direction, e.g. a hook's side), when it has any; 0: no such
        check (a flat face matched alone may then carry a bent template).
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
    wall_acceptance: float = 0.0
    nms_radius: float = 0.01
    nms_angle: float = float(np.deg2rad(30.0))
    max_candidates: int = 400
    max_votes: int = 2_000_000
    k_s: float = 1.0
    free_tolerance: float = 0.02
    free_radius_ratio: float = 0.75

    def __post_init__(self) -> None:
        owner = "detection parameter"
        require_positive(
            owner,
            initial_voxel_size=self.initial_voxel_size,
            angle_step=self.angle_step,
            distance_step_ratio=self.distance_step_ratio,
            inlier_distance_ratio=self.inlier_distance_ratio,
            inlier_angle=self.inlier_angle,
            nms_radius=self.nms_radius,
            k_s=self.k_s,
            free_radius_ratio=self.free_radius_ratio,
        )
        require_fraction(owner, "acceptance", self.acceptance, open_at_zero=True)
        require_fraction(owner, "wall_acceptance", self.wall_acceptance)
        require_fraction(owner, "free_tolerance", self.free_tolerance)
        require_at_least(
            owner,
            1,
            min_template_surfels=self.min_template_surfels,
            max_template_surfels=self.max_template_surfels,
            alpha_bins=self.alpha_bins,
            reference_stride=self.reference_stride,
            max_candidates=self.max_candidates,
            max_votes=self.max_votes,
        )


def params_for_template(name: str, learnt: bool = False) -> MatchParams:
    """Detection parameters tuned on the object library (benchmarks/perception_ppf.py) for
    a template name: flat push patches check normals within 12°; the hooks get finer voxels
    (≥ 20 template surfels; ≥ 14 for the smooth crook) and a 20° normal check, and accept
    70% (right-angled hook), 80% (open hook) or 85% (crook) of their surfels matched; flat
    lift patches and the right-angled hook and crook use every scene surfel as a reference,
    the open hook every other one. Push templates tolerate 5 of the 16 angular free-space
    sectors of :func:`~toolcog.perception.template.example_templates` blocked near the end
    (the deep ring has its own tolerance), others one blocked sample in 50. Unknown names
    get the defaults. A learnt pull template (the cross-section of the hand's hooking
    corner, :mod:`toolcog.perception.from_acquisition`) accepts 60% of its surfels matched,
    a quarter of its wall's among them: the wall is the Panda finger's outer face, straight
    for 1 cm and then leaning back, which no tool's shaft follows all the way, and the
    contact face alone, about half the template, fits any edge (benchmarks/perception_ppf.py).
    """
    if learnt and name.startswith("pull"):
        return replace(_hook_params(acceptance=0.6), wall_acceptance=0.25)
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
