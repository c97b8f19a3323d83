"""A ``toolcog task --report DIR`` folder as a Rerun recording.

Reads what :mod:`toolcog.tooluse.report` writes there: ``outcome.json`` (the outcome and
the table as perceived), ``plan.json`` (the plan executed: its key joint configurations),
``heatmap_<tool>.png`` and ``snapshot_<moment>_<camera>.png``; every other PNG goes in as a
figure. The plan's key configurations (the rack grasp, then each push's start and end) are
posed one step apart on a ``plan_step`` timeline: the folder keeps the plan, not the
executed motion or its timing. What ``extra`` logs goes on the usual ``sim_time``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.layout import WorldLayout
from toolcog.recording.recorder import TaskRecorder

PLAN_TIMELINE = "plan_step"


def record_report(
    report_dir: str | Path,
    out_rrd: str | Path,
    extra: Callable[[TaskRecorder], None] | None = None,
    *,
    robot: str | RobotConfig = "olivia",
    robot_geometry: str = "visual",
    layout: WorldLayout | None = None,
) -> Path:
    """Record the report folder ``report_dir`` into ``out_rrd``; returns the file.

    ``extra(recorder)`` may log more into the same recording before it is closed (camera
    frames, joint states kept by the caller). ``robot_geometry``: see
    :class:`TaskRecorder`. ``layout``: the world's boxes and table height (default:
    :class:`WorldLayout`'s).
    """
    folder = Path(report_dir)
    outcome_file = folder / "outcome.json"
    if not outcome_file.is_file():
        raise ToolcogError(f"{folder} is not a task report folder (no outcome.json)")
    outcome = _read_json(outcome_file)
    plan = _read_json(folder / "plan.json") if (folder / "plan.json").is_file() else None
    layout = layout or WorldLayout()
    config = robot if isinstance(robot, RobotConfig) else load_robot_config(robot)
    with TaskRecorder(
        out_rrd, config, robot_geometry=robot_geometry, recording_name=str(folder)
    ) as recorder:
        recorder.log_boxes(layout.static_boxes())
        perceived = outcome.get("perceived") or {}
        if "object" in perceived and "target" in perceived:
            recorder.log_table(
                perceived["object"],
                perceived["target"],
                perceived.get("obstacles") or [],
                z=layout.table_z,
            )
        if plan is not None:
            with recorder.on_timeline(PLAN_TIMELINE, sequence=True):
                _log_plan(recorder, config, plan)
            path = object_path(plan)
            if len(path) >= 2:
                xyz = np.column_stack([path, np.full(len(path), layout.table_z)])
                recorder.log_path("object_path", xyz, color=(250, 200, 20))
        for png in sorted(folder.glob("*.png")):
            group, name = figure_place(png.stem)
            recorder.log_image_file(group, name, png)
        recorder.log_outcome(outcome)
        if extra is not None:
            extra(recorder)
    return Path(out_rrd)


def figure_place(stem: str) -> tuple[str, str]:
    """Where a report PNG goes under ``report/``: (group, name) from its file stem."""
    for prefix, group in (("heatmap_", "heatmaps"), ("snapshot_", "snapshots")):
        if stem.startswith(prefix) and len(stem) > len(prefix):
            return group, stem[len(prefix) :]
    return "figures", stem


def plan_configurations(plan: dict[str, Any]) -> list[tuple[str, list[float]]]:
    """The key planning-joint configurations of a ``plan.json``, in order, each with a
    label: the rack grasp (a tool plan), then each push's start and end."""
    steps: list[tuple[str, list[float]]] = []
    if plan.get("q_grasp") is not None:
        steps.append(("grasp", list(plan["q_grasp"])))
    for index, push in enumerate(plan.get("pushes") or []):
        steps.append((f"push {index} start", list(push["q_start"])))
        steps.append((f"push {index} end", list(push["q_end"])))
    return steps


def object_path(plan: dict[str, Any]) -> np.ndarray:
    """The object's planned centres (k, 2) [m] of a ``plan.json``: where the first push
    takes it from, then where each push leaves it."""
    pushes = plan.get("pushes") or []
    if not pushes:
        return np.zeros((0, 2))
    return np.array([pushes[0]["object_from"]] + [p["object_to"] for p in pushes], dtype=float)


def _log_plan(recorder: TaskRecorder, config: RobotConfig, plan: dict[str, Any]) -> None:
    steps = plan_configurations(plan)
    names = list(config.planning_joints)
    for step, (label, q) in enumerate(steps):
        if len(q) != len(names):
            raise ToolcogError(
                f"plan.json: '{label}' has {len(q)} joints; robot {config.name!r} plans "
                f"{len(names)}"
            )
        recorder.log_joint_states(step, names, q)
        recorder.log_text(label, t=step)
    tcp = [
        recorder.robot.frame_position(recorder.robot.configuration(names, q), config.tcp)
        for _, q in steps
    ]
    if len(tcp) >= 2:
        recorder.log_path("tcp_key_poses", np.array(tcp))


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ToolcogError(f"{path}: not JSON ({error})") from None
    if not isinstance(data, dict):
        raise ToolcogError(f"{path}: expected a JSON object")
    return data
