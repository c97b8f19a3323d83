"""The sim and perception services in one process (the in-process bus): what a scene load
costs, what the idle sim costs the CPU at its rates, and how long each perception query
takes against the same work called in this process on the same frames.

A scene (default: an L tool, the umbrella, a mug and a bottle on the rack, one obstacle)
is loaded; the sim then idles for ``--idle`` s at the given rates (CPU share of this
process, frames and joint states published per second, MB/s of frames); then each
perception query (table, object, rack) is asked ``--repeat`` times right after a short
robot command (so fresh frames answer it): reply time, the part spent waiting for frames,
and the perception work, beside the library's own time on the frames used; with
``--loads N``, N more scene loads and this process's RSS after each. Prints figures,
asserts nothing.

Run: python benchmarks/sim_perception_service.py [--idle 10] [--repeat 3] [--loads 0]
"""

from __future__ import annotations

import argparse
import os
import threading
import time
from statistics import median
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.messages import Keys, decode, encode
from toolcog.messages.perception import ObjectSeen, PerceptionRequest, RackSeen, TableSeen
from toolcog.messages.sensors import RgbdFrame
from toolcog.messages.sim import LoadScene, SceneInfo, Truth, message_frame
from toolcog.objects.fixtures import Box
from toolcog.perception.camera_frames import CameraFrame
from toolcog.perception.template import example_template_sets
from toolcog.tooluse.camera_views import object_in, rack_objects_in, table_in
from toolcog.tooluse.grasp_balance import holdable_grasps
from toolcog.tooluse.perceive_tools import perceive_rack
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog_services.local_bus import LocalBus
from toolcog_services.node import ServiceNode
from toolcog_services.perception.service import PerceptionService
from toolcog_services.sim.service import SimRates, SimService

SCENE = {
    "object": [0.8, 0.1],
    "target": [1.05, -0.25],
    "obstacles": [[0.95, -0.05]],
    "rack": ["l_tool", "umbrella", "mug", "bottle"],
}


class Tally:
    """Samples on the bus by kind: count and bytes."""

    def __init__(self) -> None:
        self.count: dict[str, int] = {}
        self.bytes: dict[str, int] = {}
        self.kept: dict[tuple[str, int], RgbdFrame] = {}

    def on(self, kind: str) -> Any:
        def count(_key: str, payload: bytes) -> None:
            self.count[kind] = self.count.get(kind, 0) + 1
            self.bytes[kind] = self.bytes.get(kind, 0) + len(payload)
            if kind == "frames":
                frame = decode(payload, RgbdFrame)
                self.kept[(frame.camera, frame.seq)] = frame

        return count


