"""The sim and perception services on one in-process bus: a scene loaded, frames published
after commands, the table and the rack perceived from frames taken after the query, the
truth, and bad input answered on the error keys while both keep serving.

One world for the module (an L tool and a mug on the rack, one obstacle): building and the
first renders take seconds on two cores.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from toolcog.layout import WorldLayout
from toolcog.messages import Keys, decode, encode, peek_type
from toolcog.messages.common import ErrorReport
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
from toolcog.messages.sensors import RgbdFrame
from toolcog.messages.sim import (
    JointStates,
    LoadScene,
    SceneInfo,
    Truth,
    TruthRequest,
    message_frame,
)
from toolcog.messages.tree import from_tree
from toolcog.objects.fixtures import Box
from toolcog.perception.template import example_template_sets
from toolcog.tooluse.camera_views import rack_objects_in, table_in
from toolcog_services.local_bus import LocalBus
from toolcog_services.node import ServiceNode
from toolcog_services.perception.client import see_object
from toolcog_services.perception.service import PerceptionService
from toolcog_services.robot_io_remote import RemoteRobotIO
from toolcog_services.sim.client import scene_info, truth
from toolcog_services.sim.service import SimRates, SimService

pytestmark = pytest.mark.slow

SCENE: dict[str, Any] = {
    "name": "two_on_the_rack",
    "object": [0.8, 0.1],
    "target": [1.05, -0.25],
    "obstacles": [[0.95, -0.05]],
    "rack": ["l_tool", "mug"],
}


@dataclass
class Stack:
    bus: LocalBus
    keys: Keys
    sim: SimService
    info: SceneInfo
    errors: dict[str, list[ErrorReport]]

    def ask(self, key: str, payload: bytes, timeout_s: float = 60.0) -> Any:
        (reply,) = self.bus.query(key, payload, timeout_s=timeout_s)
        return reply

    def after_a_command(self, key: str, request: PerceptionRequest) -> Any:
        """Query ``key`` on a thread, then let the robot hold still a moment (a command
        over the bus, as the executor sends them): its frames answer the query."""
        replies: list[Any] = []
        asking = threading.Thread(target=lambda: replies.append(self.ask(key, encode(request))))
        asking.start()
        time.sleep(0.2)  # the query has arrived
        RemoteRobotIO(self.bus, self.keys).wait(0.05)
        asking.join(timeout=120.0)
        return replies[0]


@pytest.fixture(scope="module")
def stack() -> Iterator[Stack]:
    bus, keys = LocalBus(), Keys("test")
    errors: dict[str, list[ErrorReport]] = {"sim": [], "perception": []}
    for service, kept in errors.items():
        bus.subscribe(
            keys.error(service), lambda _k, p, kept=kept: kept.append(decode(p, ErrorReport))
        )
    sim_node = ServiceNode(bus, keys, "sim", "sim-1", log=lambda _t: None)
    # no frames but after loads and commands; slow idle ticks: little work for the test
    sim = SimService(sim_node, SimRates(step_hz=20.0, joint_hz=10.0, camera_hz=0.0))
    sim.declare()
    sim_node.start()
    sim.start()
    perception_node = ServiceNode(bus, keys, "perception", "perception-1", log=lambda _t: None)
    sets = example_template_sets()
    templates = {"push": sets["push-forward"], "pull": sets["pull-back"]}
    PerceptionService(perception_node, templates).declare()
    perception_node.start()
    before = bus.query(keys.sim_scene, b"", timeout_s=5.0)[0]
    assert not before.ok and "no scene is loaded" in decode(before.payload, ErrorReport).reason
    reply = bus.query(keys.sim_scene, encode(LoadScene(scene=SCENE, seed=3)), timeout_s=120.0)[0]
    assert reply.ok, decode(reply.payload, ErrorReport).reason
    yield Stack(bus, keys, sim, decode(reply.payload, SceneInfo), errors)
    sim.stop()
    sim_node.stop()
    perception_node.stop()


def _published(stack: Stack, key: str) -> list[bytes]:
    return [p for k, p in stack.bus.published if k == key]


def _frames(stack: Stack, camera: str) -> list[RgbdFrame]:
    return [decode(p, RgbdFrame) for p in _published(stack, stack.keys.sim_camera(camera))]


def test_the_scene_info_says_what_the_robot_knows(stack: Stack) -> None:
    info = stack.info
    assert info.scene["rack"] == ["l_tool", "mug"] and info.scene["name"] == "two_on_the_rack"
    assert info.robot == "olivia" and info.seed == 3 and info.depth_noise == 0.001
    assert from_tree(WorldLayout, info.layout) == WorldLayout()
    assert [c.name for c in info.cameras] == ["rack", "rack-low", "rack-low-left", "table"]
    assert all((c.width, c.height) == (640, 480) for c in info.cameras)
    assert len(info.fixtures) == 2  # the L tool's pair of pegs
    # the empty payload answers the same scene; every camera's first frame went out
    assert scene_info(stack.bus, stack.keys).scene_id == info.scene_id
    for camera in info.cameras:
        frames = _frames(stack, camera.name)
        assert frames and frames[0].seq == 0
        assert np.allclose(frames[0].K, camera.K) and np.allclose(
            frames[0].T_world_camera, camera.T_world_camera
        )


def test_the_table_is_seen_in_a_frame_from_after_the_query(stack: Stack) -> None:
    keys = stack.keys
    reply = stack.after_a_command(keys.perception_table, PerceptionRequest(request_id="t1"))
    assert reply.ok, decode(reply.payload, ErrorReport).reason
    seen = decode(reply.payload, TableSeen)
    assert seen.request_id == "t1" and seen.scene_id == stack.info.scene_id
    assert seen.frames["table"] >= 1  # not the frame of the load
    table = table_of(seen)
    assert np.linalg.norm(table.object_xy - SCENE["object"]) < 0.02
    assert np.linalg.norm(table.target_xy - SCENE["target"]) < 0.02
    assert table.obstacles_xy.shape == (1, 2)
    # the same frame in this process gives the same table; the answer was published too
    (frame,) = [f for f in _frames(stack, "table") if f.seq == seen.frames["table"]]
    here = table_in(message_frame(frame), WorldLayout())
    assert np.allclose(here.object_xy, table.object_xy, atol=1e-4)
    found = [p for p in _published(stack, keys.perception_found) if peek_type(p)[0] == "TableSeen"]
    assert [decode(p, TableSeen).request_id for p in found] == ["t1"]


def test_the_rack_tools_come_with_functionality_and_holdable_grasps(stack: Stack) -> None:
    keys = stack.keys
    reply = stack.after_a_command(keys.perception_rack, PerceptionRequest(request_id="r1"))
    assert reply.ok, decode(reply.payload, ErrorReport).reason
    answer = decode(reply.payload, RackSeen)
    seen, rack = seen_of(answer), rack_of(answer)
    assert [o.label for o in seen] == ["rack0", "rack1"]
    assert set(answer.frames) == {"rack", "rack-low", "rack-low-left"}
    (l_tool,) = [t for t in rack.tools if t.label == "rack0"]
    assert l_tool.functional["push"].any() and len(l_tool.tool2d.grasp_points) > 0
    # the truth: rack0 is the L tool, rack1 the mug
    points = {o.label: o.points.mean(axis=0) for o in seen}
    assert truth(stack.bus, keys, points).names == {"rack0": "l_tool", "rack1": "mug"}
    # the same frames here give the same objects
    cameras = ("rack", "rack-low", "rack-low-left")
    frames = {k: f for k in cameras for f in _frames(stack, k) if f.seq == answer.frames[k]}
    fixtures = [Box(np.array(b.half), np.array(b.centre)) for b in stack.info.fixtures]
    here = rack_objects_in([message_frame(frames[k]) for k in cameras], fixtures, WorldLayout())
    for a, b in zip(here, seen, strict=True):
        assert abs(len(a.points) - len(b.points)) <= 0.002 * len(b.points)


def test_the_object_alone_and_the_truth(stack: Stack) -> None:
    keys = stack.keys
    reply = stack.after_a_command(keys.perception_object, PerceptionRequest())
    xy = object_of(decode(reply.payload, ObjectSeen))
    now = truth(stack.bus, keys)
    object_xy = np.array(now.poses["object"])[:2, 3]
    assert np.linalg.norm(xy - object_xy) < 0.02
    # the client asks the same: the object alone, in a frame from after the question
    asked: list[np.ndarray] = []
    asking = threading.Thread(target=lambda: asked.append(see_object(stack.bus, keys)))
    asking.start()
    time.sleep(0.2)
    RemoteRobotIO(stack.bus, keys).wait(0.05)
    asking.join(timeout=60.0)
    assert np.linalg.norm(asked[0] - xy) < 0.005
    assert now.object_to_target_m == pytest.approx(
        np.linalg.norm(object_xy - SCENE["target"]), abs=1e-6
    )


def test_no_frame_after_the_query_is_a_clear_error(stack: Stack) -> None:
    reply = stack.ask(stack.keys.perception_table, encode(PerceptionRequest(timeout_s=0.3)))
    assert not reply.ok
    assert (
        "no frame of camera(s) table came within 0.3 s" in decode(reply.payload, ErrorReport).reason
    )


def test_idle_physics_runs_in_real_time_and_joint_states_stream(stack: Stack) -> None:
    keys = stack.keys
    first = decode(stack.ask(keys.sim_truth, b"").payload, Truth).stamp_s
    time.sleep(1.0)
    later = decode(stack.ask(keys.sim_truth, b"").payload, Truth).stamp_s
    assert 0.5 < later - first < 1.5
    states = [decode(p, JointStates) for p in _published(stack, keys.sim_joint_states)]
    assert len(states) >= 5 and states[-1].names == stack.info.joint_names
    assert [s.seq for s in states] == list(range(len(states)))
    stamps = [s.stamp_s for s in states]
    assert np.all(np.diff(stamps) > 0) and np.median(np.diff(stamps)) == pytest.approx(
        0.1, abs=0.02
    )


def test_bad_input_is_reported_and_both_keep_serving(stack: Stack) -> None:
    keys = stack.keys
    bad_scene = dict(SCENE, rack=["l_tool", "spoon"])
    for key, payload, service in [
        (keys.sim_scene, b"junk", "sim"),
        (keys.sim_scene, encode(LoadScene(scene=bad_scene)), "sim"),
        (keys.sim_scene, encode(LoadScene(scene=SCENE, robot="../etc")), "sim"),
        (keys.sim_truth, encode(PerceptionRequest()), "sim"),
        (keys.perception_rack, b"junk", "perception"),
        (keys.perception_table, encode(TruthRequest()), "perception"),
    ]:
        before = len(stack.errors[service])
        reply = stack.ask(key, payload)
        assert not reply.ok, key
        assert len(stack.errors[service]) == before + 1, key
    assert "spoon" in stack.errors["sim"][-3].reason and "robot" in stack.errors["sim"][-2].reason
    before = len(stack.errors["perception"])
    stack.bus.publish(keys.sim_camera("table"), b"junk")
    assert len(stack.errors["perception"]) == before + 1
    # the loaded scene is still there and served
    assert decode(stack.ask(keys.sim_scene, b"").payload, SceneInfo).scene_id == stack.info.scene_id


def test_after_a_command_over_the_bus_every_camera_sends_a_frame_table_first(stack: Stack) -> None:
    keys = stack.keys
    robot = RemoteRobotIO(stack.bus, keys)
    assert list(robot.joint_names) == stack.info.joint_names
    start = len(stack.bus.published)
    robot.wait(0.05)
    deadline = time.monotonic() + 30.0
    cameras = [c.name for c in stack.info.cameras]
    while time.monotonic() < deadline:
        sent = [
            k for k, _ in stack.bus.published[start:] if k.startswith(f"{keys.root}/sim/camera/")
        ]
        if len(sent) >= len(cameras):
            break
        time.sleep(0.05)
    assert sent[: len(cameras)] == [keys.sim_camera(n) for n in ["table", *cameras[:3]]]
