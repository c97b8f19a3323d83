"""Messages of the full-robot augmentation (the tool-use pipeline's planner over the bus).

The library's own dataclasses travel as trees (:mod:`toolcog.messages.tree`): the planar
task (:class:`~toolcog.planar.task.PlanarTask`), the perceived tools
(:class:`~toolcog.tooluse.perceived_tool.PerceivedTool`), and the answers
(:class:`~toolcog.tooluse.robot_solve.ToolChoice`, ``ToolAugmentation``,
:class:`~toolcog.tooluse.hand_check.HandPlan`). These messages check the envelope (ranges,
names, unique labels); the service rebuilds and checks the trees, and rejects a bad one
with the path of the part that is wrong.

The robot the service plans for is named (``config/robots/<robot>.yaml``) with the world
it stands in: the table and rack layout and the rack's fixed boxes (its pegs), so that the
service builds the same :class:`~toolcog.tooluse.tooluse_robot.ToolUseRobot` as the
in-process pipeline. World frame (x towards the table, y left, z up), metres, radians;
times are wall-clock seconds.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal

from pydantic import Field, field_validator, model_validator

from toolcog.limits import MAX_NSIM, MAX_SEED
from toolcog.messages.augmentation import check_part_indices, new_request_id
from toolcog.messages.codec import Message, register
from toolcog.messages.sim import FixtureBox

#: Robot names are file stems of config/robots/ (never a path: an asker names, it does not
#: point the service at files).
ROBOT_NAME = r"^[A-Za-z0-9_][A-Za-z0-9_\-]*$"
#: Most fixture boxes a request may carry (the rack has a few pegs and boards).
MAX_FIXTURES = 64
#: Most tools in one request (RequestBounds.max_tools bounds it further per instance).
MAX_ROBOT_TOOLS = 64
#: The field version 2 of the robot solve messages added (a v1 request has no rack bodies).
_RACK_ADDED = frozenset({"rack"})


def _finite(values: list[float], what: str) -> list[float]:
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{what} must be finite numbers")
    return values


class _RobotProblem(Message):
    """What every robot request carries: the robot, its world, the task, the deadline."""

    robot: str = Field(
        default="olivia", pattern=ROBOT_NAME, description="Robot, config/robots/<robot>.yaml."
    )
    layout: dict[str, Any] | None = Field(
        default=None,
        description="to_tree(WorldLayout) of the table and rack; None: WorldLayout().",
    )
    fixtures: list[FixtureBox] = Field(
        default_factory=list,
        max_length=MAX_FIXTURES,
        description="The rack's fixed boxes (pegs) the robot avoids, as in the pipeline.",
    )
    task: dict[str, Any] = Field(
        description="to_tree(PlanarTask): the perceived object, target and obstacles."
    )
    motion: Literal["push", "pull"] = Field(description="What the tool does to the object.")
    request_id: str = Field(default_factory=new_request_id, min_length=1, description="Request id.")
    timeout_s: float | None = Field(
        default=None,
        gt=0,
        description="How long the asker waits [s]; the work is skipped once this long has "
        "passed since the request reached the instance. None: no deadline.",
    )

    @field_validator("fixtures")
    @classmethod
    def _unique_fixtures(cls, value: list[FixtureBox]) -> list[FixtureBox]:
        names = [f.name or f"peg{i}" for i, f in enumerate(value)]
        if len(set(names)) != len(names):
            raise ValueError(f"fixture names must be unique, got {names}")
        return value


class _Search(_RobotProblem):
    nsim: int = Field(default=400, ge=1, le=MAX_NSIM, description="MCTS simulations per tool.")
    seed: int = Field(default=0, ge=0, le=MAX_SEED, description="Seed of each tool's search.")


class _Tools(_Search):
    tools: list[dict[str, Any]] = Field(
        min_length=1,
        max_length=MAX_ROBOT_TOOLS,
        description="to_tree(PerceivedTool) of each candidate tool, in order; labels unique.",
    )
    method: Literal["mcts", "exhaustive"] = Field(default="mcts", description="The search.")
    rack: list[dict[str, Any]] = Field(
        default_factory=list,
        max_length=MAX_ROBOT_TOOLS,
        description="to_tree(RackBody) of every object seen on the rack: each tool's pick "
        "keeps clear of the others (v2; empty: none known).",
    )

    @model_validator(mode="after")
    def _unique_labels(self) -> _Tools:
        labels = [tool.get("label") for tool in self.tools]
        if not all(isinstance(label, str) and label for label in labels):
            raise ValueError("every tool needs a non-empty string label")
        repeated = sorted({str(x) for x in labels if labels.count(x) > 1})
        if repeated:
            raise ValueError(f"tool labels must be unique, repeated: {repeated}")
        return self


@register
class RobotSolveRequest(_Tools):
    """Query on ``…/augmentation/robot/solve``: choose among the perceived tools
    (:func:`~toolcog.tooluse.robot_solve.choose_tool`).

    Every tool is searched with the request's method, nsim and seed wherever it runs, so
    the choice does not depend on how the tools are split across instances.
    """

    MESSAGE_TYPE: ClassVar[str] = "RobotSolveRequest"
    MESSAGE_VERSION: ClassVar[int] = 2
    READS_OLDER: ClassVar[dict[int, frozenset[str]]] = {1: _RACK_ADDED}

    split: bool = Field(default=True, description="Whether tools may go to other instances.")


@register
class RobotSolvePart(_Tools):
    """Query on ``…/augmentation/robot/part/<instance>``: a share of a split solve."""

    MESSAGE_TYPE: ClassVar[str] = "RobotSolvePart"
    MESSAGE_VERSION: ClassVar[int] = 2
    READS_OLDER: ClassVar[dict[int, frozenset[str]]] = {1: _RACK_ADDED}

    indices: list[int] = Field(description="Position of each tool in the original request.")

    @model_validator(mode="after")
    def _indices_match_tools(self) -> RobotSolvePart:
        check_part_indices(self.indices, len(self.tools))
        return self


@register
class RobotToolResult(Message):
    """One tool's search (:func:`~toolcog.tooluse.robot_solve.solve_tool`)."""

    MESSAGE_TYPE: ClassVar[str] = "RobotToolResult"
    MESSAGE_VERSION: ClassVar[int] = 1

    index: int = Field(ge=0, description="Position of the tool in the request.")
    tool: str = Field(description="The tool's label.")
    instance: str = Field(description="Instance that searched it.")
    augmentation: dict[str, Any] = Field(description="to_tree(ToolAugmentation).")
    solve_s: float = Field(ge=0, description="Wall time of the search there [s].")


