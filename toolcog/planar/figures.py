"""Pictures of the planar experiment: tools with candidates, scenes, heat maps (Fig. 4, S6).

Matplotlib with the Agg backend, written to PNG; nothing here computes results.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Polygon as PolygonPatch

from toolcog.kinematics.poses import SE2
from toolcog.planar.arm import joint_positions
from toolcog.planar.solve import PlanarResult
from toolcog.planar.task import PlanarTask
from toolcog.planar.tool2d import Tool2D

FloatArray = np.ndarray


def heat_matrices(result: PlanarResult, tool: Tool2D) -> list[FloatArray]:
    """(G, P) matrices of the best utility per (grasp, push point) — one per leg.

    NaN: never evaluated; 0: evaluated and infeasible. For via tasks, leg 1 takes the max over
    orientation, via point and second push, leg 2 over orientation, via point and first push.
    """
    via = result.has_via
    n_legs = 2 if via else 1
    mats = [np.full((tool.n_grasp, tool.n_push), np.nan) for _ in range(n_legs)]
    for action, u in result.utilities.items():
        g = action[0] // 2
        points = (action[2], action[3]) if via else (action[1],)
        for leg, p in enumerate(points):
            current = mats[leg][g, p]
            mats[leg][g, p] = u if np.isnan(current) else max(current, u)
    return mats


def draw_heat_map(ax: Axes, matrix: FloatArray, best: tuple[int, int] | None, title: str) -> None:
    """log10 utility over (grasp, push); grey = infeasible, white = not evaluated."""
    shown = np.where(matrix > 0, np.log10(np.where(matrix > 0, matrix, 1.0)), np.nan)
    ax.imshow(
        np.where(matrix == 0, 1.0, np.nan).T,
        cmap="Greys",
        vmin=0.0,
        vmax=3.0,
        aspect="auto",
        origin="lower",
        interpolation="nearest",
    )
    image = ax.imshow(shown.T, cmap="jet", aspect="auto", origin="lower", interpolation="nearest")
    if best is not None:
        ax.plot(best[0], best[1], marker="*", color="red", markersize=14, markeredgecolor="white")
    ax.set_xlabel("grasp location #")
    ax.set_ylabel("push location #")
    ax.set_title(title, fontsize=9)
    ax.figure.colorbar(image, ax=ax, fraction=0.046, label="log10 utility")


def draw_tool(ax: Axes, tool: Tool2D, best: dict | None = None, label: bool = True) -> None:
    """The tool outline with push (red) and grasp (blue) candidates in the tool frame."""
    ax.add_patch(PolygonPatch(tool.outline, closed=True, fc="0.85", ec="k"))
    ax.quiver(
        tool.push_points[:, 0],
        tool.push_points[:, 1],
        tool.push_normals[:, 0],
        tool.push_normals[:, 1],
        color="r",
        scale=40,
        width=0.004,
    )
    ax.plot(tool.grasp_points[:, 0], tool.grasp_points[:, 1], "o", color="tab:blue", ms=5)
    if len(tool.rejected_grasps):
        ax.plot(tool.rejected_grasps[:, 0], tool.rejected_grasps[:, 1], "x", color="0.5", ms=5)
    if label:
        for i, p in enumerate(tool.push_points):
            if i % 5 == 0:
                ax.annotate(
                    str(i), p + 0.025 * tool.push_normals[i], color="r", fontsize=6, ha="center"
                )
        for i, g in enumerate(tool.grasp_points):
            ax.annotate(
                str(i), g, color="tab:blue", fontsize=7, xytext=(3, 3), textcoords="offset points"
            )
    if best is not None:
        ax.plot(*tool.grasp_points[best["grasp"]], "*", color="tab:blue", ms=14, mec="k")
        for key in ("point", "point2"):
            if key in best:
                ax.plot(*tool.push_points[best[key]], "*", color="red", ms=14, mec="k")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_title(f"{tool.name}: {tool.n_push} push, {tool.n_grasp} grasp", fontsize=9)


def draw_scene(
    ax: Axes,
    task: PlanarTask,
    tool: Tool2D | None,
    result: PlanarResult | None,
    lengths: FloatArray,
) -> None:
    """The task in the world frame; with a result, the tool and arm at each push's start and end."""
    obj = task.object
    ax.add_patch(CirclePatch(tuple(obj.centre), obj.radius, fill=False, ec="k", lw=1.5))
    ax.add_patch(CirclePatch(tuple(task.target), obj.radius, fill=False, ec="k", ls=":", lw=1.5))
    for obs in task.obstacles:
        ax.add_patch(CirclePatch(tuple(obs.centre), obs.radius, fc="tab:red", alpha=0.6))
    for wall in task.walls:
        ax.plot(wall[[0, 2]], wall[[1, 3]], "k-", lw=3)
    ax.annotate(
        "", tuple(task.target), tuple(obj.centre), arrowprops={"arrowstyle": "->", "ls": "--"}
    )
    if tool is not None and result is not None and result.best is not None:
        via = result.best.get("via_point")
        if via is not None:
            ax.plot(*via, "x", color="tab:red", ms=10, mew=2)
        colours = ["tab:green", "tab:purple"]
        for i, push in enumerate(result.best["pushes"]):
            for key_pose, key_q, alpha in (
                ("T_world_tool_start", "q_start", 1.0),
                ("T_world_tool_end", "q_end", 0.45),
            ):
                pose = SE2(*push[key_pose])
                ax.add_patch(
                    PolygonPatch(
                        pose.apply(tool.outline),
                        closed=True,
                        fc=colours[i % 2],
                        alpha=0.35 * alpha,
                        ec=colours[i % 2],
                    )
                )
                _draw_arm(ax, np.array(push[key_q]), lengths, alpha)
    ax.plot(0, 0, "ks", ms=8)
    ax.set_aspect("equal")
    ax.set_xlim(-0.15, 1.05)
    ax.set_ylim(-0.7, 0.5)
    ax.grid(alpha=0.3)
    ax.set_title(task.name, fontsize=9)


