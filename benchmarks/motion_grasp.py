"""Grasp section of the motion benchmark: olivia picks the L tool off the rack's pegs n times.

Each trial (seed k): the L tool dropped onto the rack's two pegs (shifted along the rack by
up to ±3 cm, turned by up to ±3° about two axes, 1.5-3 cm in front of the board) settles
there by itself; the rack cameras (2 views, 320x240) see it; the grasp is planned from the
cloud (medial-axis candidate nearest its centroid); the robot approaches, closes its
coupled fingers with the configured grip force, lifts 5 cm, retreats 15 cm and holds the
tool up for 2 s. Then it carries the tool over the table and pushes a 0.1 kg box 8 cm
along +x with the tool's end (the tool attached to the kinematics at its measured in-hand
pose, eq. 20).

* success: the tool came up with the hand (rose > half the lift) and stayed in it;
* slip [mm at the grasp point, deg]: pose change of the tool in the TCP frame while
  lifting, retreating and holding (carry), while carried to the push (move), during the
  push;
* box moved [cm] by the push; time per trial [s] (wall clock, one core).

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/motion_grasp.py [--n 20] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.sim.grasp import world_picker
from toolcog.sim.pick_trial import pick_trial, push_with_held_tool


def run_grasp(n: int = 20, seed: int = 0, push: bool = True) -> dict[str, object]:
    """``n`` rack picks of the L tool by olivia (seeds ``seed`` .. ``seed + n - 1``), each
    followed by a push with the held tool; returns the figures (see the module docstring)
    and prints one line per trial."""
    rows = []
    for k in range(seed, seed + n):
        rng = np.random.default_rng(k)
        t0 = time.perf_counter()
        row: dict[str, object] = {"seed": k}
        try:
            trial = pick_trial("olivia", "rack", rng)
        except ToolcogError as exc:
            row |= {"lifted": False, "reason": f"perception: {exc}"}
            rows.append(row)
            print(f"seed {k}: {row['reason']}")
            continue
        picker = world_picker(trial.world)
        report = picker.pick(trial.tool.name, trial.sequence, rng, trial.obstacles(), hold=2.0)
        row |= {
            "lifted": report.lifted,
            "reason": report.reason,
            "carry_mm": report.slip_carry.mm,
            "carry_deg": report.slip_carry.deg,
            "hold_mm": report.slip_hold.mm,
        }
        if push and report.lifted:
            pushed, moved = push_with_held_tool(trial, picker, rng)
            row |= {
                "pushed": pushed.done,
                "push_reason": pushed.reason,
                "move_mm": pushed.slip_carry.mm,
                "push_mm": pushed.slip.mm,
                "push_deg": pushed.slip.deg,
                "box_cm": 100.0 * moved,
            }
        row["time_s"] = time.perf_counter() - t0
        rows.append(row)
        print(
            f"seed {k}: lifted {row['lifted']} {row['reason']}"
            + (
                f" carry {row['carry_mm']:.2f} mm {row['carry_deg']:.2f}°"
                if "carry_mm" in row
                else ""
            )
            + (
                f", push {row['push_mm']:.2f} mm {row['push_deg']:.2f}°, box {row['box_cm']:.1f} cm"
                if row.get("pushed")
                else f" push: {row.get('push_reason', '-')}"
            )
            + f"  ({row['time_s']:.1f} s)"
        )
    return summarise(rows)


def _stats(rows: list[dict[str, object]], key: str) -> tuple[float, float]:
    values = [float(r[key]) for r in rows if key in r]  # type: ignore[arg-type]
    return (float(np.mean(values)), float(np.max(values))) if values else (float("nan"),) * 2


def summarise(rows: list[dict[str, object]]) -> dict[str, object]:
    """Success counts and slip mean/max over the trials."""
    lifted = [r for r in rows if r.get("lifted")]
    pushed = [r for r in lifted if r.get("pushed")]
    summary: dict[str, object] = {
        "trials": len(rows),
        "grasped": len(lifted),
        "pushed": len(pushed),
        "slip_carry_mm": _stats(lifted, "carry_mm"),
        "slip_carry_deg": _stats(lifted, "carry_deg"),
        "slip_move_mm": _stats(pushed, "move_mm"),
        "slip_push_mm": _stats(pushed, "push_mm"),
        "slip_push_deg": _stats(pushed, "push_deg"),
        "box_cm": _stats(pushed, "box_cm"),
        "time_s": _stats(rows, "time_s"),
        "rows": rows,
    }
    print(f"\ngrasp success {len(lifted)}/{len(rows)}, pushes run {len(pushed)}/{len(lifted)}")
    for key in ("slip_carry_mm", "slip_carry_deg", "slip_move_mm", "slip_push_mm", "slip_push_deg"):
        mean, worst = summary[key]  # type: ignore[misc]
        print(f"  {key:<15} mean {mean:7.3f}  max {worst:7.3f}")
    mean, worst = summary["box_cm"]  # type: ignore[misc]
    print(f"  box moved [cm]  mean {mean:7.2f}  max {worst:7.2f} (asked 8)")
    mean, worst = summary["time_s"]  # type: ignore[misc]
    print(f"  time per trial  mean {mean:7.1f} s  max {worst:7.1f} s")
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-push", action="store_true")
    args = parser.parse_args()
    run_grasp(args.n, args.seed, push=not args.no_push)


if __name__ == "__main__":
    main()
