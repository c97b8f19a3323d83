"""Messages of the augmentation service: planar problems in, plans out.

A request carries the *contents* of the task and tool files (not paths), so an instance on
another machine can serve it. Utilities are the planar solver's (dimensionless, eq. 10);
times are wall-clock seconds.
"""

from __future__ import annotations

import uuid
from typing import Any, ClassVar

from pydantic import Field, field_validator, model_validator

from toolcog.limits import MAX_NSIM, MAX_SEED
from toolcog.messages.codec import Message, register

_TIMEOUT_ADDED = frozenset({"timeout_s"})


def check_part_indices(indices: list[int], n_tools: int) -> None:
    """A part of a split request names one position >= 0 in the original per tool it holds;
    ValueError (pydantic's validation error) otherwise."""
    if len(indices) != n_tools or any(i < 0 for i in indices):
        raise ValueError("indices must give one position >= 0 per tool")


def new_request_id() -> str:
    """A fresh random request id (random, not seeded: it names a request, not a result)."""
    return uuid.uuid4().hex


@register
class ToolSpec(Message):
    """One candidate tool: its name and the contents of its tool file (README, "File formats")."""

    MESSAGE_TYPE: ClassVar[str] = "ToolSpec"
    MESSAGE_VERSION: ClassVar[int] = 1

    name: str = Field(min_length=1, description="Tool name, unique within a request.")
    data: dict[str, Any] = Field(
        description="Planar tool file contents: outline [[x, y], …] in the tool frame [m], "
        "optional push_spacing and grasp_spacing [m]."
    )


class _Problem(Message):
    task: dict[str, Any] = Field(
        description="Planar task file contents: object {position [m], radius [m]}, target [m], "
        "optional obstacles and channel, in the robot base frame."
    )
    tools: list[ToolSpec] = Field(min_length=1, description="Candidate tools, in order.")
    method: str = Field(default="mcts", description="Solver, one of toolcog.planar.solve.METHODS.")
    nsim: int = Field(default=3200, ge=1, le=MAX_NSIM, description="MCTS simulations per tool.")
    seed: int = Field(
        default=0, ge=0, le=MAX_SEED, description="Seed of each tool's solver generator."
    )
    timeout_s: float | None = Field(
        default=None,
        gt=0,
        description="How long the asker waits [s]; an instance skips the work once this long "
        "has passed since the request reached it. None: no deadline. Added in version 2.",
    )

    @field_validator("method")
    @classmethod
    def _known_method(cls, value: str) -> str:
        from toolcog.planar.solve import METHODS  # the solver's own list; imported on use

        if value not in METHODS:
            raise ValueError(f"unknown method {value!r}: use one of {', '.join(METHODS)}")
        return value

    @model_validator(mode="after")
    def _unique_tool_names(self) -> _Problem:
        names = [tool.name for tool in self.tools]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"tool names must be unique, repeated: {repeated}")
        return self


@register
class SolveRequest(_Problem):
    """Query on ``…/augmentation/solve``: one task, one or more tools.

    Each tool is solved on its own with the request's method, nsim and seed, so the answer
    does not depend on how the tools are split across instances.
    """

    MESSAGE_TYPE: ClassVar[str] = "SolveRequest"
    MESSAGE_VERSION: ClassVar[int] = 2
    READS_OLDER: ClassVar[dict[int, frozenset[str]]] = {1: _TIMEOUT_ADDED}

    request_id: str = Field(default_factory=new_request_id, min_length=1, description="Request id.")
    split: bool = Field(
        default=True, description="Whether the tools may be split across live instances."
    )


@register
class SolvePart(_Problem):
    """Query on ``…/augmentation/part/<instance>``: a share of a split request."""

    MESSAGE_TYPE: ClassVar[str] = "SolvePart"
    MESSAGE_VERSION: ClassVar[int] = 2
    READS_OLDER: ClassVar[dict[int, frozenset[str]]] = {1: _TIMEOUT_ADDED}

    request_id: str = Field(min_length=1, description="Id of the request this part belongs to.")
    indices: list[int] = Field(description="Position of each tool in the original request.")

    @model_validator(mode="after")
    def _indices_match_tools(self) -> SolvePart:
        check_part_indices(self.indices, len(self.tools))
        return self


@register
class ToolResult(Message):
    """The planar solver's result for one tool of a request."""

    MESSAGE_TYPE: ClassVar[str] = "ToolResult"
    MESSAGE_VERSION: ClassVar[int] = 1

    index: int = Field(ge=0, description="Position of the tool in the request.")
    tool: str = Field(description="Tool name.")
    instance: str = Field(description="Instance that solved it.")
    utility: float | None = Field(
        description="Best utility found (dimensionless); None when infeasible."
    )
    result: dict[str, Any] = Field(
        description="PlanarResult.to_dict(): feasible, best (grasp, orientation, segment, "
        "point, utility) or None, n_solutions, evaluations, elapsed_s [s], method, nsim, seed."
    )
    solve_s: float = Field(ge=0, description="Wall time of the solve on that instance [s].")


@register
class PartReply(Message):
    """Answer to a SolvePart: the results of its tools."""

    MESSAGE_TYPE: ClassVar[str] = "PartReply"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str = Field(description="Id of the request the part belongs to.")
    instance: str = Field(description="Instance that solved the part.")
    results: list[ToolResult] = Field(description="One result per tool of the part.")
    elapsed_s: float = Field(ge=0, description="Wall time of the part on that instance [s].")


@register
class Plan(Message):
    """Answer to a SolveRequest, also published on ``…/augmentation/plan``."""

    MESSAGE_TYPE: ClassVar[str] = "Plan"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str = Field(description="Id of the request answered.")
    feasible: bool = Field(description="Whether any tool has a feasible solution.")
    best_index: int | None = Field(
        description="Position of the chosen tool: highest utility, ties to the earlier tool."
    )
    best_tool: str | None = Field(description="Name of the chosen tool, None when infeasible.")
    best: dict[str, Any] | None = Field(
        description="Best solution of the chosen tool (grasp, orientation, segment, point, utility)."
    )
    results: list[ToolResult] = Field(description="Per-tool results, in request order.")
    instances: list[str] = Field(description="Instances that took part, in split order.")
    coordinator: str = Field(description="Instance that received the request and merged it.")
    elapsed_s: float = Field(ge=0, description="Wall time from receipt to answer [s].")
