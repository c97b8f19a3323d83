"""The pure function behind ``toolcog detect``: functionality and grasp candidates on a tool cloud.

Everything is in the cloud's frame [m]. Grasp candidates come from the 2D tool of Sec. 4.6:
the tool's outline in a plane (the table's, or the tool's own dominant plane) is handed to
:class:`toolcog.planar.tool2d.Tool2D`, whose medial-axis grasps (at ``grasp_spacing``) are
lifted back to 3D at the height of the tool's points there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, unit_vector
from toolcog.limits import MAX_DETECT_POINTS
from toolcog.perception.cloud import check_cloud, check_normals, check_tool_cloud, thin_cloud
from toolcog.perception.match_params import MatchParams
from toolcog.perception.matching import FunctionalityCandidate, detect_functionality
from toolcog.perception.outline2d import tool_outline
from toolcog.perception.silhouette import Silhouette
from toolcog.perception.template import SurfaceTemplate, check_version

if TYPE_CHECKING:
    from toolcog.planar.tool2d import Tool2D

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DetectParams:
    """Parameters of :func:`detect`.

    match: PPF matching parameters for every template (None: those tuned for each
    template's name, see :func:`toolcog.perception.match_params.params_for_template`).
    grasp_spacing: medial-axis grasp interval [m] (0.03 as in Sec. 4.6).
    T_cloud_plane: the plane of the 2D tool (z its normal), e.g. the table for a tool lying
    on it; the tool's own dominant plane when None.
    outline_resolution: raster cell of the outline [m].
    viewpoint: the camera position (3,) [m] in the cloud's frame, for a single view without
    normals (the origin for a cloud in its camera's frame); when None, estimated normals are
    made to agree along the surface and the templates are matched against both of its sides,
    each candidate's side being the one where the template's free space is clear.
    max_points: a denser cloud is thinned to this many points, drawn uniformly by a
    generator seeded with thin_seed (see toolcog.limits.MAX_DETECT_POINTS).
    """

    match: MatchParams | None = None
    grasp_spacing: float = 0.03
    T_cloud_plane: SE3 | None = None
    outline_resolution: float = 0.002
    viewpoint: FloatArray | None = None
    max_points: int = MAX_DETECT_POINTS
    thin_seed: int = 0


@dataclass(frozen=True)
class GraspCandidate:
    """A grasp on the tool's medial axis: position (3,) [m] and unit axis (3,) along the tool
    there (the gripper closes across it), cloud frame."""

    position: FloatArray
    axis: FloatArray


@dataclass(frozen=True)
class DetectionResult:
    """candidates: functionality candidates, best first; grasps: grasp candidates;
    outline (K, 2) [m] and T_cloud_plane: the 2D tool they came from; tool2d: the planar
    tool (toolcog.planar.tool2d.Tool2D) built from that outline."""

    candidates: tuple[FunctionalityCandidate, ...]
    grasps: tuple[GraspCandidate, ...]
    outline: FloatArray
    T_cloud_plane: SE3
    tool2d: Tool2D

    def to_json(self) -> dict[str, list[dict[str, object]]]:
        """The ``toolcog detect --json`` object (README, "Commands")."""
        return {
            "candidates": [
                {
                    "position": [float(v) for v in c.position],
                    "direction": [float(v) for v in c.direction],
                    "score": float(c.score),
                    "template": c.template,
                }
                for c in self.candidates
            ],
            "grasps": [
                {"position": [float(v) for v in g.position], "axis": [float(v) for v in g.axis]}
                for g in self.grasps
            ],
        }


def grasps_from_tool2d(
    points: FloatArray,
    T_cloud_plane: SE3,
    grasp_points: FloatArray,
    grasp_axes: FloatArray,
    supported: bool = False,
) -> tuple[GraspCandidate, ...]:
    """Lift planar grasps (G, 2) back to the cloud, at the mid-height of the tool's points
    within 1 cm of each grasp (the plane itself when none are). With ``supported`` the plane
    is the one the tool lies on, so the tool spans from it to its highest point there."""
    local = T_cloud_plane.inverse().apply(points)
    out = []
    for p2, a2 in zip(grasp_points, grasp_axes, strict=True):
        near = np.linalg.norm(local[:, :2] - p2, axis=1) < 0.01
        z = 0.0
        if np.any(near):
            low = 0.0 if supported else local[near, 2].min()
            z = 0.5 * (low + local[near, 2].max())
        position = T_cloud_plane.apply(np.array([p2[0], p2[1], z]))
        axis = T_cloud_plane.apply_direction(np.array([a2[0], a2[1], 0.0]))
        out.append(GraspCandidate(position, unit_vector(axis, "grasp axis")))
    return tuple(out)


def detect(
    points: FloatArray,
    normals: FloatArray | None,
    templates: SurfaceTemplate | Sequence[SurfaceTemplate],
    params: DetectParams | None = None,
    name: str = "tool",
) -> DetectionResult:
    """Functionality candidates of a template (or of a task's template set: the union of
    their candidates, best first) and grasp candidates on a segmented tool cloud.

    points (N, 3) [m] in any frame; normals (N, 3) or None (then estimated). A cloud of
    more than ``toolcog.limits.MAX_DETECT_POINTS`` is first thinned on a grid of
    ``DETECT_GRID_M``, as dense as the detector can use. A bent template's wall that the
    cloud barely shows may be held by the cloud projected into the 2D tool's plane
    (:mod:`toolcog.perception.silhouette`). Raises ToolcogError for an empty
    cloud, NaN/inf values, one beyond the limits or with no 3D extent, a template of
    another version, or a cloud whose outline gives no valid 2D tool.
    """
    from toolcog.planar.tool2d import Tool2D

    params = params or DetectParams()
    templates = [templates] if isinstance(templates, SurfaceTemplate) else list(templates)
    for template in templates:
        check_version(template)
    p = check_cloud(points, "point cloud", min_points=3)
    if normals is not None:
        normals = check_normals(normals, len(p))
    check_tool_cloud(p)
    rng = np.random.default_rng(params.thin_seed)
    p, normals = thin_cloud(p, normals, params.max_points, rng)
    outline, frame = tool_outline(p, params.T_cloud_plane, resolution=params.outline_resolution)
    # no templates: the outline and grasps alone (e.g. a tool's shape without its functions)
    candidates = (
        detect_functionality(
            p, normals, templates, params.match, params.viewpoint, Silhouette(p, frame)
        )
        if templates
        else []
    )
    try:
        tool = Tool2D.from_outline(outline, name, grasp_spacing=params.grasp_spacing)
    except ToolcogError as exc:
        raise ToolcogError(f"{name}: its outline gives no 2D tool ({exc})") from exc
    grasps = grasps_from_tool2d(
        p, frame, tool.grasp_points, tool.grasp_axes, supported=params.T_cloud_plane is not None
    )
    return DetectionResult(tuple(candidates), grasps, outline, frame, tool)
