"""Functionality acquisition figures (paper Sec. 4.1): time for 60 trials on one core,
success rate, contact voxels after 1/10/20/40 successful trials, IoU of two seeds after
40 successful trials, and the render time of one camera frame.

Run: OMP_NUM_THREADS=1 python benchmarks/acquisition_benchmark.py [--tasks ...] [--trials 60]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from toolcog.functionality.acquisition import voxel_iou
from toolcog.functionality.config import load_acquisition_config
from toolcog.functionality.learn import Acquisition, acquire
from toolcog.motion.task_controllers import TASKS
from toolcog.sim.contact_trial import sapien_trial_scene

#: The issue's stability figure: IoU of two seeds' templates after this many successes.
IOU_AT = 40


def snapshot_voxels(acq: Acquisition, n: int) -> np.ndarray:
    """Voxel indices (k, 3) of the contact feature after ``n`` successful trials."""
    return acq.voxels.indices[acq.snapshots[n]]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--tasks", nargs="*", default=list(TASKS))
    parser.add_argument("--trials", type=int, default=60)
    parser.add_argument("--seeds", type=int, nargs=2, default=(0, 1))
    parser.add_argument("--no-render", action="store_true")
    args = parser.parse_args()
    config = load_acquisition_config()
    for task in args.tasks:
        runs = []
        for seed in args.seeds:
            t0, c0 = time.perf_counter(), time.process_time()
            acq = acquire(task, config, seed, args.trials, scenes=sapien_trial_scene)
            elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
            runs.append(acq)
            t = acq.template.trials
            hist = ", ".join(f"{n}: {h['voxels']}" for n, h in sorted(acq.template.history.items()))
            print(
                f"{task:14s} seed {seed}: {args.trials} trials in {elapsed:5.1f} s "
                f"({elapsed / args.trials * 1000:.0f} ms/trial; CPU {cpu:5.1f} s), success {t['successful']}/{t['attempted']} "
                f"= {t['success_rate']:.2f}; voxels after N successes {{{hist}}} of {len(acq.voxels)}; "
                f"final {len(acq.template.points)} voxels, r = {t['radius'] * 100:.2f} cm"
            )
        missing = [
            f"seed {seed} reached only {r.template.trials['successful']}"
            for seed, r in zip(args.seeds, runs, strict=True)
            if IOU_AT not in r.snapshots
        ]
        if not missing:
            a, b = (snapshot_voxels(r, IOU_AT) for r in runs)
            print(
                f"{task:14s} IoU of seeds {args.seeds} after {IOU_AT} successful trials: "
                f"{voxel_iou(a, b):.3f}"
            )
            continue
        print(
            f"{task:14s} IoU after {IOU_AT} successful trials: MISSING "
            f"({'; '.join(missing)} successful trials)"
        )
        common = sorted(set(runs[0].snapshots) & set(runs[1].snapshots))
        if common:
            n = max(common)
            a, b = (snapshot_voxels(r, n) for r in runs)
            print(
                f"{task:14s} IoU of seeds {args.seeds} after {n} successful trials "
                f"(the largest snapshot both reached, not {IOU_AT}): {voxel_iou(a, b):.3f}"
            )
    if not args.no_render:
        from toolcog.sim.scenes import tabletop_scene

        world = tabletop_scene(np.random.default_rng(0), 2)
        for name in world.cameras:
            world.capture(name)  # first frame compiles shaders
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(10):
                frame = world.capture(name)
            per, cpu_per = (time.perf_counter() - t0) / 10, (time.process_time() - c0) / 10
            t1 = time.perf_counter()
            frame.point_cloud()
            pc = time.perf_counter() - t1
            print(
                f"render {name:5s} {frame.rgb.shape[1]}x{frame.rgb.shape[0]}: {per * 1000:.1f} ms/frame "
                f"(CPU {cpu_per * 1000:.1f} ms) "
                f"(+{pc * 1000:.1f} ms to a world point cloud)"
            )


if __name__ == "__main__":
    main()
