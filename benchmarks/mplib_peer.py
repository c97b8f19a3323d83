"""The mplib side of ``benchmarks/motion.py --section planning`` (runs in .venv-mplib).

Reads a JSON file of planning queries, plans each with mplib 0.2.1 (OMPL RRTConnect with
FCL collision checks, its path simplification), writes one JSON result per query. Only the
search and simplification are timed (``OMPLPlanner.plan``), not mplib's TOPP-RA step.

Usage: .venv-mplib/bin/python benchmarks/mplib_peer.py queries.json results.json

Input: {"urdf", "srdf", "move_group", "base_pose": [x, y, z, qw, qx, qy, qz], "timeout",
"rrt_range", "tool": null | {"size": [3], "pose": [7] in the move group link,
"touch_links": [...]}, "queries": [{"obstacles": [{"type": "box", "size": [3]} or
{"type": "cylinder", "radius", "length"}, each with "pose": [7]], "start": [nq],
"goal": [nq]}]}. Output: [{"success", "status", "time" [s], "path": [[n]]}].
"""

from __future__ import annotations

import json
import sys
import time

import mplib
import numpy as np
from mplib.collision_detection import fcl


def pose(values: list[float]) -> mplib.Pose:
    return mplib.Pose(np.array(values[:3]), np.array(values[3:]))


def shape(spec: dict) -> fcl.CollisionGeometry:
    if spec["type"] == "box":
        return fcl.Box(np.array(spec["size"], dtype=float))
    return fcl.Cylinder(float(spec["radius"]), float(spec["length"]))


def main(source: str, target: str) -> None:
    with open(source) as f:
        job = json.load(f)
    mplib.set_global_seed(int(job.get("seed", 0)))
    planner = mplib.Planner(urdf=job["urdf"], srdf=job["srdf"], move_group=job["move_group"])
    planner.set_base_pose(pose(job["base_pose"]))
    tool = job.get("tool")
    if tool:
        planner.planning_world.attach_object(
            "tool",
            fcl.Box(np.array(tool["size"], dtype=float)),
            planner.robot.get_name(),
            planner.move_group_link_id,
            pose(tool["pose"]),
            list(tool["touch_links"]),
        )
    moving = planner.move_group_joint_indices
    results = []
    names: list[str] = []
    for query in job["queries"]:
        for name in names:
            planner.planning_world.remove_object(name)
        names = []
        for k, spec in enumerate(query["obstacles"]):
            name = f"obstacle_{k}"
            geometry = fcl.CollisionObject(shape(spec))
            planner.planning_world.add_object(
                fcl.FCLObject(name, pose(spec["pose"]), [geometry], [mplib.Pose()])
            )
            names.append(name)
        start = np.array(query["start"], dtype=float)
        goal = np.array(query["goal"], dtype=float)
        planner.robot.set_qpos(start, True)
        t0 = time.perf_counter()
        status, path = planner.planner.plan(
            start[moving],
            [goal[moving]],
            time=float(job["timeout"]),
            range=float(job["rrt_range"]),
            simplify=True,
        )
        elapsed = time.perf_counter() - t0
        ok = status.startswith("Exact solution")
        results.append(
            {
                "success": ok,
                "status": status,
                "time": elapsed,
                "path": np.asarray(path).tolist() if ok else [],
            }
        )
    with open(target, "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