def _ask(bus: LocalBus, key: str, kind: Any, answers: list[Any]) -> None:
    """Ask ``key`` for fresh frames; append (reply time [s], the decoded answer)."""
    t = time.perf_counter()
    (r,) = bus.query(key, encode(PerceptionRequest(timeout_s=30)), timeout_s=120)
    answers.append((time.perf_counter() - t, decode(r.payload, kind)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--idle", type=float, default=10.0, help="idle time measured [s]")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--step-hz", type=float, default=50.0)
    parser.add_argument("--joint-hz", type=float, default=20.0)
    parser.add_argument("--camera-hz", type=float, default=0.5)
    parser.add_argument("--loads", type=int, default=0, help="more scene loads, RSS after each")
    args = parser.parse_args()

    bus, keys = LocalBus(), Keys("bench")
    tally = Tally()
    bus.subscribe(keys.sim_camera_pattern, tally.on("frames"))
    bus.subscribe(keys.sim_joint_states, tally.on("joints"))
    rates = SimRates(step_hz=args.step_hz, joint_hz=args.joint_hz, camera_hz=args.camera_hz)
    sim_node = ServiceNode(bus, keys, "sim", "sim-1", log=lambda _t: None)
    sim = SimService(sim_node, rates)
    sim.declare()
    sim_node.start()
    sim.start()
    sets = example_template_sets()
    templates = {"push": sets["push-forward"], "pull": sets["pull-back"]}
    perception_node = ServiceNode(bus, keys, "perception", "p-1", log=lambda _t: None)
    PerceptionService(perception_node, templates).declare()
    perception_node.start()

    started = time.perf_counter()
    (reply,) = bus.query(keys.sim_scene, encode(LoadScene(scene=SCENE, seed=0)), timeout_s=300)
    info = decode(reply.payload, SceneInfo)
    print(
        f"LoadScene ({len(SCENE['rack'])} rack objects, {len(info.cameras)} cameras "
        f"{info.cameras[0].width}x{info.cameras[0].height}): {time.perf_counter() - started:.1f} s "
        f"(world build {info.build_s:.1f} s)"
    )

    before = {k: dict(getattr(tally, k)) for k in ("count", "bytes")}
    cpu0, wall0 = time.process_time(), time.perf_counter()
    sim0 = info.stamp_s
    time.sleep(args.idle)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    (truth,) = bus.query(keys.sim_truth, b"", timeout_s=10)
    sim_t = decode(truth.payload, Truth).stamp_s - sim0
    frames = tally.count.get("frames", 0) - before["count"].get("frames", 0)
    joints = tally.count.get("joints", 0) - before["count"].get("joints", 0)
    mb = (tally.bytes.get("frames", 0) - before["bytes"].get("frames", 0)) / 1e6
    print(
        f"idle {wall:.1f} s (step {args.step_hz:g} Hz, joints {args.joint_hz:g} Hz, cameras "
        f"{args.camera_hz:g} Hz each): CPU {100 * cpu / wall:.0f}% of one core, sim time "
        f"{sim_t:.2f} s, {frames / wall:.2f} frames/s ({mb / wall:.2f} MB/s), "
        f"{joints / wall:.1f} joint states/s"
    )

    layout = WorldLayout()
    fixtures = [Box(np.array(b.half), np.array(b.centre)) for b in info.fixtures]
    force = load_robot_config(info.robot).gripper.force

    def rack_here(frames: list[CameraFrame]) -> list[PerceivedTool]:
        rack = perceive_rack(rack_objects_in(frames, fixtures, layout), templates)
        return [holdable_grasps(t, force) for t in rack.tools]

    queries = [
        ("table", keys.perception_table, TableSeen, lambda fs: table_in(fs[0], layout)),
        ("object", keys.perception_object, ObjectSeen, lambda fs: object_in(fs[0], layout)),
        ("rack", keys.perception_rack, RackSeen, rack_here),
    ]
    for name, key, kind, local in queries:
        total, waits, works, here = [], [], [], []
        for _ in range(args.repeat):
            answers: list[Any] = []
            asking = threading.Thread(target=_ask, args=(bus, key, kind, answers))
            asking.start()
            time.sleep(0.05)
            with sim.lock:
                sim.robot_io.wait(0.02)
            asking.join()
            elapsed, answer = answers[0]
            total.append(elapsed)
            waits.append(answer.wait_s)
            works.append(answer.work_s)
            frames_used = [message_frame(tally.kept[(c, s)]) for c, s in answer.frames.items()]
            t = time.perf_counter()
            local(frames_used)
            here.append(time.perf_counter() - t)
        print(
            f"perception/{name}: reply {median(total):.2f} s (waiting for frames "
            f"{median(waits):.2f} s, work {median(works):.2f} s); the library on the same "
            f"frames in this process {median(here):.2f} s (medians of {args.repeat})"
        )
    rss = []
    for seed in range(1, args.loads + 1):
        bus.published.clear()  # the in-process bus keeps every sample; Zenoh does not
        tally.kept.clear()
        bus.query(keys.sim_scene, encode(LoadScene(scene=SCENE, seed=seed)), timeout_s=300)
        rss.append(_rss_mb())
    if rss:
        print(
            f"RSS after each of {args.loads} more loads [MB]: {' '.join(f'{r:.0f}' for r in rss)}"
        )
    sim.stop()


def _rss_mb() -> float:
    """This process's resident memory [MB] (Linux)."""
    with open(f"/proc/{os.getpid()}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


if __name__ == "__main__":
    main()
