"""Functionality detection on the procedural object library: ours vs OpenCV's PPF3DDetector.

For every object (the library defaults plus ``--variants`` seeded variants), a cloud is
ray-cast from three depth cameras around it (random azimuth offset, elevation 35-65°,
0.6-0.9 m, 1 mm depth noise at 1 m growing with depth²), fused and thinned to at most 20k
points; its normals are estimated per view (open3d PCA, turned towards that view's camera) and
given to both detectors. For each task (push-forward, pull-back, lift) and its example
templates (``example_template_sets``: pull has a right-angled and an open hook; a cloud's
candidates for a task are the union over its templates, and its time the sum):

* recall: of the true functional regions the cameras see, the fraction with a candidate
  within 1.5 cm (to the region's segment) and 20° (direction vs. the region's normal);
* distractors (ball, mug, bottle, box): the fraction of clouds with any accepted candidate;
* time per object cloud [ms], one core: ours = surfels + voting + check + NMS;
  OpenCV = ``match`` on the same cloud voxelised to the same size.

OpenCV returns clustered poses ranked by votes and has no acceptance score; its poses are
reported raw (recall: all poses) and after our hypothesis check (matched fraction ≥ the
acceptance and the template's free space clear), which is the one that counts for
distractors. OpenCV runs on the first ``--opencv-variants`` + 1 clouds of each object
(it is slow); ``ours@cv`` is ours on those same clouds. Prints figures, asserts nothing.

Run it in .venv-opencv, which scripts/setup.sh makes (OpenCV's contrib build, no SAPIEN: the two
OpenCV distributions cannot share an environment, docs/install.md):
    .venv-opencv/bin/python benchmarks/perception_ppf.py [--variants 30] [--opencv-variants 3]
``--templates learnt`` matches the learnt templates (``toolcog learn``, from $TOOLCOG_CACHE)
instead, ours and OpenCV's alike.
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict
from dataclasses import dataclass

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from toolcog.kinematics.poses import SE3, rotation_z
from toolcog.objects.library import (
    DISTRACTOR_NAMES,
    OBJECT_NAMES,
    FunctionalRegion,
    ObjectModel,
    draw_variant,
    make_object,
)
from toolcog.objects.sampling import cast_view, look_at_camera, region_visible
from toolcog.perception.cloud import estimate_normals
from toolcog.perception.free_space import free_space_clear, free_space_occupancy
from toolcog.perception.from_acquisition import load_surface_templates
from toolcog.perception.match_params import MatchParams, params_for_template
from toolcog.perception.matching import match_templates
from toolcog.perception.prepared_template import PreparedTemplate, prepare_template
from toolcog.perception.surfels import compute_surfels
from toolcog.perception.template import example_template_sets
from toolcog.perception.verification import matched_surfels

TASKS = {"push": "push-forward", "pull": "pull-back", "lift": "lift"}
POS_TOL, ANG_TOL = 0.015, np.deg2rad(20.0)
PARAMS: dict[str, MatchParams] = {}  # detection parameters by template name


@dataclass
class Cloud:
    obj: ObjectModel
    points: np.ndarray
    normals: np.ndarray
    regions: dict[str, list[FunctionalRegion]]


def make_cloud(obj: ObjectModel, rng: np.random.Generator, max_points: int = 20000) -> Cloud:
    yaw = rng.uniform(-np.pi, np.pi)
    T_world_object = SE3(rotation_z(yaw), np.zeros(3))
    centre = T_world_object.apply(obj.mesh.bounds.mean(axis=0))
    offset = rng.uniform(0, 2 * np.pi)
    cams = [
        look_at_camera(
            centre,
            rng.uniform(0.6, 0.9),
            offset + k * 2 * np.pi / 3,
            rng.uniform(np.deg2rad(35), np.deg2rad(65)),
            width=640,
            height=480,
        )
        for k in range(3)
    ]
    views = [cast_view(obj.mesh, T_world_object, cam, rng, None) for cam in cams]
    points = np.vstack([v.points for v in views])
    # as a depth sensor does: each view's normals estimated and turned towards its camera
    normals = np.vstack(
        [
            estimate_normals(v.points, viewpoint=cam.position)
            for v, cam in zip(views, cams, strict=True)
        ]
    )
    if len(points) > max_points:
        keep = rng.choice(len(points), max_points, replace=False)
        points, normals = points[keep], normals[keep]
    regions: dict[str, list[FunctionalRegion]] = {}
    for task in TASKS:
        seen = [
            r
            for r in obj.regions_for(task)  # type: ignore[arg-type]
            if any(
                region_visible(obj.mesh, T_world_object, cam, r.position, r.normal) for cam in cams
            )
        ]
        regions[task] = [
            r.transformed(T_world_object.rotation, T_world_object.translation) for r in seen
        ]
    return Cloud(obj, points, normals, regions)


def hits(regions: list[FunctionalRegion], positions: np.ndarray, directions: np.ndarray) -> int:
    found = 0
    for r in regions:
        if len(positions) and np.any(
            (r.distance(positions) < POS_TOL) & (directions @ r.normal > np.cos(ANG_TOL))
        ):
            found += 1
    return found


def ours(cloud: Cloud, prepared: list[PreparedTemplate]) -> tuple[np.ndarray, np.ndarray, float]:
    """Our candidates' positions and directions on a cloud for a task's templates, and the
    time [s] (surfels, shared scene pairs, voting, check, NMS)."""
    params = [PARAMS[prep.template.name] for prep in prepared]
    t0 = time.perf_counter()
    cands = match_templates(cloud.points, cloud.normals, prepared, params)
    elapsed = time.perf_counter() - t0
    pos = np.array([c.position for c in cands]).reshape(-1, 3)
    dirs = np.array([c.direction for c in cands]).reshape(-1, 3)
    return pos, dirs, elapsed


class OpenCVDetector:
    """cv2.ppf_match_3d.PPF3DDetector trained on a template, run at our voxel size."""

    def __init__(self, prepared: PreparedTemplate, rng: np.random.Generator):
        import cv2

        if not hasattr(cv2, "ppf_match_3d_PPF3DDetector"):
            raise SystemExit(
                "perception_ppf: this cv2 has no ppf_match_3d (SAPIEN's opencv-python); "
                "run the benchmark with .venv-opencv/bin/python (scripts/setup.sh makes it)"
            )
        t = prepared.template
        voxel = prepared.surfels.voxel_size
        rel = voxel / t.diameter
        # a flat template has zero extent along its normal, which OpenCV's per-axis grid divides by
        jitter = rng.normal(0.0, 1e-4, t.points.shape)
        model = np.hstack([t.points + jitter, t.normals]).astype(np.float32)
        self.detector = cv2.ppf_match_3d_PPF3DDetector(rel, rel)  # type: ignore[attr-defined]
        self.detector.trainModel(model)
        self.voxel = voxel
        self.direction = t.direction

    def run(self, cloud: Cloud) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        import open3d as o3d

        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points))
        pcd.normals = o3d.utility.Vector3dVector(cloud.normals)
        t0 = time.perf_counter()
        down = pcd.voxel_down_sample(self.voxel)
        p = np.asarray(down.points)
        n = np.asarray(down.normals)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        scene = np.hstack([p, n]).astype(np.float32)
        extent = float(np.ptp(p, axis=0).max())
        results = self.detector.match(scene, 0.5, self.voxel / extent)
        elapsed = time.perf_counter() - t0
        poses = np.array([r.pose for r in results]).reshape(-1, 4, 4)
        pos = poses[:, :3, 3]
        dirs = poses[:, :3, :3] @ self.direction
        return pos, dirs, poses, elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", type=int, default=30, help="seeded variants per object")
    ap.add_argument("--opencv-variants", type=int, default=3, help="of which OpenCV also runs on")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--objects", nargs="*", default=list(OBJECT_NAMES))
    ap.add_argument(
        "--templates",
        choices=("example", "learnt"),
        default="example",
        help="the example template sets, or the learnt templates from the cache (toolcog learn)",
    )
    args = ap.parse_args()

    rng = np.random.default_rng(args.seed)
    if args.templates == "learnt":
        templates = {name: load_surface_templates(name) for name in TASKS.values()}
    else:
        templates = example_template_sets()
    for name in TASKS.values():
        for tpl in templates[name]:
            PARAMS[tpl.name] = params_for_template(tpl.name, tpl.learnt)
    prepared = {
        task: [prepare_template(tpl, PARAMS[tpl.name]) for tpl in templates[name]]
        for task, name in TASKS.items()
    }
    # the jitter has a generator of its own, so that the clouds do not depend on the templates
    jitter = np.random.default_rng(args.seed + 1)
    cv_det = {task: [OpenCVDetector(p, jitter) for p in prepared[task]] for task in TASKS}
    for preps in prepared.values():
        for prep in preps:
            print(
                f"template {prep.template.name}: {len(prep.surfels)} surfels at "
                f"{prep.surfels.voxel_size * 100:.2f} cm, {len(prep.table.keys)} hashed pairs, "
                f"{len(prep.free)} free-space samples"
            )

    # per (object, task): [hits, visible regions, clouds with accepted candidates, clouds]
    stats: dict[tuple[str, str, str], list[float]] = defaultdict(lambda: [0, 0, 0, 0])
    times: dict[tuple[str, str], list[float]] = defaultdict(list)
    n_points: list[int] = []
    obj_times: dict[tuple[str, str], list[float]] = defaultdict(list)
    lift_up: dict[str, int] = defaultdict(int)
    for name in args.objects:
        for k in range(args.variants + 1):
            obj = make_object(name) if k == 0 else draw_variant(name, rng)
            cloud = make_cloud(obj, rng)
            n_points.append(len(cloud.points))
            for task in TASKS:
                pos, dirs, dt = ours(cloud, prepared[task])
                times[("ours", task)].append(dt)
                obj_times[(name, task)].append(dt)
                labels = ["ours"] + (["ours@cv"] if k <= args.opencv_variants else [])
                for label in labels:  # ours@cv: on OpenCV's clouds only
                    s = stats[(name, task, label)]
                    s[0] += hits(cloud.regions[task], pos, dirs)
                    s[1] += len(cloud.regions[task])
                    s[2] += len(pos) > 0
                    s[3] += 1
                if k <= args.opencv_variants:
                    times[("ours@cv", task)].append(dt)
                if task == "lift":
                    # a lift patch is only of use facing up (world +z)
                    lift_up[name] += bool(
                        np.any(dirs @ np.array([0.0, 0.0, 1.0]) > np.cos(ANG_TOL))
                    )
                if k > args.opencv_variants:
                    continue
                cpos_l, cdirs_l, ok_l, cdt = [], [], [], 0.0
                for det, prep in zip(cv_det[task], prepared[task], strict=True):
                    cp, cd, poses, dt_cv = det.run(cloud)
                    cdt += dt_cv
                    scene = compute_surfels(cloud.points, cloud.normals, prep.surfels.voxel_size)
                    rot, trans = poses[:, :3, :3], poses[:, :3, 3]
                    params = PARAMS[prep.template.name]
                    score = matched_surfels(scene, prep, rot, trans, params).mean(axis=1)
                    blocked = free_space_occupancy(
                        scene, prep, rot, trans, params.free_radius_ratio * scene.voxel_size
                    )
                    cpos_l.append(cp)
                    cdirs_l.append(cd)
                    ok_l.append((score >= params.acceptance) & free_space_clear(prep, blocked))
                times[("opencv", task)].append(cdt)
                cpos, cdirs, ok = np.vstack(cpos_l), np.vstack(cdirs_l), np.concatenate(ok_l)
                for label, (pp, dd) in {
                    "opencv": (cpos, cdirs),
                    "opencv+check": (cpos[ok], cdirs[ok]),
                }.items():
                    s = stats[(name, task, label)]
                    s[0] += hits(cloud.regions[task], pp, dd)
                    s[1] += len(cloud.regions[task])
                    s[2] += len(pp) > 0
                    s[3] += 1

    print(
        f"\nclouds: {len(n_points)}, points per cloud: median {int(np.median(n_points))}, max {max(n_points)}"
    )
    print("\nrecall of visible true regions (hits/visible) and clouds with any accepted candidate")
    header = f"{'object':<13}{'task':<6}{'ms mean/max':>12}" + "".join(
        f"{m:>26}" for m in ("ours", "opencv", "opencv+check")
    )
    print(header)
    totals: dict[tuple[str, str, bool], list[float]] = defaultdict(lambda: [0, 0, 0, 0])
    for name in args.objects:
        distractor = name in DISTRACTOR_NAMES
        for task in TASKS:
            obj_ms = 1e3 * np.asarray(obj_times[(name, task)])
            spread = f"{obj_ms.mean():.0f}/{obj_ms.max():.0f}"
            row = f"{name:<13}{task:<6}{spread:>12}"
            for method in ("ours@cv",):
                h, v, pos_clouds, n = stats[(name, task, method)]
                t = totals[(method, task, distractor)]
                t[0], t[1], t[2], t[3] = t[0] + h, t[1] + v, t[2] + pos_clouds, t[3] + n
            for method in ("ours", "opencv", "opencv+check"):
                h, v, pos_clouds, n = stats[(name, task, method)]
                t = totals[(method, task, distractor)]
                t[0], t[1], t[2], t[3] = t[0] + h, t[1] + v, t[2] + pos_clouds, t[3] + n
                cell = f"{int(h)}/{int(v)} any:{int(pos_clouds)}/{int(n)}" if n else "-"
                row += f"{cell:>26}"
            print(row)
    n_clouds = args.variants + 1
    print("\nlift candidates facing up (within 20° of +z), clouds per distractor (ours):")
    print(
        "  "
        + ", ".join(f"{d} {lift_up[d]}/{n_clouds}" for d in args.objects if d in DISTRACTOR_NAMES)
    )
    print(
        "\nnot a held-out measure: the example templates (shapes, free space) and the matching"
        "\nparameters (params_for_template) were tuned on this same object library"
    )
    print("\nsummary")
    for task in TASKS:
        for method in ("ours", "ours@cv", "opencv", "opencv+check"):
            h, v, _, _ = totals[(method, task, False)]
            _, _, fp, n = totals[(method, task, True)]
            rec = f"{h / v:.1%}" if v else "n/a"
            fpr = f"{fp / n:.1%}" if n else "n/a"
            t = times.get((method.split("+")[0], task), [])  # opencv+check: opencv's time
            ms = (
                f"mean {1e3 * np.mean(t):.0f} ms, p95 {1e3 * np.percentile(t, 95):.0f} ms, max {1e3 * np.max(t):.0f} ms"
                if t
                else ""
            )
            print(
                f"{task:<6}{method:<14} recall {rec:>6} ({int(h)}/{int(v)})  distractor clouds with a candidate {fpr:>6} ({int(fp)}/{int(n)})  {ms}"
            )


if __name__ == "__main__":
    main()
