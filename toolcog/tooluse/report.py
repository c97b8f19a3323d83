"""A task's report folder: the outcome, the plan, heat maps and camera snapshots.

Layout of ``DIR`` (``toolcog task --report DIR``):
    outcome.json        the ``toolcog task --json`` object
    plan.json           the plan executed: the tool's (grasp, tool frame in the hand, poses
                        and joints per push) or the bare hand's, world frame [m, rad]
    heatmap_<tool>.png  utility over grasp x functionality point of each rack tool (Fig. 4)
    snapshot_<moment>_<camera>.png  the cameras at key moments (start, rack, grasped, end)
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from toolcog.tooluse.hand_check import HandPlan
from toolcog.tooluse.pipeline import TaskReport
from toolcog.tooluse.robot_figures import tool_figure


def hand_plan_json(plan: HandPlan) -> dict[str, Any]:
    """The bare hand's plan: its touching frame and, per push, the object's path and the
    joint path's ends."""
    return {
        "tool": None,
        "frame": plan.frame,
        "functionality": plan.functionality,
        "pushes": [
            {
                "object_from": [float(v) for v in p.object_from],
                "object_to": [float(v) for v in p.object_to],
                "q_start": [float(v) for v in p.q[0]],
                "q_end": [float(v) for v in p.q[-1]],
                "duration_s": float(p.times[-1]),
            }
            for p in plan.pushes
        ],
    }


def write_json(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


def write_snapshots(folder: Path, snapshots: Mapping[str, Mapping[str, np.ndarray]]) -> list[Path]:
    """Each kept camera picture (H, W, 3) uint8 as ``snapshot_<moment>_<camera>.png``."""
    import matplotlib.image

    written = []
    for moment, pictures in snapshots.items():
        for camera, rgb in pictures.items():
            path = folder / f"snapshot_{moment}_{camera}.png"
            matplotlib.image.imsave(path, rgb)
            written.append(path)
    return written


def write_report(
    folder: Path, report: TaskReport, snapshots: Mapping[str, Mapping[str, np.ndarray]]
) -> list[Path]:
    """Write ``report``'s folder (see the module docstring); returns the files."""
    folder.mkdir(parents=True, exist_ok=True)
    written = [write_json(folder / "outcome.json", report.to_json())]
    if report.plan is not None:
        written.append(write_json(folder / "plan.json", report.plan.to_dict()))
    elif report.hand_plan is not None and report.hand_plan.feasible:
        written.append(write_json(folder / "plan.json", hand_plan_json(report.hand_plan)))
    if report.choice is not None:
        for tool, result in zip(report.tools, report.choice.results, strict=True):
            if tool.tool2d.n_grasp == 0 or tool.tool2d.n_push == 0:
                continue  # nothing to draw: no candidate at all
            path = folder / f"heatmap_{tool.label}.png"
            tool_figure(path, tool, result, report.scene)
            written.append(path)
    return written + write_snapshots(folder, snapshots)
