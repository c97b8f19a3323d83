"""``toolcog task``: one tool-use scene end to end in SAPIEN (paper Sec. 4.6).

Perceive the table, try the bare hand, else turn to the rack, perceive its objects, choose
a tool by utility, grasp it and do the task with it; write a report folder. The command
contract is in the README ("Commands").
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from toolcog.errors import ToolcogError
from toolcog.limits import check_nsim, check_seed
from toolcog.tooluse.motion_templates import TEMPLATE_SOURCES

DEFAULT_NSIM = 800


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "task",
        help="run one tool-use scene end to end in SAPIEN (paper Sec. 4.6)",
        description="Perceive the scene, try the bare hand, else choose a tool from the rack "
        "by utility, grasp it and do the task with it; writes a report folder.",
    )
    parser.add_argument("scene", type=Path, help="scene YAML, e.g. config/scenes/s2_trial1.yaml")
    parser.add_argument(
        "--report", type=Path, default=None, help="report folder (default toolcog-reports/SCENE)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")
    parser.add_argument(
        "--record",
        type=Path,
        default=None,
        help="also write the report folder as a Rerun recording (FILE.rrd)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the world's noise and of the search (default: the scene's, else 0)",
    )
    add_run_options(parser)
    parser.set_defaults(handler=run)


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """Options shared with ``toolcog tooluse-experiment``."""
    parser.add_argument(
        "--nsim", type=int, default=DEFAULT_NSIM, help=f"MCTS simulations per tool ({DEFAULT_NSIM})"
    )
    parser.add_argument(
        "--templates",
        choices=TEMPLATE_SOURCES,
        default="learnt",
        help="functionality templates: learnt with the robot's own hand (learnt first when "
        "not cached, about 40 s each), the synthetic examples, or both",
    )
    parser.add_argument(
        "--open-loop", action="store_true", help="execute the plan without looking again"
    )
    parser.add_argument(
        "--no-hand",
        action="store_true",
        help="skip the bare-hand check: go to the rack at once (tests tool use anywhere)",
    )


def run(args: argparse.Namespace) -> int:
    from toolcog.layout import WorldLayout
    from toolcog.limits import check_output_dir
    from toolcog.tooluse.scene import load_scene

    check_nsim(args.nsim, "--nsim")
    if args.seed is not None:
        check_seed(args.seed, "--seed")
    if args.record is not None and args.record.suffix != ".rrd":
        raise ToolcogError(f"--record: a Rerun recording is a .rrd file, got {args.record}")
    scene = load_scene(args.scene, layout=WorldLayout())
    folder = check_output_dir("--report", args.report or Path("toolcog-reports") / scene.name)
    seed = args.seed if args.seed is not None else (scene.seed or 0)
    templates = motion_templates(args.templates)
    outcome = run_scene(
        scene, seed, args.nsim, templates, not args.open_loop, folder, not args.no_hand
    )
    if args.record is not None:
        from toolcog.recording import record_report

        record_report(folder, args.record)
    if args.json:
        json.dump(outcome, sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(summary_line(outcome, folder))
    return 0


def summary_line(outcome: dict[str, Any], folder: Path) -> str:
    result = "success" if outcome["success"] else f"failed ({outcome['failure_stage']})"
    tool = outcome["tool"] or "the bare hand"
    line = (
        f"{outcome['scene']}: {result} with {tool}; object {outcome['final_distance_m']:.3f} m "
        f"from the target; {outcome['elapsed_s']:.1f} s; report in {folder}"
    )
    return line + (f"\n  {outcome['reason']}" if outcome["reason"] else "")


def learn_missing(source: str) -> None:
    """Acquire the learnt templates of every motion that are not cached yet (about 40 s each,
    in SAPIEN), when ``source`` uses learnt ones."""
    if source not in ("learnt", "both"):
        return
    from toolcog.commands.learn import learn_or_load
    from toolcog.tooluse.perceive_tools import MOTION_TEMPLATES

    for tasks in MOTION_TEMPLATES.values():
        for task in tasks:
            learn_or_load(task, announce=_say)


def motion_templates(source: str) -> dict[str, list[Any]]:
    """The functionality templates of each motion: learnt (acquired now when not cached),
    the synthetic examples, or both (the union: a rack object backed by either)."""
    from toolcog.tooluse.motion_templates import cached_motion_templates

    learn_missing(source)
    return dict(cached_motion_templates(source))


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def run_scene(
    scene: Any,
    seed: int,
    nsim: int,
    templates: dict[str, list[Any]],
    closed_loop: bool,
    folder: Path,
    try_hand: bool = True,
) -> dict[str, Any]:
    """Run one scene in SAPIEN and write its report folder; returns the outcome object."""
    import numpy as np

    from toolcog.sim.tooluse_task import SapienTaskWorld
    from toolcog.tooluse.pipeline import TaskOptions, run_task
    from toolcog.tooluse.planner import LocalPlanner
    from toolcog.tooluse.report import write_report
    from toolcog.tooluse.tooluse_robot import ToolUseRobot

    started = time.perf_counter()

    def progress(stage: str) -> None:
        _say(f"[{time.perf_counter() - started:6.1f} s] {scene.name}: {stage}")

    progress("building the world")
    world = SapienTaskWorld.build(scene, np.random.default_rng(seed))
    robot = ToolUseRobot(world.world.robot_config, world.layout, fixtures=world.fixtures())
    options = TaskOptions(nsim=nsim, seed=seed, closed_loop=closed_loop, try_hand=try_hand)
    report = run_task(scene, world, LocalPlanner(robot, templates), options, progress=progress)
    write_report(folder, report, world.snapshots)
    progress("done" if report.success else f"failed ({report.failure_stage}): {report.reason}")
    return report.to_json()
