"""MCTS convergence on the planar pairs: the fraction of search seeds within 1% of the
exhaustive optimum at Nsim = 3200, on the nine paper pairs and on held-out Task 2 placements.

The nine pairs are what the search was developed against; the held-out placements (object,
target and obstacle of Task 2 moved at random by up to 10 cm, seeded, skipping placements
no tool can do) were not looked at while tuning. Prints one row per pair.

    .venv/bin/python benchmarks/planar_convergence.py [--seeds 20] [--nsim 3200] [--held-out 10]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import statistics  # noqa: E402
from collections.abc import Iterator  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from toolcog.planar.solve import default_arm, solve  # noqa: E402
from toolcog.planar.task import Circle, PlanarTask, load_task  # noqa: E402
from toolcog.planar.tool2d import Tool2D, load_tool  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "config" / "planar"


def paper_pairs() -> Iterator[tuple[PlanarTask, Tool2D]]:
    for task_file in sorted(CONFIG.glob("task*.yaml")):
        for tool_file in sorted((CONFIG / "tools").glob("*.yaml")):
            yield load_task(task_file), load_tool(tool_file)


def held_out_task2(n: int, seed: int = 2026) -> Iterator[PlanarTask]:
    """Task 2 with object, target and obstacle each moved uniformly within ±0.1 m."""
    base = load_task(CONFIG / "task2.yaml")
    rng = np.random.default_rng(seed)
    for k in range(n):
        jitter = rng.uniform(-0.1, 0.1, (3, 2))
        yield dataclasses.replace(
            base,
            name=f"task2-held-out-{k}",
            object=Circle(base.object.centre + jitter[0], base.object.radius),
            target=base.target + jitter[1],
            obstacles=(Circle(base.obstacles[0].centre + jitter[2], base.obstacles[0].radius),),
        )


def measure(task: PlanarTask, tool: Tool2D, seeds: int, nsim: int) -> dict[str, float] | None:
    """Within-1% fraction over search seeds, mean evaluations and times; None if infeasible."""
    exhaustive = solve(task, tool, "exhaustive")
    if not exhaustive.feasible:
        return None
    runs = [solve(task, tool, "mcts", nsim, seed) for seed in range(seeds)]
    return {
        "space": exhaustive.evaluations,
        "optimum": exhaustive.best_utility,
        "within": statistics.mean(r.best_utility >= 0.99 * exhaustive.best_utility for r in runs),
        "evals": statistics.mean(r.evaluations for r in runs),
        "mcts_s": statistics.median(r.elapsed_s for r in runs),
        "exh_s": exhaustive.elapsed_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--nsim", type=int, default=3200)
    parser.add_argument("--held-out", type=int, default=10)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    default_arm()
    print(f"one core; MCTS Nsim = {args.nsim}, {args.seeds} search seeds per pair\n")
    header = (
        f"{'set':9} {'task':18} {'tool':6} {'space':>7} {'optimum':>8} {'within 1%':>9} "
        f"{'mcts evals':>10} {'mcts [s]':>9} {'exh. [s]':>9}"
    )
    print(header)
    print("-" * len(header))
    pairs = [("paper", task, tool) for task, tool in paper_pairs()]
    tools = [load_tool(f) for f in sorted((CONFIG / "tools").glob("*.yaml"))]
    pairs += [("held-out", task, tool) for task in held_out_task2(args.held_out) for tool in tools]
    worst = {"paper": 1.0, "held-out": 1.0}
    for group, task, tool in tqdm(pairs, desc="pairs", leave=False):
        row = measure(task, tool, args.seeds, args.nsim)
        if row is None:
            tqdm.write(f"{group:9} {task.name:18} {tool.name:6} infeasible for this tool")
            continue
        worst[group] = min(worst[group], row["within"])
        tqdm.write(
            f"{group:9} {task.name:18} {tool.name:6} {row['space']:7.0f} {row['optimum']:8.4f} "
            f"{row['within']:9.2f} {row['evals']:10.0f} {row['mcts_s']:9.3f} {row['exh_s']:9.3f}"
        )
    print(
        f"\nworst within-1% fraction: paper pairs {worst['paper']:.2f}, "
        f"held-out placements {worst['held-out']:.2f}"
    )


if __name__ == "__main__":
    main()
