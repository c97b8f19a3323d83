"""Motion benchmarks, each side by side with its peer on the same inputs.

Sections:
  ik        ours (toolcog.kinematics.ik.IKSolver) against TRAC-IK (pytracik 0.0.3) on the
            Panda arm, panda_link0 -> panda_link8, over random reachable poses (FK of
            uniform random q); ours on olivia's 10 planning joints (torso + arm) to its TCP.
  planning  ours (toolcog.motion.planning.MotionPlanner) against mplib 0.2.1 (OMPL
            RRTConnect + FCL) on seeded tabletop queries for the Panda (table, rack, three
            obstacles), the robot alone and holding a stick.
  timing    our jerk-limited timing against TOPP-RA's time-optimal duration on the same
            paths (benchmarks/motion_timing.py).
  execution tracking error of planned, timed motions executed in SAPIEN
            (benchmarks/motion_execution.py).
  grasp     olivia's physical rack picks of the L tool: success, slip in the hand while
            carrying and during a push with it (benchmarks/motion_grasp.py; seeds 0..n-1).

Run (one core):
  pip install -e '.[bench]'                  # pytracik, toppra
  benchmarks/mplib_env.sh                    # mplib in its own venv, .venv-mplib
  taskset -c 0 .venv/bin/python benchmarks/motion.py --section all
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from toolcog.kinematics.ik import IKSolver
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.motion.planning import (
    MotionPlanner,
    PlannerOptions,
    ToolAttachment,
    first_collision,
    path_length,
    planning_robot,
    scene_checker,
)
from toolcog.motion.planning_scene import (
    Box,
    Cylinder,
    PlanningScene,
    Primitive,
    tabletop_obstacles,
)

#: Success for both solvers: the pose reached within these errors, inside the limits.
POSITION_TOL = 1e-4  # [m]
ROTATION_TOL = 1e-4  # [rad]
#: Per-pose time budget of both solvers [s] (TRAC-IK's default timeout; --ik-timeout).
IK_TIMEOUT = 0.005


def pose_error(T: SE3, target: SE3) -> tuple[float, float]:
    """Position [m] and rotation [rad] error of ``T`` against ``target``."""
    position = float(np.linalg.norm(T.translation - target.translation))
    rotation = float(np.linalg.norm(pin.log3(target.rotation @ T.rotation.T)))
    return position, rotation


def random_poses(
    config: RobotConfig, frame: str, count: int, rng: np.random.Generator
) -> list[SE3]:
    """FK poses (world frame) of ``frame`` at uniform random planning-joint values."""
    return [
        forward_kinematics(config.robot, config.full_from_planning(q), frame)
        for q in rng.uniform(config.lower, config.upper, size=(count, config.n_planning))
    ]


def summary(name: str, solved: list[bool], times: list[float]) -> str:
    t = np.array(times) * 1e3
    return (
        f"  {name:34s} solved {np.mean(solved) * 100:5.1f}%  mean {t.mean():6.3f} ms  "
        f"p95 {np.percentile(t, 95):6.3f} ms  (n={len(t)})"
    )


def run_ours(
    config: RobotConfig, frame: str, targets: list[SE3], rng: np.random.Generator, timeout: float
) -> tuple[list[bool], list[float]]:
    solver = IKSolver(config.robot, frame, config.planning_joints, tol=1e-5)
    solved, times = [], []
    for target in targets:
        t0 = time.perf_counter()
        result = solver.solve(
            target, config.home, rng=rng, restarts=10**6, max_iters=100, time_limit=timeout
        )
        times.append(time.perf_counter() - t0)
        errors = pose_error(forward_kinematics(config.robot, result.q, frame), target)
        solved.append(result.success and errors[0] < POSITION_TOL and errors[1] < ROTATION_TOL)
    return solved, times


def run_tracik(
    config: RobotConfig, base: str, tip: str, targets: list[SE3], timeout: float
) -> tuple[list[bool], list[float]] | None:
    try:
        from trac_ik import TracIK
    except ImportError:
        print("  TRAC-IK: not installed (pip install -e '.[bench]')")
        return None
    solver = TracIK(base, tip, str(config.robot.urdf_path), timeout=timeout, epsilon=1e-5)
    # pytracik 0.0.3 reads the Panda's limits wrongly: set them from the URDF.
    solver.joint_limits = (list(config.lower), list(config.upper))
    T_base_world = forward_kinematics(config.robot, config.home, base).inverse()
    seed = config.home[config.planning_q]
    solved, times = [], []
    for target in targets:
        local = T_base_world @ target
        t0 = time.perf_counter()
        q = solver.ik(np.array(local.translation), np.array(local.rotation), seed)
        times.append(time.perf_counter() - t0)
        ok = q is not None
        if ok:
            q = np.asarray(q, dtype=float)
            inside = bool(np.all(q >= config.lower - 1e-9) and np.all(q <= config.upper + 1e-9))
            reached = forward_kinematics(config.robot, config.full_from_planning(q), tip)
            errors = pose_error(reached, target)
            ok = inside and errors[0] < POSITION_TOL and errors[1] < ROTATION_TOL
        solved.append(ok)
    return solved, times


def section_ik(count: int, seed: int, timeout: float = IK_TIMEOUT) -> None:
    print(
        f"== ik: {count} random reachable poses per robot; success = within {POSITION_TOL} m and "
        f"{ROTATION_TOL} rad inside the joint limits; {timeout * 1e3:.0f} ms budget per pose"
    )
    panda = load_robot_config("panda")
    targets = random_poses(panda, "panda_link8", count, np.random.default_rng(seed))
    ours = run_ours(panda, "panda_link8", targets, np.random.default_rng(seed + 1), timeout)
    peer = run_tracik(panda, "panda_link0", "panda_link8", targets, timeout)
    print(" Panda arm, 7 DoF, panda_link0 -> panda_link8:")
    print(summary("ours (IKSolver)", *ours))
    if peer is not None:
        print(summary("TRAC-IK (pytracik 0.0.3, Speed)", *peer))
        ratio = np.mean(ours[1]) / np.mean(peer[1])
        print(f"  mean time ours / TRAC-IK: {ratio:.2f}")
    olivia = load_robot_config("olivia")
    targets = random_poses(olivia, olivia.tcp, count, np.random.default_rng(seed + 2))
    ours = run_ours(olivia, olivia.tcp, targets, np.random.default_rng(seed + 3), timeout)
    print(f" olivia, 10 DoF (torso + arm) -> {olivia.tcp}:")
    print(summary("ours (IKSolver)", *ours))


REPO = Path(__file__).resolve().parents[1]
MPLIB_PYTHON = REPO / ".venv-mplib" / "bin" / "python"
#: Planning time limit of both planners per query [s].
PLAN_TIMEOUT = 5.0
DOWN = np.diag([1.0, -1.0, -1.0])  # TCP z pointing down


def _rot_z(angle: float) -> FloatArray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def random_obstacles(rng: np.random.Generator, table_z: float) -> list[Primitive]:
    """Three boxes or cylinders standing on the table in the Panda's work area."""
    out: list[Primitive] = []
    for i in range(3):
        x, y, h = rng.uniform(0.45, 0.85), rng.uniform(-0.4, 0.4), rng.uniform(0.15, 0.35)
        pose = SE3(_rot_z(rng.uniform(-np.pi, np.pi)), np.array([x, y, table_z + h / 2]))
        if rng.random() < 0.5:
            size = (float(rng.uniform(0.04, 0.1)), float(rng.uniform(0.04, 0.1)), float(h))
            out.append(Box(f"obstacle_{i}", size, pose))
        else:
            out.append(Cylinder(f"obstacle_{i}", float(rng.uniform(0.025, 0.05)), float(h), pose))
    return out


