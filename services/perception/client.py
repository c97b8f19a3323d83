"""Asking the perception service: the table, the object, the rack, each from frames taken
after the question (ServiceError with the service's reason when it cannot answer)."""

from __future__ import annotations

from toolcog.kinematics.poses import FloatArray
from toolcog.messages import Keys
from toolcog.messages.perception import (
    ObjectSeen,
    PerceptionRequest,
    RackSeen,
    TableSeen,
    object_of,
    rack_of,
    seen_of,
    table_of,
)
from toolcog.perception.rack import SeenObject
from toolcog.tooluse.perceive_tools import RackPerception, TablePerception
from toolcog_services.ask import ask
from toolcog_services.bus import Bus

#: Beyond the wait for frames, the perception work itself may take this long [s].
WORK_S = 60.0


def see_table(bus: Bus, keys: Keys, frame_wait_s: float = 10.0) -> TablePerception:
    """The object, target and obstacles as the table camera sees them."""
    request = PerceptionRequest(timeout_s=frame_wait_s)
    seen = ask(bus, keys.perception_table, request, TableSeen, timeout_s=frame_wait_s + WORK_S)
    return table_of(seen)


def see_object(bus: Bus, keys: Keys, frame_wait_s: float = 10.0) -> FloatArray:
    """The object's centre (2,) [m] as the table camera sees it."""
    request = PerceptionRequest(timeout_s=frame_wait_s)
    seen = ask(bus, keys.perception_object, request, ObjectSeen, timeout_s=frame_wait_s + WORK_S)
    return object_of(seen)


def see_rack(
    bus: Bus, keys: Keys, frame_wait_s: float = 10.0
) -> tuple[list[SeenObject], RackPerception]:
    """Every seen rack object, and the tools among them with their functionality and the
    grasp candidates the gripper can hold."""
    request = PerceptionRequest(timeout_s=frame_wait_s)
    seen = ask(bus, keys.perception_rack, request, RackSeen, timeout_s=frame_wait_s + WORK_S)
    return seen_of(seen), rack_of(seen)
