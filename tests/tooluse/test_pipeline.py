"""The Sec. 4.6 pipeline against a scripted world: real perception of synthetic rack clouds,
the real bare-hand check and full-robot augmentation; the world only moves the object as
told (or short of it) instead of simulating physics. SAPIEN runs it in test_task_command."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pytest
import trimesh

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.layout import WorldLayout
from toolcog.objects.library import make_object
from toolcog.perception.rack import SeenObject
from toolcog.perception.template import example_template_sets
from toolcog.planar.task import Circle
from toolcog.sim.object_scene import R_RACK_OBJECT
from toolcog.tooluse.hand_check import HandPlan
from toolcog.tooluse.perceive_tools import TablePerception
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.pipeline import Outcome, TaskOptions, TaskReport, run_task
from toolcog.tooluse.planner import LocalPlanner
from toolcog.tooluse.robot_solve import ToolChoice, ToolPlan, ToolPush
from toolcog.tooluse.scene import Scene
from toolcog.tooluse.tooluse_robot import ToolUseRobot

VIEWPOINT = np.array([0.15, -0.3, 1.3])  # the rack cameras' side of the board


def rack_cloud(name: str, centre: Sequence[float], rng: np.random.Generator) -> FloatArray:
    """Points of library object ``name`` hung flat on the rack at ``centre`` that face the
    rack cameras, 1 mm noise (a single-view stand-in for the rendered views)."""
    obj = make_object(name)
    points, faces = trimesh.sample.sample_surface(obj.mesh, 15000, seed=0)
    T = SE3(R_RACK_OBJECT, np.asarray(centre) - R_RACK_OBJECT @ obj.mesh.bounds.mean(axis=0))
    world = T.apply(points)
    normals = obj.mesh.face_normals[faces] @ R_RACK_OBJECT.T
    front = np.einsum("ij,ij->i", normals, VIEWPOINT - world) > 0
    return world[front] + rng.normal(scale=0.001, size=world[front].shape)


@dataclass
class ScriptedWorld:
    """Sees what it was given; a push moves the object ``reach`` of the way asked."""

    object_xy: FloatArray
    target_xy: FloatArray
    rack: tuple[str, ...]
    reach: float = 1.0
    log: list[str] = field(default_factory=list)

    def see_table(self) -> TablePerception:
        return TablePerception(
            self.object_xy.copy(), self.target_xy.copy(), np.zeros((0, 2)), np.zeros(0), 0.72, 0.1
        )

    def see_object(self) -> FloatArray:
        return self.object_xy.copy()

    def see_rack(self) -> list[SeenObject]:
        rng = np.random.default_rng(0)
        return [
            SeenObject(
                f"rack{i}", rack_cloud(n, (0.15, -1.04, 1.3 - 0.2 * i), rng), None, VIEWPOINT
            )
            for i, n in enumerate(self.rack)
        ]

    def do_by_hand(self, plan: HandPlan, obstacles: Sequence[Circle]) -> Outcome:
        self.log.append("hand")
        self.object_xy = np.asarray(plan.pushes[-1].object_to, dtype=float)
        return Outcome(True)

    def grasp(self, tool: PerceivedTool, plan: ToolPlan) -> Outcome:
        self.log.append(f"grasp {tool.label}")
        return Outcome(True)

    def push_with_tool(
        self,
        tool: PerceivedTool,
        plan: ToolPlan,
        push: ToolPush,
        object_xy: FloatArray,
        obstacles: Sequence[Circle],
    ) -> Outcome:
        self.log.append("push")
        self.object_xy = object_xy + self.reach * (np.asarray(push.object_to) - object_xy)
        return Outcome(True)

    def put_back(
        self, tool: PerceivedTool, object_xy: FloatArray, obstacles: Sequence[Circle]
    ) -> Outcome:
        self.log.append(f"put back {tool.label}")
        return Outcome(True)

    def snapshot(self, label: str) -> None:
        pass

    def object_to_target(self) -> float:
        return float(np.linalg.norm(self.object_xy - self.target_xy))

    def truth_name(self, label: str) -> str | None:
        return self.rack[int(label.removeprefix("rack"))]


TEMPLATES = {
    "push": list(example_template_sets()["push-forward"]),
    "pull": list(example_template_sets()["pull-back"]),
}
OPTIONS = TaskOptions(nsim=200, seed=0)


def scene(obj: tuple[float, float], target: tuple[float, float], rack: tuple[str, ...]) -> Scene:
    return Scene("test", np.array(obj), np.array(target), np.zeros((0, 2)), rack)


def run(
    sc: Scene, robot: ToolUseRobot, reach: float = 1.0, **options: object
) -> tuple[TaskReport, ScriptedWorld]:
    world = ScriptedWorld(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack, reach)
    opts = TaskOptions(**{**OPTIONS.__dict__, **options})  # type: ignore[arg-type]
    return run_task(sc, world, LocalPlanner(robot, TEMPLATES), opts), world


@pytest.fixture(scope="module")
def robot() -> ToolUseRobot:
    return ToolUseRobot.load("olivia", WorldLayout())


S2_TRIAL1 = ((0.89, 0.16), (0.94, -0.09))


@pytest.fixture(scope="module")
def s2(robot: ToolUseRobot) -> tuple[TaskReport, ScriptedWorld]:
    return run(scene(*S2_TRIAL1, ("mug", "l_tool")), robot)


def test_out_of_reach_the_robot_takes_the_l_tool_and_succeeds(s2) -> None:
    report, world = s2
    assert report.hand_feasible is False
    assert report.success and report.failure_stage is None
    assert report.tool == "l_tool" and world.log[0] == "grasp rack1"
    assert report.final_distance_m is not None and report.final_distance_m < 0.02
    assert set(report.stages) >= {"perception", "augmentation", "grasp", "execution"}
    assert report.to_json()["tool"] == "l_tool"


def test_same_seed_same_plan(robot: ToolUseRobot, s2) -> None:
    again, _ = run(scene(*S2_TRIAL1, ("mug", "l_tool")), robot)
    assert again.plan is not None and s2[0].plan is not None
    assert again.plan.to_dict() == s2[0].plan.to_dict()


def test_within_the_hands_reach_no_tool_is_used(robot: ToolUseRobot) -> None:
    report, world = run(scene((0.45, -0.25), (0.55, -0.25), ("l_tool",)), robot)
    assert report.hand_feasible, report.hand_reason
    assert report.success and report.tool is None and world.log == ["hand"]


def test_unreachable_target_no_tool_can_do_this(robot: ToolUseRobot) -> None:
    report, world = run(scene((1.25, 0.8), (1.3, 0.9), ("l_tool",)), robot)
    assert not report.success and report.failure_stage == "augmentation"
    assert "no tool can do this" in report.reason
    assert world.log == []


def test_without_the_l_tool_another_tool_or_none(robot: ToolUseRobot) -> None:
    report, _ = run(scene(*S2_TRIAL1, ("mug", "bottle")), robot)
    assert not report.success and report.failure_stage == "augmentation"
    assert report.tool is None


def test_closed_loop_replans_when_the_object_falls_short(robot: ToolUseRobot) -> None:
    closed, world = run(scene(*S2_TRIAL1, ("mug", "l_tool")), robot, reach=0.7)
    assert closed.replans >= 1 and "from where the plan expected it" in closed.replan_reasons[0]
    assert closed.success, closed.reason
    assert world.log.count("grasp rack1") == 1  # re-planned with the tool in the hand
    open_loop, _ = run(scene(*S2_TRIAL1, ("mug", "l_tool")), robot, reach=0.7, closed_loop=False)
    assert open_loop.replans == 0 and not open_loop.success
    assert open_loop.failure_stage == "execution"


def test_a_long_push_is_done_in_pieces_each_aimed_from_where_the_object_is(
    robot: ToolUseRobot,
) -> None:
    """S2 trial 1's push of 25 cm in pieces of at most 12 cm; each falls 10% short, the next
    aims from where the object is seen, and only the last piece's shortfall is left (no
    re-plan in between); whole, the one push leaves 2.5 cm and is re-planned."""
    pieces, world = run(scene(*S2_TRIAL1, ("mug", "l_tool")), robot, reach=0.9)
    assert pieces.plan is not None and len(pieces.plan.pushes) == 1
    assert world.log.count("push") == 3 and pieces.replans == 0
    assert pieces.success, pieces.reason
    whole, world = run(scene(*S2_TRIAL1, ("mug", "l_tool")), robot, reach=0.9, max_push_m=None)
    assert world.log.count("push") >= 2 and whole.replans >= 1


class BlindRack(ScriptedWorld):
    """Sees the table, but its rack camera answers nothing (a service gone)."""

    def see_rack(self) -> list[SeenObject]:
        raise ToolcogError("no frame of camera(s) rack came within 30 s")


def test_a_world_that_cannot_answer_ends_the_task_in_its_stage(robot: ToolUseRobot) -> None:
    sc = scene(*S2_TRIAL1, ("l_tool",))
    world = BlindRack(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack)
    report = run_task(sc, world, LocalPlanner(robot, TEMPLATES), OPTIONS)
    assert report.success is False and report.failure_stage == "perception"
    assert "rack came within 30 s" in report.reason
    assert report.final_distance_m is not None and report.final_distance_m > 0.2


POST = (0.915, 0.035)  # half way from S2 trial 1's object to its target


@dataclass
class PostedWorld(ScriptedWorld):
    """A scripted world with obstacles on the table."""

    obstacles: tuple[tuple[float, float], ...] = ()

    def see_table(self) -> TablePerception:
        seen = super().see_table()
        xy = np.array(self.obstacles, dtype=float).reshape(-1, 2)
        return TablePerception(
            seen.object_xy, seen.target_xy, xy, np.full(len(xy), 0.02), 0.72, 0.1
        )


class NoReplans(LocalPlanner):
    """Plans as LocalPlanner, but a re-plan never finds anything."""

    def replan(self, task, tool, motion, grasp, orientation, T_tcp_plane, q_grasp, nsim, seed):  # type: ignore[no-untyped-def, override]
        found = super().replan(
            task, tool, motion, grasp, orientation, T_tcp_plane, q_grasp, nsim, seed
        )
        return dataclasses.replace(found, feasible=False, plan=None, reason="nothing (test)")


def test_a_failed_replan_with_pushes_to_do_carries_on_with_the_plan(robot: ToolUseRobot) -> None:
    """Table S2 trial 1 with an obstacle on the way (two pushes through a via point); the
    first push falls 30% short, the re-plan finds nothing, and the second push of the plan,
    aimed from where the object is seen, still takes it to the target."""
    world = PostedWorld(
        np.array(S2_TRIAL1[0]), np.array(S2_TRIAL1[1]), ("mug", "l_tool"), obstacles=(POST,)
    )
    pushes: list[int] = []
    push = world.push_with_tool

    def short_first(*args: object) -> Outcome:
        pushes.append(1)
        world.reach = 0.7 if len(pushes) == 1 else 1.0
        return push(*args)  # type: ignore[arg-type]

    world.push_with_tool = short_first  # type: ignore[method-assign]
    sc = Scene(
        "posted", world.object_xy.copy(), world.target_xy.copy(), np.array([POST]), world.rack
    )
    whole = TaskOptions(nsim=800, seed=0, max_push_m=None)  # two pushes, not their pieces
    report = run_task(sc, world, NoReplans(robot, TEMPLATES), whole)
    assert report.plan is not None and len(report.plan.pushes) == 2, report.reason
    assert report.replans == 1 and "the old one goes on" in report.replan_reasons[0]
    assert len(pushes) == 2
    assert report.success, report.reason


class OffsetCamera(ScriptedWorld):
    """A scripted world whose table camera sees the object 2.5 cm off (+x) its true place."""

    def see_object(self) -> FloatArray:
        return self.object_xy + np.array([0.025, 0.0])


def test_a_failed_replan_after_the_last_push_leaves_the_outcome_to_the_object(
    robot: ToolUseRobot,
) -> None:
    """The last push takes the object to the target, the camera sees it 2.5 cm off, and the
    re-plan finds nothing: the task ends there, a success by the object's true place (the
    re-plan's reason kept), not a failure of the augmentation."""
    sc = scene(*S2_TRIAL1, ("mug", "l_tool"))
    world = OffsetCamera(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack)
    whole = TaskOptions(nsim=200, seed=0, max_push_m=None)
    report = run_task(sc, world, NoReplans(robot, TEMPLATES), whole)
    assert report.replans == 1 and "no new plan: nothing (test)" in report.replan_reasons[0]
    assert report.failure_stage is None and report.success, report.reason
    # the same 2.5 cm off in truth is a failure of the outcome, not of the augmentation
    world = ScriptedWorld(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack, reach=0.9)
    report = run_task(sc, world, NoReplans(robot, TEMPLATES), whole)
    assert report.replans == 1 and report.failure_stage == "execution", report.reason
    assert "away" in report.reason