def stick_in_hand() -> ToolAttachment:
    """A 30 cm stick grasped 5 cm from one end, across the fingers (along the TCP's x)."""
    return ToolAttachment(
        "tcp", SE3.identity(), ((coal.Box(0.3, 0.03, 0.03), SE3.from_translation([0.1, 0, 0])),)
    )


def random_tabletop_configuration(
    planner: MotionPlanner, exact: object, rng: np.random.Generator
) -> FloatArray | None:
    """A collision-free configuration with the TCP above the table, pointing down."""
    config = planner.config
    for _ in range(50):
        p = np.array([rng.uniform(0.4, 0.85), rng.uniform(-0.45, 0.45), rng.uniform(0.8, 1.05)])
        R = _rot_z(rng.uniform(-np.pi / 2, np.pi / 2)) @ DOWN
        goals, _ = planner.goal_configurations(config.home, SE3(R, p))
        for qp in goals:
            q = config.full_from_planning(qp)
            if not exact.in_collision(q):  # type: ignore[attr-defined]
                return q
    return None


def make_queries(
    config: RobotConfig,
    base_scene: PlanningScene,
    tool: ToolAttachment | None,
    count: int,
    seed: int,
) -> list[tuple[PlanningScene, FloatArray, FloatArray]]:
    """``count`` seeded (scene, start, goal) queries with starts and goals 30 cm apart or more."""
    rng = np.random.default_rng(seed)
    queries = []
    while len(queries) < count:
        scene = base_scene.with_obstacles(*random_obstacles(rng, 0.72))
        planner = MotionPlanner(config, scene, tool=tool, options=PlannerOptions(seed=seed))
        exact = scene_checker(planning_robot(config, tool, convex=False), planner.scene)
        start = random_tabletop_configuration(planner, exact, rng)
        goal = random_tabletop_configuration(planner, exact, rng)
        if start is None or goal is None:
            continue
        tcp = [forward_kinematics(config.robot, q, config.tcp).translation for q in (start, goal)]
        if np.linalg.norm(tcp[0] - tcp[1]) < 0.3:
            continue
        queries.append((scene, start, goal))
    return queries


