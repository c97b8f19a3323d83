"""Rerun recordings of a tool-use task: cameras, the robot's joint states, the perceived
clouds with their candidates, the report's figures, the executed path and the outcome.

Rerun (``rerun-sdk``, the ``record`` extra) is imported only inside this package.
"""

from toolcog.recording.readback import EntityRows, read_entities
from toolcog.recording.recorder import ENTITY, TaskRecorder, outcome_markdown
from toolcog.recording.report_folder import record_report
from toolcog.recording.robot_links import LinkShape, RobotLinks

__all__ = [
    "ENTITY",
    "EntityRows",
    "LinkShape",
    "RobotLinks",
    "TaskRecorder",
    "outcome_markdown",
    "read_entities",
    "record_report",
]
