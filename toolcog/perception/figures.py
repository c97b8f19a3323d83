"""Pictures of a detection like the paper's Fig. 3 (matplotlib Figure API, Agg; no pyplot).

Four panels, all in the cloud's frame [m] except (d), which is in the 2D tool's plane:
(a) the scene cloud (grey) with the segmented tool (blue); (b) voxel surfels: centroids with
short normal lines; (c) functionality candidates: red spikes along the task direction for
push and pull, red discs (patches) across it for lift; (d) the tool's 2D outline with its
grasp candidates as blue dots (and short lines along the tool axis there).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolcog.kinematics.poses import plane_axes
from toolcog.perception.detect import DetectionResult
from toolcog.perception.template import SurfaceTemplate

FloatArray = NDArray[np.float64]


def _thin(points: FloatArray, limit: int) -> FloatArray:
    """At most ``limit`` of ``points``, a fixed random subset (a stride would alias with the
    image rows of a depth camera)."""
    if len(points) <= limit:
        return points
    return points[np.random.default_rng(0).choice(len(points), limit, replace=False)]


def _equal_axes(ax: Any, points: FloatArray) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * max(float(np.max(hi - lo)), 1e-3)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x [m]", fontsize=7)
    ax.set_ylabel("y [m]", fontsize=7)
    ax.set_zlabel("z [m]", fontsize=7)
    ax.tick_params(labelsize=6)


def _disc(centre: FloatArray, normal: FloatArray, radius: float, n: int = 24) -> FloatArray:
    """Points (n + 1, 3) on a circle of ``radius`` [m] about ``centre``, across ``normal``."""
    u, v = plane_axes(normal)
    t = np.linspace(0.0, 2 * np.pi, n + 1)
    return centre + radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


def detection_figure(
    tool_points: FloatArray,
    result: DetectionResult,
    template: SurfaceTemplate,
    scene_points: FloatArray | None = None,
    normals: FloatArray | None = None,
    viewpoint: FloatArray | None = None,
    title: str = "",
    max_candidates: int = 20,
) -> Any:
    """The Fig. 3-style figure (a matplotlib ``Figure``) of a detection on ``tool_points``
    (N, 3) [m]; ``scene_points`` (M, 3) the whole view for panel (a) (the tool alone when
    None); ``normals``/``viewpoint`` as given to the detector (for the surfels of (b));
    at most ``max_candidates`` best candidates drawn in (c)."""
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from toolcog.perception.match_params import params_for_template
    from toolcog.perception.prepared_template import prepare_template
    from toolcog.perception.surfels import compute_surfels

    fig = Figure(figsize=(13, 3.6), dpi=110)
    # (a) scene and segmented tool
    ax = fig.add_subplot(1, 4, 1, projection="3d")
    shown = [tool_points]
    if scene_points is not None and len(scene_points):
        s = _thin(scene_points, 6000)
        ax.scatter(s[:, 0], s[:, 1], s[:, 2], s=0.3, c="0.7", depthshade=False)
        shown.append(s)
    t = _thin(tool_points, 4000)
    ax.scatter(t[:, 0], t[:, 1], t[:, 2], s=0.5, c="tab:blue", depthshade=False)
    _equal_axes(ax, np.vstack(shown))
    ax.set_title("(a) segmented cloud", fontsize=9)

    # (b) surfels at the template's voxel size
    ax = fig.add_subplot(1, 4, 2, projection="3d")
    voxel = prepare_template(
        template, params_for_template(template.name, template.learnt)
    ).surfels.voxel_size
    surfels = compute_surfels(tool_points, normals, voxel, viewpoint=viewpoint)
    c, n = surfels.centroids, surfels.normals
    ax.scatter(c[:, 0], c[:, 1], c[:, 2], s=2, c="k", depthshade=False)
    ends = c + 1.5 * voxel * n
    for a, b in zip(c, ends, strict=True):
        ax.plot([a[0], b[0]], [a[1], b[1]], [a[2], b[2]], color="tab:green", lw=0.5)
    _equal_axes(ax, tool_points)
    ax.set_title(f"(b) surfels ({voxel * 100:.1f} cm voxels)", fontsize=9)

    # (c) functionality candidates
    # drawn in call order (no depth sorting), so the candidates stay on top of the cloud
    ax = fig.add_subplot(1, 4, 3, projection="3d", computed_zorder=False)
    ax.scatter(t[:, 0], t[:, 1], t[:, 2], s=0.3, c="0.75", depthshade=False)
    spike = 0.4 * template.diameter
    patch = 0.3 * template.diameter
    lift = template.name.startswith("lift")
    for cand in result.candidates[:max_candidates]:
        p, d = cand.position, cand.direction
        if lift:
            ring = _disc(p, d, patch)
            ax.add_collection3d(
                Poly3DCollection([ring], facecolor="red", edgecolor="darkred", alpha=0.45)
            )
        else:
            q = p + spike * d
            ax.plot([p[0], q[0]], [p[1], q[1]], [p[2], q[2]], color="red", lw=1.5)
        ax.scatter([p[0]], [p[1]], [p[2]], s=6, c="red", depthshade=False)
    _equal_axes(ax, tool_points)
    ax.set_title(f"(c) {template.name}: {len(result.candidates)} candidates", fontsize=9)

    # (d) 2D tool outline and grasps, in the plane frame
    ax = fig.add_subplot(1, 4, 4)
    outline = np.vstack([result.outline, result.outline[:1]])
    ax.plot(outline[:, 0], outline[:, 1], color="k", lw=1.0)
    if result.grasps:
        to_plane = result.T_cloud_plane.inverse()
        g = to_plane.apply(np.array([gr.position for gr in result.grasps]))
        axes = to_plane.apply_direction(np.array([gr.axis for gr in result.grasps]))
        for p, a in zip(g, axes, strict=True):
            ax.plot(
                [p[0] - 0.01 * a[0], p[0] + 0.01 * a[0]],
                [p[1] - 0.01 * a[1], p[1] + 0.01 * a[1]],
                color="tab:blue",
                lw=0.8,
            )
        ax.scatter(g[:, 0], g[:, 1], s=12, c="tab:blue", zorder=3)
    ax.set_aspect("equal")
    ax.set_xlabel("u [m]", fontsize=7)
    ax.set_ylabel("v [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.set_title(f"(d) 2D tool, {len(result.grasps)} grasps", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def save_detection_figure(path: str | Path, *args: Any, **kwargs: Any) -> Path:
    """Draw :func:`detection_figure` (same arguments) and write it as a PNG to ``path``."""
    from toolcog.errors import ToolcogError

    out = Path(path)
    fig = detection_figure(*args, **kwargs)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, format="png")
    except OSError as exc:
        raise ToolcogError(f"{out}: cannot write the picture ({exc.strerror})") from exc
    return out