def test_an_object_seen_off_the_target_after_the_last_push_is_given_to_another_tool(
    robot: ToolUseRobot,
) -> None:
    """Two L tools; the camera sees the object 2.5 cm off after every push, and no re-plan
    helps: the first L is put back and the other one takes the object on from where it is
    seen. With no other tool left, the object's true place decides the outcome."""
    sc = scene(*S2_TRIAL1, ("mug", "l_tool", "l_tool"))
    world = OffsetCamera(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack)
    whole = TaskOptions(nsim=200, seed=0, max_push_m=None)
    report = run_task(sc, world, NoReplans(robot, TEMPLATES), whole)
    (switch,) = report.tool_switches
    assert "seen 0.025 m from the target, no new plan" in switch["why"]
    assert report.tool_label != switch["label"] and report.replans == 2
    assert report.failure_stage in (None, "execution"), report.reason


@dataclass
class SeenOff(ScriptedWorld):
    """A scripted world whose table camera sees the object ``off`` [m] (+x) its true place."""

    off: float = 0.0

    def see_object(self) -> FloatArray:
        return self.object_xy + np.array([self.off, 0.0])


def test_an_object_seen_near_the_edge_of_the_radius_is_aimed_again(robot: ToolUseRobot) -> None:
    """The last push ends at the target and the camera sees the object 1.7 cm off: inside
    the 2 cm, but within the camera's error of its edge, so a re-plan is asked for; 1 cm off
    is close enough."""
    sc = scene(*S2_TRIAL1, ("mug", "l_tool"))
    reports = {}
    for off in (0.017, 0.01):
        world = SeenOff(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack, off=off)
        reports[off] = run_task(sc, world, NoReplans(robot, TEMPLATES), OPTIONS)
        assert reports[off].success, reports[off].reason  # the object is at the target
    assert reports[0.017].replans == 1
    assert reports[0.017].replan_reasons[0].startswith("object 0.017 m from the target")
    assert reports[0.01].replans == 0
    with pytest.raises(ToolcogError, match="aim_margin must lie in"):
        TaskOptions(aim_margin=0.02)


