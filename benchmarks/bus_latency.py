"""What the bus costs: query latency across processes, RGBD throughput, scaling out.

Prints, from one run:
1. the latency a query gains by crossing processes (client -> router -> augmentation
   service -> back) over the same call on the in-process bus: median and p95 over
   ``--requests`` requests, for a health query and for a small planar solve;
2. the throughput of 640x480 RGBD frames (uint8 RGB + float32 depth, ~2.15 MB each)
   published to a subscriber in another process that decodes and checks each one;
3. one vs two augmentation instances on a three-tool request: same plan? wall-time ratio.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bus_latency.py``
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import socket
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml
from bus_peer import frames_key, stats_key

from toolcog.messages import Keys, decode, encode
from toolcog.messages.augmentation import Plan, SolveRequest, ToolSpec
from toolcog.messages.common import Health
from toolcog.messages.sensors import RgbdFrame
from toolcog_services import control
from toolcog_services.augmentation.client import request_plan
from toolcog_services.augmentation.service import AugmentationService
from toolcog_services.local_bus import LocalBus
from toolcog_services.run_dir import RunDir
from toolcog_services.zenoh_bus import ZenohBus

ROOT = Path(__file__).resolve().parent.parent

NAMESPACE = "bench"
KEYS = Keys(NAMESPACE)
PLANAR = ROOT / "config" / "planar"


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def load(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def solve_request(task: int, tools: list[int], nsim: int, split: bool = True) -> SolveRequest:
    return SolveRequest(
        task=load(PLANAR / f"task{task}.yaml"),
        tools=[
            ToolSpec(name=f"tool{t}", data=load(PLANAR / "tools" / f"tool{t}.yaml")) for t in tools
        ],
        nsim=nsim,
        seed=0,
        split=split,
    )


def timed_pair(
    first: Callable[[], object], second: Callable[[], object], n: int
) -> tuple[list[float], list[float]]:
    """Wall times [ms] of ``n`` calls of each, alternated so load drift hits both alike."""
    for _ in range(10):
        first()
        second()
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(n):
        for call, out in ((first, times[0]), (second, times[1])):
            start = time.perf_counter()
            call()
            out.append((time.perf_counter() - start) * 1e3)
    return times


def p95(values: list[float]) -> float:
    return float(np.percentile(values, 95))


def start_stack(base: Path, instances: int, with_peer: bool) -> tuple[RunDir, str]:
    stack = load(ROOT / "config" / "stack.yaml")
    stack["namespace"] = NAMESPACE
    stack["services"]["augmentation"]["instances"] = instances
    if with_peer:
        stack["services"]["bench"] = {
            "command": ["python", str(ROOT / "benchmarks" / "bus_peer.py")],
            "restart": {"policy": "never"},
        }
    path = base / f"stack-{instances}.yaml"
    path.write_text(yaml.safe_dump(stack))
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    run_dir = RunDir(base / f"run-{instances}")
    result = control.up(run_dir, str(path), listen=[endpoint], timeout_s=120)
    if not result.ok:
        control.down(run_dir)
        raise SystemExit(f"stack did not start: {result.message}")
    return run_dir, endpoint


def latency(bus: ZenohBus, requests: int, nsim: int) -> None:
    local = LocalBus()
    service = AugmentationService(local, KEYS, "local", log=lambda _: None)
    service.start()
    solve = encode(solve_request(1, [1], nsim, split=False))
    cases = {
        "health query": (KEYS.augmentation_health, b""),
        f"solve task1/tool1 nsim={nsim}": (KEYS.augmentation_solve, solve),
    }
    print(f"\n1. query latency over {requests} requests [ms] (in-process bus vs across processes;")
    print("   'added' is cross minus in-process for each pair of back-to-back calls)")
    print(
        f"   {'call':<28} {'in-proc med':>11} {'p95':>7} {'cross med':>10} {'p95':>7} {'added med':>10} {'p95':>7}"
    )
    for name, (key, payload) in cases.items():

        def ask(on: object, key: str = key, payload: bytes = payload) -> None:
            replies = on.query(key, payload, timeout_s=30)  # type: ignore[attr-defined]
            assert replies and replies[0].ok, replies
            decode(replies[0].payload, Health, Plan)

        inner, cross = timed_pair(lambda: ask(local), lambda: ask(bus), requests)
        added = [c - i for c, i in zip(cross, inner, strict=True)]  # paired: back-to-back calls
        print(
            f"   {name:<28} {statistics.median(inner):>11.3f} {p95(inner):>7.3f} "
            f"{statistics.median(cross):>10.3f} {p95(cross):>7.3f} "
            f"{statistics.median(added):>10.3f} {p95(added):>7.3f}"
        )
    service.stop()


def stats(bus: ZenohBus, reset: bool = False) -> dict:
    replies = bus.query(stats_key(KEYS), b"reset" if reset else b"", timeout_s=10)
    return json.loads(replies[0].payload)


def throughput(bus: ZenohBus, frames: int) -> None:
    rng = np.random.default_rng(0)
    frame = RgbdFrame(
        camera="head",
        stamp_s=0.0,
        seq=0,
        rgb=rng.integers(0, 256, (480, 640, 3), dtype=np.uint8),
        depth=rng.random((480, 640), dtype=np.float32),
        K=np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]]),
        T_world_camera=np.eye(4),
    )
    start = time.perf_counter()
    payload = encode(frame)
    encode_ms = (time.perf_counter() - start) * 1e3
    start = time.perf_counter()
    decode(payload, RgbdFrame)
    decode_ms = (time.perf_counter() - start) * 1e3
    key = frames_key(KEYS)
    for _ in range(20):
        bus.publish(key, payload)
    deadline = time.monotonic() + 30
    while stats(bus)["count"] < 20 and time.monotonic() < deadline:
        time.sleep(0.05)
    stats(bus, reset=True)
    sent_at = time.monotonic()
    for _ in range(frames):
        bus.publish(key, payload)
    sent_s = time.monotonic() - sent_at
    deadline = time.monotonic() + 60
    got = stats(bus)
    while got["count"] + got["bad"] < frames and time.monotonic() < deadline:
        time.sleep(0.02)
        got = stats(bus)
    elapsed = got["last_s"] - sent_at
    mb = got["nbytes"] / 1e6
    print(
        f"\n2. RGBD 640x480 throughput: {frames} frames of {len(payload) / 1e6:.3f} MB, one subscriber process"
    )
    print(
        f"   received {got['count']} valid, {got['bad']} bad, in {elapsed:.3f} s (publishing took {sent_s:.3f} s)"
    )
    print(f"   {got['count'] / elapsed:.1f} messages/s, {mb / elapsed:.1f} MB/s")
    print(f"   encode {encode_ms:.2f} ms, decode+check {decode_ms:.3f} ms per frame (in-process)")


def scaling(base: Path, task: int, nsim: int, repeats: int, one_stack_bus: ZenohBus) -> None:
    request = solve_request(task, [1, 2, 3], nsim)
    whole = solve_request(task, [1, 2, 3], nsim, split=False)
    run_dir, endpoint = start_stack(base, instances=2, with_peer=False)
    one: list[Plan] = []
    two: list[Plan] = []
    alone: list[Plan] = []
    try:
        bus = ZenohBus.connect([endpoint])
        time.sleep(0.5)
        for _ in range(repeats):  # interleaved, so load from other users hits all alike
            one.append(request_plan(one_stack_bus, KEYS, request, timeout_s=600))
            two.append(request_plan(bus, KEYS, request, timeout_s=600))
            alone.append(request_plan(bus, KEYS, whole, timeout_s=600))
        bus.close()
    finally:
        control.down(run_dir)

    def summary(plan: Plan) -> list:
        return [
            (r.index, r.tool, {k: v for k, v in r.result.items() if k != "elapsed_s"})
            for r in plan.results
        ] + [plan.best_tool, plan.best]

    same = all(summary(p) == summary(one[0]) for p in [*one, *two, *alone])
    t_one = statistics.median(p.elapsed_s for p in one)
    t_two = statistics.median(p.elapsed_s for p in two)
    t_alone = statistics.median(p.elapsed_s for p in alone)
    costs = [statistics.median(p.results[i].solve_s for p in one) for i in range(3)]
    # the best any split of three whole tools over two instances can do: no tool is cut
    makespan = min(
        max(
            sum(c for c, m in zip(costs, mask, strict=True) if m),
            sum(c for c, m in zip(costs, mask, strict=True) if not m),
        )
        for mask in itertools.product([True, False], repeat=3)
    )
    print(f"\n3. task{task}, tools 1-3, nsim={nsim}, median of {repeats} interleaved requests")
    print(
        f"   per-tool solve [s] on one instance: {[round(c, 3) for c in costs]}; best tool {one[0].best_tool}"
    )
    print(
        f"   one instance: {t_one:.3f} s; two instances: {t_two:.3f} s (tools solved by "
        f"{[r.instance for r in two[0].results]}); two-instance stack with split=False: {t_alone:.3f} s"
    )
    print(
        f"   same plan: {same}; wall-time ratio one/two: {t_one / t_two:.2f}x "
        f"(best possible for these tool costs: {sum(costs) / makespan:.2f}x)"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--requests", type=int, default=300, help="queries per latency case (>= 200)"
    )
    parser.add_argument("--solve-nsim", type=int, default=20, help="nsim of the latency solve case")
    parser.add_argument("--frames", type=int, default=300, help="RGBD frames to publish")
    parser.add_argument(
        "--task", type=int, default=2, choices=[1, 2, 3], help="task of the scaling case"
    )
    parser.add_argument("--nsim", type=int, default=3200, help="nsim of the scaling case")
    parser.add_argument("--repeats", type=int, default=5, help="requests per scaling case")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="toolcog-bench-") as tmp:
        base = Path(tmp)
        run_dir, endpoint = start_stack(base, instances=1, with_peer=True)
        try:
            bus = ZenohBus.connect([endpoint])
            time.sleep(0.5)
            print(
                f"router {endpoint}; services in their own processes; {len(__import__('os').sched_getaffinity(0))} cores"
            )
            latency(bus, args.requests, args.solve_nsim)
            throughput(bus, args.frames)
            scaling(base, args.task, args.nsim, args.repeats, bus)
            bus.close()
        finally:
            print("\n" + control.down(run_dir))
            print(f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
