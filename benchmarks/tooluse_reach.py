"""The bare hand's reach beside the tool-holding TCP's, and the bare-hand check on the scenes.

Over a grid of the table top: where the bare-hand check can move the object 10 cm forward,
left, right and back (pull), and where the TCP reaches pointing straight down at z = 0.78 m
(holding a tool whose underside clears the table). Prints the fractions and the farthest x
of each map, then the bare-hand check on the 12 scene files of Tables S2-S4 (target: none
by hand) and on 10 near placements (target: all by hand). Writes the maps as a PNG.

Run: OMP_NUM_THREADS=1 python benchmarks/tooluse_reach.py [--step 0.1] [--out reach.png]
(about 35 min on one core at the default 10 cm grid: 800 bare-hand checks)
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.tooluse.hand_check import HandParams, plan_by_hand
from toolcog.tooluse.placements import near_scenes
from toolcog.tooluse.reach import (
    HAND_DIRECTIONS,
    ReachMap,
    hand_reach_map,
    table_grid,
    tcp_down_reach_map,
)
from toolcog.tooluse.scene import Scene, load_scene

SCENES = Path(__file__).resolve().parents[1] / "config" / "scenes"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step", type=float, default=0.1, help="grid step [m]")
    parser.add_argument("--out", type=Path, default=Path("tooluse_reach.png"))
    parser.add_argument("--near", type=int, default=10, help="near placements to check")
    args = parser.parse_args()

    robot = load_robot_config("olivia")
    layout = WorldLayout()
    xs, ys = table_grid(layout, args.step, 0.05)
    # Fewer restarts for the map than for the check: a map point is one of hundreds.
    map_params = HandParams(attempts=3)
    maps: list[ReachMap] = []
    for direction in HAND_DIRECTIONS:
        t0 = time.perf_counter()
        reach = hand_reach_map(robot, direction, xs, ys, layout, params=map_params)
        maps.append(reach)
        _report(reach, time.perf_counter() - t0)
    t0 = time.perf_counter()
    tcp = tcp_down_reach_map(robot, xs, ys, layout, 0.78)
    maps.append(tcp)
    _report(tcp, time.perf_counter() - t0)

    paper = [load_scene(p, layout=layout) for p in sorted(SCENES.glob("s[234]_*.yaml"))]
    by_hand = _check(robot, layout, paper, "Tables S2-S4")
    near = near_scenes(args.near, seed=0, layout=layout)
    near_by_hand = _check(robot, layout, near, "near placements")
    print(
        f"\nby hand: {by_hand}/{len(paper)} paper placements (target 0), "
        f"{near_by_hand}/{len(near)} near placements (target {len(near)})"
    )
    _figure(maps, paper, near, args.out)
    print(f"wrote {args.out}")


def _report(reach: ReachMap, seconds: float) -> None:
    print(
        f"{reach.label:28s}: {reach.fraction:.3f} of {reach.reached.size} grid points, "
        f"farthest x {reach.farthest_x():.2f} m; {seconds:.1f} s"
    )


def _check(robot: object, layout: WorldLayout, scenes: list[Scene], label: str) -> int:
    print(f"\nbare-hand check, {label}:")
    feasible = 0
    for scene in scenes:
        t0 = time.perf_counter()
        plan = plan_by_hand(scene.planar_task(), robot, scene.motion, layout)  # type: ignore[arg-type]
        feasible += plan.feasible
        verdict = "BY HAND " if plan.feasible else "no hand "
        where = f"{scene.object_xy.round(2).tolist()} -> {scene.target_xy.round(2).tolist()}"
        print(
            f"  {scene.name:16s} {scene.motion:4s} {where:28s} {verdict} "
            f"{time.perf_counter() - t0:4.1f} s  {plan.reason[:110]}"
        )
    return feasible


def _figure(maps: list[ReachMap], paper: list[Scene], near: list[Scene], out: Path) -> None:
    fig, axes = plt.subplots(1, len(maps), figsize=(3.2 * len(maps), 2.8), sharey=True)
    for ax, reach in zip(axes, maps, strict=True):
        step = float(reach.xs[1] - reach.xs[0]) if len(reach.xs) > 1 else 0.1
        extent = (
            reach.ys[-1] + step / 2,
            reach.ys[0] - step / 2,
            reach.xs[0] - step / 2,
            reach.xs[-1] + step / 2,
        )
        ax.imshow(
            reach.reached[:, ::-1].astype(float),
            origin="lower",
            extent=extent,
            cmap="Greens",
            vmin=0,
            vmax=1.4,
            aspect="equal",
        )
        for scene in paper:
            ax.plot(*scene.object_xy[::-1], "o", color="goldenrod", ms=4)
            ax.plot(*scene.target_xy[::-1], "x", color="red", ms=4)
        for scene in near:
            ax.plot(*scene.object_xy[::-1], ".", color="blue", ms=3)
        ax.set_title(f"{reach.label}\n{reach.fraction:.0%} reached", fontsize=9)
        ax.set_xlabel("y [m] (left <-)")
        ax.set_xlim(extent[0], extent[1])
    axes[0].set_ylabel("x [m] (away from the robot)")
    fig.suptitle("green: reached; o/x: Tables S2-S4 object/target; blue: near placements")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