def _pose7(T: SE3) -> list[float]:
    q = pin.Quaternion(np.array(T.rotation))
    return [*map(float, T.translation), float(q.w), float(q.x), float(q.y), float(q.z)]


def _primitive_json(primitive: Primitive) -> dict[str, object]:
    if isinstance(primitive, Box):
        return {"type": "box", "size": list(primitive.size), "pose": _pose7(primitive.pose)}
    if isinstance(primitive, Cylinder):
        return {
            "type": "cylinder",
            "radius": primitive.radius,
            "length": primitive.length,
            "pose": _pose7(primitive.pose),
        }
    raise TypeError(f"mplib peer: no {type(primitive).__name__} support here")


def absolute_urdf(config: RobotConfig, folder: Path) -> Path:
    """The robot's URDF with ``package://`` mesh paths relative to ``folder`` (mplib resolves
    neither example-robot-data's package nor absolute paths)."""
    from toolcog.kinematics.robot_model import example_robot_data_share

    share = os.path.relpath(example_robot_data_share(), folder)
    text = config.robot.urdf_path.read_text().replace("package://", f"{share}/")
    path = folder / f"{config.name}.urdf"
    path.write_text(text)
    return path


def run_mplib(
    config: RobotConfig,
    queries: list[tuple[PlanningScene, FloatArray, FloatArray]],
    tool: ToolAttachment | None,
    seed: int,
) -> list[dict[str, object]] | None:
    if not MPLIB_PYTHON.is_file():
        print(f"  mplib: no {MPLIB_PYTHON} (run benchmarks/mplib_env.sh)")
        return None
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tool_json = None
        if tool is not None:
            shape, T_tool_shape = tool.pieces[0]
            T_hand_tcp = forward_kinematics(
                config.robot, config.home, config.end_effector
            ).inverse() @ (forward_kinematics(config.robot, config.home, tool.parent_frame))
            size = [float(v) for v in 2 * np.asarray(shape.halfSide)]
            tool_json = {
                "size": size,
                "pose": _pose7(T_hand_tcp @ tool.T_parent_tool @ T_tool_shape),
                # The links our attach_tool leaves out: the body holding the TCP and below.
                "touch_links": [
                    "panda_link7",
                    "panda_hand",
                    "panda_leftfinger",
                    "panda_rightfinger",
                ],
            }
        job = {
            "urdf": str(absolute_urdf(config, folder)),
            "srdf": str(config.srdf),
            "move_group": config.end_effector,
            "base_pose": _pose7(config.T_world_base),
            "timeout": PLAN_TIMEOUT,
            "rrt_range": 0.1,
            "seed": seed,
            "tool": tool_json,
            "queries": [
                {
                    "obstacles": [_primitive_json(p) for p in scene.obstacles],
                    "start": start.tolist(),
                    "goal": goal.tolist(),
                }
                for scene, start, goal in queries
            ],
        }
        (folder / "queries.json").write_text(json.dumps(job))
        subprocess.run(
            [
                str(MPLIB_PYTHON),
                str(REPO / "benchmarks" / "mplib_peer.py"),
                str(folder / "queries.json"),
                str(folder / "results.json"),
            ],
            check=True,
        )
        results: list[dict[str, object]] = json.loads((folder / "results.json").read_text())
        return results


def plan_summary(
    name: str, solved: list[bool], times: list[float], lengths: list[float], bad: int
) -> str:
    t = np.array(times)
    ok = np.array(solved)
    lengths_ok = np.array(lengths)[ok] if ok.any() else np.array([np.nan])
    return (
        f"  {name:26s} success {ok.sum():3d}/{len(ok)}  median {np.median(t):6.3f} s  "
        f"p95 {np.percentile(t, 95):6.3f} s  path {np.median(lengths_ok):5.2f} rad (median)  "
        f"dense re-check collisions {bad}"
    )


