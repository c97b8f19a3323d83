"""The Sec. 4.6 task, end to end: perceive the table, try the bare hand, else perceive the
rack, choose a tool by utility, grasp it and do the task with it, re-planning when what is
seen after a push differs from what the plan expected (closed loop, beyond the paper). A
held tool that can no longer do the task from where things are (no motion to its next push,
and no new plan with it in the hand) is put back on the rack and the best of the other
tools is taken instead.

The sequence runs against a :class:`TaskWorld`: what the robot can see and do. SAPIEN
implements it (:class:`toolcog.sim.tooluse_task.SapienTaskWorld`); another simulator or a
real robot can provide the same few methods. Everything the pipeline decides, it decides
from what the world's cameras returned, never from the world's truth; the truth is asked
once, at the end, to report the outcome. World frame of Tables S2-S4 (the robot's base at
the origin, x towards the table, y left), metres, seconds.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.perception.rack import SeenObject
from toolcog.planar.task import Circle, PlanarTask
from toolcog.tooluse.hand_check import HandPlan
from toolcog.tooluse.perceive_tools import TablePerception, with_shared_faces
from toolcog.tooluse.perceived_tool import Motion, PerceivedTool
from toolcog.tooluse.planner import TaskPlanner
from toolcog.tooluse.push_segments import split_pushes
from toolcog.tooluse.rack_bodies import RackBody, rack_bodies
from toolcog.tooluse.robot_solve import ToolChoice, ToolPlan, ToolPush
from toolcog.tooluse.scene import OBJECT_RADIUS, Scene, default_motion

T = TypeVar("T")

#: Stages a task can fail in (``TaskReport.failure_stage``), in the order they run.
STAGES = ("perception", "augmentation", "planning", "grasp", "execution")


@dataclass(frozen=True)
class Outcome:
    """What the world reports after doing something: ``ok``, why not (``reason``), the
    stage a failure belongs to (``planning`` when no motion was found, ``execution`` when
    the motion did not run through), the worst slip of a held tool in the hand [mm], and
    where the held tool is in the hand afterwards (``T_tcp_plane``, measured; None without
    a tool)."""

    ok: bool
    reason: str = ""
    stage: str = "execution"
    slip_mm: float = 0.0
    T_tcp_plane: SE3 | None = None


class TaskWorld(Protocol):
    """What the pipeline asks of the world it runs in."""

    def see_table(self) -> TablePerception:
        """The object, target and obstacles as the table camera sees them (world frame)."""
        ...

    def see_object(self) -> FloatArray:
        """The object's centre (2,) [m] as the table camera sees it now."""
        ...

    def see_rack(self) -> Sequence[SeenObject]:
        """Every object seen on the rack, in rack order."""
        ...

    def do_by_hand(self, plan: HandPlan, obstacles: Sequence[Circle]) -> Outcome:
        """Execute the bare hand's pushes of ``plan`` among ``obstacles`` (as perceived)."""
        ...

    def grasp(self, tool: PerceivedTool, plan: ToolPlan) -> Outcome:
        """Take ``tool`` from the rack with the plan's grasp and hold it."""
        ...

    def push_with_tool(
        self,
        tool: PerceivedTool,
        plan: ToolPlan,
        push: ToolPush,
        object_xy: FloatArray,
        obstacles: Sequence[Circle],
    ) -> Outcome:
        """Do one push of ``plan`` with the held tool among ``obstacles``, the object seen
        at ``object_xy`` (2,) [m]: it is pushed from there to the push's ``object_to``."""
        ...

    def put_back(
        self, tool: PerceivedTool, object_xy: FloatArray, obstacles: Sequence[Circle]
    ) -> Outcome:
        """Put the held ``tool`` back on the rack where it was taken from and let go,
        keeping clear of the object seen at ``object_xy`` (2,) [m] and the ``obstacles``."""
        ...

    def snapshot(self, label: str) -> None:
        """Keep the cameras' pictures now, under ``label`` (for the report)."""
        ...

    def object_to_target(self) -> float:
        """Truth, for the report only: the object's distance to the target [m]."""
        ...

    def truth_name(self, label: str) -> str | None:
        """Truth, for the report only: the library name of the rack object ``label``."""
        ...


