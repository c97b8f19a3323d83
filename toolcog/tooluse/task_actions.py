"""The doing half of the Sec. 4.6 task: push by hand, take a tool from the rack, push with
it, put it back, through a :class:`~toolcog.motion.picker.Picker` over any
:class:`~toolcog.motion.robot_io.RobotIO`.

Free moves are planned (OMPL) among the known fixtures, the perceived obstacles (standing
cylinders) and, for a grasp, every seen rack object (grown voxel cells of its cloud); each
push's touching frame is IK-tracked along the plan's task motion, re-solved from where the
arm is. The held tool's pose in the hand is the plan's, moved as the in-hand pose
measurement (:meth:`RobotIO.object_pose` of the held body) says the tool moved since it was
planned. World frame [m].
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.tool_extension import corrected_tool_pose, perceived_tool_pieces
from toolcog.kinematics.tool_geometry import grown_cells
from toolcog.layout import WorldLayout
from toolcog.motion.cartesian_tracking import track_motion
from toolcog.motion.picker import GraspSequence, Picker
from toolcog.motion.planning import ToolAttachment
from toolcog.motion.planning_scene import ConvexMesh, Cylinder, Primitive
from toolcog.perception.rack import SeenObject
from toolcog.planar.task import Circle
from toolcog.tooluse.grasp_sequence import GraspParams, plan_grasp_sequence
from toolcog.tooluse.hand_check import HandPlan
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.pipeline import Outcome
from toolcog.tooluse.robot_solve import ToolPlan, ToolPush
from toolcog.tooluse.scene import OBJECT_HEIGHT, OBJECT_RADIUS, OBSTACLE_HEIGHT
from toolcog.tooluse.tool_motion import (
    TOUCH_FRAME,
    held_tool,
    push_motion,
    tool_points_in_plane,
)

#: After a push the held tool goes back and up by this much [m], out of the object's way and
#: of the table camera's view of it (after a pull, only up); the bare hand only rises
#: LIFT_OFF. TOOL_LIFT_OFF takes a tool used 2.5 cm above the table over the 10 cm object,
#: which the next planned move (the object an obstacle) then goes round.
BACK_OFF = 0.10
LIFT_OFF = 0.05
TOOL_LIFT_OFF = 0.10
#: When the object is hidden (by the arm, the held tool), the hand rises this much [m] and
#: the camera looks again.
CLEAR_VIEW = 0.2
#: The bare hand comes down onto a push's start from this high above it [m].
HAND_ABOVE = 0.1
#: A planned move off the object keeps every planning joint within this of where it is
#: [rad or m] (the same IK branch).
NEAR_BRANCH = 0.3
#: The body the task pushes (its name to the robot's contact sensing).
OBJECT = "object"
#: After letting go of a tool put back on the rack, the hand waits this long [s] for it to
#: settle on its pegs (or the shelf) before backing out; a tool whose origin then sits lower
#: than where it was taken by more than FELL [m] fell off the rack.
SETTLE_S = 0.3
FELL = 0.05
#: Reasons of the Picker that mean no motion was found (rather than a motion that failed).
_PLANNING_REASONS = ("planning", "timing", "no collision-free", "the push has no IK path")


def _stage(reason: str) -> str:
    return "planning" if reason.startswith(_PLANNING_REASONS) else "execution"


@dataclass(frozen=True)
class Taken:
    """Where a held tool came from: its label (as seen on the rack), its body's pose on the
    rack before the pick (``T_world_body``, world frame), the pick's key poses, and every
    rack object seen then."""

    label: str
    T_world_body: SE3
    sequence: GraspSequence
    seen: tuple[SeenObject, ...]


class TaskActions:
    """The pipeline's hands: ``picker`` moves the robot in ``layout``; ``rng`` draws the IK
    restarts; ``fixtures`` are the rack's pegs as planning boxes (known, like the board and
    the shelf); ``body_of(label)`` names the body of a seen rack object (the name the
    robot's contact sensing and in-hand pose measurement know it by), None when unknown."""

    def __init__(
        self,
        picker: Picker,
        layout: WorldLayout,
        rng: np.random.Generator,
        fixtures: Sequence[Primitive],
        body_of: Callable[[str], str | None],
    ) -> None:
        self.picker, self.layout, self.rng = picker, layout, rng
        self.fixtures, self.body_of = list(fixtures), body_of
        self.held: str | None = None  # the body in the hand
        self._planned: tuple[SE3, SE3] | None = None  # T_tcp_plane, T_tcp_body as planned
        self._taken: Taken | None = None  # where the held tool came from

    def _cylinders(self, obstacles: Sequence[Circle]) -> list[Primitive]:
        """Perceived obstacles as standing cylinders for the planner."""
        z = self.layout.table_z + OBSTACLE_HEIGHT / 2
        return [
            Cylinder(
                f"seen_obstacle{i}", o.radius, OBSTACLE_HEIGHT, SE3.from_translation([*o.centre, z])
            )
            for i, o in enumerate(obstacles)
        ]

    def _object_cylinder(self, object_xy: FloatArray) -> Cylinder:
        """The object seen at ``object_xy`` (2,) [m] as a standing cylinder for the planner."""
        centre = [*object_xy, self.layout.table_z + OBJECT_HEIGHT / 2]
        return Cylinder("seen_object", OBJECT_RADIUS, OBJECT_HEIGHT, SE3.from_translation(centre))

    def do_by_hand(self, plan: HandPlan, obstacles: Sequence[Circle]) -> Outcome:
        """Each push as the tool's: a planned move to above its start, straight down, then
        the touching frame tracked along the plan's motion (re-solved from where the arm
        is, so the executed path is continuous)."""
        picker = self.picker
        for k, push in enumerate(plan.pushes):
            picker.io.hold_fingers(push.q[0][picker.fingers])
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
            result = picker.follow(path, allowed={OBJECT})
            if not result.success:
                return Outcome(False, f"push {k + 1}: {result.message}")
            why = picker.move_by(np.array([0.0, 0.0, LIFT_OFF]), {OBJECT})
            if why:
                return Outcome(False, f"push {k + 1}: backing off: {why}")
        return Outcome(True)

    def rise(self, height: float) -> Outcome:
        """The hand (and the held tool) straight up by ``height`` [m], e.g. out of the table
        camera's view of the object."""
        allowed = {self.held} if self.held else set()
        why = self.picker.move_by(np.array([0.0, 0.0, height]), allowed)
        return Outcome(False, f"rising: {why}", _stage(why)) if why else Outcome(True)

    def _seed(self, q_planning: FloatArray) -> FloatArray:
        """A full configuration with the plan's planning joints, the rest as now."""
        q = self.picker.io.joint_positions()
        q[self.picker.arm] = q_planning
        return q

    def in_hand(self) -> SE3:
        """``T_tcp_plane`` of the held tool now: the plan's, moved as the in-hand pose
        measurement says the tool moved in the hand since it was planned."""
        assert self.held is not None and self._planned is not None
        T_tcp_plane, T_tcp_body = self._planned
        return corrected_tool_pose(T_tcp_plane, T_tcp_body, self.picker.in_hand(self.held))

    def _rack_obstacles(self, seen: Sequence[SeenObject]) -> list[Primitive]:
        """The rack's pegs and every seen rack object (grown voxel cells of its cloud)."""
        cells: list[Primitive] = []
        for s in seen:
            for i, v in enumerate(grown_cells(s.points)):
                cells.append(ConvexMesh(f"seen_{s.label}_{i}", v, SE3.identity()))
        return self.fixtures + cells

    def _others(self) -> list[SeenObject]:
        """The rack objects seen when the held tool was taken, but the held tool."""
        if self._taken is None:
            return []
        held = self._taken.label
        return [s for s in self._taken.seen if s.label != held]

    def grasp(self, tool: PerceivedTool, plan: ToolPlan, seen: Sequence[SeenObject]) -> Outcome:
        """Take ``tool`` from the rack with the plan's grasp, every object ``seen`` on the
        rack (the tool included) an obstacle of the way there, and hold it."""
        name = self.body_of(tool.label)
        if name is None:
            return Outcome(False, f"{tool.label} was not seen on the rack", "perception")
        picker = self.picker
        T_world_body_seen = picker.io.object_pose(name)  # the in-hand measurement's reference
        # The plan's lift: the augmentation chose it clear of the tool's rack neighbours.
        params = GraspParams(lift=plan.lift, min_lift=0.0)
        sequence = plan_grasp_sequence(plan.T_world_tcp_grasp, params)
        report = picker.pick(name, sequence, self.rng, self._rack_obstacles(seen), hold=0.5)
        if not report.lifted:
            return Outcome(False, f"grasp: {report.reason}", _stage(report.reason))
        self._planned = (plan.T_tcp_plane, plan.T_world_tcp_grasp.inverse() @ T_world_body_seen)
        self._taken = Taken(tool.label, T_world_body_seen, sequence, tuple(seen))
        self.held = name
        return Outcome(True, slip_mm=report.slip_carry.mm)

    def put_back(
        self, tool: PerceivedTool, object_xy: FloatArray, obstacles: Sequence[Circle]
    ) -> Outcome:
        """Put the held ``tool`` back where it was taken from (its pegs or the rack's shelf)
        and let go: a planned move (the tool attached; the object seen at ``object_xy`` (2,)
        [m], the ``obstacles``, the other rack objects and the pegs avoided) to where the
        pick's retreat ended, then the pick's straight moves backwards, in and down, open,
        and straight out along the approach. The hand's poses are the pick's, moved as the
        tool moved in the hand since (the in-hand measurement), so that the tool comes back
        to where it was. ``ok`` once the hand is free; ``reason`` says so when the tool then
        fell off the rack."""
        if self.held is None or self._taken is None:
            return Outcome(False, "no tool in the hand to put back", "execution")
        picker, taken, name = self.picker, self._taken, self.held
        T_world_tcp = taken.T_world_body @ picker.in_hand(name).inverse()
        grasp = taken.sequence.grasp.translation

        def like(pose: SE3) -> SE3:  # the pick's pose moved as the tool moved in the hand
            return SE3(T_world_tcp.rotation, T_world_tcp.translation + pose.translation - grasp)

        lifted, retreated = like(taken.sequence.lifted), like(taken.sequence.retreated)
        out = like(taken.sequence.pre_grasp)
        pieces = perceived_tool_pieces(tool_points_in_plane(tool))
        attachment = ToolAttachment(picker.tcp, self.in_hand(), pieces)
        world = [*self._rack_obstacles(self._others()), *self._cylinders(obstacles)]
        planner = picker.planner(attachment, [*world, self._object_cylinder(object_xy)])
        speed = GraspParams().speed
        inward = picker.straight_in(lifted, retreated, self.rng, speed, valid=planner.is_valid)
        if inward is None:
            return Outcome(False, "putting the tool back: no IK path in to the rack", "planning")
        why = picker.move_to(inward.q[0], planner, allowed={name})
        if not why:
            result = picker.follow(inward, allowed={name})
            why = "" if result.success else f"execution: {result.message}"
        why = why or picker.move_by(T_world_tcp.translation - lifted.translation, {name})
        if why:
            return Outcome(False, f"putting the tool back: {why}", _stage(why))
        picker.io.open_gripper()
        picker.io.wait(SETTLE_S)
        self.held, self._planned, self._taken = None, None, None
        why = picker.move_by(out.translation - T_world_tcp.translation, {name})
        if why:
            return Outcome(False, f"backing out of the rack: {why}", _stage(why))
        drop = taken.T_world_body.translation[2] - picker.io.object_pose(name).translation[2]
        return Outcome(True, f"the tool fell {drop:.2f} m off the rack" if drop > FELL else "")

    def push_with_tool(
        self,
        tool: PerceivedTool,
        plan: ToolPlan,
        push: ToolPush,
        object_xy: FloatArray,
        obstacles: Sequence[Circle],
    ) -> Outcome:
        """One push of ``plan`` with the held tool among ``obstacles``, the object seen at
        ``object_xy`` (2,) [m]; then the tool backs off (a pull's only rises)."""
        if self.held is None or self._planned is None:
            return Outcome(False, "no tool in the hand", "execution")
        picker = self.picker
        motion = push_motion(tool, push, object_xy, self.layout.table_z)
        if motion is None:
            return Outcome(True)
        direction = motion.rotation[:, 2]
        held, attachment = held_tool(picker.robot, picker.tcp, self.in_hand(), tool, push)
        # The object is an obstacle of the move to the push's start (not of the push): the
        # tool carried over the table would sweep it away. So are the pegs and the other
        # rack objects: the first move starts beside them, where the pick's retreat ended.
        the_object = self._object_cylinder(object_xy)
        report = picker.push(
            self.held,
            held,
            attachment,
            TOUCH_FRAME,
            motion,
            self.rng,
            OBJECT,
            [*self._cylinders(obstacles), the_object, *self._rack_obstacles(self._others())],
            q_seed=self._seed(push.q_start),
        )
        slip = max(report.slip.mm, report.slip_carry.mm)
        if not report.done:  # where the tool is in the hand, for a re-plan
            return Outcome(False, report.reason, _stage(report.reason), slip, self.in_hand())
        # A push's tool backs off the object; a pull's hook would run back into it, and the
        # hand holding the shaft beside it too: it only rises.
        back = -BACK_OFF * direction[:2] if plan.motion == "push" else np.zeros(2)
        why = self._get_clear(back, attachment, obstacles)
        if why:
            return Outcome(False, f"backing off after the push: {why}", "execution", slip)
        return Outcome(True, slip_mm=slip, T_tcp_plane=self.in_hand())

    def _get_clear(
        self, back: FloatArray, attachment: ToolAttachment, obstacles: Sequence[Circle]
    ) -> str:
        """Take the held tool off the object after a push: straight back by ``back`` (2,)
        and up by TOOL_LIFT_OFF; where that straight line has no IK path (a wrist at its
        limit), straight up alone; else a planned move (the tool attached) to TOOL_LIFT_OFF
        above where the hand is. "" or why none of them ran."""
        picker = self.picker
        allowed = {self.held, OBJECT} if self.held else {OBJECT}
        up = np.array([0.0, 0.0, TOOL_LIFT_OFF])
        offsets = [np.array([*back, TOOL_LIFT_OFF]), up] if np.any(back) else [up]
        tried = []
        for offset in offsets:
            why = picker.move_by(offset, allowed)
            if not why:
                return ""
            tried.append(why)
            if not why.startswith("no IK path"):
                return why  # it moved and hit something: not a reach problem
        # The planned move may not swing the tool round to another IK branch: the object
        # is not among the planner's obstacles, and the tool would sweep it off the table.
        here, q_now = picker.io.tcp_pose(), picker.io.joint_positions()
        lifted = SE3(here.rotation, here.translation + up)
        q = picker.solve(lifted, self.rng, restarts=0, q_seed=q_now)
        if q is None or np.max(np.abs(q - q_now)[picker.arm]) > NEAR_BRANCH:
            return f"{tried[-1]}; no IK {TOOL_LIFT_OFF:.2f} m above the hand on the same branch"
        planner = picker.planner(attachment, self._cylinders(obstacles))
        why = picker.move_to(q, planner, {self.held} if self.held else ())
        return f"{tried[-1]}; planned move up: {why}" if why else ""
