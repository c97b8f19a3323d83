"""Speed of the kinematics core: prints microseconds per call (or per pose).

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/kinematics_speed.py
"""

from __future__ import annotations

import time
from collections.abc import Callable

import coal
import numpy as np
import pinocchio as pin

from toolcog.kinematics.collision import CollisionChecker
from toolcog.kinematics.planar_ik import planar3_fk, planar3_ik, planar3_lengths
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import (
    RobotModel,
    example_robot_data_share,
    load_robot,
    load_robot_from_urdf,
)


def per_call_us(fn: Callable[[], object], min_time: float = 0.5) -> float:
    """Median over 5 rounds of the mean time of one call [us]."""
    fn()
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        if time.perf_counter() - t0 > min_time / 5:
            break
        n *= 2
    rounds = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        rounds.append((time.perf_counter() - t0) / n)
    return float(np.median(rounds)) * 1e6


def fk_and_jacobian(robot: RobotModel, q: np.ndarray) -> Callable[[], object]:
    model, data = robot.model, robot.data

    def run() -> object:
        pin.forwardKinematics(model, data, q)
        return pin.computeJointJacobians(model, data, q)

    return run


def main() -> None:
    rng = np.random.default_rng(0)
    planar3 = load_robot("planar3")
    share = example_robot_data_share() / "example-robot-data" / "robots" / "panda_description"
    panda = load_robot_from_urdf(share / "urdf" / "panda.urdf", srdf=share / "srdf" / "panda.srdf")
    lengths = planar3_lengths(planar3)

    print("kinematics_speed (one core)")
    for n in (1, 10_000):
        q = rng.uniform(planar3.lower, planar3.upper, size=(n, 3))
        x, y, phi = planar3_fk(q, lengths)

        def ik(x: np.ndarray = x, y: np.ndarray = y, phi: np.ndarray = phi) -> object:
            return planar3_ik(x, y, phi, lengths)

        us = per_call_us(ik)
        print(f"planar3_ik, {n:>6} poses: {us:10.2f} us per call, {us / n:8.4f} us per pose")
    q = rng.uniform(planar3.lower, planar3.upper, size=(10_000, 3))
    us = per_call_us(lambda: planar3_fk(q, lengths))
    print(f"planar3_fk, {10_000:>6} poses: {us:10.2f} us per call, {us / 1e4:8.4f} us per pose")
    for robot in (planar3, panda):
        q1 = rng.uniform(robot.lower, robot.upper)
        us = per_call_us(fk_and_jacobian(robot, q1))
        print(f"pin forwardKinematics + computeJointJacobians, {robot.name}: {us:.2f} us")
    checker = CollisionChecker(planar3)
    qs = rng.uniform(planar3.lower, planar3.upper, size=(256, 3))
    i = iter(range(10**12))
    us = per_call_us(lambda: checker.in_collision(qs[next(i) % 256]))
    print(f"CollisionChecker.in_collision, planar3 ({checker.n_pairs} pair): {us:.2f} us")
    checker.add_obstacle("post", coal.Cylinder(0.05, 0.3), SE3.from_translation([0.5, 0.2, 0.0]))
    us = per_call_us(lambda: checker.in_collision(qs[next(i) % 256]))
    print(
        f"CollisionChecker.in_collision, planar3 + 1 cylinder ({checker.n_pairs} pairs): {us:.2f} us"
    )
    panda_checker = CollisionChecker(panda)
    qp = rng.uniform(panda.lower, panda.upper, size=(64, panda.nq))
    us = per_call_us(lambda: panda_checker.in_collision(qp[next(i) % 64]))
    print(
        f"CollisionChecker.in_collision, panda meshes ({panda_checker.n_pairs} pairs, "
        f"stops at first hit, random q): {us:.2f} us"
    )


if __name__ == "__main__":
    main()