@dataclass(frozen=True)
class TaskOptions:
    """Settings of one run.

    Fields:
        nsim: MCTS simulations per tool.
        seed: MCTS seed (the same seed gives the same plan).
        success_radius: the object within this distance of the target is a success [m].
        aim_margin: after the plan's last push, the object seen farther than
            ``success_radius`` less this from the target asks for a re-plan (the table
            camera's distance errs by up to 5 mm) [m].
        replan_distance: after a push, the object farther than this from where the plan
            expected it triggers a re-plan [m].
        replan_slip_mm: a tool slip in the hand beyond this triggers a re-plan [mm].
        max_replans: re-plans allowed with each tool held.
        closed_loop: False executes the plan open-loop, as the paper does.
        try_hand: False skips the bare-hand check and goes to the rack at once (to test
            tool use where the hand could do the task).
        max_push_m: a planned push longer than this is done in equal pieces, each looked
            at and aimed from where the object is seen (closed loop only; None: whole) [m].
        tool_switches: how many times a held tool that cannot go on is put back for the
            best of the others (closed loop only).
    """

    nsim: int = 800
    seed: int = 0
    success_radius: float = 0.02
    aim_margin: float = 0.005
    replan_distance: float = 0.02
    replan_slip_mm: float = 5.0
    max_replans: int = 2
    closed_loop: bool = True
    try_hand: bool = True
    max_push_m: float | None = 0.12
    tool_switches: int = 1

    def __post_init__(self) -> None:
        if not 0.0 <= self.aim_margin < self.success_radius:
            raise ToolcogError(
                f"aim_margin must lie in [0, success_radius = {self.success_radius}) m, "
                f"got {self.aim_margin}"
            )

    @property
    def close_enough(self) -> float:
        """[m] how near the target the object must be seen after the last push."""
        return self.success_radius - self.aim_margin


@dataclass
class TaskReport:
    """The outcome of one scene (``toolcog task --json`` prints :meth:`to_json`)."""

    scene: str
    success: bool = False
    tool: str | None = None
    tool_label: str | None = None
    motion: str | None = None
    failure_stage: str | None = None
    reason: str = ""
    final_distance_m: float | None = None
    hand_feasible: bool | None = None
    hand_reason: str = ""
    stages: dict[str, float] = field(default_factory=dict)
    elapsed_s: float = 0.0
    replans: int = 0
    replan_reasons: list[str] = field(default_factory=list)
    tool_switches: list[dict[str, Any]] = field(default_factory=list)
    #: why no tool could do it with its own faces, when the shared ones were searched too
    own_faces_reason: str = ""
    pushes: list[dict[str, Any]] = field(default_factory=list)
    perceived: dict[str, Any] = field(default_factory=dict)
    choice: ToolChoice | None = None
    plan: ToolPlan | None = None
    hand_plan: HandPlan | None = None
    tools: tuple[PerceivedTool, ...] = ()

    def fail(self, stage: str, reason: str) -> TaskReport:
        self.failure_stage, self.reason = stage, reason
        return self

    def to_json(self) -> dict[str, Any]:
        return {
            "scene": self.scene,
            "success": self.success,
            "tool": self.tool,
            "tool_label": self.tool_label,
            "motion": self.motion,
            "failure_stage": self.failure_stage,
            "reason": self.reason,
            "final_distance_m": self.final_distance_m,
            "hand_feasible": self.hand_feasible,
            "hand_reason": self.hand_reason,
            "stages": dict(self.stages),
            "elapsed_s": self.elapsed_s,
            "replans": self.replans,
            "replan_reasons": list(self.replan_reasons),
            "tool_switches": list(self.tool_switches),
            "own_faces_reason": self.own_faces_reason,
            "pushes": list(self.pushes),
            "perceived": self.perceived,
            "augmentation": self.choice.to_dict() if self.choice is not None else None,
        }


class _Stages:
    """Wall time per stage [s], summed when a stage runs more than once."""

    def __init__(self, report: TaskReport, progress: Callable[[str], None] | None) -> None:
        self.report, self.progress = report, progress
        self.current = STAGES[0]  # the stage running (or the last one run)

    def run(self, stage: str, work: Callable[..., T], *args: Any, **kwargs: Any) -> T:
        """``work(*args, **kwargs)``, its wall time added to ``stage``'s."""
        if self.progress is not None:
            self.progress(stage)
        self.current = stage
        started = time.perf_counter()
        try:
            return work(*args, **kwargs)
        finally:
            spent = time.perf_counter() - started
            self.report.stages[stage] = self.report.stages.get(stage, 0.0) + spent


