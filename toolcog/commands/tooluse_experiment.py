"""``toolcog tooluse-experiment``: Tables S2-S4 and seeded random placements, end to end.

Runs every scene of ``config/scenes/`` (the 12 placements of Tables S2-S4) and ``--random
N`` seeded placements out of the hand's reach and within a tool's (one of the rack's tools,
its true shape, has a plan: :class:`toolcog.sim.true_tools.ToolReach`; ``--box-only``: only
in the tools' box), each as ``toolcog task`` does (one report folder per scene under ``--out``), then writes a summary table and
figures (``summary.md``, ``summary.json``, ``success.png``, ``stages.png``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from toolcog.commands.task import add_run_options
from toolcog.limits import check_nsim, check_range, check_seed

SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes"
MAX_RANDOM = 1000


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "tooluse-experiment",
        help="run Tables S2-S4 and seeded random placements end to end (paper Sec. 4.6)",
        description="Every scene of config/scenes/ and N seeded random placements, each run "
        "as `toolcog task` does; a summary table and figures.",
    )
    parser.add_argument("--out", type=Path, default=Path("tooluse-experiment"))
    parser.add_argument("--random", type=int, default=0, help="seeded random placements (0)")
    parser.add_argument(
        "--box-only",
        action="store_true",
        help="random placements anywhere in the tools' box, not only where a rack tool "
        "(its true shape) has a plan",
    )
    parser.add_argument("--near", type=int, default=0, help="placements within the hand's reach")
    parser.add_argument("--seed", type=int, default=0, help="seed of the placements and runs")
    parser.add_argument("--only", nargs="*", default=None, help="scene names to run (all)")
    add_run_options(parser)
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from toolcog.commands.task import motion_templates, run_scene
    from toolcog.layout import WorldLayout
    from toolcog.limits import check_output_dir
    from toolcog.tooluse.experiment import summarise, write_summary
    from toolcog.tooluse.placements import near_scenes, random_scenes
    from toolcog.tooluse.scene import load_scene

    check_nsim(args.nsim, "--nsim")
    check_seed(args.seed, "--seed")
    check_range("--random", args.random, 0, MAX_RANDOM, "placements")
    check_range("--near", args.near, 0, MAX_RANDOM, "placements")
    out = check_output_dir("--out", args.out)
    layout = WorldLayout()
    scenes = [load_scene(p, layout=layout) for p in sorted(SCENES.glob("*.yaml"))]
    if args.random:
        from toolcog.kinematics.robot_config import load_robot_config
        from toolcog.sim.true_tools import ToolReach
        from toolcog.tooluse.placements import DEFAULT_RACK

        olivia = load_robot_config("olivia")
        reach = None if args.box_only else ToolReach(olivia, layout, DEFAULT_RACK)
        scenes += random_scenes(args.random, args.seed, olivia, layout, tool_can_do=reach)
    scenes += near_scenes(args.near, args.seed, layout) if args.near else []
    if args.only is not None:
        scenes = [s for s in scenes if s.name in set(args.only)]
    templates = motion_templates(args.templates)
    results: list[dict[str, Any]] = []
    for scene in tqdm(scenes, desc="tool-use scenes", unit="scene"):
        seed = scene.seed if scene.seed is not None else args.seed
        folder = out / scene.name
        results.append(
            run_scene(
                scene, seed, args.nsim, templates, not args.open_loop, folder, not args.no_hand
            )
        )
        (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    summary = summarise(results)
    write_summary(out, results, summary)
    json.dump(summary, sys.stdout, indent=2)
    sys.stdout.write("\n")
    return 0
