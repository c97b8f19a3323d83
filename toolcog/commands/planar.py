"""``toolcog planar``: solve one planar augmentation problem (the README's command contract)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from toolcog.limits import check_nsim, check_seed


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "planar",
        help="solve one planar tool-use problem (paper Sec. 4.5)",
        description="Find the best grasp and push pair of a 2D tool for a planar pushing task.",
    )
    parser.add_argument(
        "--task", required=True, type=Path, help="task YAML (config/planar/task1.yaml)"
    )
    parser.add_argument(
        "--tool", required=True, type=Path, help="tool YAML (config/planar/tools/tool1.yaml)"
    )
    parser.add_argument("--method", default="mcts", choices=["mcts", "exhaustive", "template"])
    parser.add_argument("--nsim", type=int, default=3200, help="MCTS simulations (default 3200)")
    parser.add_argument("--seed", type=int, default=0, help="MCTS random seed (default 0)")
    parser.add_argument("--params", type=Path, default=None, help="reward/search parameters YAML")
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from toolcog.planar.params import load_params
    from toolcog.planar.task import load_task
    from toolcog.planar.tool2d import load_tool

    check_nsim(args.nsim, "--nsim")
    check_seed(args.seed, "--seed")
    params = load_params(args.params) if args.params else None
    task, tool = load_task(args.task), load_tool(args.tool)

    from toolcog.planar.solve import solve

    result = solve(task, tool, args.method, args.nsim, args.seed, params)
    if args.json:
        json.dump(result.to_dict(), sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(f"{result.task} with {result.tool} ({result.method}): ", end="")
    if not result.feasible or result.best is None:
        print(f"infeasible; {result.evaluations} evaluations in {result.elapsed_s:.3f} s")
        return 0
    best = result.best
    print(
        f"grasp {best['grasp']} (orientation {best['orientation']}), push point {best['point']} "
        f"on segment {best['segment']}"
        + (f", via {best['via']} then point {best['point2']}" if "via" in best else "")
        + f"; utility {best['utility']:.4f}"
    )
    print(
        f"  {result.n_solutions} solutions, {result.evaluations} evaluations, "
        f"{result.elapsed_s:.3f} s"
    )
    return 0
