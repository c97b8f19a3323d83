"""toolcog.limits: the paper's inputs pass, the bounds sit where their docstrings say."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog import limits
from toolcog.errors import ConfigError
from toolcog.planar.tool2d import Tool2D, check_tool_data, load_tool

TOOLS = sorted((Path(__file__).resolve().parents[1] / "config" / "planar" / "tools").glob("*.yaml"))


def _box(width: float, height: float) -> list[list[float]]:
    return [[0, 0], [width, 0], [width, height], [0, height]]


def test_the_paper_tools_are_well_inside_the_limits() -> None:
    for path in TOOLS:
        tool = load_tool(path)
        assert tool.n_push < limits.MAX_PUSH_CANDIDATES / 5
        assert len(tool.outline) < limits.MAX_OUTLINE_VERTICES / 10


def test_a_long_thin_tool_at_the_limits_passes_and_its_candidates_stay_bounded() -> None:
    outline = _box(limits.MAX_TOOL_EXTENT_M, 0.04)
    spec = check_tool_data({"outline": outline, "push_spacing": 0.02}, "pole")
    tool = Tool2D.from_outline(np.array(spec.outline), "pole", push_spacing=spec.push_spacing)
    assert tool.n_push <= limits.MAX_PUSH_CANDIDATES
    assert tool.n_grasp <= limits.MAX_GRASP_SAMPLES


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"outline": _box(2.01, 0.04)}, "2.01 m across, above the maximum 2 m"),
        ({"outline": _box(1.0, 0.51)}, "above the maximum 0.5 m\\^2"),
        ({"outline": _box(0.3, 0.1), "push_spacing": 0.0049}, "push_spacing 0.0049 is below"),
        ({"outline": _box(1.9, 0.2), "push_spacing": 0.005}, "push candidates"),
        ({"outline": _box(1.9, 0.2), "grasp_spacing": 0.005}, "grasp samples"),
    ],
)
def test_tools_past_a_limit_are_refused_naming_it(data, message) -> None:
    with pytest.raises(ConfigError, match=message):
        check_tool_data(data, "tool")


def test_check_range_names_the_field_and_refuses_non_numbers() -> None:
    limits.check_range("x", 1, 0, 2)
    for value, message in ((3, "x 3 is above the maximum 2"), (-1.5, "below the minimum 0")):
        with pytest.raises(ConfigError, match=message):
            limits.check_range("x", value, 0, 2)
    for value in (True, "1", float("nan")):
        with pytest.raises(ConfigError, match="x must be a"):
            limits.check_range("x", value, 0, 2)  # type: ignore[arg-type]


def test_output_checks_make_the_folder_or_refuse(tmp_path: Path) -> None:
    assert limits.check_output_dir("--out", tmp_path / "a" / "b").is_dir()
    blocker = tmp_path / "file"
    blocker.write_text("")
    for folder in (blocker, blocker / "below"):
        with pytest.raises(ConfigError, match="--out"):
            limits.check_output_dir("--out", folder)
    with pytest.raises(ConfigError, match="is a folder"):
        limits.check_output_file("--picture", tmp_path)