@dataclass
class FirstPushUnreachable(ScriptedWorld):
    """Finds no motion to the start of its first push; then pushes as told."""

    tries: int = 0

    def push_with_tool(
        self,
        tool: PerceivedTool,
        plan: ToolPlan,
        push: ToolPush,
        object_xy: FloatArray,
        obstacles: Sequence[Circle],
    ) -> Outcome:
        self.tries += 1
        if self.tries == 1:
            return Outcome(False, "no collision-free IK path down to the push's start", "planning")
        return super().push_with_tool(tool, plan, push, object_xy, obstacles)


def test_a_push_that_cannot_be_started_is_planned_again(robot: ToolUseRobot) -> None:
    """The first push finds no motion to its start (the tool a few millimetres elsewhere in
    the hand than planned): the pipeline re-plans with the tool in the hand, and the new
    plan's push takes the object to the target; with no re-plans allowed it fails there."""
    for max_replans, succeeds in ((2, True), (0, False)):
        sc = scene(*S2_TRIAL1, ("mug", "l_tool"))
        world = FirstPushUnreachable(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack)
        options = TaskOptions(nsim=200, seed=0, max_replans=max_replans)
        report = run_task(sc, world, LocalPlanner(robot, TEMPLATES), options)
        assert report.success is succeeds, report.reason
        if succeeds:
            assert report.replans == 1 and "could not be started" in report.replan_reasons[0]
            assert world.log.count("grasp rack1") == 1  # the tool stayed in the hand
        else:
            assert report.failure_stage == "planning" and world.tries == 1


