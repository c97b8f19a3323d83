"""The Rerun recording of a task run through the stack: what the coordinator received
(camera frames and joint states on the sim's clock) and what the task found and did (the
table as seen, the rack's tools with their candidates, the plan, the report's figures)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from toolcog.layout import WorldLayout
from toolcog.recording.recorder import TaskRecorder
from toolcog.recording.report_folder import figure_place
from toolcog.tooluse.pipeline import TaskReport
from toolcog_services.coordinator.frames import StreamKeeper


def record_task(
    path: Path,
    report: TaskReport,
    outcome: dict[str, Any],
    folder: Path,
    streams: StreamKeeper,
    robot: str,
    layout: WorldLayout,
) -> Path:
    """Write the recording of one task to ``path`` (.rrd); returns it."""
    with TaskRecorder(path, robot, recording_name=f"toolcog demo {report.scene}") as recorder:
        recorder.log_boxes(layout.static_boxes())
        perceived = report.perceived
        if "object" in perceived and "target" in perceived:
            recorder.log_table(
                perceived["object"], perceived["target"], perceived.get("obstacles") or [],
                z=layout.table_z,
            )  # fmt: skip
        recorder.log_rack(report.tools, plan=report.plan)
        if report.plan is not None:
            held = next((t for t in report.tools if t.label == report.plan.tool), None)
            recorder.log_plan(report.plan, held, table_z=layout.table_z)
        for frame in streams.frames():
            recorder.log_rgbd(frame)
        track = streams.joint_track()
        for t, q in zip(track.times, track.positions, strict=True):
            recorder.log_joint_states(t, track.names, q)
        for png in sorted(folder.glob("*.png")):
            group, name = figure_place(png.stem)
            recorder.log_image_file(group, name, png)
        recorder.log_outcome(outcome)
    return path
