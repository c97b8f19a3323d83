"""The Sec. 4.6 pipeline's world in SAPIEN: :class:`SapienTaskWorld` implements
:class:`toolcog.tooluse.pipeline.TaskWorld` on a :class:`~toolcog.sim.tooluse_world.TooluseWorld`.

Seeing goes through the rendered cameras (:mod:`toolcog.sim.rack_views`); doing goes
through the :class:`~toolcog.sim.grasp.Picker` (OMPL-planned, Ruckig-timed free moves and
IK-tracked Cartesian moves streamed by the executor to the joint drives). The simulator's
truth is read only where a real robot would have a sensor we do not model (which body the
fingers hold, and the tool's pose in the hand: the in-hand pose measurement) and for the
report's outcome. World frame [m].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.tool_extension import corrected_tool_pose
from toolcog.kinematics.tool_geometry import grown_cells
from toolcog.motion.cartesian_tracking import track_motion
from toolcog.motion.planning_scene import Box as PlanningBox
from toolcog.motion.planning_scene import ConvexMesh, Cylinder, Primitive
from toolcog.perception.rack import SeenObject
from toolcog.planar.task import Circle
from toolcog.sim.grasp import Picker
from toolcog.sim.rack_views import see_object, see_rack_objects, see_table
from toolcog.sim.tooluse_world import TooluseWorld, tooluse_world
from toolcog.sim.world import WorldLayout
from toolcog.tooluse.grasp_sequence import GraspParams, plan_grasp_sequence
from toolcog.tooluse.hand_check import HandPlan
from toolcog.tooluse.perceive_tools import TablePerception
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.pipeline import Outcome
from toolcog.tooluse.robot_solve import ToolPlan, ToolPush
from toolcog.tooluse.scene import OBSTACLE_HEIGHT, Scene
from toolcog.tooluse.tool_motion import TOUCH_FRAME, held_tool, push_motion

#: After a push the held tool goes back and up by this much [m], out of the object's way and
#: of the table camera's view of it (after a pull, only up).
BACK_OFF = 0.10
LIFT_OFF = 0.05
#: When the object is hidden (by the arm, the held tool), the hand rises this much [m] and
#: the camera looks again.
CLEAR_VIEW = 0.2
#: The bare hand comes down onto a push's start from this high above it [m].
HAND_ABOVE = 0.1
#: Moments whose camera pictures the report keeps, and the cameras pictured.
SNAPSHOT_CAMERAS = ("table", "rack")
#: Reasons of the Picker that mean no motion was found (rather than a motion that failed).
_PLANNING_REASONS = ("planning", "timing", "no collision-free", "the push has no IK path")


def _stage(reason: str) -> str:
    return "planning" if reason.startswith(_PLANNING_REASONS) else "execution"


class SapienTaskWorld:
    """The pipeline's eyes and hands in a SAPIEN :class:`TooluseWorld`."""

    def __init__(self, tw: TooluseWorld, rng: np.random.Generator, depth_noise: float = 0.001):
        self.tw, self.world, self.rng, self.depth_noise = tw, tw.world, rng, depth_noise
        self.picker = Picker(self.world)
        self.snapshots: dict[str, dict[str, np.ndarray]] = {}
        self._table: TablePerception | None = None
        self._seen: dict[str, SeenObject] = {}
        self._held: str | None = None
        self._planned: tuple[SE3, SE3] | None = None  # T_tcp_plane, T_tcp_body as planned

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
            allowed = {self._held} if self._held else set()
            if self.picker.move_by(np.array([0.0, 0.0, CLEAR_VIEW]), allowed):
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

    # --- doing ----------------------------------------------------------------------------
    def _cylinders(self, obstacles: Sequence[Circle]) -> list[Primitive]:
        """Perceived obstacles as standing cylinders for the planner."""
        z = self.layout.table_z + OBSTACLE_HEIGHT / 2
        return [
            Cylinder(
                f"seen_obstacle{i}", o.radius, OBSTACLE_HEIGHT, SE3.from_translation([*o.centre, z])
            )
            for i, o in enumerate(obstacles)
        ]

    def do_by_hand(self, plan: HandPlan, obstacles: Sequence[Circle]) -> Outcome:
        """Each push as the tool's: a planned move to above its start, straight down, then
        the touching frame tracked along the plan's motion (re-solved from where the arm
        is, so the executed path is continuous)."""
        picker = self.picker
        for k, push in enumerate(plan.pushes):
            picker.hold_fingers(push.q[0][picker.fingers])
            planner = picker.planner(obstacles=self._cylinders(obstacles))
            start = push.motion.pose_at(0.0)
            above = SE3(start.rotation, start.translation + np.array([0.0, 0.0, HAND_ABOVE]))
            down = picker.straight_in(
                start, above, self.rng, 0.1, picker.robot, plan.frame, valid=planner.is_valid
            )
            if down is None:
                return Outcome(
                    False, f"push {k + 1}: no collision-free way down to its start", "planning"
                )
            reason = picker.move_to(down.q[0], planner)
            if reason:
                return Outcome(False, f"push {k + 1}: to its start: {reason}", _stage(reason))
            result = picker.follow(down)
            if not result.success:
                return Outcome(False, f"push {k + 1}: going down: {result.message}")
            fixed = {n: float(down.q[-1][picker.robot.joint_names.index(n)]) for n in picker.held}
            path = track_motion(
                picker.robot, plan.frame, push.motion, down.q[-1], fixed_joints=fixed, tol=1e-4
            )
            if not path.success:
                return Outcome(False, f"push {k + 1}: no IK path along it", "planning")
            result = picker.follow(path, allowed={"object"})
            if not result.success:
                return Outcome(False, f"push {k + 1}: {result.message}")
            why = picker.move_by(np.array([0.0, 0.0, LIFT_OFF]), {"object"})
            if why:
                return Outcome(False, f"push {k + 1}: backing off: {why}")
        return Outcome(True)

    def _seed(self, q_planning: FloatArray) -> FloatArray:
        """A full configuration with the plan's planning joints, the rest as now."""
        q = self.world.joint_positions()
        q[self.picker.arm] = q_planning
        return q

    def in_hand(self) -> SE3:
        """``T_tcp_plane`` of the held tool now: the plan's, moved as the in-hand pose
        measurement says the tool moved in the hand since it was planned."""
        assert self._held is not None and self._planned is not None
        T_tcp_plane, T_tcp_body = self._planned
        return corrected_tool_pose(T_tcp_plane, T_tcp_body, self.picker.in_hand(self._held))

    def fixtures(self) -> list[Primitive]:
        """The rack's pegs, known fixtures like the board and the shelf, for planners."""
        return [
            PlanningBox(f"peg{i}", tuple(2.0 * b.half), SE3.from_translation(b.center))  # type: ignore[arg-type]
            for i, b in enumerate(self.tw.fixtures)
        ]

    def _rack_obstacles(self, tool: PerceivedTool) -> list[Primitive]:
        """The rack's pegs and every seen rack object (grown voxel cells of its cloud)."""
        cells: list[Primitive] = []
        for label, seen in self._seen.items():
            for i, v in enumerate(grown_cells(seen.points)):
                cells.append(ConvexMesh(f"seen_{label}_{i}", v, SE3.identity()))
        return self.fixtures() + cells

    def grasp(self, tool: PerceivedTool, plan: ToolPlan) -> Outcome:
        name = self.truth_name(tool.label)
        if name is None:
            return Outcome(False, f"{tool.label} was not seen on the rack", "perception")
        T_world_body_seen = self.world.object_pose(name)  # the in-hand pose measurement's reference
        sequence = plan_grasp_sequence(plan.T_world_tcp_grasp, GraspParams())
        report = self.picker.pick(name, sequence, self.rng, self._rack_obstacles(tool), hold=0.5)
        if not report.lifted:
            return Outcome(False, f"grasp: {report.reason}", _stage(report.reason))
        self._planned = (plan.T_tcp_plane, plan.T_world_tcp_grasp.inverse() @ T_world_body_seen)
        self._held = name
        return Outcome(True, slip_mm=report.slip_carry.mm)

    def push_with_tool(
        self,
        tool: PerceivedTool,
        plan: ToolPlan,
        push: ToolPush,
        object_xy: FloatArray,
        obstacles: Sequence[Circle],
    ) -> Outcome:
        if self._held is None or self._planned is None:
            return Outcome(False, "no tool in the hand", "execution")
        picker = self.picker
        motion = push_motion(tool, push, object_xy, self.layout.table_z)
        if motion is None:
            return Outcome(True)
        direction = motion.rotation[:, 2]
        held, attachment = held_tool(picker.robot, picker.tcp, self.in_hand(), tool, push)
        report = picker.push(
            self._held,
            held,
            attachment,
            TOUCH_FRAME,
            motion,
            self.rng,
            "object",
            self._cylinders(obstacles),
            q_seed=self._seed(push.q_start),
        )
        slip = max(report.slip.mm, report.slip_carry.mm)
        if not report.done:
            return Outcome(False, report.reason, _stage(report.reason), slip)
        # A push's tool backs off the object; a pull's hook would run back into it, and the
        # hand holding the shaft beside it too: it only rises.
        back = -BACK_OFF * direction[:2] if plan.motion == "push" else np.zeros(2)
        why = picker.move_by(np.array([*back, LIFT_OFF]), {self._held, "object"})
        if why:
            return Outcome(False, f"backing off after the push: {why}", "execution", slip)
        return Outcome(True, slip_mm=slip, T_tcp_plane=self.in_hand())
