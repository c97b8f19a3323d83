"""The full-robot tool choice split across two augmentation processes against one: wall
time, and whether the choice is the same (and the same as the library's in this process).

The tools are those of the Sec. 4.6 rack seen in SAPIEN and perceived
(``perceive_rack`` with the example templates), the task Table S2's first placement. Two
instances run as processes (``python -m toolcog_services.augmentation``) on a Zenoh
router in this process; each request goes once with ``split=False`` (one instance
searches every tool) and once with ``split=True`` (the tools go one at a time to whichever
instance is free), interleaved, after a warm-up that has each instance build its robot and
search every tool once (on its part key).

    .venv/bin/python benchmarks/robot_augmentation_split.py [--nsim 200] [--repeats 3]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import itertools  # noqa: E402
import json  # noqa: E402
import socket  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import zenoh  # noqa: E402

from toolcog.kinematics.poses import SE3  # noqa: E402
from toolcog.kinematics.robot_config import load_robot_config  # noqa: E402
from toolcog.layout import WorldLayout  # noqa: E402
from toolcog.messages import Keys, encode  # noqa: E402
from toolcog.messages.sim import fixture_messages  # noqa: E402
from toolcog.messages.tooluse import (  # noqa: E402
    RobotPartReply,
    RobotSolvePart,
    RobotSolveRequest,
)
from toolcog.messages.tree import to_tree  # noqa: E402
from toolcog.motion.planning_scene import Box  # noqa: E402
from toolcog.perception.template import example_template_sets  # noqa: E402
from toolcog.planar.task import Circle, PlanarTask  # noqa: E402
from toolcog.sim.rack_views import see_rack_objects  # noqa: E402
from toolcog.sim.tooluse_world import tooluse_world  # noqa: E402
from toolcog.tooluse.grasp_balance import holdable_grasps  # noqa: E402
from toolcog.tooluse.perceive_tools import perceive_rack  # noqa: E402
from toolcog.tooluse.perceived_tool import PerceivedTool  # noqa: E402
from toolcog.tooluse.robot_solve import ToolChoice, choose_tool  # noqa: E402
from toolcog.tooluse.tooluse_robot import ToolUseRobot  # noqa: E402
from toolcog_services.augmentation.client import ask  # noqa: E402
from toolcog_services.augmentation.robot_client import ServicePlanner  # noqa: E402
from toolcog_services.zenoh_bus import ZenohBus, router_config  # noqa: E402

KEYS = Keys("bench_robot")
TASK = PlanarTask("S2-1", Circle(np.array([0.89, 0.16]), 0.04), np.array([0.94, -0.09]))
INSTANCES = ("a", "b")


def perceived_rack(names: list[str]) -> tuple[list[PerceivedTool], list[Box]]:
    """The rack's tools as the pipeline perceives them, and its pegs as planning boxes."""
    rng = np.random.default_rng(0)
    world = tooluse_world((0.89, 0.16), (0.94, -0.09), np.zeros((0, 2)), names, rng)
    seen = see_rack_objects(world, rng)
    sets = example_template_sets()
    rack = perceive_rack(seen, {"push": sets["push-forward"], "pull": sets["pull-back"]})
    if rack.rejected:
        print(f"not tools: {dict(rack.rejected)}")
    force = load_robot_config("olivia").gripper.force
    tools = [holdable_grasps(t, force) for t in rack.tools]
    pegs = [
        Box(f"peg{i}", tuple(2.0 * b.half), SE3.from_translation(b.center))  # type: ignore[arg-type]
        for i, b in enumerate(world.fixtures)
    ]
    return tools, pegs


def comparable(choice: ToolChoice) -> str:
    """The choice without wall times, with every action's utility."""
    results = []
    for r in choice.results:
        d = r.to_dict()
        d.pop("elapsed_s")
        d["utilities"] = sorted([list(a), u] for a, u in r.utilities.items())
        results.append(d)
    return json.dumps([choice.best.tool if choice.best else None, choice.reason, results])


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def start_instances(endpoint: str) -> list[subprocess.Popen[bytes]]:
    command = [sys.executable, "-m", "toolcog_services.augmentation", "--connect", endpoint]
    return [
        subprocess.Popen([*command, "--namespace", KEYS.namespace, "--instance", name])
        for name in INSTANCES
    ]