def _draw_arm(ax: Axes, q: FloatArray, lengths: FloatArray, alpha: float) -> None:
    xy = joint_positions(q, lengths)
    ax.plot(xy[:, 0], xy[:, 1], "-o", color="0.2", lw=3, ms=4, alpha=alpha)


def best_cell(result: PlanarResult, leg: int) -> tuple[int, int] | None:
    if result.best is None:
        return None
    return result.best["grasp"], result.best["point2" if leg == 1 else "point"]


def pair_figure(
    path: Path, task: PlanarTask, tool: Tool2D, result: PlanarResult, lengths: FloatArray
) -> None:
    """One task/tool pair: the tool, the scene with the chosen pushes, and the heat map(s)."""
    via = result.has_via
    mats = heat_matrices(result, tool)
    fig = Figure(figsize=(5 * (2 + len(mats)), 4.5))
    axes = fig.subplots(1, 2 + len(mats))
    draw_tool(axes[0], tool, result.best)
    draw_scene(axes[1], task, tool, result, lengths)
    for leg, mat in enumerate(mats):
        title = f"{task.name} / {tool.name}" + (f", leg {leg + 1}" if via else "")
        draw_heat_map(axes[2 + leg], mat, best_cell(result, leg), title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def fig4(
    path: Path,
    tasks: Sequence[PlanarTask],
    tools: Sequence[Tool2D],
    results: dict[tuple[str, str], PlanarResult],
    chosen: dict[str, str],
) -> None:
    """Fig. 4: tools on top, then per task a row of heat maps (two for via tasks)."""

    def legs(task: PlanarTask) -> int:
        return 2 if results[(task.name, tools[0].name)].has_via else 1

    rows = 1 + sum(legs(t) for t in tasks)
    fig = Figure(figsize=(4.2 * len(tools), 3.4 * rows))
    axes = fig.subplots(rows, len(tools), squeeze=False)
    for j, tool in enumerate(tools):
        draw_tool(axes[0, j], tool)
    row = 1
    for task in tasks:
        via = legs(task) == 2
        for j, tool in enumerate(tools):
            result = results[(task.name, tool.name)]
            mats = heat_matrices(result, tool)
            for leg, mat in enumerate(mats):
                mark = " (chosen)" if chosen.get(task.name) == tool.name else ""
                title = (
                    f"{task.name}{', leg ' + str(leg + 1) if via else ''} / {tool.name}: "
                    f"{result.best_utility:.3f}{mark}"
                )
                draw_heat_map(axes[row + leg, j], mat, best_cell(result, leg), title)
        row += legs(task)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def fig_s6(
    path: Path,
    runs: dict[tuple[int, int], PlanarResult],
    tool: Tool2D,
    nsims: Sequence[int],
    run_sets: int,
) -> None:
    """Fig. S6: heat maps of independent runs (rows) at increasing Nsim (columns); for a via
    task, those of the first push."""
    fig = Figure(figsize=(4 * len(nsims), 3.3 * run_sets))
    axes = fig.subplots(run_sets, len(nsims), squeeze=False)
    for i in range(run_sets):
        for j, nsim in enumerate(nsims):
            result = runs[(i, nsim)]
            mat = heat_matrices(result, tool)[0]
            leg = ", leg 1" if result.has_via else ""
            title = f"{result.task}/{result.tool}{leg}: run set {i + 1}, Nsim = {nsim}"
            draw_heat_map(axes[i, j], mat, best_cell(result, 0), title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
