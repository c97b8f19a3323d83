"""The robot's perception of the Sec. 4.6 world: every rack object, and the table.

Per seed: a world (``toolcog.sim.tooluse_world``) with the rack holding ``--rack`` (hung
tools in rows, distractors on the shelf), the object, the target and ``--obstacles``
obstacles at seeded places on the table. The rack cameras (three views, 640x480) are
segmented into one cluster per object (``toolcog.sim.rack_views.see_rack_objects``) and
every cluster handed to ``toolcog.tooluse.perceive_tools.perceive_tool`` with the example
template sets (``--learnt``: the learnt templates from the cache, learning any missing
first). The table camera gives the object, target and obstacle centres
(``see_table``).

Printed per rack object (over the seeds): how often its cluster was found (a cluster
whose bounding-box centre lies within 3 cm of the object's), how often it gave a valid 2D
tool, the mean number of push points functional for push and for pull, and the mean time
of ``perceive_tool``; per world: render + segmentation time; and the table's errors [cm]
(mean and worst over the seeds) of the object, the target and the obstacles. Asserts
nothing.

Run: OMP_NUM_THREADS=1 python benchmarks/tooluse_perception.py [--seeds 3] [--learnt]
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from toolcog.perception.from_acquisition import EXAMPLE_PREFIX, load_surface_templates
from toolcog.sim.rack_views import see_rack_objects, see_table
from toolcog.sim.tooluse_world import TooluseWorld, tooluse_world
from toolcog.tooluse.perceive_tools import MOTION_TEMPLATES, NotATool, perceive_tool

FOUND_TOL = 0.03  # [m]


def template_sets(learnt: bool) -> dict[str, list]:
    """Templates by motion: the example sets, or the learnt ones (learnt first if missing)."""
    if not learnt:
        return {
            motion: load_surface_templates(EXAMPLE_PREFIX + names[0])
            for motion, names in MOTION_TEMPLATES.items()
        }
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from perception_sim import ensure_templates

    names = tuple(n for ns in MOTION_TEMPLATES.values() for n in ns)
    ensure_templates(names)
    return {
        motion: [t for n in ns for t in load_surface_templates(n)]
        for motion, ns in MOTION_TEMPLATES.items()
    }


def table_placement(rng: np.random.Generator, n_obstacles: int) -> tuple[list, list, list]:
    """Object, target and obstacles on the table, at least 12 cm apart."""
    spots: list[np.ndarray] = []
    while len(spots) < 2 + n_obstacles:
        xy = rng.uniform([0.5, -0.6], [1.25, 0.6])
        if all(np.linalg.norm(xy - s) > 0.12 for s in spots):
            spots.append(xy)
    return list(spots[0]), list(spots[1]), [list(s) for s in spots[2:]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--rack", nargs="*", default=["l_tool", "umbrella", "mug", "bottle"])
    parser.add_argument("--obstacles", type=int, default=2)
    parser.add_argument("--learnt", action="store_true", help="learnt templates, not examples")
    args = parser.parse_args()
    templates = template_sets(args.learnt)
    print(
        f"templates: {'learnt' if args.learnt else 'example'}: "
        + ", ".join(f"{m}: {[t.name for t in ts]}" for m, ts in templates.items())
    )
    rows: dict[str, list[dict[str, float]]] = defaultdict(list)
    table_err: dict[str, list[float]] = defaultdict(list)
    seen_ms = []
    extra: list[int] = []
    for seed in range(args.seeds):
        rng = np.random.default_rng(seed)
        object_xy, target_xy, obstacles_xy = table_placement(rng, args.obstacles)
        tw: TooluseWorld = tooluse_world(object_xy, target_xy, obstacles_xy, args.rack, rng)
        t0 = time.perf_counter()
        seen = see_rack_objects(tw, rng)
        seen_ms.append(1e3 * (time.perf_counter() - t0))
        for slot in tw.truth.rack:
            centres = [0.5 * (o.points.min(axis=0) + o.points.max(axis=0)) for o in seen]
            dist = [float(np.linalg.norm(c - slot.centre)) for c in centres]
            row = {"found": 0.0, "valid": 0.0, "push": 0.0, "pull": 0.0, "ms": np.nan}
            if dist and min(dist) < FOUND_TOL:
                row["found"] = 1.0
                obj = seen[int(np.argmin(dist))]
                t1 = time.perf_counter()
                try:
                    tool = perceive_tool(
                        obj.points, obj.normals, obj.viewpoint, templates, obj.label, slot.name
                    )
                    row.update(valid=1.0, push=float(tool.usable("push").sum()))
                    row["pull"] = float(tool.usable("pull").sum())
                except NotATool:
                    pass
                row["ms"] = 1e3 * (time.perf_counter() - t1)
            rows[slot.name].append(row)
        table = see_table(tw, rng)
        truth = tw.truth
        table_err["object"].append(100 * float(np.linalg.norm(table.object_xy - truth.object_xy)))
        table_err["target"].append(100 * float(np.linalg.norm(table.target_xy - truth.target_xy)))
        for xy in truth.obstacles_xy:
            d = np.linalg.norm(table.obstacles_xy - xy, axis=1) if len(table.obstacles_xy) else []
            table_err["obstacle"].append(100 * float(np.min(d)) if len(d) else np.inf)
        extra.append(len(table.obstacles_xy) - len(truth.obstacles_xy))
    print(f"\n{'object':<14}{'found':>8}{'valid':>8}{'push pts':>10}{'pull pts':>10}{'ms':>8}")
    for name, rs in rows.items():
        n = len(rs)
        found = sum(r["found"] for r in rs)
        valid = sum(r["valid"] for r in rs)
        push = np.mean([r["push"] for r in rs])
        pull = np.mean([r["pull"] for r in rs])
        ms = np.nanmean([r["ms"] for r in rs]) if found else np.nan
        print(f"{name:<14}{found:>5.0f}/{n}{valid:>5.0f}/{n}{push:>10.1f}{pull:>10.1f}{ms:>8.0f}")
    print(
        f"\nrack views rendered + segmented: {np.mean(seen_ms[1:] or seen_ms):.0f} ms per world "
        f"(the first, with shader compilation: {seen_ms[0]:.0f} ms)"
    )
    print(
        "table perception error [cm]: "
        + ", ".join(f"{k} mean {np.mean(v):.2f} max {np.max(v):.2f}" for k, v in table_err.items())
        + f"; obstacles seen beyond the true ones: {extra}"
    )


if __name__ == "__main__":
    main()
