"""From segmented clouds to what the full-robot augmentation works on (paper Sec. 4.6).

The rack side: one object's cloud (world frame [m], seen from ``viewpoint``) becomes a
:class:`~toolcog.tooluse.perceived_tool.PerceivedTool`: the tool's own plane with its z
towards the viewpoint (the robot's side of the rack), its 2D outline there, and per
motion which push points of the outline a detected functionality candidate backs.

The table side: the tabletop cloud becomes the task's object, target and obstacle centres.

Pure: plain arrays in, plain data out; no simulator.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray, rotation_x
from toolcog.perception.cloud import check_cloud
from toolcog.perception.detect import DetectionResult, DetectParams, detect
from toolcog.perception.matching import FunctionalityCandidate
from toolcog.perception.outline2d import dominant_plane_frame
from toolcog.perception.rack import SeenObject as SeenObject  # what perceive_rack takes
from toolcog.perception.segmentation import colour_match, euclidean_clusters, segment_table_scene
from toolcog.perception.template import SurfaceTemplate
from toolcog.planar.tool2d import Tool2D
from toolcog.tooluse.perceived_tool import MOTIONS, Motion, PerceivedTool

#: A table cluster of fewer points is noise, not an obstacle (a 4 cm obstacle shows
#: about 150 to the table camera at 640x480).
MIN_OBSTACLE_POINTS = 40

#: Template names per motion: push forward and sideways use the same flat contact
#: (the learnt ``push-forward`` and ``push-sideways``); pulling uses the hooks.
MOTION_TEMPLATES: dict[str, tuple[str, ...]] = {
    "push": ("push-forward", "push-sideways"),
    "pull": ("pull-back",),
}


@dataclass(frozen=True)
class BackingRule:
    """When a functionality candidate backs a push point of the 2D tool.

    The candidate's contact position, projected into the tool's plane, lies within
    ``distance`` [m] of the push point, and its 3D task direction lies within ``angle``
    [rad] of the push point's outward normal (an in-plane vector), so a candidate pointing
    mostly out of the plane (a flat face towards the camera) backs nothing. With
    ``along_face`` the backing spreads over the rest of the face (see the field).
    """

    distance: float = 0.03
    angle: float = np.deg2rad(45.0)
    #: [rad] or None: a backed push point also backs its neighbours along the outline, both
    #: ways, while their normals stay within this of its own and they lie within
    #: ``face_reach`` [m] of it (the rest of the face a candidate found: a hook's template
    #: lies at a fixed distance from the bay's wall, but the object may touch the face
    #: farther out, and a wide one must: an 8 cm object pulled by the L touches its foot
    #: 4-10 cm from the shaft, the reach covering the whole foot)
    along_face: float | None = None
    face_reach: float = 0.15


#: How a candidate backs push points, per motion: a pull's template marks where a hook's
#: face is, and the object may touch all of it.
MOTION_BACKING: dict[str, BackingRule] = {
    "push": BackingRule(),
    "pull": BackingRule(along_face=np.deg2rad(25.0)),
}

#: Faces a motion may use where no tool can do the task with its own: a face that pushes an
#: object (a narrow end, found by the push templates) pulls it too where the tool's shape
#: puts that face beyond the object, facing back; a crook's tip, bent back towards the
#: handle, drags an object too wide for the crook's mouth. The face moves along its own
#: normal either way; whether the tool's shape allows it is the augmentation's to decide
#: (its check of the tool's outline against the object). Only a second choice: an object
#: dragged on a narrow end slides off it more often than from a hook's bay.
SHARED_FACES: dict[Motion, tuple[Motion, ...]] = {"pull": ("push",)}


class NotATool(ToolcogError):
    """A rack object whose cloud gives no 2D tool (e.g. a round ball seen from the front)."""


@dataclass(frozen=True)
class RackPerception:
    """Every rack object perceived: ``tools`` those with a 2D tool (usable or not for a
    motion: see their ``functional`` masks), ``rejected`` label -> why not a tool."""

    tools: tuple[PerceivedTool, ...]
    rejected: dict[str, str]


@dataclass(frozen=True)
class TablePerception:
    """The tabletop as the robot sees it, world frame [m]: the object's and the target's
    centres (2,), the obstacles' centres (K, 2) and radii (K,) (half their widest seen
    extent on the table), the table's height ``table_z`` and the object's seen height."""

    object_xy: FloatArray
    target_xy: FloatArray
    obstacles_xy: FloatArray
    obstacle_radii: FloatArray
    table_z: float
    object_height: float


def facing_plane_frame(points: FloatArray, viewpoint: ArrayLike) -> SE3:
    """T_cloud_plane of a tool's own dominant plane (PCA: x its longest axis, z its
    thinnest) with z turned towards ``viewpoint`` (a turn about x when it was away, which
    mirrors y with it, so the frame stays right-handed), and its origin on the seen
    surface: at the centroid across the plane, at the front-most points (98th percentile)
    along z."""
    frame = dominant_plane_frame(points)
    view = np.asarray(viewpoint, dtype=float).reshape(3)
    centroid = frame.translation
    if (view - centroid) @ frame.rotation[:, 2] < 0:
        frame = SE3(frame.rotation @ rotation_x(np.pi), centroid)
    heights = (points - centroid) @ frame.rotation[:, 2]
    front = float(np.percentile(heights, 98.0))
    return SE3(frame.rotation, centroid + front * frame.rotation[:, 2])


def seen_thickness(
    points: FloatArray, T_cloud_plane: SE3, tool2d: Tool2D | None = None, floor: float = 0.01
) -> float:
    """The tool's depth behind its seen surface [m]: twice the seen points' extent along
    the plane normal (2nd to 98th percentile; a round section shows the front half of its
    depth, a flat one its face and edges), at most the widest section of ``tool2d`` (its
    2D outline in that plane) and at least ``floor``.

    Twice the extent over-estimates what several views see round a section (1.4 times a
    bottle's 7 cm); held that much too high, a round tool touches the object near its top
    and tips it over. The plane is the cloud's thinnest direction, so no section is deeper
    than the tool is wide."""
    local = T_cloud_plane.inverse().apply(points)
    lo, hi = np.percentile(local[:, 2], [2.0, 98.0])
    depth = 2.0 * float(hi - lo)
    if tool2d is not None:
        depth = min(depth, widest_section(tool2d))
    return max(floor, depth)


def widest_section(tool2d: Tool2D) -> float:
    """The widest the 2D tool is across [m]: twice the largest distance from a point of its
    medial axis (its grasp candidates, kept or rejected) to its outline; infinite when it
    has none."""
    from shapely.geometry import Point, Polygon

    axis = np.vstack([tool2d.grasp_points.reshape(-1, 2), tool2d.rejected_grasps.reshape(-1, 2)])
    if len(axis) == 0:
        return float("inf")
    boundary = Polygon(tool2d.outline).exterior
    return 2.0 * max(boundary.distance(Point(float(x), float(y))) for x, y in axis)


def backed_push_points(
    tool2d: Tool2D,
    T_cloud_plane: SE3,
    candidates: Sequence[FunctionalityCandidate],
    rule: BackingRule | None = None,
) -> NDArray[np.bool_]:
    """(P,) True where push point p of ``tool2d`` (plane frame) is backed by a candidate
    (cloud frame) under ``rule``."""
    rule = rule or BackingRule()
    mask = np.zeros(tool2d.n_push, dtype=bool)
    if not candidates or tool2d.n_push == 0:
        return mask
    T_plane_cloud = T_cloud_plane.inverse()
    positions = T_plane_cloud.apply(np.array([c.position for c in candidates]))[:, :2]
    directions = T_plane_cloud.apply_direction(np.array([c.direction for c in candidates]))
    near = (
        np.linalg.norm(tool2d.push_points[:, None, :] - positions[None, :, :], axis=-1)
        < rule.distance
    )
    # the normals are unit and in-plane, so this is the cosine of the 3D angle
    aligned = tool2d.push_normals @ directions[:, :2].T > np.cos(rule.angle)
    mask = np.asarray(np.any(near & aligned, axis=1), dtype=bool)
    if rule.along_face is not None:
        mask = spread_along_face(
            mask, tool2d.push_points, tool2d.push_normals, rule.along_face, rule.face_reach
        )
    return mask


def spread_along_face(
    mask: NDArray[np.bool_], points: FloatArray, normals: FloatArray, angle: float, reach: float
) -> NDArray[np.bool_]:
    """(P,) ``mask`` grown from each marked push point along the closed outline (push
    points (P, 2) [m] in outline order, unit normals (P, 2)), both ways, while the normals
    stay within ``angle`` [rad] of the marked point's own and the points within ``reach``
    [m] of it."""
    grown = mask.copy()
    n = len(mask)
    cos = np.cos(angle)
    for seed in np.flatnonzero(mask):
        for step in (1, -1):
            i = (seed + step) % n
            while (
                i != seed
                and normals[i] @ normals[seed] > cos
                and np.linalg.norm(points[i] - points[seed]) <= reach
            ):
                grown[i] = True
                i = (i + step) % n
    return grown


def with_shared_faces(tool: PerceivedTool, motion: Motion) -> PerceivedTool | None:
    """``tool`` whose push points usable for ``motion`` include those of its motions in
    :data:`SHARED_FACES`, or None when they add none."""
    mask = tool.usable(motion)
    wider = np.logical_or.reduce([mask, *(tool.usable(o) for o in SHARED_FACES.get(motion, ()))])
    if np.array_equal(wider, mask):
        return None
    return dataclasses.replace(tool, functional={**tool.functional, motion: wider})


def perceive_tool(
    points: ArrayLike,
    normals: ArrayLike | None,
    viewpoint: ArrayLike,
    templates_by_motion: Mapping[str, Sequence[SurfaceTemplate]],
    label: str,
    truth_name: str | None = None,
    rule: BackingRule | None = None,
) -> PerceivedTool:
    """One rack object's cloud (world frame [m], normals facing the cameras or None,
    seen from ``viewpoint`` (3,)) as a :class:`PerceivedTool`.

    ``detect`` runs once per motion of ``templates_by_motion`` (e.g. ``push``: push-forward
    and push-sideways; ``pull``: pull-back), all in the tool's plane facing the viewpoint
    (:func:`facing_plane_frame`); ``functional[motion]`` marks the push points a candidate
    of that motion backs (``rule``, or the motion's rule of :data:`MOTION_BACKING` when
    None). A motion without templates gets an all-False mask. Raises :class:`NotATool` when
    the cloud gives no 2D tool, ToolcogError for a bad cloud or an unknown motion.
    """
    unknown = sorted(set(templates_by_motion) - set(MOTIONS))
    if unknown:
        raise ToolcogError(f"{label}: unknown motion(s) {unknown}; known: {list(MOTIONS)}")
    p = check_cloud(points, f"{label} points", min_points=3)
    view = np.asarray(viewpoint, dtype=float).reshape(3)
    n = None if normals is None else np.asarray(normals, dtype=float)
    frame = facing_plane_frame(p, view)
    params = DetectParams(T_cloud_plane=frame, viewpoint=view)
    results: dict[str, DetectionResult] = {}
    try:
        for motion, templates in templates_by_motion.items():
            if templates:
                results[motion] = detect(p, n, list(templates), params, name=label)
        if not results:  # no templates at all: the outline alone
            results[""] = detect(p, n, [], params, name=label)
    except ToolcogError as exc:
        if "no 2D tool" in str(exc):
            raise NotATool(f"{label}: not a tool: {exc}") from exc
        raise
    first = next(iter(results.values()))
    functional = {
        motion: (
            backed_push_points(
                first.tool2d, frame, results[motion].candidates, rule or MOTION_BACKING[motion]
            )
            if motion in results
            else np.zeros(first.tool2d.n_push, dtype=bool)
        )
        for motion in templates_by_motion
    }
    return PerceivedTool(
        label=label,
        points=p,
        T_world_plane=frame,
        tool2d=first.tool2d,
        functional=functional,
        thickness=seen_thickness(p, frame, first.tool2d),
        truth_name=truth_name,
    )


def perceive_rack(
    seen: Sequence[SeenObject],
    templates_by_motion: Mapping[str, Sequence[SurfaceTemplate]],
    truth_names: Mapping[str, str] | None = None,
) -> RackPerception:
    """:func:`perceive_tool` on every seen rack object; the ones that are not tools are
    listed with the reason. ``truth_names`` (label -> library name) travels along for
    reports only."""
    tools, rejected = [], {}
    names = truth_names or {}
    for obj in seen:
        try:
            tools.append(
                perceive_tool(
                    obj.points,
                    obj.normals,
                    obj.viewpoint,
                    templates_by_motion,
                    obj.label,
                    names.get(obj.label),
                )
            )
        except NotATool as exc:
            rejected[obj.label] = str(exc)
    return RackPerception(tuple(tools), rejected)


def perceive_table(
    points: ArrayLike,
    colours: ArrayLike,
    object_colour: ArrayLike = (1.0, 1.0, 0.0),
    target_colour: ArrayLike = (1.0, 0.0, 0.0),
) -> TablePerception:
    """The task's object (the yellow cluster), target (the red disc) and obstacles (every
    other cluster above the table) from a tabletop cloud (world frame, z up [m]) and its
    colours (N, 3) RGB (:func:`toolcog.perception.segmentation.segment_table_scene`).
    Clusters of fewer than MIN_OBSTACLE_POINTS points, or of the object's or the target's
    colour (a fragment of either, split off by a gap in the view), are no obstacles.
    Raises ToolcogError when the object or the target is not seen."""
    scene = segment_table_scene(
        points, colours, object_colour=object_colour, goal_colour=target_colour
    )
    if scene.object is None:
        raise ToolcogError("table perception: no object (object-coloured cluster) on the table")
    if scene.goal is None:
        raise ToolcogError("table perception: no target (target-coloured disc) on the table")
    obstacles = [
        o
        for o in scene.obstacles
        if len(o.indices) >= MIN_OBSTACLE_POINTS
        and not colour_match(o.mean_colour[None], np.asarray(object_colour, float), 0.3)[0]
        and not colour_match(o.mean_colour[None], np.asarray(target_colour, float), 0.3)[0]
    ]
    xy = np.array([o.position[:2] for o in obstacles]).reshape(-1, 2)
    radii = np.array([_half_width(o.points) for o in obstacles], dtype=float)
    table_z = float(-scene.table.offset / scene.table.normal[2])
    return TablePerception(
        object_xy=scene.object.position[:2].copy(),
        target_xy=scene.goal.position[:2].copy(),
        obstacles_xy=xy,
        obstacle_radii=radii,
        table_z=table_z,
        object_height=scene.object.height,
    )


#: Object points stand at least this high above the table plane [m].
OBJECT_MIN_HEIGHT = 0.008


def perceive_object(
    points: ArrayLike, colours: ArrayLike, object_colour: ArrayLike = (1.0, 1.0, 0.0)
) -> FloatArray:
    """The object's centre (2,) [m] in a tabletop cloud: the object-coloured cluster of
    :func:`perceive_table`, or, when it touches something else (an obstacle, the tool)
    and their cluster is no longer of its colour, the largest cluster of the
    object-coloured points alone. Raises ToolcogError when it is not seen."""
    scene = segment_table_scene(points, colours, object_colour=object_colour)
    if scene.object is not None:
        return scene.object.position[:2].copy()
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    c = np.asarray(colours, dtype=float).reshape(-1, 3)
    above = scene.table.signed_distance(p) > OBJECT_MIN_HEIGHT
    coloured = np.flatnonzero(above & colour_match(c, np.asarray(object_colour, float), 0.3))
    clusters = euclidean_clusters(p[coloured])
    if not clusters:
        raise ToolcogError("table perception: no object (object-coloured cluster) on the table")
    return p[coloured[clusters[0]], :2].mean(axis=0)


def _half_width(points: FloatArray) -> float:
    """Half the widest extent [m] of ``points`` along world x or y."""
    extent = points[:, :2].max(axis=0) - points[:, :2].min(axis=0)
    return 0.5 * float(extent.max())