@register
class RobotPartReply(Message):
    """Answer to a RobotSolvePart: the results of its tools."""

    MESSAGE_TYPE: ClassVar[str] = "RobotPartReply"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str = Field(description="Id of the request the part belongs to.")
    instance: str = Field(description="Instance that searched the part.")
    results: list[RobotToolResult] = Field(description="One result per tool of the part.")
    elapsed_s: float = Field(ge=0, description="Wall time of the part there [s].")


@register
class RobotChoiceReply(Message):
    """Answer to a RobotSolveRequest: the ToolChoice one instance gives for these seeds."""

    MESSAGE_TYPE: ClassVar[str] = "RobotChoiceReply"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str = Field(description="Id of the request answered.")
    choice: dict[str, Any] = Field(description="to_tree(ToolChoice).")
    solved_by: list[str] = Field(description="Instance that searched each tool, in order.")
    solve_s: list[float] = Field(description="Wall time of each tool's search [s], in order.")
    coordinator: str = Field(description="Instance that received the request and merged it.")
    elapsed_s: float = Field(ge=0, description="Wall time from receipt to answer [s].")


@register
class HandRequest(_RobotProblem):
    """Query on ``…/augmentation/robot/hand``: can the bare hand do the task
    (:func:`~toolcog.tooluse.hand_check.plan_by_hand`)?"""

    MESSAGE_TYPE: ClassVar[str] = "HandRequest"
    MESSAGE_VERSION: ClassVar[int] = 1


class _Answer(Message):
    """What every answer of one instance carries: the request, who answered, how long."""

    request_id: str = Field(description="Id of the request answered.")
    instance: str = Field(description="Instance that answered.")
    elapsed_s: float = Field(ge=0, description="Wall time from receipt to answer [s].")


@register
class HandReply(_Answer):
    """Answer to a HandRequest."""

    MESSAGE_TYPE: ClassVar[str] = "HandReply"
    MESSAGE_VERSION: ClassVar[int] = 1

    plan: dict[str, Any] = Field(description="to_tree(HandPlan).")


@register
class ReplanRequest(_Search):
    """Query on ``…/augmentation/robot/replan``: new push points for the tool in the hand
    (:func:`~toolcog.tooluse.replan.replan_held`)."""

    MESSAGE_TYPE: ClassVar[str] = "ReplanRequest"
    MESSAGE_VERSION: ClassVar[int] = 1

    tool: dict[str, Any] = Field(description="to_tree(PerceivedTool) of the held tool.")
    grasp: int = Field(ge=0, description="The grasp candidate it was taken with.")
    orientation: Literal[0, 1] = Field(description="1: the TCP turned by pi about its approach.")
    T_tcp_plane: dict[str, Any] = Field(description="to_tree(SE3): the tool's plane in the hand.")
    q_grasp: dict[str, Any] = Field(description="to_tree of the (n,) planning joints at grasp.")


@register
class ReplanReply(_Answer):
    """Answer to a ReplanRequest."""

    MESSAGE_TYPE: ClassVar[str] = "ReplanReply"
    MESSAGE_VERSION: ClassVar[int] = 1

    augmentation: dict[str, Any] = Field(description="to_tree(ToolAugmentation).")


@register
class RobotPlan(Message):
    """Every full-robot plan answered, published on ``…/augmentation/plan`` (beside the
    planar service's Plan): what was planned, for whom, and the plan itself."""

    MESSAGE_TYPE: ClassVar[str] = "RobotPlan"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str = Field(description="Id of the request answered.")
    kind: Literal["choice", "hand", "replan"] = Field(
        description="choice: a tool chosen; hand: the bare-hand check; replan: the held tool."
    )
    instance: str = Field(description="Instance that answered (the coordinator of a split).")
    feasible: bool = Field(description="Whether a plan was found.")
    reason: str = Field(description="Why not, when infeasible (the hand's route when feasible).")
    tool: str | None = Field(description="Label of the tool used; None for the hand.")
    plan: dict[str, Any] | None = Field(
        description="to_tree(ToolPlan) (choice, replan) or to_tree(HandPlan) (hand); None when "
        "no tool plan was found."
    )
    elapsed_s: float = Field(ge=0, description="Wall time from receipt to answer [s].")
