"""Planar augmentation speed: MCTS (Nsim = 3200) against exhaustive search, per task x tool.

Prints, from one run on one core: reward evaluations per second, MCTS time at Nsim = 3200
(median over seeds) and exhaustive time. Targets (issue 2): MCTS under 0.5 s per pair;
exhaustive over the Task 2 space (with via points) under 5 s.

    .venv/bin/python benchmarks/planar_mcts.py [--seeds 5] [--nsim 3200]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
from pathlib import Path  # noqa: E402

from toolcog.planar.solve import default_arm, solve  # noqa: E402
from toolcog.planar.task import load_task  # noqa: E402
from toolcog.planar.tool2d import load_tool  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "config" / "planar"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--nsim", type=int, default=3200)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    default_arm()  # load the URDF once, outside the timings
    print(f"one core; MCTS Nsim = {args.nsim}, median over {args.seeds} seeds\n")
    header = (
        f"{'task':6} {'tool':6} {'space':>7} {'mcts evals':>10} {'mcts [s]':>9} {'evals/s':>9} "
        f"{'exh. [s]':>9} {'exh. evals/s':>12} {'pushes/s':>9}"
    )
    print(header)
    print("-" * len(header))
    for task_file in sorted(CONFIG.glob("task*.yaml")):
        task = load_task(task_file)
        for tool_file in sorted((CONFIG / "tools").glob("*.yaml")):
            tool = load_tool(tool_file)
            runs = [solve(task, tool, "mcts", args.nsim, seed) for seed in range(args.seeds)]
            mcts_time = statistics.median(r.elapsed_s for r in runs)
            mcts_evals = statistics.median(r.evaluations for r in runs)
            exhaustive = min(
                (solve(task, tool, "exhaustive") for _ in range(3)), key=lambda r: r.elapsed_s
            )
            print(
                f"{task.name:6} {tool.name:6} {exhaustive.evaluations:7d} {mcts_evals:10.0f} "
                f"{mcts_time:9.3f} {mcts_evals / mcts_time:9.0f} {exhaustive.elapsed_s:9.3f} "
                f"{exhaustive.evaluations / exhaustive.elapsed_s:12.0f} "
                f"{exhaustive.pushes_checked / exhaustive.elapsed_s:9.0f}"
            )
    print(
        "\nspace: valid actions (grasp x orientation x push [x via x push]); evals: distinct"
        " actions whose reward was computed; pushes/s: single pushes checked over the sweep"
        " per second in the exhaustive run."
    )


if __name__ == "__main__":
    main()
