"""Summary of a tool-use experiment: success per group of scenes, failures by stage, time
per stage, as a table (Markdown and JSON) and figures.

A scene's group is the prefix of its name (``s2_trial3`` → ``s2``, ``random_07`` →
``random``), so Tables S2, S3, S4 and the random placements are counted apart.
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

STAGE_ORDER = ("perception", "augmentation", "planning", "grasp", "execution")


def group_of(scene: str) -> str:
    return scene.split("_", 1)[0]


def summarise(results: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per group: scenes, successes, the tools used, failures by stage, mean seconds per
    stage and per scene; and the same over all scenes."""
    groups: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in results:
        groups[group_of(r["scene"])].append(r)
    summary = {name: _summary(rs) for name, rs in sorted(groups.items())}
    summary["all"] = _summary(list(results))
    return summary


def _summary(results: Sequence[dict[str, Any]]) -> dict[str, Any]:
    stages: dict[str, list[float]] = defaultdict(list)
    for r in results:
        for stage, seconds in r["stages"].items():
            stages[stage].append(float(seconds))
    distances = [r["final_distance_m"] for r in results if r["final_distance_m"] is not None]
    return {
        "scenes": len(results),
        "successes": sum(bool(r["success"]) for r in results),
        "tools": dict(Counter(str(r["tool"]) for r in results)),
        "failures": dict(Counter(r["failure_stage"] for r in results if not r["success"])),
        "replanned": sum(r.get("replans", 0) > 0 for r in results),
        "replanned_and_succeeded": sum(
            r.get("replans", 0) > 0 and bool(r["success"]) for r in results
        ),
        "switched_tool": sum(bool(r.get("tool_switches")) for r in results),
        "switched_tool_and_succeeded": sum(
            bool(r.get("tool_switches")) and bool(r["success"]) for r in results
        ),
        "median_final_distance_m": float(np.median(distances)) if distances else None,
        "mean_stage_s": {s: float(np.mean(v)) for s, v in stages.items()},
        "mean_elapsed_s": float(np.mean([r["elapsed_s"] for r in results])) if results else 0.0,
    }


def markdown_table(results: Sequence[dict[str, Any]], summary: dict[str, Any]) -> str:
    """One row per scene, then one per group."""
    lines = [
        "| scene | success | tool | motion | failure stage | final distance [m] | re-plans "
        "| tools put back | time [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        d = r["final_distance_m"]
        lines.append(
            f"| {r['scene']} | {'yes' if r['success'] else 'no'} | {_used(r)} | "
            f"{r.get('motion') or ''} | {r['failure_stage'] or ''} | "
            f"{'' if d is None else f'{d:.3f}'} | {r.get('replans', 0)} | "
            f"{', '.join(str(t['tool']) for t in r.get('tool_switches', []))} | "
            f"{r['elapsed_s']:.1f} |"
        )
    lines += ["", "| group | successes | failures by stage | mean time [s] |", "|---|---|---|---|"]
    for name, s in summary.items():
        failures = ", ".join(f"{k}: {v}" for k, v in s["failures"].items()) or "-"
        lines.append(
            f"| {name} | {s['successes']}/{s['scenes']} | {failures} | {s['mean_elapsed_s']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def _used(result: dict[str, Any]) -> str:
    """What did the task: the tool's library name, the bare hand, or nothing."""
    if result["tool"]:
        return str(result["tool"])
    return "hand" if result.get("hand_feasible") else "-"


def write_summary(
    folder: Path, results: Sequence[dict[str, Any]], summary: dict[str, Any]
) -> list[Path]:
    """summary.json, summary.md, success.png (per group) and stages.png (time per stage)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = [folder / "summary.json", folder / "summary.md"]
    paths[0].write_text(json.dumps(summary, indent=2) + "\n")
    paths[1].write_text(markdown_table(results, summary))
    groups = [g for g in summary if g != "all"]
    fig, ax = plt.subplots(figsize=(1.2 * len(groups) + 2, 3.2))
    rate = [summary[g]["successes"] / max(1, summary[g]["scenes"]) for g in groups]
    ax.bar(groups, rate, color="tab:green")
    for i, g in enumerate(groups):
        ax.text(i, rate[i] + 0.02, f"{summary[g]['successes']}/{summary[g]['scenes']}", ha="center")
    ax.set_ylim(0, 1.15)
    ax.set_ylabel("success rate")
    ax.set_title("tool use: success per group of scenes")
    fig.tight_layout()
    fig.savefig(folder / "success.png", dpi=120)
    plt.close(fig)
    stages = [s for s in STAGE_ORDER if any(s in r["stages"] for r in results)]
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.boxplot([[r["stages"].get(s, 0.0) for r in results] for s in stages], tick_labels=stages)
    ax.set_ylabel("seconds per scene")
    ax.set_title("time per stage")
    fig.tight_layout()
    fig.savefig(folder / "stages.png", dpi=120)
    plt.close(fig)
    return [*paths, folder / "success.png", folder / "stages.png"]
