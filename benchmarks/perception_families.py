"""Detection on randomised tool families, hung on the rack and lying on the table (issue 11).

Families (``toolcog/objects/families.py``): hooks at 60-120° with 4-15 cm legs on 1-5 cm
square or round bars, crooks of 2-8 cm radius, L and T tools of other proportions, and
distractors (cups, bottles, balls, boxes, a flat plate). Each draw is seen once:

* ``table``: lying on the table (underside hidden), camera above and in front (the robot's
  side, azimuth 180 ± 35°, elevation 40-70°, 0.6-0.9 m);
* ``rack``: hung with its plane vertical, turned about the rack's normal, camera in front of
  the rack (elevation -10..30°).

One depth view, 2 mm noise along the rays (σ at the object's distance), points only. Methods
on the same clouds (a task's candidates are the union over its templates):

* ``learnt``: the learnt templates (``toolcog learn``, from the cache), normals estimated and
  turned towards the known camera;
* ``example``: the example template sets, same normals;
* ``learnt/frame``: the learnt templates on the cloud moved into a random rigid frame,
  without normals or camera (matched from both sides, see perception/matching.py);
* ``learnt+sil``: the learnt templates as ``learnt``, a hook's wall also held by the cloud's
  silhouette in its dominant plane (perception/silhouette.py), as ``toolcog detect`` does.

Recall: of the true regions the camera sees, the fraction with a candidate within 1.5 cm and
20°; distractors: the fraction of clouds with any candidate, per task; time per cloud and
task [ms], one core. OpenCV's PPF3DDetector runs beside ours in benchmarks/perception_ppf.py.
Prints figures, asserts nothing.

    TOOLCOG_CACHE=... .venv/bin/python benchmarks/perception_families.py [--draws 5] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
from scipy.spatial.transform import Rotation

from toolcog.kinematics.poses import SE3, rotation_z
from toolcog.objects.families import DISTRACTOR_FAMILIES, FAMILIES, draw_family
from toolcog.objects.library import FunctionalRegion, ObjectModel
from toolcog.objects.sampling import Camera, cast_view, look_at_camera, region_visible
from toolcog.perception.from_acquisition import load_surface_templates
from toolcog.perception.match_params import params_for_template
from toolcog.perception.matching import match_templates
from toolcog.perception.outline2d import dominant_plane_frame
from toolcog.perception.prepared_template import prepare_template
from toolcog.perception.silhouette import Silhouette

TASKS = {"push": "push-forward", "pull": "pull-back", "lift": "lift"}
PLACEMENTS = ("rack", "table")
POS_TOL, ANG_TOL = 0.015, np.deg2rad(20.0)
NOISE_M = 0.002


def placement_pose(obj: ObjectModel, placement: str, rng: np.random.Generator) -> SE3:
    """T_world_object, the object's centre at the origin."""
    centre = obj.mesh.bounds.mean(axis=0)
    if placement == "table":
        rotation = rotation_z(rng.uniform(-np.pi, np.pi))
    else:
        hang = Rotation.from_euler("y", rng.uniform(-np.pi, np.pi)).as_matrix()
        rotation = hang @ Rotation.from_euler("x", np.pi / 2).as_matrix()
    return SE3(rotation, -rotation @ centre)


def camera_for(placement: str, rng: np.random.Generator) -> Camera:
    distance = rng.uniform(0.6, 0.9)
    if placement == "table":
        azimuth = np.pi + rng.uniform(-0.6, 0.6)
        elevation = rng.uniform(np.deg2rad(40), np.deg2rad(70))
    else:
        azimuth = -np.pi / 2 + rng.uniform(-0.6, 0.6)
        elevation = rng.uniform(np.deg2rad(-10), np.deg2rad(30))
    return look_at_camera(
        np.zeros(3),
        distance,
        azimuth,
        elevation,
        width=640,
        height=480,
        noise_sigma=NOISE_M / distance**2,
    )


