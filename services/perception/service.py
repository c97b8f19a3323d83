"""The perception service: the sim's camera frames in, the table and the rack as the
robot sees them out.

Inputs:
- ``…/sim/camera/*`` (subscribed): RgbdFrame; the latest of each camera is kept.
- ``…/perception/table``, ``…/perception/object``, ``…/perception/rack`` (queryables): an
  empty payload or a PerceptionRequest; answered with TableSeen, ObjectSeen or RackSeen
  from frames that arrived after the query did (waiting up to the request's
  ``timeout_s`` for each camera needed; a clear error when none comes). The rack answer
  holds every seen object and, per tool, its functionality against the templates and
  the grasp candidates the robot's gripper can hold (``holdable_grasps``).

Each answer is also published on ``…/perception/found``. What the robot knows of the
workplace (the layout, the rack's fixtures, the cameras, the robot's gripper) comes from
the sim's SceneInfo (``…/sim/scene``), asked once per query. The work is the library's:
:mod:`toolcog.tooluse.camera_views`, :func:`~toolcog.tooluse.perceive_tools.perceive_rack`.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.messages import encode
from toolcog.messages.codec import Message
from toolcog.messages.perception import (
    ObjectSeen,
    PerceptionRequest,
    RackSeen,
    TableSeen,
    rack_message,
)
from toolcog.messages.sensors import RgbdFrame
from toolcog.messages.sim import SceneInfo, message_frame
from toolcog.messages.tree import from_tree, to_tree
from toolcog.objects.fixtures import Box
from toolcog.perception.camera_frames import CameraFrame
from toolcog.perception.regions import TABLE_CAMERA, rack_camera_names
from toolcog.perception.template import SurfaceTemplate
from toolcog.tooluse.camera_views import object_in, rack_objects_in, table_in
from toolcog.tooluse.grasp_balance import holdable_grasps
from toolcog.tooluse.perceive_tools import perceive_rack
from toolcog_services.ask import ServiceError, ask
from toolcog_services.node import Rejected, ServiceNode

SERVICE = "perception"
#: How long to wait for the sim's SceneInfo [s].
SCENE_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class Arrived:
    """A frame and when it arrived [s, this process's monotonic clock]."""

    at: float
    frame: RgbdFrame


@dataclass(frozen=True)
class Workplace:
    """What the robot knows of the loaded scene: its id, layout, rack fixtures, the
    cameras (names) and the gripper's force [N]."""

    scene_id: str
    layout: WorldLayout
    fixtures: tuple[Box, ...]
    cameras: tuple[str, ...]
    grip_force: float


@lru_cache(maxsize=8)
def _grip_force(robot: str) -> float:
    return float(load_robot_config(robot).gripper.force)


def workplace_of(info: SceneInfo) -> Workplace:
    """The :class:`Workplace` of a SceneInfo."""
    import numpy as np

    return Workplace(
        scene_id=info.scene_id,
        layout=from_tree(WorldLayout, info.layout, "layout"),
        fixtures=tuple(Box(np.array(b.half), np.array(b.centre)) for b in info.fixtures),
        cameras=tuple(c.name for c in info.cameras),
        grip_force=_grip_force(info.robot),
    )


class LatestFrames:
    """The latest frame of each camera, and a wait for frames newer than an instant."""

    def __init__(self) -> None:
        self._latest: dict[str, Arrived] = {}
        self._changed = threading.Condition()

    def put(self, frame: RgbdFrame) -> None:
        with self._changed:
            self._latest[frame.camera] = Arrived(time.monotonic(), frame)
            self._changed.notify_all()

    def after(self, cameras: Sequence[str], since: float, timeout_s: float) -> list[RgbdFrame]:
        """The latest frame of each of ``cameras`` once each arrived after ``since``;
        Rejected naming the cameras without one after ``timeout_s`` [s]."""

        def fresh() -> list[str]:
            return [c for c in cameras if c not in self._latest or self._latest[c].at <= since]

        with self._changed:
            if not self._changed.wait_for(lambda: not fresh(), timeout=timeout_s):
                raise Rejected(
                    f"no frame of camera(s) {', '.join(fresh())} came within {timeout_s:g} s "
                    "of the query (is the sim service running with a scene loaded?)"
                )
            return [self._latest[c].frame for c in cameras]


class PerceptionService:
    """The perception service on ``node`` with the functionality ``templates`` per motion."""

    def __init__(
        self, node: ServiceNode, templates: Mapping[str, Sequence[SurfaceTemplate]]
    ) -> None:
        self.node, self.keys, self.templates = node, node.keys, templates
        self.frames = LatestFrames()

    def declare(self) -> None:
        keys = self.keys
        self.node.subscribe(keys.sim_camera_pattern, self._on_frame)
        self.node.answer(keys.perception_table, self._answering(self.table), threaded=True)
        self.node.answer(keys.perception_object, self._answering(self.object), threaded=True)
        self.node.answer(keys.perception_rack, self._answering(self.rack), threaded=True)
        self.node.publishes(keys.perception_found)

    def _on_frame(self, _key: str, payload: bytes) -> None:
        self.frames.put(ServiceNode.read(payload, RgbdFrame))

    def _answering(
        self, work: Callable[[PerceptionRequest, float], Message]
    ) -> Callable[[bytes], bytes]:
        def answer(payload: bytes) -> bytes:
            arrived = time.monotonic()
            request = ServiceNode.read(payload, PerceptionRequest) if payload else None
            message = work(request or PerceptionRequest(), arrived)
            data = encode(message)
            self.node.bus.publish(self.keys.perception_found, data)
            return data

        return answer

    def _workplace(self, request: PerceptionRequest) -> Workplace:
        try:
            info = ask(
                self.node.bus, self.keys.sim_scene, None, SceneInfo, timeout_s=SCENE_TIMEOUT_S
            )
        except ServiceError as error:
            raise Rejected(f"no scene from the sim: {error}", request.request_id) from error
        return workplace_of(info)

    def _frames(
        self, request: PerceptionRequest, cameras: Sequence[str], since: float
    ) -> tuple[list[CameraFrame], dict[str, object]]:
        """Frames of ``cameras`` newer than ``since``, and the answer's frame fields."""
        started = time.monotonic()
        try:
            messages = self.frames.after(cameras, since, request.timeout_s)
        except Rejected as error:
            raise Rejected(error.reason, request.request_id) from None
        fields: dict[str, object] = {
            "request_id": request.request_id,
            "frames": {m.camera: m.seq for m in messages},
            "stamp_s": max(m.stamp_s for m in messages),
            "wait_s": time.monotonic() - started,
        }
        return [message_frame(m) for m in messages], fields

    def table(self, request: PerceptionRequest, since: float) -> TableSeen:
        place = self._workplace(request)
        (frame,), fields = self._frames(request, [self._table_camera(place)], since)
        started = time.monotonic()
        table = table_in(frame, place.layout)
        return TableSeen(
            **fields,  # type: ignore[arg-type]
            scene_id=place.scene_id,
            table=to_tree(table),
            work_s=time.monotonic() - started,
        )

    def object(self, request: PerceptionRequest, since: float) -> ObjectSeen:
        place = self._workplace(request)
        (frame,), fields = self._frames(request, [self._table_camera(place)], since)
        started = time.monotonic()
        xy = object_in(frame, place.layout)
        return ObjectSeen(
            **fields,  # type: ignore[arg-type]
            scene_id=place.scene_id,
            object_xy=(float(xy[0]), float(xy[1])),
            work_s=time.monotonic() - started,
        )

    def rack(self, request: PerceptionRequest, since: float) -> RackSeen:
        place = self._workplace(request)
        cameras = rack_camera_names(place.cameras)
        if not cameras:
            raise Rejected(f"scene {place.scene_id} has no rack camera", request.request_id)
        frames, fields = self._frames(request, cameras, since)
        started = time.monotonic()
        seen = rack_objects_in(frames, place.fixtures, place.layout)
        rack = perceive_rack(seen, self.templates)
        rack = dataclasses.replace(
            rack, tools=tuple(holdable_grasps(t, place.grip_force) for t in rack.tools)
        )
        return rack_message(
            seen, rack, **fields, scene_id=place.scene_id, work_s=time.monotonic() - started
        )

    @staticmethod
    def _table_camera(place: Workplace) -> str:
        if TABLE_CAMERA not in place.cameras:
            raise Rejected(f"scene {place.scene_id} has no {TABLE_CAMERA!r} camera")
        return TABLE_CAMERA
