"""``toolcog planar-experiment``: all 9 task x tool pairs of paper Sec. 4.5, with figures."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from toolcog.errors import ConfigError
from toolcog.limits import MAX_LEVELS, MAX_SEEDS, check_nsim, check_output_dir, check_range

CONFIG = Path(__file__).resolve().parents[2] / "config" / "planar"


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "planar-experiment",
        help="run the planar experiment: Fig. 4 heat maps, Table S1, Fig. S6 convergence",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("runs/planar-experiment"), help="report folder"
    )
    parser.add_argument(
        "--tasks", type=Path, nargs="+", default=None, help="task YAMLs (default: tasks 1-3)"
    )
    parser.add_argument(
        "--tools", type=Path, nargs="+", default=None, help="tool YAMLs (default: tools 1-3)"
    )
    parser.add_argument("--nsim", type=int, default=3200, help="MCTS simulations of the main runs")
    parser.add_argument(
        "--seeds", type=int, default=20, help="seeds per Nsim in the convergence study"
    )
    parser.add_argument("--levels", type=int, nargs="+", default=[400, 800, 1600, 3200])
    parser.add_argument(
        "--extra-levels",
        type=int,
        nargs="*",
        default=[6400, 12800, 25600, 51200],
        help="Nsim tried on via tasks until 95%% of seeds reach the optimum",
    )
    parser.add_argument("--params", type=Path, default=None, help="reward/search parameters YAML")
    parser.set_defaults(handler=run)


def check_arguments(args: argparse.Namespace) -> None:
    """Every budget within toolcog.limits and the report folder writable, before any run."""
    check_nsim(args.nsim, "--nsim")
    check_range("--seeds", args.seeds, 1, MAX_SEEDS, "seeds per Nsim")
    for option, levels in (("--levels", args.levels), ("--extra-levels", args.extra_levels)):
        if len(levels) > MAX_LEVELS:
            raise ConfigError(f"{option}: {len(levels)} levels, above the maximum {MAX_LEVELS}")
        for level in levels:
            check_nsim(level, option)
    if not args.levels:
        raise ConfigError("--levels needs at least one Nsim")
    check_output_dir("--out", args.out)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from toolcog.planar.experiment import (
        ExperimentSettings,
        count_runs,
        run_experiment,
        write_report,
    )
    from toolcog.planar.params import load_params
    from toolcog.planar.task import load_task
    from toolcog.planar.tool2d import load_tool

    check_arguments(args)
    tasks = [load_task(p) for p in (args.tasks or sorted(CONFIG.glob("task*.yaml")))]
    tools = [load_tool(p) for p in (args.tools or sorted((CONFIG / "tools").glob("*.yaml")))]
    settings = ExperimentSettings(
        nsim=args.nsim,
        seeds=args.seeds,
        levels=tuple(args.levels),
        extra_levels=tuple(args.extra_levels),
    )
    params = load_params(args.params) if args.params else None
    with tqdm(total=count_runs(len(tasks), len(tools), settings), unit="run", desc="planar") as bar:

        def progress(label: str) -> None:
            bar.set_postfix_str(label, refresh=False)
            bar.update()

        report = run_experiment(tasks, tools, settings, params, progress)
    files = write_report(report, tasks, tools, args.out)
    print((args.out / "summary.md").read_text())
    print(f"wrote {len(files)} files to {args.out}")
    return 0
