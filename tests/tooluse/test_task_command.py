"""``toolcog task``: a bad scene file is one line and exit 2; one scene end to end in SAPIEN."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def toolcog(*args: str, timeout: float = 600.0) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run(
        [sys.executable, "-m", "toolcog.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env=env,
    )


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("object: [0.9, 0.1]\ntarget: [0.9, -0.1]\nrack: [l_tol]\n", "l_tol"),
        ("object: [0.9, 0.1]\ntarget: '0.9'\nrack: [l_tool]\n", "target"),
        ("object: [0.9, 0.1]\ntarget: [0.9, -0.1]\nrack: [l_tool]\ncolour: red\n", "colour"),
    ],
)
def test_a_bad_scene_is_one_line_and_exit_2(tmp_path: Path, text: str, says: str) -> None:
    scene = tmp_path / "bad.yaml"
    scene.write_text(text)
    done = toolcog("task", str(scene), "--report", str(tmp_path / "report"), timeout=60)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0], done.stderr


@pytest.mark.slow
def test_table_s3_trial_1_in_sapien(tmp_path: Path) -> None:
    """Table S3 trial 1 (round an obstacle): the robot cannot reach, takes the L tool from
    the rack and pushes the object onto the target; the report folder holds the outcome,
    the plan, heat maps and snapshots."""
    report = tmp_path / "report"
    done = toolcog(
        "task",
        "config/scenes/s3_trial1.yaml",
        "--templates",
        "example",
        "--nsim",
        "400",
        "--report",
        str(report),
        "--json",
    )
    assert done.returncode == 0, done.stderr[-2000:]
    outcome = json.loads(done.stdout)
    assert outcome["hand_feasible"] is False
    assert outcome["tool"] == "l_tool", outcome
    assert outcome["success"], outcome
    assert outcome["final_distance_m"] < 0.02
    assert set(outcome["stages"]) >= {"perception", "augmentation", "grasp", "execution"}
    names = {p.name for p in report.iterdir()}
    assert {"outcome.json", "plan.json", "snapshot_start_table.png"} <= names
    assert any(n.startswith("heatmap_") for n in names)