def task_from_view(view: TablePerception, name: str = "perceived") -> PlanarTask:
    """The planar task of what the table camera saw: the object as a disc of the scene's
    radius, the obstacles as discs of their perceived half widths, at the perceived
    centres."""
    return PlanarTask(
        name=name,
        object=Circle(np.asarray(view.object_xy, dtype=float), OBJECT_RADIUS),
        target=np.asarray(view.target_xy, dtype=float),
        obstacles=tuple(
            Circle(np.asarray(xy, dtype=float), float(r))
            for xy, r in zip(view.obstacles_xy, view.obstacle_radii, strict=True)
        ),
    )


def run_task(
    scene: Scene,
    world: TaskWorld,
    planner: TaskPlanner,
    options: TaskOptions | None = None,
    progress: Callable[[str], None] | None = None,
) -> TaskReport:
    """Run ``scene`` in ``world``, thinking with ``planner`` (in this process:
    :class:`toolcog.tooluse.planner.LocalPlanner`; in the service stack, the perception and
    augmentation services)."""
    options = options or TaskOptions()
    started = time.perf_counter()
    report = TaskReport(scene=scene.name)
    stages = _Stages(report, progress)
    try:
        _run(scene, world, planner, options, report, stages)
    except ToolcogError as error:
        # a world or planner that cannot answer (a service gone, a camera that sees nothing)
        # ends the task in the stage it was in, with the reason
        report.fail(stages.current, str(error))
    finally:
        _measure_outcome(world, options, report)
        report.elapsed_s = time.perf_counter() - started
    return report


def _measure_outcome(world: TaskWorld, options: TaskOptions, report: TaskReport) -> None:
    """The object's final distance to the target (the world's truth), and the success; a
    world that cannot tell (a simulator gone) leaves the distance unknown, not a success."""
    try:
        report.final_distance_m = float(world.object_to_target())
    except ToolcogError as error:
        if report.failure_stage is None:
            report.fail("execution", f"the outcome could not be measured: {error}")
        return
    report.success = report.failure_stage is None and (
        report.final_distance_m <= options.success_radius
    )
    if report.failure_stage is None and not report.success:
        report.fail("execution", f"the object ended {report.final_distance_m:.3f} m away")


def _run(
    scene: Scene,
    world: TaskWorld,
    planner: TaskPlanner,
    options: TaskOptions,
    report: TaskReport,
    stages: _Stages,
) -> None:
    world.snapshot("start")
    try:
        view = stages.run("perception", world.see_table)
    except ToolcogError as error:
        report.fail("perception", f"table: {error}")
        return
    task = task_from_view(view, scene.name)
    report.perceived = _describe_task(task)
    motion: Motion = scene.task or default_motion(task)  # type: ignore[assignment]
    report.motion = motion

    if options.try_hand:
        hand = stages.run("augmentation", planner.by_hand, task, motion)
        report.hand_plan, report.hand_feasible = hand, hand.feasible
        report.hand_reason = hand.reason
    if report.hand_plan is not None and report.hand_plan.feasible:
        hand = report.hand_plan
        done = stages.run("execution", world.do_by_hand, hand, task.obstacles)
        world.snapshot("end")
        if not done.ok:
            report.fail(done.stage, f"by hand: {done.reason}")
        return

    seen = stages.run("perception", world.see_rack)
    rack = stages.run("perception", planner.rack_tools, seen)
    report.perceived["rack"] = [s.label for s in seen]
    report.perceived["not_tools"] = dict(rack.rejected)
    tools = list(rack.tools)
    report.tools = tuple(tools)
    world.snapshot("rack")
    bodies = rack_bodies(seen)
    choice, tools = _choose(planner, stages, report, task, tools, motion, options, bodies)
    report.choice = choice
    if choice.best is None or choice.best.plan is None:
        report.fail("augmentation", choice.reason or "no tool can do this")
        return
    plan = choice.best.plan
    while True:
        tool = next(t for t in tools if t.label == plan.tool)
        report.plan, report.tool_label = plan, tool.label
        report.tool = world.truth_name(tool.label)
        taken = stages.run("grasp", world.grasp, tool, plan)
        world.snapshot("grasped")
        if not taken.ok:
            report.fail("grasp" if taken.stage == "execution" else taken.stage, taken.reason)
            return
        stuck = _use_tool(task, tool, plan, world, planner, motion, options, report, stages)
        if stuck is None:
            break
        # The held tool cannot go on: the best of the others from where the object is now,
        # if one can do it, and only then is the held one put back.
        tools = [t for t in tools if t.label != tool.label]
        if len(report.tool_switches) >= options.tool_switches or not tools:
            if stuck.fatal:
                report.fail(stuck.stage, stuck.reason)
                return
            break
        task = PlanarTask(
            task.name, Circle(stuck.object_xy, OBJECT_RADIUS), task.target, task.obstacles
        )
        other, tools = _choose(planner, stages, report, task, tools, motion, options, bodies)
        if other.best is None or other.best.plan is None:
            if stuck.fatal:
                report.fail(stuck.stage, f"{stuck.reason}; no other tool can do it from here")
                return
            break
        back = stages.run("grasp", world.put_back, tool, stuck.object_xy, task.obstacles)
        report.tool_switches.append(
            {"tool": report.tool, "label": tool.label, "why": stuck.reason, "put_back": back.reason}
        )
        if not back.ok:
            report.fail(back.stage, f"{stuck.reason}; putting the tool back: {back.reason}")
            return
        plan = other.best.plan
    world.snapshot("end")