@dataclass
class FirstToolStuck(ScriptedWorld):
    """Finds no motion to any push's start with the first tool it grasps; pushes as told
    with any other."""

    first: str | None = None

    def grasp(self, tool: PerceivedTool, plan: ToolPlan) -> Outcome:
        self.first = self.first or tool.label
        return super().grasp(tool, plan)

    def push_with_tool(
        self,
        tool: PerceivedTool,
        plan: ToolPlan,
        push: ToolPush,
        object_xy: FloatArray,
        obstacles: Sequence[Circle],
    ) -> Outcome:
        if tool.label == self.first:
            self.log.append("stuck")
            return Outcome(False, "no collision-free IK path down to the push's start", "planning")
        return super().push_with_tool(tool, plan, push, object_xy, obstacles)


def test_a_tool_that_cannot_go_on_is_put_back_for_another(robot: ToolUseRobot) -> None:
    """Two L tools on the rack; with the first one taken no push can be started and no
    re-plan helps: it is put back and the other one does the task. Without switches (or
    open loop) the task ends where the first tool got stuck."""
    sc = scene(*S2_TRIAL1, ("mug", "l_tool", "l_tool"))
    world = FirstToolStuck(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack)
    report = run_task(sc, world, NoReplans(robot, TEMPLATES), OPTIONS)
    assert report.success, report.reason
    first = world.first
    other = "rack2" if first == "rack1" else "rack1"
    assert world.log[: world.log.index("push")] == [
        f"grasp {first}",
        "stuck",
        f"put back {first}",
        f"grasp {other}",
    ]
    assert report.tool_label == other and report.replans == 1
    (switch,) = report.tool_switches
    assert switch["label"] == first and "re-plan after" in switch["why"]

    for options in (
        dataclasses.replace(OPTIONS, tool_switches=0),
        dataclasses.replace(OPTIONS, closed_loop=False),
    ):
        world = FirstToolStuck(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack)
        report = run_task(sc, world, NoReplans(robot, TEMPLATES), options)
        assert report.success is False and not report.tool_switches
        assert not any(entry.startswith("put back") for entry in world.log)
        expected = "augmentation" if options.closed_loop else "planning"
        assert report.failure_stage == expected, report.reason


