"""Many tool-use tasks in one `toolcog up`: success against the in-process pipeline on the
same scenes and seeds, lost plans and statuses, each service's memory over the run, and the
time the services add to a task.

The stack (sim, perception, augmentation, executor on loopback) is started once; each
seeded random placement (object out of the hand's reach, within a tool's; Sec. 4.6) is
loaded into the sim and run by the coordinator through the services. A subscriber counts
every plan on ``…/augmentation/plan`` and every outcome on ``…/executor/status`` against
what the coordinator asked for (a plan or an outcome missing is "lost"). After each task
the RSS of every service process is read from /proc. With ``--in-process`` the same scenes
then run in this process (``toolcog task``'s pipeline: SapienTaskWorld + LocalPlanner) for
the success rate and the time per task beside the stack's. Prints figures, asserts nothing.

Run: python benchmarks/stack_tasks.py [--n 10] [--seed 0] [--templates example] [--in-process | --only-in-process]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path
from statistics import median
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import yaml

from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.messages import decode, peek_type
from toolcog.messages.executor import ExecutorStatus
from toolcog.sim.true_tools import ToolReach
from toolcog.tooluse.pipeline import TaskOptions
from toolcog.tooluse.placements import DEFAULT_RACK, random_scenes
from toolcog_services import control
from toolcog_services.coordinator.session import StackSession
from toolcog_services.run_dir import RunDir
from toolcog_services.supervisor import PROJECT_ROOT


class Counter:
    """Plans and executor outcomes seen on the bus, by kind."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.plans: dict[str, int] = {}
        self.outcomes: dict[str, int] = {}

    def on_plan(self, _key: str, payload: bytes) -> None:
        if peek_type(payload)[0] != "RobotPlan":
            return
        from toolcog.messages.tooluse import RobotPlan

        kind = decode(payload, RobotPlan).kind
        with self.lock:
            self.plans[kind] = self.plans.get(kind, 0) + 1

    def on_status(self, _key: str, payload: bytes) -> None:
        status = decode(payload, ExecutorStatus)
        if status.phase == "outcome":
            with self.lock:
                self.outcomes[status.kind] = self.outcomes.get(status.kind, 0) + 1

    def snapshot(self) -> tuple[dict[str, int], dict[str, int]]:
        with self.lock:
            return dict(self.plans), dict(self.outcomes)


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def stack_file(templates: str, port: int, folder: Path) -> Path:
    data = yaml.safe_load((PROJECT_ROOT / "config" / "stack.yaml").read_text())
    data["services"]["perception"]["env"]["TOOLCOG_PERCEPTION_TEMPLATES"] = templates
    data["zenoh"]["listen"] = [f"tcp/127.0.0.1:{port}"]
    path = folder / "stack.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def minus(a: dict[str, int], b: dict[str, int]) -> dict[str, int]:
    return {k: a.get(k, 0) - b.get(k, 0) for k in set(a) | set(b) if a.get(k, 0) != b.get(k, 0)}


def run_stack(scenes: list[Any], args: argparse.Namespace, folder: Path) -> list[dict[str, Any]]:
    folder.mkdir(parents=True, exist_ok=True)
    run_dir = RunDir(folder / "run")
    up = control.up(run_dir, str(stack_file(args.templates, args.port, folder)), timeout_s=300)
    if not up.ok:
        sys.exit(f"toolcog up failed: {up.message}")
    rows: list[dict[str, Any]] = []
    try:
        session = StackSession.connect(run_dir, timeout_s=900, progress=print)
        counter = Counter()
        session.bus.subscribe(session.keys.augmentation_plan, counter.on_plan)
        session.bus.subscribe(session.keys.executor_status, counter.on_status)
        time.sleep(1.0)  # the subscriptions reach the router
        pids = {s["instance"]: s["pid"] for s in control.status(run_dir)["services"]}  # type: ignore[index]
        rss0 = {name: rss_mb(pid) for name, pid in pids.items()}
        for k, scene in enumerate(scenes):
            before = counter.snapshot()
            started = time.perf_counter()
            options = TaskOptions(nsim=args.nsim, seed=scene.seed or 0)
            outcome = session.run_scene(scene, scene.seed or 0, options, folder / scene.name, None)
            time.sleep(0.5)  # the last status on its way
            plans, outcomes = (minus(a, b) for a, b in zip(counter.snapshot(), before, strict=True))
            calls = outcome["stack_calls"]
            lost_plans = sum(calls["augmentation"].values()) - sum(plans.values())
            lost_status = sum(calls["executor"].values()) - sum(outcomes.values())
            now = control.status(run_dir)
            restarts = sum(s["restarts"] for s in now["services"])  # type: ignore[index]
            rss = {name: rss_mb(pid) for name, pid in pids.items()}
            rows.append(
                {
                    **{k2: outcome[k2] for k2 in ("scene", "success", "tool", "failure_stage")},
                    "reason": outcome["reason"][:120],
                    "replans": outcome.get("replans", 0),
                    "tool_switches": len(outcome.get("tool_switches", ())),
                    "wall_s": time.perf_counter() - started,
                    "elapsed_s": outcome["elapsed_s"],
                    "lost_plans": lost_plans,
                    "lost_status": lost_status,
                    "restarts": restarts,
                    "rss_mb": rss,
                }
            )
            r = rows[-1]
            print(
                f"stack {k + 1}/{len(scenes)} {r['scene']}: success {r['success']} "
                f"({r['failure_stage']}) {r['wall_s']:.1f} s; lost plans {lost_plans}, lost "
                f"status {lost_status}; RSS " + ", ".join(f"{n} {v:.0f}" for n, v in rss.items())
            )
        rows.append({"rss0_mb": rss0})
        session.close()
    finally:
        print(control.down(run_dir))
    return rows


