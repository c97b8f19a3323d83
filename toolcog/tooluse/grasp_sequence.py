"""A tool grasp as plain poses: where the gripper goes, from a perceived grasp candidate.

The gripper's grasp frame (TCP) has z along the approach and y along the fingers' closing
motion (olivia's ``tcp``, the Panda's ``panda_hand_tcp``). A grasp candidate of
:mod:`toolcog.perception.detect` is a point on the tool's medial axis with the tool's axis
there; the gripper comes along ``approach`` (e.g. towards the rack board, or down onto the
table), closes across the tool's axis and sinks ``depth`` past the tool's seen surface.
The sequence: pre-grasp (``pre_grasp`` back along the approach), straight in to the grasp,
close, lift (``lift`` along ``lift_direction``), retreat (``retreat`` along
``retreat_direction``). World frame, metres.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray, unit_vector
from toolcog.motion.picker import GraspSequence as GraspSequence
from toolcog.perception.detect import GraspCandidate
from toolcog.perception.tool_grasps import grasp_candidates, local_axis
from toolcog.validation import require_non_negative, require_positive

#: How far short of a surface behind the tool the TCP stops [m]: the fingers' collision
#: hulls reach about 1 cm past the TCP and the planners keep 5 mm or more from the world.
FINGERTIP_ROOM = 0.025


@dataclass(frozen=True)
class GraspParams:
    """Distances and speed of a grasp.

    Fields:
        pre_grasp: stand-off of the pre-grasp pose before the grasp, along the approach [m].
        depth: how far the TCP goes past the tool's seen surface along the approach [m].
        lift: lift distance after closing [m].
        min_lift: the least lift that takes a hung tool off its pegs (a peg is a 2 cm box
            under the hook's bay), for where a neighbour above leaves no room for ``lift``
            [m].
        retreat: distance moved away after the lift [m].
        speed: mean speed of the straight Cartesian moves [m/s].
        neighbourhood: radius of the tool points that give a candidate's surface [m].
        opening: the gripper's widest opening [m].
    """

    pre_grasp: float = 0.10
    depth: float = 0.012
    lift: float = 0.05
    min_lift: float = 0.02
    retreat: float = 0.15
    speed: float = 0.08
    neighbourhood: float = 0.015
    opening: float = 0.08

    def __post_init__(self) -> None:
        require_positive(
            "grasp",
            pre_grasp=self.pre_grasp,
            depth=self.depth,
            speed=self.speed,
            neighbourhood=self.neighbourhood,
            opening=self.opening,
        )
        require_non_negative("grasp", lift=self.lift, min_lift=self.min_lift, retreat=self.retreat)
        if self.min_lift > self.lift:
            raise ToolcogError(
                f"grasp min_lift ({self.min_lift}) must not exceed lift ({self.lift})"
            )

    @property
    def lifts(self) -> tuple[float, ...]:
        """The lifts a pick tries, highest first: ``lift``, then ``min_lift`` [m]."""
        return (self.lift,) if self.min_lift == self.lift else (self.lift, self.min_lift)


def depth_for_thickness(
    thickness: float,
    params: GraspParams,
    room: float = np.inf,
    most: float = 0.03,
    fingertip: float = 0.015,
) -> GraspParams:
    """``params`` with the grasp's depth past the seen surface half the tool's
    ``thickness`` [m] (at least ``params.depth``, at most ``most``, and ``fingertip`` [m]
    short of ``room``, the free depth behind the seen surface, e.g. to the rack board):
    fingers closing across a round section (an umbrella's 6 cm canopy) at its front
    squeeze it out of the hand; at its widest chord they hold it."""
    deepest = min(most, room - fingertip)
    depth = float(np.clip(0.5 * thickness, params.depth, max(deepest, params.depth)))
    return dataclasses.replace(params, depth=depth)


def grasp_rotation(approach: ArrayLike, tool_axis: ArrayLike) -> FloatArray:
    """R_world_tcp (3, 3): z along ``approach``, y across the tool (the closing direction,
    perpendicular to the approach and to the tool's axis), x = y × z."""
    z = unit_vector(approach, "approach")
    axis = unit_vector(tool_axis, "tool axis")
    y = np.cross(z, axis)
    norm = float(np.linalg.norm(y))
    if norm < 1e-6:
        raise ToolcogError("the approach runs along the tool's axis: no closing direction")
    y /= norm
    return np.column_stack([np.cross(y, z), y, z])


def choose_candidate(
    candidates: Sequence[GraspCandidate], points: ArrayLike, slide: float = 0.015
) -> GraspCandidate:
    """The candidate nearest the tool cloud's centroid (the best guess of its centre of
    mass from what was seen: the least torque in the hand), slid along its axis towards
    the centroid by at most ``slide`` [m] (half the candidates' spacing)."""
    if not candidates:
        raise ToolcogError("no grasp candidate on the tool")
    centre = np.asarray(points, dtype=float).reshape(-1, 3).mean(axis=0)
    best = min(candidates, key=lambda c: float(np.linalg.norm(c.position - centre)))
    shift = float(np.clip((centre - best.position) @ best.axis, -slide, slide))
    return GraspCandidate(best.position + shift * best.axis, best.axis)


def grasp_pose(
    candidate: GraspCandidate, points: ArrayLike, approach: ArrayLike, params: GraspParams
) -> SE3:
    """``T_world_tcp`` grasping ``candidate``: rotation from :func:`grasp_rotation` with the
    tool's axis re-estimated from the cloud there; origin centred between the tool's seen
    extremes across the fingers (the points within ``params.neighbourhood`` along the axis
    and half the opening across it; the medial axis of a traced outline can be off by
    millimetres, and a finger that meets the tool first pushes it), and ``params.depth``
    past the tool surface seen there along the approach (the candidate itself when no
    point is near)."""
    R = grasp_rotation(approach, local_axis(points, candidate, approach))
    x, y, z = R.T
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    offset = p - candidate.position
    slab = (np.abs(offset @ x) < params.neighbourhood) & (np.abs(offset @ y) < params.opening / 2)
    centre = candidate.position.copy()
    if np.count_nonzero(slab) >= 10:
        lo, hi = np.percentile(offset[slab] @ y, [2.0, 98.0])
        centre += 0.5 * (lo + hi) * y
    offset = p - centre
    along = offset @ z
    across = np.linalg.norm(offset - along[:, None] * z, axis=1)
    near = across < params.neighbourhood
    surface = float(np.min(along[near])) if np.any(near) else 0.0
    return SE3(R, centre + (surface + params.depth) * z)


def seen_depth(
    points: ArrayLike, T_world_grasp: SE3, params: GraspParams
) -> tuple[float, FloatArray]:
    """At the grasp: twice the tool's seen depth along the approach (the points within
    ``params.neighbourhood`` along the tool and within the gripper's opening across it; a
    round section shows only its front half) [m], and the seen surface point there (3,),
    world frame. (0, the grasp's position) when fewer than 10 points are there."""
    x, y, z = T_world_grasp.rotation.T
    offset = np.asarray(points, dtype=float).reshape(-1, 3) - T_world_grasp.translation
    slab = (np.abs(offset @ x) < params.neighbourhood) & (np.abs(offset @ y) < params.opening / 2)
    if np.count_nonzero(slab) < 10:
        return 0.0, T_world_grasp.translation.copy()
    lo, hi = np.percentile(offset[slab] @ z, [2.0, 98.0])
    return 2.0 * float(hi - lo), T_world_grasp.translation + float(lo) * z


def room_behind(
    surface: ArrayLike, approach: ArrayLike, planes: Sequence[tuple[ArrayLike, ArrayLike]]
) -> float:
    """Free depth [m] from ``surface`` (3,) along ``approach`` (3,) to the nearest of
    ``planes`` ((point, normal) each, world frame, the normal facing the gripper; e.g. the
    rack board's front face, the table top) the approach runs into; inf when none."""
    s = np.asarray(surface, dtype=float)
    a = unit_vector(approach, "approach")
    room = np.inf
    for point, normal in planes:
        n = unit_vector(normal, "plane normal")
        into = -float(a @ n)
        if into > 0.5:  # runs into it within 60 deg of head-on
            room = min(room, float((s - np.asarray(point, dtype=float)) @ n) / into)
    return room


def fitted_grasp_pose(
    candidate: GraspCandidate,
    points: ArrayLike,
    approach: ArrayLike,
    params: GraspParams,
    planes: Sequence[tuple[ArrayLike, ArrayLike]] = (),
) -> SE3:
    """:func:`grasp_pose` sunk to the tool's widest chord: the depth past the seen surface
    from :func:`depth_for_thickness` with the thickness seen at the grasp and the room to
    the nearest of ``planes`` behind it (:func:`room_behind`), the TCP FINGERTIP_ROOM short
    of it."""
    shallow = grasp_pose(candidate, points, approach, params)
    thickness, surface = seen_depth(points, shallow, params)
    room = room_behind(surface, approach, planes)
    fitted = depth_for_thickness(thickness, params, room, fingertip=FINGERTIP_ROOM)
    return grasp_pose(candidate, points, approach, fitted)


def plan_grasp_sequence(
    T_world_grasp: SE3,
    params: GraspParams,
    lift_direction: ArrayLike = (0.0, 0.0, 1.0),
    retreat_direction: ArrayLike | None = None,
) -> GraspSequence:
    """Key poses around ``T_world_grasp``; the retreat goes back along the approach
    (``retreat_direction`` None) or along the given direction."""
    z = T_world_grasp.rotation[:, 2]
    up = unit_vector(lift_direction, "lift direction")
    back = -z if retreat_direction is None else unit_vector(retreat_direction, "retreat direction")
    R = T_world_grasp.rotation
    grasp = T_world_grasp.translation
    lifted = grasp + params.lift * up
    return GraspSequence(
        pre_grasp=SE3(R, grasp - params.pre_grasp * z),
        grasp=T_world_grasp,
        lifted=SE3(R, lifted),
        retreated=SE3(R, lifted + params.retreat * back),
    )


def plan_tool_grasp(
    points: ArrayLike,
    approach: ArrayLike,
    params: GraspParams,
    T_cloud_plane: SE3 | None = None,
    lift_direction: ArrayLike = (0.0, 0.0, 1.0),
    retreat_direction: ArrayLike | None = None,
    planes: Sequence[tuple[ArrayLike, ArrayLike]] | None = None,
) -> GraspSequence:
    """The grasp sequence of a perceived tool cloud (N, 3), world frame: the medial-axis
    candidate nearest its centroid, approached along ``approach``; ``T_cloud_plane`` as in
    :func:`toolcog.perception.tool_grasps.grasp_candidates`. With ``planes`` (the surfaces
    behind the tool, :func:`toolcog.layout.backstops`) the fingers sink to the tool's
    widest chord (:func:`fitted_grasp_pose`); without, ``params.depth`` past its surface."""
    candidates, _ = grasp_candidates(points, T_cloud_plane)
    candidate = choose_candidate(candidates, points)
    if planes is None:
        T_world_grasp = grasp_pose(candidate, points, approach, params)
    else:
        T_world_grasp = fitted_grasp_pose(candidate, points, approach, params, planes)
    return plan_grasp_sequence(T_world_grasp, params, lift_direction, retreat_direction)
