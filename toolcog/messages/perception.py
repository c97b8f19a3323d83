"""Messages of the perception service: what the cameras show of the table and the rack.

The library's results travel as :func:`toolcog.messages.tree.to_tree` trees; the receiver
rebuilds them with :func:`~toolcog.messages.tree.from_tree` (:func:`table_of`,
:func:`rack_of`). World frame of Tables S2-S4 [m]; frame stamps are the simulation
clock's [s], timings wall-clock [s].
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import Field, FiniteFloat, model_validator

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray
from toolcog.messages.arrays import ArraySpec
from toolcog.messages.codec import Message, MessageError, register
from toolcog.messages.tree import from_tree, to_tree

if TYPE_CHECKING:  # the library's types, imported where they are built: a remote worker
    # reads these messages without the perception extras
    from toolcog.perception.rack import SeenObject
    from toolcog.tooluse.perceive_tools import RackPerception, TablePerception

Vec3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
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
    candidates the gripper can hold. The seen objects' clouds travel as raw arrays, one
    after another in rack order (``sizes`` points each); build one with
    :func:`rack_message`, read it with :func:`seen_of` and :func:`rack_of`."""

    MESSAGE_TYPE: ClassVar[str] = "RackSeen"
    MESSAGE_VERSION: ClassVar[int] = 1
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {
        "points": ArraySpec("<f8", (None, 3)),
        "normals": ArraySpec("<f8", (None, 3)),
        "sizes": ArraySpec("<i8", (None,)),
    }

    labels: list[str] = Field(description="The seen objects' labels, in rack order.")
    viewpoints: list[Vec3] = Field(description="Each seen object's viewpoint [m].")
    points: np.ndarray = Field(description="Every seen object's points (N, 3) [m], stacked.")
    normals: np.ndarray = Field(description="Their unit normals (N, 3), facing the cameras.")
    sizes: np.ndarray = Field(description="Points of each seen object (K,).")
    rack: dict[str, Any] = Field(
        description="RackPerception (tools with holdable grasps, rejected) as a tree, each "
        "tool's points left out (they are its seen object's)."
    )

    @model_validator(mode="after")
    def _consistent(self) -> RackSeen:
        k = len(self.labels)
        if len(self.viewpoints) != k or len(self.sizes) != k:
            raise ValueError(
                f"{k} labels, {len(self.viewpoints)} viewpoints and {len(self.sizes)} sizes"
            )
        if np.any(self.sizes < 0) or int(self.sizes.sum()) != len(self.points):
            raise ValueError(
                f"sizes {self.sizes.tolist()} do not add up to {len(self.points)} points"
            )
        if self.normals.shape != self.points.shape:
            raise ValueError(f"normals {self.normals.shape} and points {self.points.shape} differ")
        if not (np.isfinite(self.points).all() and np.isfinite(self.normals).all()):
            raise ValueError("points and normals must be finite")
        return self


def rack_message(seen: Sequence[SeenObject], rack: RackPerception, **fields: Any) -> RackSeen:
    """The RackSeen of ``seen`` (each with normals) and ``rack``; ``fields`` the rest."""
    missing = [o.label for o in seen if o.normals is None]
    if missing:
        raise ToolcogError(f"rack objects {missing} have no normals")
    tools = [dataclasses.replace(t, points=np.zeros((0, 3))) for t in rack.tools]
    return RackSeen(
        labels=[o.label for o in seen],
        viewpoints=[tuple(float(v) for v in o.viewpoint) for o in seen],  # type: ignore[misc]
        points=np.vstack([o.points for o in seen]).reshape(-1, 3).astype(float),
        normals=np.vstack([o.normals for o in seen]).reshape(-1, 3).astype(float),  # type: ignore[misc]
        sizes=np.array([len(o.points) for o in seen], dtype=np.int64),
        rack=to_tree(dataclasses.replace(rack, tools=tuple(tools))),
        **fields,
    )


def table_of(message: TableSeen) -> TablePerception:
    """The TablePerception a TableSeen carries (MessageError naming a bad part)."""
    from toolcog.tooluse.perceive_tools import TablePerception

    return from_tree(TablePerception, message.table, "table")


def seen_of(message: RackSeen) -> list[SeenObject]:
    """The seen rack objects a RackSeen carries, in rack order."""
    from toolcog.perception.rack import SeenObject

    ends = np.cumsum(message.sizes)
    return [
        SeenObject(
            label,
            message.points[end - n : end].copy(),
            message.normals[end - n : end].copy(),
            np.array(viewpoint, dtype=float),
        )
        for label, viewpoint, n, end in zip(
            message.labels, message.viewpoints, message.sizes, ends, strict=True
        )
    ]


def rack_of(message: RackSeen) -> RackPerception:
    """The RackPerception a RackSeen carries, each tool with its seen object's points
    (MessageError for a tool of no seen label)."""
    from toolcog.tooluse.perceive_tools import RackPerception

    rack: RackPerception = from_tree(RackPerception, message.rack, "rack")
    points = {o.label: o.points for o in seen_of(message)}
    unknown = [t.label for t in rack.tools if t.label not in points]
    if unknown:
        raise MessageError(f"rack: tools {unknown} are none of the seen objects")
    tools = tuple(dataclasses.replace(t, points=points[t.label]) for t in rack.tools)
    return dataclasses.replace(rack, tools=tools)


def object_of(message: ObjectSeen) -> FloatArray:
    """The object's centre (2,) [m] an ObjectSeen carries."""
    return np.array(message.object_xy, dtype=float)
