"""Messages of the executor service: one action of the Sec. 4.6 task in
(:class:`ExecutorAction` on ``…/executor/do``), its outcome out (:class:`ExecutorOutcome`),
and progress on ``…/executor/status`` (:class:`ExecutorStatus`).

The library's plans travel as :func:`toolcog.messages.tree.to_tree` of their dataclasses
(:class:`~toolcog.tooluse.hand_check.HandPlan`, :class:`~toolcog.tooluse.perceived_tool.
PerceivedTool`, :class:`~toolcog.tooluse.robot_solve.ToolPlan` and ``ToolPush``,
:class:`~toolcog.planar.task.Circle`, :class:`~toolcog.perception.rack.SeenObject`, the
:class:`~toolcog.tooluse.pipeline.Outcome`); :func:`action_inputs` and :func:`outcome_of`
rebuild them. World frame [m]; wall-clock times [s].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
from pydantic import Field, FiniteFloat, model_validator

from toolcog.kinematics.poses import FloatArray
from toolcog.limits import MAX_SEED
from toolcog.messages.augmentation import new_request_id
from toolcog.messages.codec import Message, register
from toolcog.messages.tree import from_tree, to_tree

if TYPE_CHECKING:  # the library's classes are imported on use: a worker without the
    # perception and simulation extras reads these messages too
    from toolcog.perception.rack import SeenObject
    from toolcog.planar.task import Circle
    from toolcog.tooluse.hand_check import HandPlan
    from toolcog.tooluse.perceived_tool import PerceivedTool
    from toolcog.tooluse.pipeline import Outcome
    from toolcog.tooluse.robot_solve import ToolPlan, ToolPush

ActionKind = Literal["by_hand", "grasp", "push", "put_back", "rise"]
#: What each kind of action must carry.
_NEEDS: dict[str, tuple[str, ...]] = {
    "by_hand": ("hand_plan",),
    "grasp": ("tool", "tool_plan"),
    "push": ("tool", "tool_plan", "push", "object_xy"),
    "put_back": ("tool", "object_xy"),
    "rise": ("height_m",),
}
#: seen objects of one action (a rack holds a handful).
MAX_SEEN = 64
#: perceived obstacles of one action.
MAX_OBSTACLES = 64


@register
class ExecutorAction(Message):
    """Query on ``…/executor/do``: one action of the task, done in the sim's loaded scene.

    ``by_hand``: the bare hand's pushes of ``hand_plan`` among ``obstacles``; ``grasp``:
    take ``tool`` from the rack with ``tool_plan``'s grasp, every object ``seen`` on the
    rack an obstacle of the way there; ``push``: one ``push`` of ``tool_plan`` with the held
    tool among ``obstacles``, the object seen at ``object_xy``; ``put_back``: put the held
    ``tool`` back on the rack where it was taken from, clear of the object seen at
    ``object_xy`` and the ``obstacles``; ``rise``: the hand (and the held tool) straight up
    by ``height_m`` (e.g. out of the table camera's view).
    """

    MESSAGE_TYPE: ClassVar[str] = "ExecutorAction"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str = Field(default_factory=new_request_id, min_length=1, description="Id.")
    kind: ActionKind = Field(description="by_hand | grasp | push | put_back | rise.")
    scene_id: str | None = Field(
        default=None,
        description="The sim scene the action was planned in: refused when the sim has "
        "another loaded. None: whatever the sim has loaded.",
    )
    hand_plan: dict[str, Any] | None = Field(default=None, description="HandPlan (by_hand).")
    tool: dict[str, Any] | None = Field(
        default=None, description="PerceivedTool (grasp, push, put_back)."
    )
    tool_plan: dict[str, Any] | None = Field(default=None, description="ToolPlan (grasp, push).")
    push: dict[str, Any] | None = Field(default=None, description="ToolPush (push).")
    object_xy: tuple[FiniteFloat, FiniteFloat] | None = Field(
        default=None, description="Where the object is seen (push, put_back) [m]."
    )
    obstacles: list[dict[str, Any]] = Field(
        default_factory=list, max_length=MAX_OBSTACLES, description="Circle each (perceived)."
    )
    seen: list[dict[str, Any]] = Field(
        default_factory=list, max_length=MAX_SEEN, description="SeenObject each (grasp)."
    )
    body: str | None = Field(
        default=None,
        description="grasp: the sim's name of the tool's body; None: the executor asks the "
        "sim's truth for the rack object nearest the seen tool (the in-process pipeline's "
        "truth_name).",
    )
    height_m: float | None = Field(default=None, gt=0, le=1.0, description="rise: how far [m].")
    seed: int = Field(default=0, ge=0, le=MAX_SEED, description="Seed of the IK restarts.")

    @model_validator(mode="after")
    def _carries_what_its_kind_needs(self) -> ExecutorAction:
        missing = [name for name in _NEEDS[self.kind] if getattr(self, name) is None]
        if missing:
            raise ValueError(f"a {self.kind} action needs {', '.join(missing)}")
        return self


@dataclass(frozen=True)
class ActionInputs:
    """An action's library values (those its kind does not use are None or empty)."""

    hand_plan: HandPlan | None
    tool: PerceivedTool | None
    tool_plan: ToolPlan | None
    push: ToolPush | None
    object_xy: FloatArray | None
    obstacles: tuple[Circle, ...]
    seen: tuple[SeenObject, ...]


def action_inputs(action: ExecutorAction) -> ActionInputs:
    """The library values of ``action``; MessageError naming the part that is wrong."""
    from toolcog.perception.rack import SeenObject
    from toolcog.planar.task import Circle
    from toolcog.tooluse.hand_check import HandPlan
    from toolcog.tooluse.perceived_tool import PerceivedTool
    from toolcog.tooluse.robot_solve import ToolPlan, ToolPush

    def tree(cls: type[Any], value: Any, name: str) -> Any:
        return None if value is None else from_tree(cls, value, name)

    return ActionInputs(
        hand_plan=tree(HandPlan, action.hand_plan, "hand_plan"),
        tool=tree(PerceivedTool, action.tool, "tool"),
        tool_plan=tree(ToolPlan, action.tool_plan, "tool_plan"),
        push=tree(ToolPush, action.push, "push"),
        object_xy=None if action.object_xy is None else np.array(action.object_xy, dtype=float),
        obstacles=tuple(
            from_tree(Circle, o, f"obstacles[{i}]") for i, o in enumerate(action.obstacles)
        ),
        seen=tuple(from_tree(SeenObject, s, f"seen[{i}]") for i, s in enumerate(action.seen)),
    )


def by_hand_action(plan: HandPlan, obstacles: Sequence[Circle], **fields: Any) -> ExecutorAction:
    """The ``by_hand`` action of ``plan`` (``fields``: request_id, scene_id, seed)."""
    return ExecutorAction(
        kind="by_hand", hand_plan=to_tree(plan), obstacles=[to_tree(o) for o in obstacles], **fields
    )


def grasp_action(
    tool: PerceivedTool, plan: ToolPlan, seen: Sequence[SeenObject], **fields: Any
) -> ExecutorAction:
    """The ``grasp`` action of ``tool`` with ``plan`` (``fields``: request_id, scene_id,
    seed, body)."""
    return ExecutorAction(
        kind="grasp",
        tool=to_tree(tool),
        tool_plan=to_tree(plan),
        seen=[to_tree(s) for s in seen],
        **fields,
    )


def push_action(
    tool: PerceivedTool,
    plan: ToolPlan,
    push: ToolPush,
    object_xy: FloatArray,
    obstacles: Sequence[Circle],
    **fields: Any,
) -> ExecutorAction:
    """The ``push`` action of one push of ``plan`` (``fields``: request_id, scene_id, seed)."""
    return ExecutorAction(
        kind="push",
        tool=to_tree(tool),
        tool_plan=to_tree(plan),
        push=to_tree(push),
        object_xy=(float(object_xy[0]), float(object_xy[1])),
        obstacles=[to_tree(o) for o in obstacles],
        **fields,
    )


def put_back_action(
    tool: PerceivedTool, object_xy: FloatArray, obstacles: Sequence[Circle], **fields: Any
) -> ExecutorAction:
    """The ``put_back`` action of the held ``tool`` (``fields``: request_id, scene_id, seed)."""
    return ExecutorAction(
        kind="put_back",
        tool=to_tree(tool),
        object_xy=(float(object_xy[0]), float(object_xy[1])),
        obstacles=[to_tree(o) for o in obstacles],
        **fields,
    )


@register
class ExecutorOutcome(Message):
    """Reply of ``…/executor/do``: the action's Outcome and what it took."""

    MESSAGE_TYPE: ClassVar[str] = "ExecutorOutcome"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str = Field(description="The action's id.")
    kind: ActionKind
    scene_id: str | None = Field(description="The sim scene it was done in (None: none was).")
    outcome: dict[str, Any] = Field(description="toolcog.tooluse.pipeline.Outcome as a tree.")
    wall_s: float = Field(ge=0, description="Wall time of the action [s].")
    robot_s: float = Field(ge=0, description="Of which waiting for the robot's operations [s].")
    robot_queries: int = Field(ge=0, description="Robot operations asked.")


def outcome_of(message: ExecutorOutcome) -> Outcome:
    """The library Outcome of ``message``; MessageError when its tree is not one."""
    from toolcog.tooluse.pipeline import Outcome

    return from_tree(Outcome, message.outcome, "outcome")


@register
class ExecutorStatus(Message):
    """Published on ``…/executor/status``: an action started, its progress (each robot
    command), and its outcome with the reason."""

    MESSAGE_TYPE: ClassVar[str] = "ExecutorStatus"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str
    kind: ActionKind
    phase: Literal["started", "progress", "outcome"]
    text: str = Field(description="What happens, in words.")
    ok: bool | None = Field(default=None, description="The outcome's (phase outcome only).")
    reason: str = Field(default="", description="Why it failed (phase outcome only).")
    stage: str | None = Field(default=None, description="planning | execution | perception.")
    stamp_s: float = Field(description="Wall-clock time [s since the Unix epoch].")