def hits(regions: list[FunctionalRegion], positions: np.ndarray, directions: np.ndarray) -> int:
    if not len(positions):
        return 0
    return sum(
        bool(np.any((r.distance(positions) < POS_TOL) & (directions @ r.normal > np.cos(ANG_TOL))))
        for r in regions
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=5, help="draws per family and placement")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--families", nargs="*", default=list(FAMILIES))
    args = ap.parse_args()

    methods = {}
    for label, prefix in (("learnt", ""), ("example", "example:")):
        methods[label] = {}
        for task, name in TASKS.items():
            templates = load_surface_templates(prefix + name)
            params = [params_for_template(t.name, t.learnt) for t in templates]
            prepared = [prepare_template(t, p) for t, p in zip(templates, params, strict=True)]
            methods[label][task] = (prepared, params)
    rng = np.random.default_rng(args.seed)
    # (family, placement, method, task) -> [hits, regions, clouds with candidates, clouds]
    stats: dict[tuple[str, str, str, str], list[int]] = defaultdict(lambda: [0, 0, 0, 0])
    times: dict[str, list[float]] = defaultdict(list)
    n_points: list[int] = []
    for family in args.families:
        distractor = family in DISTRACTOR_FAMILIES
        for placement in PLACEMENTS:
            for _ in range(args.draws):
                obj = draw_family(family, rng)
                T_world_object = placement_pose(obj, placement, rng)
                cam = camera_for(placement, rng)
                points = cast_view(obj.mesh, T_world_object, cam, rng).points
                n_points.append(len(points))
                T_frame_world = SE3(
                    Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix(),
                    rng.uniform(-2.0, 2.0, 3),
                )
                for task in TASKS:
                    regions = [
                        r.transformed(T_world_object.rotation, T_world_object.translation)
                        for r in obj.regions_for(task)  # type: ignore[arg-type]
                        if region_visible(obj.mesh, T_world_object, cam, r.position, r.normal)
                    ]
                    if not distractor and not regions:
                        continue
                    runs = {
                        "learnt": ("learnt", points, cam.position, SE3.identity()),
                        "learnt+sil": ("learnt", points, cam.position, SE3.identity()),
                        "example": ("example", points, cam.position, SE3.identity()),
                        "learnt/frame": (
                            "learnt",
                            T_frame_world.apply(points),
                            None,
                            T_frame_world,
                        ),
                    }
                    for label, (method, cloud, viewpoint, T_frame) in runs.items():
                        prepared, params = methods[method][task]
                        t0 = time.perf_counter()
                        silhouette = (
                            Silhouette(cloud, dominant_plane_frame(cloud))
                            if label == "learnt+sil"
                            else None
                        )
                        cands = match_templates(
                            cloud, None, prepared, params, viewpoint, silhouette
                        )
                        times[label].append(time.perf_counter() - t0)
                        back = T_frame.inverse()
                        pos = back.apply(np.array([c.position for c in cands]).reshape(-1, 3))
                        dirs = back.apply_direction(
                            np.array([c.direction for c in cands]).reshape(-1, 3)
                        )
                        s = stats[(family, placement, label, task)]
                        s[0] += hits(regions, pos, dirs)
                        s[1] += len(regions)
                        s[2] += bool(cands)
                        s[3] += 1

    labels = ("learnt", "learnt+sil", "example", "learnt/frame")
    print(
        f"clouds: {len(n_points)}, points per cloud: median {int(np.median(n_points))}, max {max(n_points)}"
    )
    print(
        "\nrecall (hits/visible regions) per family, placement and task; distractors: clouds with any candidate"
    )
    print(f"{'family':<9}{'place':<7}{'task':<6}" + "".join(f"{m:>16}" for m in labels))
    totals: dict[tuple[str, str, bool], list[int]] = defaultdict(lambda: [0, 0, 0, 0])
    for family in args.families:
        distractor = family in DISTRACTOR_FAMILIES
        for placement in PLACEMENTS:
            for task in TASKS:
                if not any(stats[(family, placement, m, task)][3] for m in labels):
                    continue
                row = f"{family:<9}{placement:<7}{task:<6}"
                for m in labels:
                    h, v, c, n = stats[(family, placement, m, task)]
                    t = totals[(m, task, distractor)]
                    t[0], t[1], t[2], t[3] = t[0] + h, t[1] + v, t[2] + c, t[3] + n
                    row += f"{f'{c}/{n} clouds' if distractor else f'{h}/{v}':>16}"
                print(row)
    print("\nsummary (tools: recall of visible regions; distractors: clouds with a candidate)")
    for task in TASKS:
        for m in labels:
            h, v, _, _ = totals[(m, task, False)]
            _, _, c, n = totals[(m, task, True)]
            rec = f"{h / v:.1%} ({h}/{v})" if v else "n/a"
            fp = f"{c / n:.1%} ({c}/{n})" if n else "n/a"
            print(f"{task:<6}{m:<14} recall {rec:<18} distractor clouds {fp}")
    for m in labels:
        t = 1e3 * np.asarray(times[m])
        print(
            f"time {m:<14} per cloud and task: mean {t.mean():.0f} ms, p95 {np.percentile(t, 95):.0f} ms, max {t.max():.0f} ms"
        )


if __name__ == "__main__":
    main()