def section_planning(count: int, seed: int) -> None:
    from toolcog.sim.world import WorldLayout

    config = load_robot_config("panda")
    base_scene = tabletop_obstacles(WorldLayout())
    print(
        f"== planning: {count} seeded tabletop queries per case (table, rack, 3 obstacles), "
        f"Panda; {PLAN_TIMEOUT} s limit; re-check every 0.0025 rad with the exact meshes"
    )
    for label, tool in (("robot alone", None), ("holding a 30 cm stick", stick_in_hand())):
        queries = make_queries(config, base_scene, tool, count, seed)
        print(f" {label}:")
        ours_ok, ours_t, ours_len, ours_bad = [], [], [], 0
        for scene, start, goal in queries:
            planner = MotionPlanner(
                config, scene, tool=tool, options=PlannerOptions(timeout=PLAN_TIMEOUT, seed=seed)
            )
            result = planner.plan(start, goal[config.planning_q])
            ours_ok.append(result.success)
            ours_t.append(result.planning_time)
            ours_len.append(result.path_length)
            if result.success:
                exact = scene_checker(planning_robot(config, tool, convex=False), planner.scene)
                ours_bad += first_collision(exact, config, result.path, start, 0.0025) is not None
        print(plan_summary("ours (MotionPlanner)", ours_ok, ours_t, ours_len, ours_bad))
        peer = run_mplib(config, queries, tool, seed)
        if peer is None:
            continue
        peer_ok = [bool(r["success"]) for r in peer]
        peer_t = [float(r["time"]) for r in peer]  # type: ignore[arg-type]
        peer_len, peer_bad, peer_world, peer_examples, peer_depth = [], 0, 0, [], 0.0
        for (scene, start, _), r in zip(queries, peer, strict=True):
            path = np.array(r["path"], dtype=float) if r["success"] else np.zeros((0, 7))
            peer_len.append(path_length(path))
            if len(path):
                exact = scene_checker(
                    planning_robot(config, tool, convex=False),
                    MotionPlanner(config, scene, tool=tool).scene,
                )
                hit = first_collision(exact, config, path, start, 0.0025)
                if hit is not None:
                    peer_bad += 1
                    pairs = exact.colliding_pairs(config.full_from_planning(hit, start))
                    world = any(
                        a in exact.obstacle_names or b in exact.obstacle_names for a, b in pairs
                    )
                    peer_world += world
                    peer_depth = max(
                        peer_depth, -exact.min_distance(config.full_from_planning(hit, start))
                    )
                    if len(peer_examples) < 3:
                        peer_examples.append(", ".join(f"{a}-{b}" for a, b in pairs[:2]))
        print(plan_summary("mplib 0.2.1 (RRTConnect)", peer_ok, peer_t, peer_len, peer_bad))
        print(
            f"  mplib paths colliding on the re-check: {peer_bad} ({peer_world} with the world; "
            f"deepest first contact {peer_depth * 1e3:.2f} mm), e.g. {'; '.join(peer_examples) or '-'}"
        )
        missed = sum(p and not o for o, p in zip(ours_ok, peer_ok, strict=True))
        print(f"  queries mplib solves and ours does not: {missed}")


def section_timing(count: int, seed: int) -> None:
    from motion_timing import run_timing  # beside this file

    run_timing("olivia", n_paths=count, seed=seed, n_planned=count)


def section_execution(count: int, seed: int) -> None:
    from motion_execution import run_execution  # beside this file

    run_execution("olivia", n_motions=count, seed=seed)


def section_grasp(count: int, seed: int) -> None:
    from motion_grasp import run_grasp  # beside this file

    run_grasp(n=count, seed=seed)


SECTIONS: dict[str, Callable[[argparse.Namespace], None]] = {
    "ik": lambda args: section_ik(args.count or 1000, args.seed, args.ik_timeout),
    "planning": lambda args: section_planning(args.count or 100, args.seed),
    "timing": lambda args: section_timing(args.count or 20, args.seed),
    "execution": lambda args: section_execution(args.count or 20, args.seed),
    "grasp": lambda args: section_grasp(args.count or 20, 0),
}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", choices=[*SECTIONS, "all"], default="all")
    parser.add_argument("--count", type=int, default=0, help="poses / queries (0: default)")
    parser.add_argument("--seed", type=int, default=20261216)
    parser.add_argument("--ik-timeout", type=float, default=IK_TIMEOUT, help="per pose [s]")
    args = parser.parse_args(argv)
    for name, run in SECTIONS.items():
        if args.section in (name, "all"):
            run(args)


if __name__ == "__main__":
    main()