class OwnFacesCannot(LocalPlanner):
    """Plans as LocalPlanner, but finds nothing while a tool's pull faces lack its push
    faces (the hooks alone); records the pull masks of each search."""

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        self.searched: list[list[np.ndarray]] = []

    def choose(self, task, tools, motion, nsim, seed, rack=()):  # type: ignore[no-untyped-def, override]
        self.searched.append([t.usable("pull").copy() for t in tools])
        if any((t.usable("push") & ~t.usable("pull")).any() for t in tools):
            return ToolChoice((), None, "no tool can do this (own faces, test)")
        return super().choose(task, tools, motion, nsim, seed, rack)


def test_a_pull_no_tool_can_do_with_its_own_faces_tries_its_push_faces(
    robot: ToolUseRobot,
) -> None:
    sc = scene((0.90, -0.16), (0.76, -0.15), ("umbrella",))
    world = ScriptedWorld(sc.object_xy.copy(), sc.target_xy.copy(), sc.rack)
    planner = OwnFacesCannot(robot, TEMPLATES)
    report = run_task(sc, world, planner, OPTIONS)
    assert report.motion == "pull" and report.success, report.reason
    assert report.own_faces_reason == "no tool can do this (own faces, test)"
    assert report.to_json()["own_faces_reason"] == report.own_faces_reason
    first, second = planner.searched[:2]
    (tool,) = report.tools
    assert np.array_equal(first[0], tool.usable("pull"))
    assert np.array_equal(second[0], tool.usable("pull") | tool.usable("push"))
    # the plan taken was found with the push faces
    assert world.log[0] == "grasp rack0"
    assert report.plan is not None and all(second[0][p] for p in report.plan.points)
