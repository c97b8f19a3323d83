"""Tabletop segmentation in SAPIEN (Sec. 4.6): how far the estimated positions of the
object, the goal and the obstacles lie from where they were put.

For each seeded scene: a 5 cm yellow cube (the object), a red goal disc and one or two
obstacles (library distractors and tools, seeded sizes and yaw) on the table, seen from the
table camera (640x480, Gaussian depth noise); ``segment_table_scene`` fits the table plane
(RANSAC), clusters what stands on it, takes object and goal by colour and the rest as
obstacles. Errors are horizontal distances [cm] between each estimated position (the
footprint centre on the table) and the true one (the bounding-box centre the scene put
there); an obstacle counts as missed when no cluster lies within 5 cm of it. Prints
figures, asserts nothing.

Run: OMP_NUM_THREADS=1 python benchmarks/perception_table.py [--scenes 20] [--seed 0]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
from tqdm import tqdm

from toolcog.layout import WorldLayout
from toolcog.objects.library import draw_variant
from toolcog.perception.segmentation import segment_table_scene
from toolcog.sim.object_scene import render_cloud, table_cameras, table_scene
from toolcog.sim.world import World

OBSTACLES = ("box", "ball", "mug", "bottle", "stick", "spatula")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--depth-noise", type=float, default=0.001, help="[m]")
    args = parser.parse_args()

    layout = WorldLayout()
    rng = np.random.default_rng(args.seed)
    errors: dict[str, list[float]] = {"object": [], "goal": [], "obstacle": []}
    missed: dict[str, int] = {"object": 0, "goal": 0, "obstacle": 0}
    for _ in tqdm(range(args.scenes), desc="table scenes"):
        world = World(layout, table_cameras(layout, 640, 480))
        names = rng.choice(OBSTACLES, size=int(rng.integers(1, 3)), replace=False)
        truth = table_scene(world, rng, obstacle_models=tuple(draw_variant(n, rng) for n in names))
        cloud = render_cloud(world, "table", rng, args.depth_noise)
        scene = segment_table_scene(cloud.points, cloud.colours)
        for key, found, true in (
            ("object", scene.object, truth.object),
            ("goal", scene.goal, truth.goal),
        ):
            if found is None:
                missed[key] += 1
            else:
                errors[key].append(100 * float(np.linalg.norm(found.position[:2] - true[:2])))
        for name, true in zip(names, truth.obstacles, strict=True):
            gaps = [np.linalg.norm(c.position[:2] - true[:2]) for c in scene.obstacles]
            key = f"  {name}"
            errors.setdefault(key, [])
            missed.setdefault(key, 0)
            if not gaps or min(gaps) > 0.05:
                missed["obstacle"] += 1
                missed[key] += 1
            else:
                errors["obstacle"].append(100 * float(min(gaps)))
                errors[key].append(100 * float(min(gaps)))
    print(f"\n{args.scenes} scenes, depth noise {1000 * args.depth_noise:.1f} mm")
    print(f"{'':<10}{'n':>4}{'missed':>8}{'median cm':>11}{'p95 cm':>8}{'max cm':>8}{'≤ 1 cm':>8}")
    for key, values in errors.items():
        v = np.asarray(values)
        if len(v) == 0:
            print(f"{key:<10}{0:>4}{missed[key]:>8}")
            continue
        print(
            f"{key:<10}{len(v):>4}{missed[key]:>8}{np.median(v):>11.2f}"
            f"{np.percentile(v, 95):>8.2f}{v.max():>8.2f}{np.mean(v <= 1.0):>8.0%}"
        )


if __name__ == "__main__":
    main()
