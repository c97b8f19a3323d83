"""A physical pick in SAPIEN: the :class:`~toolcog.motion.picker.Picker` (planning, timing,
checks) over the World's robot (:class:`~toolcog.sim.sim_robot_io.SimRobotIO`: the
executor on the joint drives, the gripper's force, the slip measured at every control
cycle). Friction carries the tool, nothing welds it.
"""

from __future__ import annotations

from toolcog.kinematics.robot_config import RobotConfig
from toolcog.motion.picker import Picker, PickReport, PushReport
from toolcog.motion.planning_scene import PlanningScene, tabletop_obstacles
from toolcog.sim.sim_robot_io import SimRobotIO
from toolcog.sim.world import World

__all__ = ["PickReport", "Picker", "PushReport", "world_picker"]


def world_picker(
    world: World, config: RobotConfig | None = None, scene: PlanningScene | None = None
) -> Picker:
    """A picker for the robot of ``world`` (``config``: default the world's robot
    configuration); ``scene`` holds the planner's obstacles (default: the table and the
    rack of the world's layout)."""
    config = config or world.robot_config
    scene = scene if scene is not None else tabletop_obstacles(world.layout)
    return Picker(SimRobotIO(world, config), config, scene)