def wait_alive(bus: ZenohBus, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    want = {KEYS.alive("augmentation", n) for n in INSTANCES}
    while not want <= set(bus.alive(KEYS.alive_pattern("augmentation"), timeout_s=1.0)):
        if time.monotonic() > deadline:
            raise SystemExit("the augmentation instances did not come up")
        time.sleep(0.5)


def warm_up(
    bus: ZenohBus, name: str, tools: list[PerceivedTool], pegs: list[Box], nsim: int
) -> None:
    """Every tool searched once on instance ``name`` (its part key)."""
    part = RobotSolvePart(
        task=to_tree(TASK),
        tools=[to_tree(t) for t in tools],
        indices=list(range(len(tools))),
        motion="push",
        nsim=nsim,
        fixtures=fixture_messages(pegs),
        request_id=f"warm-up-{name}",
    )
    key = KEYS.augmentation_robot_part(name)
    ask(bus, key, encode(part), RobotPartReply, timeout_s=600)


def best_split(costs: list[float]) -> float:
    """The shortest wall time [s] of tools of these search times over two instances with a
    core each (no tool cut)."""
    total = sum(costs)
    shares = (
        sum(c for c, on_one in zip(costs, mask, strict=True) if on_one)
        for mask in itertools.product([True, False], repeat=len(costs))
    )
    return min(max(share, total - share) for share in shares)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nsim", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--tools", nargs="+", default=["l_tool", "t_tool", "stick"])
    args = parser.parse_args()

    started = time.perf_counter()
    tools, pegs = perceived_rack(args.tools)
    print(f"perceived {[t.label for t in tools]} in {time.perf_counter() - started:.1f} s")
    request = RobotSolveRequest(
        task=to_tree(TASK), tools=[to_tree(t) for t in tools], motion="push", nsim=args.nsim
    )
    points = [len(t.points) for t in tools]
    print(f"  a solve request is {len(encode(request)) / 1e3:.0f} kB (cloud points {points})")
    robot = ToolUseRobot(load_robot_config("olivia"), WorldLayout(), fixtures=pegs)
    started = time.perf_counter()
    here = choose_tool(TASK, tools, robot.with_obstacles(()), "push", nsim=args.nsim)
    t_here = time.perf_counter() - started

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = zenoh.open(router_config([endpoint]))
    processes = start_instances(endpoint)
    bus = ZenohBus.connect([endpoint])
    try:
        wait_alive(bus)
        split = ServicePlanner(bus, KEYS, "olivia", pegs, timeout_s=600)
        whole = ServicePlanner(bus, KEYS, "olivia", pegs, timeout_s=600, split=False)
        for name in INSTANCES:  # warm-up: each instance builds its robot, keeps every tool
            warm_up(bus, name, tools, pegs, args.nsim)
        one: list[float] = []
        two: list[float] = []
        alone: list[list[float]] = []  # per-tool search times on one instance [s]
        choices = []
        for _ in range(args.repeats):  # interleaved, so load from other users hits both alike
            for planner, times in ((whole, one), (split, two)):
                choices.append(planner.choose(TASK, tools, "push", args.nsim, 0))
                assert planner.last_choice is not None
                times.append(planner.last_choice.elapsed_s)
                reply = planner.last_choice
                if planner is whole:
                    alone.append(reply.solve_s)
                per_tool = [round(s, 2) for s in reply.solve_s]
                print(f"  searched by {reply.solved_by}: per-tool search {per_tool} s")
    finally:
        bus.close()
        for process in processes:
            process.terminate()
        for process in processes:
            process.wait(timeout=30)
        router.close()

    same = {comparable(c) for c in choices}
    t_one, t_two = statistics.median(one), statistics.median(two)
    best = here.best.tool if here.best else None
    print(f"\nS2-1, {len(tools)} tools, nsim={args.nsim}, median of {args.repeats} interleaved")
    print(f"  in this process (choose_tool): {t_here:.2f} s, best {best}")
    print(f"  one instance (split=False): {t_one:.2f} s   {[round(t, 2) for t in one]}")
    print(f"  two instances (split=True): {t_two:.2f} s   {[round(t, 2) for t in two]}")
    costs = [statistics.median(c) for c in zip(*alone, strict=True)]
    makespan = best_split(costs)
    print(f"  one/two wall-time ratio: {t_one / t_two:.2f}x (cores: {os.cpu_count()}; best")
    print(
        f"    possible with a free core per instance, for these tool costs: {sum(costs) / makespan:.2f}x)"
    )
    print(f"  every answer identical: {len(same) == 1}", end="; ")
    print(f"equal to the in-process choice: {same == {comparable(here)}}")
    print(f"  load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
