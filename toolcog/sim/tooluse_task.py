"""The Sec. 4.6 pipeline's world in SAPIEN: :class:`SapienTaskWorld` implements
:class:`toolcog.tooluse.pipeline.TaskWorld` on a :class:`~toolcog.sim.tooluse_world.TooluseWorld`.

Seeing goes through the rendered cameras (:mod:`toolcog.sim.rack_views`); doing is the
task's :class:`~toolcog.tooluse.task_actions.TaskActions` over the World's robot
(:func:`~toolcog.sim.grasp.world_picker`: OMPL-planned, Ruckig-timed free moves and
IK-tracked Cartesian moves streamed by the executor to the joint drives). The simulator's
truth is read only where a real robot would have a sensor we do not model (which body the
fingers hold, and the tool's pose in the hand: the in-hand pose measurement) and for the
report's outcome. World frame [m].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray
from toolcog.motion.planning_scene import Primitive
from toolcog.perception.rack import SeenObject
from toolcog.planar.task import Circle
from toolcog.sim.grasp import world_picker
from toolcog.sim.rack_views import see_object, see_rack_objects, see_table
from toolcog.sim.tooluse_world import TooluseWorld, peg_primitives, tooluse_world
from toolcog.sim.world import WorldLayout
from toolcog.tooluse.hand_check import HandPlan
from toolcog.tooluse.perceive_tools import TablePerception
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.pipeline import Outcome
from toolcog.tooluse.robot_solve import ToolPlan, ToolPush
from toolcog.tooluse.scene import Scene
from toolcog.tooluse.task_actions import CLEAR_VIEW, TaskActions

#: Moments whose camera pictures the report keeps, and the cameras pictured.
SNAPSHOT_CAMERAS = ("table", "rack")


class SapienTaskWorld:
    """The pipeline's eyes and hands in a SAPIEN :class:`TooluseWorld`."""

    def __init__(self, tw: TooluseWorld, rng: np.random.Generator, depth_noise: float = 0.001):
        self.tw, self.world, self.rng, self.depth_noise = tw, tw.world, rng, depth_noise
        self.snapshots: dict[str, dict[str, np.ndarray]] = {}
        self._table: TablePerception | None = None
        self._seen: dict[str, SeenObject] = {}
        self.picker = world_picker(self.world)
        self.actions = TaskActions(self.picker, self.layout, rng, self.fixtures(), self.truth_name)

    @staticmethod
    def build(scene: Scene, rng: np.random.Generator) -> SapienTaskWorld:
        """The world of ``scene``: its object, target, obstacles and rack."""
        tw = tooluse_world(scene.object_xy, scene.target_xy, scene.obstacles_xy, scene.rack, rng)
        return SapienTaskWorld(tw, rng)

    @property
    def layout(self) -> WorldLayout:
        return self.world.layout

    # --- seeing ---------------------------------------------------------------------------
    def see_table(self) -> TablePerception:
        self._table = see_table(self.tw, self.rng, depth_noise=self.depth_noise)
        return self._table

    def see_object(self) -> FloatArray:
        """The object's centre (2,) [m] as the table camera sees it now; when the arm hides
        it, the hand rises out of the way and the camera looks again."""
        try:
            return see_object(self.tw, self.rng, depth_noise=self.depth_noise)
        except ToolcogError:
            if not self.actions.rise(CLEAR_VIEW).ok:
                raise
            return see_object(self.tw, self.rng, depth_noise=self.depth_noise)

    def see_rack(self) -> Sequence[SeenObject]:
        seen = see_rack_objects(self.tw, self.rng, self.depth_noise)
        self._seen = {s.label: s for s in seen}
        return seen

    def snapshot(self, label: str) -> None:
        self.snapshots[label] = {
            name: self.world.capture(name).rgb
            for name in SNAPSHOT_CAMERAS
            if name in self.world.cameras
        }

    # --- truth, for the report and the simulator's bookkeeping ---------------------------
    def truth_name(self, label: str) -> str | None:
        seen = self._seen.get(label)
        if seen is None:
            return None
        return self.tw.truth.nearest_slot(seen.points.mean(axis=0)).name

    def object_to_target(self) -> float:
        xy = self.world.object_pose("object").translation[:2]
        return float(np.linalg.norm(xy - self.tw.truth.target_xy))

    # --- doing: the task's actions (toolcog.tooluse.task_actions) -------------------------
    def fixtures(self) -> list[Primitive]:
        """The rack's pegs, known fixtures like the board and the shelf, for planners."""
        return peg_primitives(self.tw.fixtures)

    def do_by_hand(self, plan: HandPlan, obstacles: Sequence[Circle]) -> Outcome:
        return self.actions.do_by_hand(plan, obstacles)

    def grasp(self, tool: PerceivedTool, plan: ToolPlan) -> Outcome:
        return self.actions.grasp(tool, plan, list(self._seen.values()))

    def push_with_tool(
        self,
        tool: PerceivedTool,
        plan: ToolPlan,
        push: ToolPush,
        object_xy: FloatArray,
        obstacles: Sequence[Circle],
    ) -> Outcome:
        return self.actions.push_with_tool(tool, plan, push, object_xy, obstacles)

    def put_back(
        self, tool: PerceivedTool, object_xy: FloatArray, obstacles: Sequence[Circle]
    ) -> Outcome:
        return self.actions.put_back(tool, object_xy, obstacles)
