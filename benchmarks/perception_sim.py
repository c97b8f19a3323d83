"""Functionality detection on library objects hung on the rack in SAPIEN, with learnt templates.

For every library object (default parameters): hung in front of the rack board (seeded
turn, lean and position), seen by the two rack cameras (``rack`` from above on the left,
``rack-low`` from below on the right; 640x480, 45° vertical field of view, Gaussian depth
noise), each view cut to the rack's volume with its normals estimated facing its camera
and the fused cloud segmented from the rack (``toolcog.perception.rack.perceive_rack_tool``,
as ``toolcog detect`` does) and given to ``toolcog.perception.detect.detect``. Templates per
object: push-forward and pull-back for objects with push or pull regions (hook tools,
sticks), lift for those with a lift region (pans, dustpans, spatula), all four for the
distractors (ball, mug, bottle, box).

* recall: of the true regions a camera sees (≥ 10 of its tool points within 1 cm of the
  region, facing it within 75°), the fraction with a candidate within 1.5 cm (to the
  region's patch) and 20° (direction vs the region's normal) — as in
  ``benchmarks/perception_ppf.py``;
* distractor false positives: the fraction of (distractor, template) pairs with any
  accepted candidate;
* time per object [ms]: ``detect`` (surfels, voting, check, NMS, outline and grasps) on one
  core, on the tool's cloud thinned at random to at most ``--max-points`` (20k), and the
  render + normals + segmentation time.

The learnt templates come from the cache; when one is missing it is learnt first
(``toolcog.functionality.learn``, as ``toolcog learn`` does). ``--examples`` also runs the
synthetic example template sets side by side (``example:pull-back`` is its three hooks),
``--whole-feature`` the learnt templates' whole contact features
(``toolcog.perception.from_acquisition`` keeps a patch around the contact centre by
default). A Fig. 3 PNG per object and template goes to ``--out`` (default
runs/perception-sim/). Prints figures, asserts nothing.

``--variants N`` adds N seeded variants of every object (sizes drawn by
``toolcog.objects.library.draw_variant``), pictured only with ``--variant-pictures``.

Run: OMP_NUM_THREADS=1 python benchmarks/perception_sim.py [--examples] [--variants N] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from toolcog.layout import WorldLayout
from toolcog.objects.library import OBJECT_NAMES, FunctionalRegion, draw_variant, make_object
from toolcog.perception.detect import detect
from toolcog.perception.figures import save_detection_figure
from toolcog.perception.from_acquisition import EXAMPLE_PREFIX, load_surface_templates
from toolcog.perception.rack import perceive_rack_tool
from toolcog.sim.object_scene import hang_on_rack, rack_cameras, render_rack_views
from toolcog.sim.world import World

POS_TOL, ANG_TOL = 0.015, np.deg2rad(20.0)
REGION_TASK = {"push-forward": "push", "push-sideways": "push", "pull-back": "pull", "lift": "lift"}
ALL = ("push-forward", "push-sideways", "pull-back", "lift")
WHOLE = " (whole)"


def ensure_templates(names: tuple[str, ...]) -> None:
    """Learn (and cache) every learnt template in ``names`` that is not cached yet."""
    from toolcog.functionality.config import load_acquisition_config
    from toolcog.functionality.learn import acquire
    from toolcog.functionality.template import save_template, template_path
    from toolcog.sim.contact_trial import sapien_trial_scene

    for name in names:
        path = template_path(name)
        if path.is_file():
            continue
        print(f"no learnt {name} template at {path}: learning it now (toolcog.functionality.learn)")
        acq = acquire(name, load_acquisition_config(), seed=0, scenes=sapien_trial_scene)
        save_template(acq.template, path)


def templates_for(regions: tuple[FunctionalRegion, ...], distractor: bool) -> tuple[str, ...]:
    if distractor:
        return ALL
    tasks = {r.task for r in regions}
    names: list[str] = []
    if tasks & {"push", "pull"}:
        names += ["push-forward", "pull-back"]
    if "lift" in tasks:
        names.append("lift")
    return tuple(names)


def visible(region: FunctionalRegion, points: np.ndarray, viewpoint: np.ndarray) -> bool:
    if np.count_nonzero(region.distance(points) < 0.01) < 10:
        return False
    ray = viewpoint - region.position
    return bool(ray @ region.normal > np.cos(np.deg2rad(75.0)) * np.linalg.norm(ray))


def found(region: FunctionalRegion, positions: np.ndarray, directions: np.ndarray) -> bool:
    if len(positions) == 0:
        return False
    near = region.distance(positions) < POS_TOL
    return bool(np.any(near & (directions @ region.normal > np.cos(ANG_TOL))))


def print_per_object(rows: list[tuple], keys: list[str]) -> None:
    """Per object (its variants together) and template: hits / true regions seen for a
    tool, clouds with a candidate / clouds for a distractor."""
    names = list(dict.fromkeys(r[0].split("#")[0] for r in rows))
    print(f"\n{'object':<13}" + "".join(f"{k:>22}" for k in keys))
    for name in names:
        cells = []
        for key in keys:
            mine = [r for r in rows if r[0].split("#")[0] == name and r[1] == key]
            if not mine:
                cells.append("-")
            elif mine[0][2]:
                cells.append(f"any {sum(r[5] > 0 for r in mine)}/{len(mine)}")
            else:
                cells.append(f"{sum(r[4] for r in mine)}/{sum(r[3] for r in mine)}")
        print(f"{name:<13}" + "".join(f"{c:>22}" for c in cells))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--depth-noise", type=float, default=0.001, help="[m]")
    parser.add_argument("--out", type=Path, default=Path("runs/perception-sim"))
    parser.add_argument("--examples", action="store_true", help="also the example templates")
    parser.add_argument(
        "--whole-feature",
        action="store_true",
        help="also the learnt templates' whole features (no patch radius)",
    )
    parser.add_argument("--objects", nargs="*", default=list(OBJECT_NAMES))
    parser.add_argument(
        "--variants", type=int, default=0, help="also N seeded variants of every object"
    )
    parser.add_argument(
        "--max-points", type=int, default=20000, help="tool clouds thinned to this many points"
    )
    parser.add_argument(
        "--variant-pictures", action="store_true", help="a picture for every variant too"
    )
    args = parser.parse_args()

    ensure_templates(ALL)
    sets = {name: load_surface_templates(name) for name in ALL}
    if args.examples:
        for name in ("push-forward", "pull-back", "lift"):
            sets[EXAMPLE_PREFIX + name] = load_surface_templates(EXAMPLE_PREFIX + name)
    if args.whole_feature:
        for name in ALL:
            sets[name + WHOLE] = load_surface_templates(name, patch_radius=math.inf)
    layout = WorldLayout()
    world = World(layout, rack_cameras(layout))
    rng = np.random.default_rng(args.seed)
    rows = []
    print(f"{'object':<13} {'template':<22} {'points':>6} {'cands':>5} {'recall':>7} {'ms':>6}")
    models = [(name, make_object(name)) for name in args.objects]
    variant_rng = np.random.default_rng(args.seed + 1)
    for k in range(args.variants):
        models += [(f"{name}#{k}", draw_variant(name, variant_rng)) for name in args.objects]
    for obj_name, model in models:
        t0 = time.perf_counter()
        placed = hang_on_rack(world, model, rng)
        views = render_rack_views(world, rng, args.depth_noise)
        world.remove_object(model.name)
        rack = perceive_rack_tool(views)
        points, keep = rack.points, rack.tool
        if len(keep) > args.max_points:  # as benchmarks/perception_ppf.py: at most 20k points
            keep = np.sort(rng.choice(keep, args.max_points, replace=False))
        tool_points, tool_normals, tool_view = points[keep], rack.normals[keep], rack.view_of[keep]
        render_ms = 1e3 * (time.perf_counter() - t0)
        regions = placed.regions()
        distractor = model.category == "distractor"
        for base in templates_for(regions, distractor):
            for key in (base, EXAMPLE_PREFIX + base, base + WHOLE):
                if key not in sets:
                    continue
                templates = sets[key]
                t1 = time.perf_counter()
                result = detect(tool_points, tool_normals, templates)
                ms = 1e3 * (time.perf_counter() - t1)
                pos = np.array([c.position for c in result.candidates]).reshape(-1, 3)
                dirs = np.array([c.direction for c in result.candidates]).reshape(-1, 3)
                seen = [
                    r
                    for r in regions
                    if r.task == REGION_TASK[base]
                    and any(
                        visible(r, tool_points[tool_view == k], v.viewpoint)
                        for k, v in enumerate(views)
                    )
                ]
                hit = sum(found(r, pos, dirs) for r in seen)
                rows.append((obj_name, key, distractor, len(seen), hit, len(pos), ms, render_ms))
                recall = f"{hit}/{len(seen)}" if not distractor else "-"
                print(
                    f"{obj_name:<13} {key:<22} {len(tool_points):>6} {len(pos):>5} "
                    f"{recall:>7} {ms:>6.0f}"
                )
                if "#" in obj_name and not args.variant_pictures:
                    continue
                save_detection_figure(
                    args.out
                    / f"{obj_name.replace('#', '-v')}_{key.replace(':', '-').replace(WHOLE, '-whole')}.png",
                    tool_points,
                    result,
                    templates[0],
                    scene_points=points,
                    normals=tool_normals,
                    title=f"{obj_name} / {key}",
                )
    print_per_object(rows, list(sets))
    print(
        "\nnot a held-out measure: the example templates, the learnt templates' patch sizes and"
        "\nthe matching parameters were tuned on this same object library on this rack\n"
    )
    for key in sets:
        mine = [r for r in rows if r[1] == key]
        tools = [r for r in mine if not r[2]]
        dis = [r for r in mine if r[2]]
        n_seen, n_hit = sum(r[3] for r in tools), sum(r[4] for r in tools)
        fp = sum(r[5] > 0 for r in dis)
        times = [r[6] for r in mine]
        rec = f"{n_hit}/{n_seen} = {n_hit / n_seen:.0%}" if n_seen else "n/a"
        fpr = f"{fp}/{len(dis)}" if dis else "n/a"
        print(
            f"{key:<22} recall {rec:<14} distractor FP {fpr:<5} "
            f"detect {np.mean(times):.0f} ms (max {np.max(times):.0f})"
        )
    render = sorted({(r[0], r[7]) for r in rows})
    print(f"render + normals + segmentation per object: {np.mean([r[1] for r in render]):.0f} ms")
    print(f"pictures in {args.out}/")


if __name__ == "__main__":
    main()
