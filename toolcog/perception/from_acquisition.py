"""The matcher's :class:`SurfaceTemplate` from a template learnt with the robot's hand (Sec. 4.1).

A learnt :class:`~toolcog.functionality.template.FunctionalityTemplate` holds one point per
contact voxel (``voxel_size``, 5 mm) with its outward normal, in a frame with its origin at
the feature's centroid F̄c, which lies inside a curved contact surface. The matcher wants a
dense surface with its origin *on* the contact surface, so the conversion

1. splats every voxel point into a small disc of points in its tangent plane (radius half
   a voxel, ``spacing`` apart), which makes the surface dense enough for 1 cm surfels;
2. moves the origin to the contact surface: the outermost point along the task direction
   among those within one voxel of the line through F̄c along that direction (the middle
   of the contact patch, where a touched object meets it);
3. keeps the voxels within ``patch_radius`` of that origin. The learnt feature is the union
   of the contacts of every trial, spread by the start-position perturbation over most of
   the palm (7-11 cm across), far wider than the end face of a stick or a hook's inside,
   where a single contact touches a much smaller patch. The default radius is 1 cm for push and 1.2 cm for pull (fingertip-sized patches, about as
   wide as a tool's end face or a hook's inside) and 2.5 cm for lift (the palm's middle,
   5 cm across); with ``patch_radius=math.inf`` the whole learnt feature is kept (on the
   rack benchmark it then finds almost no true region, see benchmarks/perception_sim.py
   ``--whole-feature``);
4. gives it the free space the task needs (the room the touched object takes in front of
   the contact, a narrow tool end behind a push patch, a thin lifting blade), the samples
   of the example template of the same task (:func:`toolcog.perception.template.
   example_templates`; push-sideways takes push-forward's), turned so that their axis is
   the learnt direction. The hand never tells how narrow a tool must be; without these
   samples a small flat patch fits every face of a box or a bottle.

Axes stay those of the learnt template frame (the touching frame); metres.

Names: ``push-forward``, ``push-sideways``, ``pull-back``, ``lift`` load the learnt
template from the cache (``toolcog learn NAME`` makes it); ``example:NAME`` gives the
synthetic hand-like stand-ins of :func:`toolcog.perception.template.example_template_sets`
(``example:pull-back`` is that task's whole set, ``example:pull-back-crook`` one of its
members); any other string is a path to a template JSON file.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import plane_axes, rotations_between, unit_vector, unit_vectors
from toolcog.perception.template import (
    TEMPLATE_VERSION,
    SurfaceTemplate,
    example_template_sets,
    example_templates,
    with_bar_free_space,
    with_pull_free_space,
)

FloatArray = NDArray[np.float64]

EXAMPLE_PREFIX = "example:"
LEARNT_NAMES = ("push-forward", "push-sideways", "pull-back", "lift")
#: patch radius [m] kept around the contact origin, by task (see the module docstring)
PATCH_RADIUS = {"push-forward": 0.010, "push-sideways": 0.010, "pull-back": 0.012, "lift": 0.025}


@dataclass(frozen=True)
class BendPatch:
    """The cross-section kept of a learnt feature that bends round a wall (a hook's inside),
    in metres: the origin lies on the face that meets the object (its normal within 30° of
    the task direction), ``offset`` from the wall (faces whose normal is within 30° of
    square to the direction); kept are the points within ``half_width`` of the plane of the
    direction and the wall's normal, from the wall to ``floor_reach`` beyond the origin, and
    up to ``wall_reach`` ahead of the face along the direction."""

    offset: float = 0.016
    half_width: float = 0.005
    behind_wall: float = 0.006
    floor_reach: float = 0.010
    wall_reach: float = 0.025
    #: fewest wall points that make a feature bent rather than flat
    min_wall_points: int = 3


#: tasks whose learnt feature is cut as a bend when it has a wall (see :class:`BendPatch`)
BEND_PATCH = {"pull-back": BendPatch()}
#: [m] free-space bars across a learnt hook's width (see template.with_bar_free_space)
BEND_BAR_OFFSETS = (0.03, 0.035)


def splat(
    points: FloatArray, normals: FloatArray, radius: float, spacing: float
) -> tuple[FloatArray, FloatArray]:
    """Each point (N, 3) [m] spread into a disc of ``radius`` [m] in its tangent plane,
    samples ``spacing`` [m] apart; returns (M, 3) points and their (copied) normals."""
    k = int(np.floor(radius / spacing + 1e-9))
    offsets = spacing * np.arange(-k, k + 1)  # the point itself is one of the samples
    a, b = np.meshgrid(offsets, offsets)
    inside = a**2 + b**2 <= radius**2 + 1e-12
    a, b = a[inside], b[inside]
    u, v = plane_axes(normals)
    out = points[:, None, :] + a[None, :, None] * u[:, None, :] + b[None, :, None] * v[:, None, :]
    return out.reshape(-1, 3), np.repeat(normals, len(a), axis=0)


def rotation_z_to(direction: FloatArray) -> FloatArray:
    """The rotation (3, 3) turning +z onto the unit ``direction`` (3,) (shortest arc; half
    a turn about x for -z)."""
    return rotations_between((0.0, 0.0, 1.0), direction, half_turn_axis=(1.0, 0.0, 0.0))


FREE_SPACE_OF = {"push-sideways": "push-forward"}


def task_free_space(template: SurfaceTemplate) -> SurfaceTemplate:
    """``template`` with the free-space samples of the example template of its task (see
    the module docstring), their +z axis turned onto its direction; unchanged when no
    example template has that task."""
    example = example_templates().get(FREE_SPACE_OF.get(template.name, template.name))
    if example is None or len(example.free) == 0:
        return template
    rotation = rotation_z_to(template.direction)
    return dataclasses.replace(
        template,
        free_points=np.vstack([template.free, example.free @ rotation.T]),
        free_groups=np.concatenate([template.groups, example.groups + len(template.groups)]),
        free_sets=np.concatenate([template.sets, example.sets]),
        free_tolerances=example.free_tolerances,
    )


def contact_origin(points: FloatArray, direction: FloatArray, radius: float) -> FloatArray:
    """The point (3,) on the contact surface at the middle of the patch: among ``points``
    within ``radius`` [m] of the line through their centroid along ``direction``, the one
    furthest along it (the nearest to that line when none is that close)."""
    rel = points - points.mean(axis=0)
    along = rel @ direction
    lateral = np.linalg.norm(rel - along[:, None] * direction, axis=1)
    near = lateral <= max(radius, float(lateral.min()))
    idx = np.flatnonzero(near)
    return points[idx[np.argmax(along[idx])]].copy()


@dataclass(frozen=True)
class Bend:
    """Where a learnt feature bends round a wall: ``origin`` (3,) [m] on the face that meets
    the object and the frame ``rotation`` (3, 3) whose columns are the wall's normal (from
    the wall towards the origin), the width across the bend, and the task direction."""

    origin: FloatArray
    rotation: FloatArray


def find_bend(
    points: FloatArray, normals: FloatArray, direction: FloatArray, patch: BendPatch
) -> Bend | None:
    """The :class:`Bend` of a learnt feature (points, normals (N, 3), unit direction (3,)),
    or None when it has no wall (fewer than ``patch.min_wall_points``): a flat feature."""
    cos30 = np.cos(np.deg2rad(30.0))
    along_n = normals @ direction
    face, wall = along_n > cos30, np.abs(along_n) < 0.6
    if np.count_nonzero(wall) < patch.min_wall_points or not face.any():
        return None
    n_wall = normals[wall].mean(axis=0)
    n_wall -= (n_wall @ direction) * direction
    if np.linalg.norm(n_wall) < 1e-6:
        return None
    n_wall = unit_vector(n_wall, "wall normal")
    width = np.cross(direction, n_wall)
    height = points @ direction
    level = float(np.median(height[face]))
    # the face points level with the contact face: where the face meets the wall is their
    # nearest to it, across the middle of the face's width
    on_face = face & (np.abs(height - level) < 0.003)
    s = points @ n_wall
    wall_s = float(np.percentile(s[on_face], 2.0))
    w_mid = float(np.median(points[on_face] @ width))
    target = level * direction + (wall_s + patch.offset) * n_wall + w_mid * width
    idx = np.flatnonzero(on_face)
    origin = points[idx[np.argmin(np.linalg.norm(points[idx] - target, axis=1))]].copy()
    return Bend(origin, np.column_stack([n_wall, width, direction]))


def bend_section(points: FloatArray, bend: Bend, patch: BendPatch) -> NDArray[np.bool_]:
    """Which feature points (N, 3) [m] the cross-section of ``patch`` round ``bend`` keeps."""
    local = (points - bend.origin) @ bend.rotation
    return (
        (np.abs(local[:, 1]) <= patch.half_width)
        & (local[:, 0] >= -patch.offset - patch.behind_wall)
        & (local[:, 0] <= patch.floor_reach)
        & (local[:, 2] >= -0.004)
        & (local[:, 2] <= patch.wall_reach)
    )


def bent_surface_template(
    task: str,
    points: FloatArray,
    normals: FloatArray,
    bend: Bend,
    patch: BendPatch,
    voxel_size: float,
    spacing: float,
    free_space: bool,
) -> SurfaceTemplate:
    """The matcher's template of a feature bent round a wall: the cross-section of ``patch``
    (see :func:`bend_section`), splatted, with the pull's free space in front of it and its
    own cross-section continued across its width kept clear (both built in the bend's frame:
    x the wall's normal, y across, z the task direction); origin on the contact face, axes
    those of the learnt template."""
    keep = bend_section(points, bend, patch)
    if np.count_nonzero(keep) < 3:
        raise ToolcogError(f"learnt template {task!r}: fewer than 3 voxels in its bend")
    local = (points[keep] - bend.origin) @ bend.rotation
    local_n = normals[keep] @ bend.rotation
    dense, dense_n = splat(local, local_n, 0.5 * voxel_size, spacing)
    inside = np.abs(dense[:, 1]) <= patch.half_width
    surface = SurfaceTemplate(
        dense[inside], dense_n[inside], np.array([0.0, 0.0, 1.0]), task, learnt=True
    )
    if free_space:
        surface = with_bar_free_space(with_pull_free_space(surface), BEND_BAR_OFFSETS)
    # back to the learnt template's axes (the touching frame), as every learnt template has
    r = bend.rotation
    return dataclasses.replace(
        surface,
        points=surface.points @ r.T,
        normals=surface.normals @ r.T,
        direction=r @ surface.direction,
        free_points=surface.free @ r.T,
    )


def surface_template(
    template: object,
    spacing: float = 0.001,
    patch_radius: float | None = None,
    free_space: bool = True,
) -> SurfaceTemplate:
    """The matcher's template of a learnt ``FunctionalityTemplate``: dense points (splats of
    ``spacing`` [m]), unit normals and the unit task direction, origin on the contact
    surface, voxels within ``patch_radius`` [m] of it (None: :data:`PATCH_RADIUS` of the
    task; ``math.inf``: all), with the task's free space when ``free_space``, template-frame
    axes (see the module docstring)."""
    from toolcog.functionality.template import VERSION, FunctionalityTemplate

    if not isinstance(template, FunctionalityTemplate):
        raise ToolcogError(f"need a FunctionalityTemplate, got {type(template).__name__}")
    if VERSION != TEMPLATE_VERSION:
        raise ToolcogError(
            f"learnt templates have format version {VERSION}; the matcher reads version "
            f"{TEMPLATE_VERSION}"
        )
    points = np.asarray(template.points, dtype=float)
    normals = np.asarray(template.normals, dtype=float)
    if len(points) == 0:
        raise ToolcogError(f"learnt template {template.task!r} has no contact points")
    if np.any(np.linalg.norm(normals, axis=1) < 1e-9):
        raise ToolcogError(f"learnt template {template.task!r} has zero-length normals")
    normals = unit_vectors(normals, "template normal")
    direction = unit_vector(template.direction, f"learnt template {template.task!r} direction")
    bend_patch = BEND_PATCH.get(template.task) if patch_radius is None else None
    # where the feature bends is read off the voxels that touched the object: early in
    # acquisition the contracting spheres still keep the whole hand round them
    touched = np.asarray(template.counts) > 0
    if not touched.any():
        touched = np.ones(len(points), dtype=bool)
    bend = (
        None
        if bend_patch is None
        else find_bend(points[touched], normals[touched], direction, bend_patch)
    )
    if bend is not None and bend_patch is not None:
        return bent_surface_template(
            template.task,
            points,
            normals,
            bend,
            bend_patch,
            template.voxel_size,
            spacing,
            free_space,
        )
    origin = contact_origin(points, direction, template.voxel_size)
    radius = PATCH_RADIUS.get(template.task, np.inf) if patch_radius is None else patch_radius
    if not radius > 0:
        raise ToolcogError(f"template patch radius must be positive, got {radius}")
    keep = np.linalg.norm(points - origin, axis=1) <= radius
    if np.count_nonzero(keep) < 3:
        raise ToolcogError(
            f"learnt template {template.task!r}: fewer than 3 voxels within {radius} m of "
            "its contact origin"
        )
    dense, dense_normals = splat(
        points[keep] - origin, normals[keep], 0.5 * template.voxel_size, spacing
    )
    surface = SurfaceTemplate(dense, dense_normals, direction, template.task, learnt=True)
    return task_free_space(surface) if free_space else surface


def load_surface_template(
    name_or_path: str, folder: str | Path | None = None, patch_radius: float | None = None
) -> SurfaceTemplate:
    """The matcher's template for ``name_or_path``: a learnt task name (from the cache, or
    ``folder``), ``example:NAME`` (a synthetic example template), or a template JSON path;
    ``patch_radius`` [m] as in :func:`surface_template`.

    Raises ToolcogError when a learnt template is not in the cache (run ``toolcog learn``),
    for an unknown name, or for a file that is not a template of this format version.
    """
    from toolcog.functionality.template import load_template, template_path

    if name_or_path.startswith(EXAMPLE_PREFIX):
        examples = {t.name: t for ts in example_template_sets().values() for t in ts}
        key = name_or_path[len(EXAMPLE_PREFIX) :]
        if key not in examples:
            names = ", ".join(EXAMPLE_PREFIX + k for k in examples)
            raise ToolcogError(f"unknown example template {name_or_path!r}; examples: {names}")
        return examples[key]
    if name_or_path in LEARNT_NAMES:
        path = template_path(name_or_path, folder)
        if not path.is_file():
            raise ToolcogError(
                f"no learnt {name_or_path!r} template at {path}: run `toolcog learn "
                f"{name_or_path}` first (or use {EXAMPLE_PREFIX}{name_or_path} for the "
                "synthetic example)"
            )
        return surface_template(load_template(path), patch_radius=patch_radius)
    path = Path(name_or_path)
    if path.suffix.lower() == ".json" and path.is_file():
        return surface_template(load_template(path), patch_radius=patch_radius)
    valid = ", ".join([*LEARNT_NAMES, *(EXAMPLE_PREFIX + k for k in example_templates())])
    raise ToolcogError(
        f"unknown template {name_or_path!r}: give a template name ({valid}) or a template "
        ".json file"
    )


def load_surface_templates(
    name_or_path: str, folder: str | Path | None = None, patch_radius: float | None = None
) -> list[SurfaceTemplate]:
    """The templates to match for ``name_or_path``: the whole example set of a task for
    ``example:TASK`` (e.g. the three hooks of ``example:pull-back``), otherwise the one
    template :func:`load_surface_template` gives."""
    if name_or_path.startswith(EXAMPLE_PREFIX):
        sets = example_template_sets()
        key = name_or_path[len(EXAMPLE_PREFIX) :]
        if key in sets:
            return list(sets[key])
    return [load_surface_template(name_or_path, folder, patch_radius)]
