"""MCTS against the exhaustive search on the full robot (olivia), over tools perceived in
SAPIEN: per scene and tool, the exhaustive optimum, the fraction of MCTS seeds within 1% of
it, the evaluations and the wall time of each, and the bounds' effect (--ablation).

The tools: the L tool and the umbrella hung on the rack of the Sec. 4.6 world
(``toolcog.sim.tooluse_world``), seen by the rack cameras and perceived by
``toolcog.tooluse.perceive_tools.perceive_rack`` with the example templates (push:
push-forward; pull: pull-back). The scenes: Table S2 and S3 placements (push); the search
was tuned on S2-1 and S3-1 only, the others are held out. Table S4's umbrella placements
are run as pulls when the perceived umbrella has pull functionality, as pushes otherwise.

    .venv/bin/python benchmarks/tooluse_augmentation.py [--seeds 10] [--nsim 400]
        [--ablation] [--figures DIR]

Columns: the exhaustive optimum, its evaluations (actions) and wall time; the fraction of
MCTS seeds within 1% of the optimum, MCTS's full evaluations and bounded prefixes (means),
the first-sample IKs of each search (IK0: the bound's unit of work) and MCTS's wall time
(mean-max over seeds) [s].
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from toolcog.layout import WorldLayout  # noqa: E402
from toolcog.perception.template import example_template_sets  # noqa: E402
from toolcog.planar.task import Circle, PlanarTask  # noqa: E402
from toolcog.sim.rack_views import see_rack_objects  # noqa: E402
from toolcog.sim.tooluse_world import tooluse_world  # noqa: E402
from toolcog.tooluse.perceive_tools import perceive_rack  # noqa: E402
from toolcog.tooluse.perceived_tool import Motion, PerceivedTool  # noqa: E402
from toolcog.tooluse.robot_problem import RobotToolProblem  # noqa: E402
from toolcog.tooluse.robot_solve import solve_tool  # noqa: E402
from toolcog.tooluse.tooluse_robot import ToolUseRobot  # noqa: E402


@dataclass(frozen=True)
class Scene:
    name: str
    object: tuple[float, float]
    target: tuple[float, float]
    obstacle: tuple[float, float] | None
    motion: Motion
    tuned: bool


SCENES = (
    Scene("S2-1", (0.89, 0.16), (0.94, -0.09), None, "push", True),
    Scene("S3-1", (0.78, 0.28), (1.07, -0.03), (0.94, 0.16), "push", True),
    Scene("S2-2", (0.75, -0.47), (0.90, -0.33), None, "push", False),
    Scene("S2-4", (0.73, -0.17), (0.97, -0.28), None, "push", False),
    Scene("S3-2", (0.99, 0.19), (0.68, -0.08), (0.79, -0.01), "push", False),
    Scene("S4-1", (0.85, 0.40), (0.86, 0.50), None, "pull", False),
)

#: The bound sets compared by --ablation (see toolcog.tooluse.robot_space).
ABLATION = {
    "UCT, rack+cheap bounds": (("rack", "cheap"), False, False),
    "+ first-sample bound": (("rack", "cheap", "start"), False, False),
    "+ dominance pruning": (("rack", "cheap", "start"), True, False),
    "+ greedy rollouts": (("rack", "cheap", "start"), True, True),
    "+ lookahead (default)": (("rack", "cheap", "start", "lookahead"), True, True),
    "+ first-push bound": (("rack", "cheap", "start", "lookahead", "first"), True, True),
}


def perceive_tools(seed: int) -> list[PerceivedTool]:
    """The L tool and the umbrella on the rack, seen and perceived (640 x 480 cameras)."""
    rng = np.random.default_rng(seed)
    world = tooluse_world(
        (0.89, 0.16), (0.94, -0.09), np.zeros((0, 2)), ["l_tool", "umbrella"], rng
    )
    seen = see_rack_objects(world, rng)
    sets = example_template_sets()
    templates = {"push": sets["push-forward"], "pull": sets["pull-back"]}
    # for the report only: which library object each seen cluster is
    names = {s.label: world.truth.nearest_slot(s.points.mean(axis=0)).name for s in seen}
    perception = perceive_rack(seen, templates, names)
    if perception.rejected:
        print("rejected:", perception.rejected)
    return list(perception.tools)


def planar_task(scene: Scene) -> PlanarTask:
    obstacles = (Circle(np.array(scene.obstacle), 0.02),) if scene.obstacle else ()
    return PlanarTask(
        scene.name, Circle(np.array(scene.object), 0.04), np.array(scene.target), obstacles
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--nsim", type=int, default=400)
    parser.add_argument("--rack-seed", type=int, default=0)
    parser.add_argument("--ablation", action="store_true", help="compare the bounds on S2-1/S3-1")
    parser.add_argument("--figures", type=Path, help="write heat maps (exhaustive) here")
    args = parser.parse_args()

    started = time.perf_counter()
    tools = perceive_tools(args.rack_seed)
    print(f"perceived in {time.perf_counter() - started:.1f} s:")
    for t in tools:
        masks = ", ".join(f"{m} {int(v.sum())}" for m, v in t.functional.items())
        print(
            f"  {t.label} ({t.truth_name}): {t.tool2d.n_push} push points ({masks} functional),"
            f" {t.tool2d.n_grasp} grasps, thickness {t.thickness:.3f} m"
        )
    base = ToolUseRobot.load("olivia", WorldLayout())
    print(
        f"\nMCTS (Nsim {args.nsim}, {args.seeds} seeds, default bounds) against exhaustive, "
        "one core, olivia (10 planning joints)"
    )
    header = (
        f"{'scene':6} {'set':8} {'tool':14} {'motion':6} {'optimum':>8} {'ex evals':>8} "
        f"{'ex s':>6} {'within1%':>8} {'mcts evals':>10} {'bounds':>7} {'IK0 ex/mcts':>11} "
        f"{'mcts s':>12}"
    )
    print(header)
    mcts_times: list[float] = []
    for scene in SCENES:
        task = planar_task(scene)
        robot = base.with_obstacles(task.obstacles)
        for tool in tools:
            motion = scene.motion
            if motion == "pull" and not tool.usable("pull").any():
                motion = "push"
            # both searches then find the tool's collision pieces cached (built once a tool)
            RobotToolProblem(task, tool, robot, motion)
            exhaustive = solve_tool(task, tool, robot, motion, "exhaustive")
            optimum = exhaustive.utility
            runs = [
                solve_tool(task, tool, robot, motion, "mcts", args.nsim, seed)
                for seed in range(args.seeds)
            ]
            within = sum(r.utility >= 0.99 * optimum for r in runs) / len(runs)
            times = [r.elapsed_s for r in runs]
            mcts_times += times
            print(
                f"{scene.name:6} {'tuned' if scene.tuned else 'held-out':8} "
                f"{tool.label + '/' + str(tool.truth_name):14} {motion:6} {optimum:8.4f} "
                f"{exhaustive.evaluations:8d} {exhaustive.elapsed_s:6.2f} {within:8.0%} "
                f"{statistics.mean(r.evaluations for r in runs):10.1f} "
                f"{statistics.mean(r.bound_evaluations for r in runs):7.0f} "
                f"{exhaustive.first_samples:5d}/{statistics.mean(r.first_samples for r in runs):5.0f} "
                f"{statistics.mean(times):5.2f}-{max(times):5.2f}"
            )
            if not exhaustive.feasible:
                print(f"       infeasible: {exhaustive.reason[:110]}")
            if args.figures:
                from toolcog.tooluse.robot_figures import tool_figure

                args.figures.mkdir(parents=True, exist_ok=True)
                tool_figure(
                    args.figures / f"{scene.name}_{tool.label}.png", tool, exhaustive, scene.name
                )
    print(
        f"augmentation time per tool (MCTS): mean {statistics.mean(mcts_times):.2f} s, "
        f"max {max(mcts_times):.2f} s (target < 5 s)"
    )
    if args.ablation:
        ablation(tools, base, args.seeds)


def ablation(tools: list[PerceivedTool], base: ToolUseRobot, seeds: int) -> None:
    """Each bound's effect on the tuned scenes with the L tool, at Nsim 50 and 200."""
    print("\nablation (L tool, tuned scenes): within 1% / mean evaluations / mean wall time")
    print("  (evaluations: full rewards; the bounds' first-sample IKs come on top)")
    tool = tools[0]
    for scene in [s for s in SCENES if s.tuned]:
        task = planar_task(scene)
        robot = base.with_obstacles(task.obstacles)
        optimum = solve_tool(task, tool, robot, scene.motion, "exhaustive").utility
        for name, (bounds, prune, greedy) in ABLATION.items():
            cells = []
            for nsim in (50, 200):
                runs = [
                    solve_tool(
                        task,
                        tool,
                        robot,
                        scene.motion,
                        "mcts",
                        nsim,
                        seed,
                        bounds=bounds,
                        prune_dominated=prune,
                        greedy_rollouts=greedy,
                    )
                    for seed in range(seeds)
                ]
                within = sum(r.utility >= 0.99 * optimum for r in runs) / len(runs)
                cells.append(
                    f"Nsim {nsim}: {within:4.0%} / {statistics.mean(r.evaluations for r in runs):6.1f}"
                    f" / {statistics.mean(r.elapsed_s for r in runs):5.2f} s"
                )
            print(f"  {scene.name} {name:24} " + "   ".join(cells))


if __name__ == "__main__":
    main()
