"""Can the robot take every hung tool from every row of the Sec. 4.6 rack? Physical picks.

The rack holds ``--tools`` (default: the L tool, the umbrella and the hockey stick), hung
in rows from the top in each cyclic order of the list, so that every tool hangs in every
row once (``toolcog.sim.tooluse_world``). For each order and seed the world is built, the
rack seen (``see_rack_objects``) and each tool, in turn in a fresh world, perceived
(``perceive_tool``: its plane gives the approach, into the board) and picked by the
robot with ``toolcog.motion.picker.Picker`` from its perceived grasp
(``toolcog.tooluse.grasp_sequence.plan_tool_grasp``, the fingers sinking half the
thickness seen at the grasp past the seen surface, 1.5 cm short of the board:
``fitted_grasp_pose``), the rack's pegs and every seen
rack object (grown voxel cells of its cloud) as the planner's obstacles. A pick counts
when the tool came up with the hand and stayed in it (``PickReport.lifted``).

Prints picks / tries per tool and row, with the failures' reasons; asserts nothing.

Run: OMP_NUM_THREADS=1 python benchmarks/rack_picks.py [--seeds 2] [--robot olivia]
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from toolcog.kinematics.poses import SE3
from toolcog.kinematics.tool_geometry import grown_cells
from toolcog.layout import backstops
from toolcog.motion.planning_scene import Box as PlanningBox
from toolcog.motion.planning_scene import ConvexMesh, Primitive
from toolcog.perception.template import example_template_sets
from toolcog.sim.grasp import world_picker
from toolcog.sim.rack_views import see_rack_objects
from toolcog.sim.tooluse_world import TooluseWorld, tooluse_world
from toolcog.tooluse.grasp_sequence import GraspParams, plan_tool_grasp, seen_depth
from toolcog.tooluse.perceive_tools import perceive_tool


def obstacles(tw: TooluseWorld, clouds: list[np.ndarray]) -> list[Primitive]:
    """The planner's obstacles besides the table and the rack: the pegs and the seen
    rack objects (their clouds' grown voxel cells)."""
    pegs: list[Primitive] = [
        PlanningBox(f"peg{i}", tuple(2.0 * b.half), SE3.from_translation(b.center))  # type: ignore[arg-type]
        for i, b in enumerate(tw.fixtures)
    ]
    cells = [
        ConvexMesh(f"seen{k}_{i}", v, SE3.identity())
        for k, c in enumerate(clouds)
        for i, v in enumerate(grown_cells(c))
    ]
    return pegs + cells


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--tools", nargs="*", default=["l_tool", "umbrella", "hockey_stick"])
    parser.add_argument("--robot", default="olivia")
    parser.add_argument("--hold", type=float, default=1.0, help="hold after the pick [s]")
    args = parser.parse_args()
    sets = example_template_sets()
    templates = {"push": sets["push-forward"]}
    n = len(args.tools)
    tally: dict[tuple[str, int], list[bool]] = defaultdict(list)
    reasons: dict[tuple[str, int], list[str]] = defaultdict(list)
    t_start = time.perf_counter()
    for shift in range(n):
        order = args.tools[shift:] + args.tools[:shift]
        for seed in range(args.seeds):
            for k, name in enumerate(order):
                rng = np.random.default_rng(1000 * shift + seed)
                tw = tooluse_world((0.9, 0.3), (1.1, 0.3), [], order, rng, robot=args.robot)
                seen = see_rack_objects(tw, rng)
                centres = [0.5 * (o.points.min(axis=0) + o.points.max(axis=0)) for o in seen]
                slot = tw.truth.rack[k]
                mine = int(np.argmin([np.linalg.norm(c - slot.centre) for c in centres]))
                obj = seen[mine]
                tool = perceive_tool(obj.points, obj.normals, obj.viewpoint, templates, obj.label)
                try:
                    sequence = plan_tool_grasp(
                        obj.points,
                        tool.approach,
                        GraspParams(),
                        planes=backstops(tw.world.layout),
                    )
                except Exception as exc:  # a benchmark reports, never stops
                    tally[(name, k)].append(False)
                    reasons[(name, k)].append(f"grasp plan: {exc}")
                    continue
                _, surface = seen_depth(obj.points, sequence.grasp, GraspParams())
                depth = float(
                    (sequence.grasp.translation - surface) @ sequence.grasp.rotation[:, 2]
                )
                picker = world_picker(tw.world)
                report = picker.pick(
                    name,
                    sequence,
                    rng,
                    obstacles(tw, [o.points for o in seen]),
                    hold=args.hold,
                )
                tally[(name, k)].append(report.lifted)
                if not report.lifted:
                    reasons[(name, k)].append(report.reason)
                print(
                    f"order {order} seed {seed}: {name} from row {k} "
                    f"(depth {100 * depth:.1f} cm): "
                    f"{'picked' if report.lifted else 'FAILED ' + report.reason} "
                    f"(rise {100 * report.tool_rise:.1f} cm, slip {report.slip_carry.mm:.1f} mm "
                    f"{report.slip_carry.deg:.1f} deg)",
                    flush=True,
                )
    print(f"\n{'tool':<14}" + "".join(f"{'row ' + str(k):>10}" for k in range(n)))
    for name in args.tools:
        cells = [tally[(name, k)] for k in range(n)]
        print(f"{name:<14}" + "".join(f"{sum(c):>7}/{len(c):<2}" for c in cells))
    total = [v for c in tally.values() for v in c]
    print(f"all: {sum(total)}/{len(total)} picks, {time.perf_counter() - t_start:.0f} s")
    for key, rs in reasons.items():
        print(f"  {key[0]} row {key[1]}: {rs}")


if __name__ == "__main__":
    main()
