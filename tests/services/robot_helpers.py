"""What the robot augmentation tests share: a task, tools hung on the rack as perception
hands them over (no SAPIEN), a rack peg, and comparisons that ignore wall times."""

from __future__ import annotations

import json

import numpy as np

from toolcog.kinematics.poses import SE3
from toolcog.motion.planning_scene import Box
from toolcog.planar.geometry2d import points_in_polygons
from toolcog.planar.task import Circle, PlanarTask
from toolcog.planar.tool2d import Tool2D
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.robot_solve import ToolAugmentation, ToolChoice

NSIM = 30  # small: the tooluse tests check the search, these the service around it
#: Table S2's first placement, world frame [m].
TASK = PlanarTask("s2", Circle(np.array([0.89, 0.16]), 0.04), np.array([0.94, -0.09]))
#: a rack peg, as SapienTaskWorld.fixtures() gives them
PEG = Box("peg0", (0.02, 0.1, 0.02), SE3.from_translation([0.5, -1.05, 1.3]))

#: The L (config/objects/l_tool.yaml: 40 cm handle, 12 cm blade, 3 cm wide) and a T
#: (35 cm shaft, 16 cm bar), outlines in their plane frames [m].
L_OUTLINE = np.array(
    [[-0.2, 0.0], [0.2, 0.0], [0.2, 0.12], [0.17, 0.12], [0.17, 0.03], [-0.2, 0.03]]
)
T_OUTLINE = np.array(
    [
        [-0.175, -0.015],
        [0.145, -0.015],
        [0.145, -0.08],
        [0.175, -0.08],
        [0.175, 0.08],
        [0.145, 0.08],
        [0.145, 0.015],
        [-0.175, 0.015],
    ]
)


def hung_tool(label: str, outline: np.ndarray, x: float, every: int = 1) -> PerceivedTool:
    """A tool hung on the rack at ``x`` as perception hands it over: its plane parallel to
    the board (z towards the robot), its seen face a 5 mm grid, push points every
    ``every``-th one usable for pushing."""
    tool2d = Tool2D.from_outline(outline, label)
    R = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    T_world_plane = SE3(R, np.array([x, -1.0, 1.2]))
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    xs, ys = np.meshgrid(np.arange(lo[0], hi[0], 0.005), np.arange(lo[1], hi[1], 0.005))
    grid = np.stack([xs.ravel(), ys.ravel()], axis=1)
    grid = grid[points_in_polygons(grid, outline)]
    points = T_world_plane.apply(np.column_stack([grid, np.zeros(len(grid))]))
    mask = np.arange(tool2d.n_push) % every == 0
    return PerceivedTool(label, points, T_world_plane, tool2d, {"push": mask}, thickness=0.025)


TOOLS = [hung_tool("rack0", L_OUTLINE, 0.15), hung_tool("rack1", T_OUTLINE, -0.1, every=2)]


def same_search(a: ToolAugmentation, b: ToolAugmentation) -> bool:
    """Equal but for the wall time."""
    da, db = a.to_dict(), b.to_dict()
    da.pop("elapsed_s"), db.pop("elapsed_s")
    return json.dumps(da) == json.dumps(db) and a.utilities == b.utilities


def same_choice(a: ToolChoice, b: ToolChoice) -> bool:
    return (
        len(a.results) == len(b.results)
        and all(same_search(x, y) for x, y in zip(a.results, b.results, strict=True))
        and a.reason == b.reason
        and (a.best is None) == (b.best is None)
        and (a.best is None or b.best is None or same_search(a.best, b.best))
    )


def library_choice() -> ToolChoice:
    """The library's choice of TOOLS for TASK in this process, as LocalPlanner asks it."""
    from toolcog.kinematics.robot_config import load_robot_config
    from toolcog.layout import WorldLayout
    from toolcog.tooluse.robot_solve import choose_tool
    from toolcog.tooluse.tooluse_robot import ToolUseRobot

    robot = ToolUseRobot(load_robot_config("olivia"), WorldLayout(), fixtures=[PEG])
    return choose_tool(TASK, TOOLS, robot.with_obstacles(TASK.obstacles), "push", nsim=NSIM)
