"""The executor service: the task's actions planned (OMPL), timed (Ruckig) and checked here,
run by the sim's robot over the bus.

Input (queryable): ``…/executor/do``, an :class:`~toolcog.messages.executor.ExecutorAction`
(by hand, grasp, push with the held tool, put the held tool back on the rack, rise out of
the camera's view), answered with an :class:`~toolcog.messages.executor.ExecutorOutcome`
holding the action's :class:`~toolcog.tooluse.pipeline.Outcome`. One action at a time: another that comes
meanwhile is refused (the asker waits for its answer).

Output: ``…/executor/status`` (:class:`~toolcog.messages.executor.ExecutorStatus`): the
action started, each robot command it sends, and its outcome with the reason.

Each action first asks the sim which scene is loaded (``…/sim/scene``, empty payload); for
a new scene it builds a :class:`~toolcog.motion.picker.Picker` over a
:class:`~toolcog_services.robot_io_remote.RemoteRobotIO` for the scene's robot, layout and
rack fixtures, and the :class:`~toolcog.tooluse.task_actions.TaskActions` doing the task's
actions (which keep the held tool from the grasp to the pushes). Every query to the sim
has a timeout: a sim that stops answering ends the action with an outcome saying so.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.messages import MessageError, encode
from toolcog.messages.codec import Message
from toolcog.messages.executor import (
    ActionInputs,
    ExecutorAction,
    ExecutorOutcome,
    ExecutorStatus,
    action_inputs,
)
from toolcog.messages.sim import planning_boxes
from toolcog.messages.tree import from_tree, to_tree
from toolcog.motion.picker import Picker
from toolcog.motion.planning_scene import Primitive, tabletop_obstacles
from toolcog.perception.rack import SeenObject
from toolcog.tooluse.pipeline import Outcome
from toolcog.tooluse.task_actions import TaskActions
from toolcog_services.ask import ServiceError
from toolcog_services.node import Rejected, ServiceNode
from toolcog_services.robot_io_remote import RemoteRobotIO, RobotIOError
from toolcog_services.sim.client import scene_info, truth

SERVICE = "executor"
M = TypeVar("M", bound=Message)


@dataclass(frozen=True)
class ExecutorTimeouts:
    """How long the executor waits for the sim.

    Fields:
        query_s: any answer [s] (a scene description, the truth, a robot reading).
        slowdown: a robot command's wait grows by this many seconds per simulated second it
            commands (the sim may run slower than real time).
    """

    query_s: float = 10.0
    slowdown: float = 5.0

    def __post_init__(self) -> None:
        if not (self.query_s > 0 and self.slowdown >= 0):
            raise ToolcogError(
                f"executor timeouts must be > 0 (query_s) and >= 0 (slowdown), got {self}"
            )


@dataclass
class _Scene:
    """What the executor built for one loaded scene of the sim."""

    scene_id: str
    io: RemoteRobotIO
    actions: TaskActions


class ExecutorService:
    """The executor on ``node``: answers ``…/executor/do``, publishes ``…/executor/status``."""

    def __init__(self, node: ServiceNode, timeouts: ExecutorTimeouts | None = None) -> None:
        self.node, self.keys, self.bus = node, node.keys, node.bus
        self.timeouts = timeouts or ExecutorTimeouts()
        self._busy = threading.Lock()
        self._scene: _Scene | None = None
        self._action: ExecutorAction | None = None  # the one being done, for its progress

    def declare(self) -> None:
        self.node.answer(self.keys.executor_do, self._do_answer, threaded=True)
        self.node.publishes(self.keys.executor_status)

    # -- the action ---------------------------------------------------------------------------
    def _do_answer(self, payload: bytes) -> bytes:
        action = self.node.read(payload, ExecutorAction)
        try:
            inputs = action_inputs(action)
        except MessageError as error:
            raise Rejected(str(error), action.request_id) from error
        if not self._busy.acquire(blocking=False):
            raise Rejected("the executor is doing another action", action.request_id)
        try:
            return encode(self.do(action, inputs))
        finally:
            self._busy.release()

    def do(self, action: ExecutorAction, inputs: ActionInputs) -> ExecutorOutcome:
        """Do ``action`` (its library values ``inputs``) in the sim's loaded scene."""
        started = time.perf_counter()
        self._action = action
        self._status(action, "started", f"{action.kind} started")
        scene: _Scene | None = None
        try:
            scene = self._current_scene()
            if action.scene_id is not None and action.scene_id != scene.scene_id:
                outcome = Outcome(
                    False,
                    f"the sim has scene {scene.scene_id} loaded, not {action.scene_id}",
                    "execution",
                )
            else:
                outcome = self._run(scene.actions, action, inputs)
        except (RobotIOError, ServiceError) as error:
            outcome = Outcome(False, f"sim: {error}", "execution")
        finally:
            self._action = None
        robot = scene.io.round_trips if scene is not None else {}
        result = ExecutorOutcome(
            request_id=action.request_id,
            kind=action.kind,
            scene_id=scene.scene_id if scene is not None else None,
            outcome=to_tree(outcome),
            wall_s=time.perf_counter() - started,
            robot_s=sum(total for _, total in robot.values()),
            robot_queries=sum(count for count, _ in robot.values()),
        )
        if scene is not None:
            scene.io.round_trips = {}
        text = "done" if outcome.ok else f"failed ({outcome.stage}): {outcome.reason}"
        self._status(action, "outcome", f"{action.kind} {text}", outcome)
        return result

    def _run(self, actions: TaskActions, action: ExecutorAction, inputs: ActionInputs) -> Outcome:
        actions.rng = np.random.default_rng(action.seed)
        if action.kind == "rise":
            assert action.height_m is not None
            return actions.rise(action.height_m)
        if action.kind == "by_hand":
            assert inputs.hand_plan is not None
            return actions.do_by_hand(inputs.hand_plan, inputs.obstacles)
        if action.kind == "put_back":
            assert inputs.tool is not None and inputs.object_xy is not None
            return actions.put_back(inputs.tool, inputs.object_xy, inputs.obstacles)
        assert inputs.tool is not None and inputs.tool_plan is not None
        if action.kind == "grasp":
            actions.body_of = self._body_finder(action, inputs.seen)
            return actions.grasp(inputs.tool, inputs.tool_plan, inputs.seen)
        assert inputs.push is not None and inputs.object_xy is not None
        return actions.push_with_tool(
            inputs.tool, inputs.tool_plan, inputs.push, inputs.object_xy, inputs.obstacles
        )

    def _body_finder(
        self, action: ExecutorAction, seen: Sequence[SeenObject]
    ) -> Callable[[str], str | None]:
        """``body_of(label)``: the action's ``body`` when given, else the sim's truth of the
        rack object nearest the label's seen points (the in-process ``truth_name``)."""
        centres = {s.label: s.points.mean(axis=0) for s in seen}

        def body_of(label: str) -> str | None:
            if action.body is not None:
                return action.body
            if label not in centres:
                return None
            found = truth(self.bus, self.keys, {label: centres[label]}, self.timeouts.query_s)
            return found.names.get(label)

        return body_of

    # -- the scene ----------------------------------------------------------------------------
    def _current_scene(self) -> _Scene:
        """The picker and actions of the scene the sim has loaded (built when it is new)."""
        info = scene_info(self.bus, self.keys, self.timeouts.query_s)
        if self._scene is not None and self._scene.scene_id == info.scene_id:
            return self._scene
        self._scene = None  # a new scene: nothing is held in it
        try:
            layout: WorldLayout = from_tree(WorldLayout, info.layout, "layout")
            config = load_robot_config(info.robot)
        except ToolcogError as error:
            raise ServiceError(self.keys.sim_scene, f"scene {info.scene_id}: {error}") from error
        io = RemoteRobotIO(
            self.bus,
            self.keys,
            self.timeouts.query_s,
            self.timeouts.slowdown,
            on_command=self._on_command,
        )
        picker = Picker(io, config, tabletop_obstacles(layout))
        fixtures: list[Primitive] = list(planning_boxes(info.fixtures))
        actions = TaskActions(picker, layout, np.random.default_rng(0), fixtures, lambda _l: None)
        self._scene = _Scene(info.scene_id, io, actions)
        return self._scene

    # -- status -------------------------------------------------------------------------------
    def _on_command(self, op: str, commanded_s: float) -> None:
        action = self._action
        if action is not None:
            what = f"{op} ({commanded_s:.2f} s)" if commanded_s else op
            self._status(action, "progress", f"{action.kind}: robot {what}")

    def _status(
        self, action: ExecutorAction, phase: str, text: str, outcome: Outcome | None = None
    ) -> None:
        self.node.publish(
            self.keys.executor_status,
            ExecutorStatus(
                request_id=action.request_id,
                kind=action.kind,
                phase=phase,  # type: ignore[arg-type]
                text=text,
                ok=None if outcome is None else outcome.ok,
                reason="" if outcome is None else outcome.reason,
                stage=None if outcome is None or outcome.ok else outcome.stage,
                stamp_s=time.time(),
            ),
        )