def _choose(
    planner: TaskPlanner,
    stages: _Stages,
    report: TaskReport,
    task: PlanarTask,
    tools: list[PerceivedTool],
    motion: Motion,
    options: TaskOptions,
    bodies: Sequence[RackBody],
) -> tuple[ToolChoice, list[PerceivedTool]]:
    """The best tool for ``task`` with each tool's own faces for ``motion``; where none can
    do it, the best with the faces of :data:`~toolcog.tooluse.perceive_tools.SHARED_FACES`
    too (a pull by a crook's tip), the first search's reason kept in ``report``. Returns the
    choice and the tools as it searched them."""
    choice: ToolChoice = stages.run(
        "augmentation", planner.choose, task, tools, motion, options.nsim, options.seed, bodies
    )
    if choice.best is not None and choice.best.plan is not None:
        return choice, tools
    wider = [with_shared_faces(t, motion) for t in tools]
    if all(w is None for w in wider):
        return choice, tools
    tools = [t if w is None else w for t, w in zip(tools, wider, strict=True)]
    report.own_faces_reason = choice.reason
    second: ToolChoice = stages.run(
        "augmentation", planner.choose, task, tools, motion, options.nsim, options.seed, bodies
    )
    return second, tools


@dataclass(frozen=True)
class _Stuck:
    """A held tool that cannot go on: why (and the stage that is), and where the object was
    seen last (2,) [m]. Not ``fatal``: its pushes are done but left the object seen off
    the target; without another tool the object's true place decides the outcome."""

    stage: str
    reason: str
    object_xy: FloatArray
    fatal: bool = True


