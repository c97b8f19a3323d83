"""How much of the 2 m x 1 m table olivia reaches (torso + arm), bare-handed.

For a 10 cm grid over the table top, solve IK (with restarts) for two hand poses: the palm
facing away from the robot for a forward push (palm frame, its lowest point 3 mm above the
table), and the grasp frame pointing down 15 cm above the table. Prints the fractions.

Run: OMP_NUM_THREADS=1 python benchmarks/acquisition_workspace.py
"""

from __future__ import annotations

import os
import time

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from toolcog.functionality.limb import frame_in_limb, limb_geometry, surface_samples
from toolcog.kinematics.ik import solve_ik
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_model import load_robot
from toolcog.layout import WorldLayout
from toolcog.motion.task_controllers import clear_height, touch_rotation
from toolcog.sim.world import OLIVIA_HOME


def main() -> None:
    robot = load_robot("olivia")
    layout = WorldLayout()
    rng = np.random.default_rng(0)
    limb = limb_geometry(robot, 0.0)
    body = frame_in_limb(robot, "palm").inverse().apply(surface_samples(limb, 0.004)[0])
    r_push = touch_rotation((1.0, 0.0, 0.0))
    h_push = clear_height(body, r_push, 0.003)
    r_down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    cx, cy = layout.table_center
    dx, dy = layout.table_size
    xs = np.arange(cx - dx / 2 + 0.05, cx + dx / 2, 0.1)
    ys = np.arange(cy - dy / 2 + 0.05, cy + dy / 2, 0.1)
    for label, frame, rot, height in (
        ("palm, forward push", "palm", r_push, h_push),
        ("tcp pointing down, 15 cm up", "tcp", r_down, 0.15),
    ):
        t0 = time.perf_counter()
        reached = np.zeros((len(xs), len(ys)), dtype=bool)
        for i, x in enumerate(xs):
            for j, y in enumerate(ys):
                target = SE3(rot, np.array([x, y, layout.table_z + height]))
                result = solve_ik(
                    robot, frame, target, OLIVIA_HOME, rng=rng, restarts=4, max_iters=150
                )
                reached[i, j] = result.success
        far = reached[xs > cx + 0.25].mean()
        print(
            f"{label:30s}: {reached.mean():.3f} of {reached.size} table points reached "
            f"(far quarter {far:.2f}); {time.perf_counter() - t0:.1f} s"
        )
        for i in range(len(xs) - 1, -1, -1):
            print(f"   x={xs[i]:.2f} " + "".join("#" if v else "." for v in reached[i]))


if __name__ == "__main__":
    main()
