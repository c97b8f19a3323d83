"""``toolcog demo``: the whole stack doing one tool-use task (paper Sec. 4.6) over Zenoh.

``toolcog up`` (unless a stack already runs), the scene loaded into the sim service, the
task run by the coordinator through the perception, augmentation and executor services
only, a report folder with a Rerun recording, then ``toolcog down`` (only of a stack this
command started). The command contract is in the README ("Commands").
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from toolcog.errors import ToolcogError
from toolcog.limits import check_nsim, check_seed, check_timeout

#: The scene of a plain ``toolcog demo``: Table S2's first placement, out of the hand's reach.
DEFAULT_SCENE = "config/scenes/s2_trial1.yaml"
DEFAULT_STACK = "config/stack.yaml"


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="start the service stack, do one tool-use task through it, stop it",
        description="toolcog up, one full tool-use task through the services (sim, "
        "perception, augmentation, executor), a report folder and a Rerun recording, "
        "toolcog down. Headless.",
    )
    parser.add_argument(
        "scene", nargs="?", type=Path, default=None, help=f"scene YAML (default {DEFAULT_SCENE})"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")
    parser.add_argument(
        "--report",
        type=Path,
        default=None,
        help="report folder (default toolcog-reports/demo-SCENE)",
    )
    parser.add_argument(
        "--record",
        type=Path,
        default=None,
        help="Rerun recording to write (default REPORT/recording.rrd)",
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="seed (default: the scene's, else 0)"
    )
    parser.add_argument("--nsim", type=int, default=800, help="MCTS simulations per tool (800)")
    parser.add_argument("--config", default=DEFAULT_STACK, help=f"stack file ({DEFAULT_STACK})")
    parser.add_argument(
        "--run-dir",
        help="run directory of the stack (default $TOOLCOG_RUN_DIR, else .toolcog-run)",
    )
    parser.add_argument(
        "--timeout", type=float, default=900.0, help="longest wait for one stage's answer [s]"
    )
    parser.add_argument("--keep-up", action="store_true", help="leave the stack running afterwards")
    parser.set_defaults(handler=run)


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def learn_templates(stack: Any) -> None:
    """Acquire the learnt templates the stack's perception reads from the cache, when they
    are not there yet (about 40 s each, in SAPIEN, here: the stack's services only read)."""
    from toolcog.commands.task import learn_missing

    perception = stack.services.get("perception")
    if perception is not None:
        learn_missing(perception.env.get("TOOLCOG_PERCEPTION_TEMPLATES", "learnt"))


def run(args: argparse.Namespace) -> int:
    from toolcog.commands.stack import DEFAULT_STACK as STACK
    from toolcog.commands.task import summary_line
    from toolcog.layout import WorldLayout
    from toolcog.limits import check_output_dir
    from toolcog.tooluse.pipeline import TaskOptions
    from toolcog.tooluse.scene import load_scene
    from toolcog_services import control
    from toolcog_services.coordinator.session import StackSession
    from toolcog_services.run_dir import RunDir, default_run_dir
    from toolcog_services.stack_config import load_stack
    from toolcog_services.supervisor import PROJECT_ROOT

    check_nsim(args.nsim, "--nsim")
    check_timeout(args.timeout, "--timeout")
    if args.record is not None and args.record.suffix != ".rrd":
        raise ToolcogError(f"--record: a Rerun recording is a .rrd file, got {args.record}")
    if args.seed is not None:
        check_seed(args.seed, "--seed")
    scene_path = args.scene or PROJECT_ROOT / DEFAULT_SCENE
    scene = load_scene(scene_path, layout=WorldLayout())
    seed = args.seed if args.seed is not None else (scene.seed or 0)
    folder = check_output_dir(
        "--report", args.report or Path("toolcog-reports") / f"demo-{scene.name}"
    )
    record = args.record or folder / "recording.rrd"
    config = args.config
    if config == STACK and not Path(config).exists():
        config = str(PROJECT_ROOT / STACK)
    run_dir = RunDir(args.run_dir or default_run_dir())

    started = time.perf_counter()
    stages: dict[str, float] = {}
    ours = not run_dir.is_locked()
    if ours:
        learn_templates(load_stack(config))
        stages["learn"] = time.perf_counter() - started
    up_started = time.perf_counter()
    if ours:
        _say("toolcog demo: starting the stack (toolcog up)")
        result = control.up(run_dir, config, timeout_s=max(args.timeout, 300.0))
        if not result.ok:
            _say(f"toolcog demo: toolcog up failed: {result.message}")
            control.down(run_dir)
            return 1
    else:
        _say(f"toolcog demo: using the stack already running in {run_dir.path}")
    stages["up"] = time.perf_counter() - up_started
    try:
        session = StackSession.connect(run_dir, timeout_s=args.timeout, progress=_say)
        try:
            options = TaskOptions(nsim=args.nsim, seed=seed)
            outcome = session.run_scene(scene, seed, options, folder, record)
        finally:
            session.close()
    finally:
        if ours and not args.keep_up:
            down_started = time.perf_counter()
            _say("toolcog demo: stopping the stack (toolcog down)")
            _say(control.down(run_dir))
            stages["down"] = time.perf_counter() - down_started
    outcome["stack_stages"] = {**stages, **outcome.get("stack_stages", {})}
    outcome["demo_elapsed_s"] = time.perf_counter() - started
    (folder / "outcome.json").write_text(json.dumps(outcome, indent=1) + "\n")
    if args.json:
        json.dump(outcome, sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(summary_line(outcome, folder))
    print(f"recording: {record} (open it with: rerun {record})")
    return 0
