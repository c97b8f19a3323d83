"""Messages of the perception service: what the cameras show of the table and the rack.

The library's results travel as :func:`toolcog.messages.tree.to_tree` trees; the receiver
rebuilds them with :func:`~toolcog.messages.tree.from_tree` (:func:`table_of`,
:func:`rack_of`). World frame of Tables S2-S4 [m]; frame stamps are the simulation
clock's [s], timings wall-clock [s].
"""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import Field, FiniteFloat

from toolcog.kinematics.poses import FloatArray
from toolcog.messages.codec import Message, register
from toolcog.messages.tree import from_tree
from toolcog.perception.rack import SeenObject
from toolcog.tooluse.perceive_tools import RackPerception, TablePerception

#: The longest a query may wait for fresh frames [s].
MAX_FRAME_WAIT_S = 300.0


@register
class PerceptionRequest(Message):
    """Asks for the table, the object or the rack as seen in frames taken after the
    query arrived (an empty payload asks the same with the defaults)."""

    MESSAGE_TYPE: ClassVar[str] = "PerceptionRequest"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str | None = Field(default=None, description="The asker's id of the request.")
    timeout_s: float = Field(
        default=10.0,
        gt=0.0,
        le=MAX_FRAME_WAIT_S,
        description="How long to wait for a frame of each camera needed [s, wall clock].",
    )


class _Seen(Message):
    request_id: str | None = Field(default=None, description="The request's id.")
    scene_id: str = Field(description="The sim's scene the frames were taken in.")
    frames: dict[str, int] = Field(description="Camera -> sequence number of the frame used.")
    stamp_s: float = Field(ge=0.0, description="The latest frame's simulation time [s].")
    wait_s: float = Field(ge=0.0, description="Time spent waiting for the frames [s].")
    work_s: float = Field(ge=0.0, description="Time spent perceiving [s].")


@register
class TableSeen(_Seen):
    """The table camera's view: the object, the target and the obstacles."""

    MESSAGE_TYPE: ClassVar[str] = "TableSeen"
    MESSAGE_VERSION: ClassVar[int] = 1

    table: dict[str, Any] = Field(description="TablePerception as a tree.")


@register
class ObjectSeen(_Seen):
    """The object's centre as the table camera sees it."""

    MESSAGE_TYPE: ClassVar[str] = "ObjectSeen"
    MESSAGE_VERSION: ClassVar[int] = 1

    object_xy: tuple[FiniteFloat, FiniteFloat] = Field(description="[x, y] [m].")


@register
class RackSeen(_Seen):
    """Every object the rack cameras see and, per tool, its functionality and the grasp
    candidates the gripper can hold."""

    MESSAGE_TYPE: ClassVar[str] = "RackSeen"
    MESSAGE_VERSION: ClassVar[int] = 1

    seen: list[Any] = Field(description="The SeenObjects in rack order, as a tree.")
    rack: dict[str, Any] = Field(
        description="RackPerception (tools with holdable grasps, rejected) as a tree."
    )


def table_of(message: TableSeen) -> TablePerception:
    """The TablePerception a TableSeen carries (MessageError naming a bad part)."""
    return from_tree(TablePerception, message.table, "table")


def seen_of(message: RackSeen) -> list[SeenObject]:
    """The seen rack objects a RackSeen carries, in rack order."""
    return from_tree(list[SeenObject], message.seen, "seen")


def rack_of(message: RackSeen) -> RackPerception:
    """The RackPerception a RackSeen carries."""
    return from_tree(RackPerception, message.rack, "rack")


def object_of(message: ObjectSeen) -> FloatArray:
    """The object's centre (2,) [m] an ObjectSeen carries."""
    import numpy as np

    return np.array(message.object_xy, dtype=float)