def run_in_process(
    scenes: list[Any], args: argparse.Namespace, folder: Path
) -> list[dict[str, Any]]:
    from toolcog.commands.task import motion_templates, run_scene

    templates = motion_templates(args.templates)
    rows = []
    for k, scene in enumerate(scenes):
        started = time.perf_counter()
        outcome = run_scene(scene, scene.seed or 0, args.nsim, templates, True, folder / scene.name)
        rows.append(
            {
                **{k2: outcome[k2] for k2 in ("scene", "success", "tool", "failure_stage")},
                "wall_s": time.perf_counter() - started,
                "elapsed_s": outcome["elapsed_s"],
            }
        )
        print(f"in-process {k + 1}/{len(scenes)} {scene.name}: success {outcome['success']}")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10, help="random placements")
    parser.add_argument("--seed", type=int, default=0, help="seed of the placements")
    parser.add_argument("--nsim", type=int, default=800)
    parser.add_argument("--templates", default="example", choices=("learnt", "example", "both"))
    parser.add_argument("--in-process", action="store_true", help="also run them in one process")
    parser.add_argument(
        "--only-in-process", action="store_true", help="run them in one process only (no stack)"
    )
    parser.add_argument(
        "--box-only", action="store_true", help="placements not checked against the true tools"
    )
    parser.add_argument("--port", type=int, default=17561)
    parser.add_argument("--out", type=Path, default=None, help="where the JSON goes")
    args = parser.parse_args()
    layout = WorldLayout()
    olivia = load_robot_config("olivia")
    reach = None if args.box_only else ToolReach(olivia, layout, DEFAULT_RACK)
    scenes = random_scenes(args.n, args.seed, olivia, layout, tool_can_do=reach)
    folder = Path(tempfile.mkdtemp(prefix="stack-tasks-"))
    if args.only_in_process:
        local = run_in_process(scenes, args, folder / "local")
        ok = sum(r["success"] for r in local)
        print(f"\nin process: {ok}/{len(local)} succeeded (seed {args.seed}, held out)")
        out = args.out or folder / "stack_tasks.json"
        out.write_text(json.dumps({"in_process": local}, indent=1))
        print(f"details: {out}")
        return
    stack = run_stack(scenes, args, folder / "stack")
    rss0 = stack.pop()["rss0_mb"]
    local = run_in_process(scenes, args, folder / "local") if args.in_process else []

    print(
        f"\n{len(scenes)} random placements (seed {args.seed}, held out), nsim {args.nsim}, {args.templates} templates"
    )
    ok = sum(r["success"] for r in stack)
    print(f"stack:      {ok}/{len(stack)} succeeded; lost plans {sum(r['lost_plans'] for r in stack)}, "
          f"lost statuses {sum(r['lost_status'] for r in stack)}, restarts {stack[-1]['restarts']}")  # fmt: skip
    switched = [r for r in stack if r["tool_switches"]]
    print(f"            a tool put back for another in {len(switched)} tasks, "
          f"{sum(r['success'] for r in switched)} of them succeeded")  # fmt: skip
    if local:
        ok_local = sum(r["success"] for r in local)
        same = sum(a["success"] == b["success"] for a, b in zip(stack, local, strict=True))
        print(
            f"in process: {ok_local}/{len(local)} succeeded; same outcome on {same}/{len(local)} scenes"
        )
        added = [a["wall_s"] - b["wall_s"] for a, b in zip(stack, local, strict=True)]
        print(f"time per task: stack median {median(r['wall_s'] for r in stack):.1f} s, in process "
              f"{median(r['wall_s'] for r in local):.1f} s; added by the services: median "
              f"{median(added):.1f} s (min {min(added):.1f}, max {max(added):.1f})")  # fmt: skip
    print("RSS per service [MB]: first task's start -> after each task (min / max / last)")
    for name in rss0:
        series = [r["rss_mb"][name] for r in stack]
        print(
            f"  {name:<14} {rss0[name]:7.0f} -> {min(series):7.0f} / {max(series):7.0f} / {series[-1]:7.0f}"
        )
    out = args.out or folder / "stack_tasks.json"
    out.write_text(json.dumps({"stack": stack, "in_process": local, "rss0_mb": rss0}, indent=1))
    print(f"details: {out}")


if __name__ == "__main__":
    main()
