"""The tool-use experiment's summary: successes, failures, re-plans and tool switches counted
per group of scenes, and the Markdown table naming the tools put back."""

from __future__ import annotations

from typing import Any

from toolcog.tooluse.experiment import markdown_table, summarise


def result(scene: str, success: bool, **fields: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "scene": scene,
        "success": success,
        "tool": "l_tool",
        "motion": "push",
        "failure_stage": None if success else "augmentation",
        "final_distance_m": 0.01 if success else 0.2,
        "stages": {"perception": 1.0, "execution": 2.0},
        "elapsed_s": 3.0,
        "replans": 0,
        "tool_switches": [],
    }
    return base | fields


def test_switches_and_replans_are_counted_per_group_and_named_in_the_table() -> None:
    switched = [{"tool": "bottle", "label": "rack3", "why": "stuck", "put_back": ""}]
    results = [
        result("random_23_0", True, replans=1, tool_switches=switched),
        result("random_23_1", False, replans=2, tool_switches=switched),
        result("random_23_2", True),
        result("s2_trial1", False, tool=None),
    ]
    summary = summarise(results)
    random = summary["random"]
    assert random["scenes"] == 3 and random["successes"] == 2
    assert random["replanned"] == 2 and random["replanned_and_succeeded"] == 1
    assert random["switched_tool"] == 2 and random["switched_tool_and_succeeded"] == 1
    assert summary["s2"]["switched_tool"] == 0 and summary["s2"]["failures"] == {"augmentation": 1}
    assert summary["all"]["scenes"] == 4
    rows = markdown_table(results, summary).splitlines()
    header = rows[0].split("|")
    assert "tools put back" in rows[0]
    row = next(r for r in rows if r.startswith("| random_23_1 "))
    assert row.split("|")[header.index(" tools put back ")].strip() == "bottle"
    # an older result without the field reads as no switch
    del results[2]["tool_switches"]
    assert summarise(results)["random"]["switched_tool"] == 2
