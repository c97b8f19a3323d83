"""Heat maps of the full-robot augmentation, one PNG per tool (like Fig. 4).

Left: the perceived outline (plane frame) with each push point and grasp coloured by the
best utility found through it; right: the utility over grasp x push point (one map per
leg of a via route). Matplotlib with the Agg backend; nothing here computes results.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon as PolygonPatch

from toolcog.kinematics.poses import FloatArray
from toolcog.planar.figures import draw_heat_map
from toolcog.planar.tool2d import Tool2D
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.robot_solve import ToolAugmentation


def utility_matrices(result: ToolAugmentation, tool: Tool2D) -> list[FloatArray]:
    """(G, P) best utility per (grasp, push point), one per leg (two for via actions, as
    :func:`toolcog.planar.figures.heat_matrices`). NaN: never evaluated; 0: infeasible."""
    via = any(len(a) == 4 for a in result.utilities)
    mats = [np.full((tool.n_grasp, tool.n_push), np.nan) for _ in range(2 if via else 1)]
    for action, u in result.utilities.items():
        points = (action[2], action[3]) if via else (action[1],)
        for leg, p in enumerate(points):
            current = mats[leg][action[0] // 2, p]
            mats[leg][action[0] // 2, p] = u if np.isnan(current) else max(current, u)
    return mats


def draw_outline_utility(ax: Axes, tool: Tool2D, matrix: FloatArray, title: str) -> None:
    """The outline with push points (by the best utility over grasps) and grasps (by the
    best over push points); grey: evaluated and infeasible, hollow: never evaluated."""
    ax.add_patch(PolygonPatch(tool.outline, closed=True, fc="0.92", ec="k"))
    with np.errstate(all="ignore"):
        push = np.nanmax(np.where(np.isnan(matrix), -1.0, matrix), axis=0)
        grasp = np.nanmax(np.where(np.isnan(matrix), -1.0, matrix), axis=1)
    top = max(float(np.max(push, initial=0.0)), 1e-9)
    for points, values, marker in ((tool.push_points, push, "o"), (tool.grasp_points, grasp, "s")):
        seen = values > 0
        unseen, infeasible, shown = points[values < 0], points[values == 0], points[seen]
        ax.scatter(
            unseen[:, 0], unseen[:, 1], marker=marker, s=14, facecolors="none", edgecolors="0.6"
        )
        ax.scatter(infeasible[:, 0], infeasible[:, 1], marker=marker, s=14, color="0.5")
        image = ax.scatter(
            shown[:, 0],
            shown[:, 1],
            marker=marker,
            s=22,
            c=values[seen],
            cmap="jet",
            vmin=0,
            vmax=top,
        )
    ax.figure.colorbar(image, ax=ax, fraction=0.046, label="utility")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_title(title, fontsize=9)


def tool_figure(path: Path, tool: PerceivedTool, result: ToolAugmentation, scene: str) -> None:
    """One tool's figure (see the module docstring), written to ``path``."""
    mats = utility_matrices(result, tool.tool2d)
    fig = Figure(figsize=(5.0 * (1 + len(mats)), 4.2))
    axes = fig.subplots(1, 1 + len(mats))
    plan = result.plan
    head = f"{scene} / {tool.label}: " + (
        f"{plan.utility:.3f}" if plan else f"infeasible ({result.reason[:60]})"
    )
    draw_outline_utility(axes[0], tool.tool2d, np.fmax.reduce(mats), head)
    for leg, mat in enumerate(mats):
        best = (plan.grasp, plan.points[leg]) if plan else None
        title = f"{result.method}, {result.evaluations} evaluated" + (
            f", leg {leg + 1}" if len(mats) == 2 else ""
        )
        if np.isnan(mat).all():
            mat = np.zeros_like(mat)
        draw_heat_map(axes[1 + leg], mat, best, title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
