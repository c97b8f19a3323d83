"""The ``toolcog planar`` and ``toolcog planar-experiment`` commands (the README's contract)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from toolcog.cli import main

ROOT = Path(__file__).resolve().parents[2]
TASK1 = str(ROOT / "config/planar/task1.yaml")
TASK2 = str(ROOT / "config/planar/task2.yaml")
TOOL1 = str(ROOT / "config/planar/tools/tool1.yaml")


def test_json_has_the_contract_keys(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["planar", "--task", TASK1, "--tool", TOOL1, "--nsim", "400", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"feasible", "best", "n_solutions", "evaluations", "elapsed_s"} <= out.keys()
    assert out["feasible"] is True
    assert {"grasp", "orientation", "segment", "point", "utility"} <= out["best"].keys()
    assert out["n_solutions"] >= 1 and out["evaluations"] >= out["n_solutions"]


@pytest.mark.parametrize("method", ["exhaustive", "template"])
def test_grid_methods_report_every_solution(
    capsys: pytest.CaptureFixture[str], method: str
) -> None:
    assert main(["planar", "--task", TASK2, "--tool", TOOL1, "--method", method, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == method and out["nsim"] is None
    if out["feasible"]:
        assert {"via", "point2", "segment2"} <= out["best"].keys()  # task 2 goes round a via point


def test_infeasible_is_not_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    far = tmp_path / "far.yaml"
    far.write_text("object: {position: [3.0, 0.0], radius: 0.04}\ntarget: [2.5, 0.0]\n")
    assert main(["planar", "--task", str(far), "--tool", TOOL1, "--nsim", "50", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["feasible"] is False and out["best"] is None


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("outline: [[0, 0], [0, 0.04], [0.3, 0.04], [0.3, 0]]\n", "clockwise"),
        ("outline: [[0, 0], [0.3, 0.04], [0.3, 0], [0, 0.04]]\n", "self-intersecting"),
        ("outline: [[0, 0], [0.3, .nan], [0.3, 0.04], [0, 0.04]]\n", "finite"),
        ("outlin: [[0, 0], [0.3, 0], [0.3, 0.04]]\n", "did you mean 'outline'"),
        ("outline: [[0, 0], [0.3, 0]\n", "malformed YAML"),
    ],
)
def test_bad_tool_file_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, message: str
) -> None:
    tool = tmp_path / "bad.yaml"
    tool.write_text(content)
    assert main(["planar", "--task", TASK1, "--tool", str(tool)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and str(tool) in err


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("object: {position: [0.6, -0.4], radius: 0.04}\n", "missing field 'target'"),
        (
            "object: {position: [0.55, -0.2], radius: 0.04}\ntarget: [0.5, 0]\n"
            "obstacles: [{position: [0.55, -0.2], radius: 0.05}]\n",
            "overlaps obstacle 0",
        ),
    ],
)
def test_bad_task_file_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, message: str
) -> None:
    task = tmp_path / "bad.yaml"
    task.write_text(content)
    assert main(["planar", "--task", str(task), "--tool", TOOL1]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("flags", [["--nsim", "0"], ["--seed", "-1"]])
def test_bad_numbers_exit_2(capsys: pytest.CaptureFixture[str], flags: list[str]) -> None:
    assert main(["planar", "--task", TASK1, "--tool", TOOL1, *flags]) == 2
    assert "error" in capsys.readouterr().err


def test_the_installed_command_prints_no_traceback(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    run = subprocess.run(
        [sys.executable, "-m", "toolcog.cli", "planar", "--task", str(missing), "--tool", TOOL1],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 2
    assert "Traceback" not in run.stderr and "no such file" in run.stderr


def test_experiment_writes_figures_and_tables(tmp_path: Path) -> None:
    out = tmp_path / "report"
    args = ["planar-experiment", "--out", str(out), "--seeds", "2", "--levels", "50", "100"]
    assert main([*args, "--nsim", "100", "--extra-levels"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"fig4.png", "results.json", "summary.md", "fig_s6_task1_tool3.png"} <= names
    assert sum(name.startswith("pair_") for name in names) == 9
    data = json.loads((out / "results.json").read_text())
    assert len(data["pairs"]) == 9 and set(data["chosen_tools"]) == {"task1", "task2", "task3"}
    for pair in data["pairs"]:
        assert pair["exhaustive"]["n_solutions"] >= pair["template"]["n_solutions"]
        assert [level["nsim"] for level in pair["convergence"]] == [50, 100]
    assert "Table S1" in (out / "summary.md").read_text()