def _use_tool(
    task: PlanarTask,
    tool: PerceivedTool,
    plan: ToolPlan,
    world: TaskWorld,
    planner: TaskPlanner,
    motion: Motion,
    options: TaskOptions,
    report: TaskReport,
    stages: _Stages,
) -> _Stuck | None:
    """The plan's pushes, one by one (a long one in pieces: :mod:`.push_segments`); after
    each, look again and re-plan from what is seen (with the same grasp: the tool stays in
    the hand) when the object is not where the plan expected it or the tool slipped; and
    re-plan when a push cannot be started (no motion to its start with the tool where it is
    in the hand, which may be millimetres from where the plan had it). A push that cannot
    be started and no new plan (or no re-plan left) returns the tool as stuck (closed loop
    only); any other end is in ``report``."""
    piece_m = options.max_push_m if options.closed_loop else None
    pushes = split_pushes(plan.pushes, piece_m)
    object_xy = np.asarray(pushes[0].push.object_from, dtype=float)
    replans = 0  # with this tool
    while pushes:
        push, last = pushes.pop(0)
        done = stages.run(
            "execution",
            world.push_with_tool,
            tool,
            plan,
            push,
            object_xy,
            task.obstacles,
        )
        if not done.ok:
            if done.stage != "planning" or not options.closed_loop:
                report.fail(done.stage, done.reason)
                return None
            if replans >= options.max_replans:
                return _Stuck(done.stage, done.reason, object_xy)
            why = f"the push could not be started: {done.reason}"
        else:
            object_xy = np.asarray(push.object_to, dtype=float)
            if not options.closed_loop:
                continue
            try:
                object_xy = np.asarray(stages.run("perception", world.see_object), dtype=float)
            except ToolcogError as error:
                report.fail("perception", f"table after a push: {error}")
                return None
            target = None if pushes else task.target
            why = _why_replan(push, object_xy, done, options, report, last, target)
            at_target = float(np.linalg.norm(object_xy - task.target))
            if not why or (at_target <= options.close_enough and not pushes):
                continue
            if replans >= options.max_replans:
                return None  # the outcome tells how far it got
        replans += 1
        report.replans += 1
        report.replan_reasons.append(why)
        # The obstacles stand still: keep the ones seen before the robot's arm and the held
        # tool came over the table (the camera would take them for obstacles).
        now = PlanarTask(task.name, Circle(object_xy, OBJECT_RADIUS), task.target, task.obstacles)
        again = stages.run(
            "augmentation",
            planner.replan,
            now,
            tool,
            motion,
            plan.grasp,
            plan.orientation,
            done.T_tcp_plane or plan.T_tcp_plane,
            plan.q_grasp,
            options.nsim,
            options.seed + report.replans,
        )
        if again.plan is None:
            if not done.ok:
                return _Stuck("augmentation", f"re-plan after '{why}': {again.reason}", object_xy)
            if not pushes:
                # Nothing left to push with. Seen beyond the radius, another tool may do
                # the rest; else the object's true place decides the outcome (the camera's
                # few millimetres may have put it just over the radius).
                report.replan_reasons[-1] += f" (no new plan: {again.reason})"
                off = float(np.linalg.norm(object_xy - task.target))
                if off <= options.success_radius:
                    return None
                why = f"object seen {off:.3f} m from the target, no new plan: {again.reason}"
                return _Stuck("execution", why, object_xy, fatal=False)
            # The rest of the plan still pushes on from where the object is seen (each push
            # aims from the seen position at its planned end): carry on with it.
            report.replan_reasons[-1] += f" (no new plan: {again.reason}; the old one goes on)"
            continue
        plan = again.plan
        report.plan = plan
        pushes = split_pushes(plan.pushes, piece_m)
    return None


def _why_replan(
    push: ToolPush,
    object_xy: FloatArray,
    done: Outcome,
    options: TaskOptions,
    report: TaskReport,
    last: bool = True,
    target: FloatArray | None = None,
) -> str:
    """Why the plan must be made again after ``push`` (the object seen at ``object_xy``), ""
    when it need not; records what was seen in ``report.pushes``. Short of the ``last``
    piece of a planned push, the next piece aims from where the object is: only a slip of
    the tool asks for a new plan. After the plan's last push (``target`` given), the object
    farther than ``options.close_enough`` from the target does too."""
    off = float(np.linalg.norm(object_xy - push.object_to))
    report.pushes.append(
        {
            "expected": [float(v) for v in push.object_to],
            "seen": [float(v) for v in object_xy],
            "off_m": off,
            "slip_mm": done.slip_mm,
        }
    )
    if last and off > options.replan_distance:
        return f"object {off:.3f} m from where the plan expected it"
    if done.slip_mm > options.replan_slip_mm:
        return f"the tool slipped {done.slip_mm:.1f} mm in the hand"
    if target is not None:
        at_target = float(np.linalg.norm(object_xy - target))
        if at_target > options.close_enough:
            return f"object {at_target:.3f} m from the target"
    return ""


def _describe_task(task: PlanarTask) -> dict[str, Any]:
    return {
        "object": [float(v) for v in task.object.centre],
        "target": [float(v) for v in task.target],
        "obstacles": [[float(v) for v in o.centre] for o in task.obstacles],
    }
