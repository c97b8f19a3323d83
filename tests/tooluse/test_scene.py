"""Scene files of the tool-use task: Tables S2-S4 load as the paper gives them; bad files
are refused with one line naming the field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.errors import ConfigError, GeometryError, ToolcogError
from toolcog.layout import WorldLayout
from toolcog.tooluse.scene import (
    OBJECT_RADIUS,
    OBSTACLE_RADIUS,
    default_motion,
    load_scene,
    parse_scene,
)

LAYOUT = WorldLayout()
SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes"
PAPER_FILES = sorted(SCENES.glob("s[234]_*.yaml"))

GOOD = {
    "object": [0.78, 0.28],
    "target": [1.07, -0.03],
    "obstacles": [[0.94, 0.16]],
    "rack": ["l_tool", "umbrella", "mug", "bottle"],
}


def test_the_twelve_placements_of_tables_s2_to_s4_are_there() -> None:
    names = [p.stem for p in PAPER_FILES]
    assert names == sorted(
        [f"s2_trial{i}" for i in range(1, 6)]
        + [f"s3_trial{i}" for i in range(1, 6)]
        + ["s4_no_obstacle", "s4_obstacle"]
    )


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_scene_file_loads(path: Path) -> None:
    scene = load_scene(path, layout=LAYOUT)
    assert scene.name == path.stem
    assert scene.object_xy.shape == (2,) and scene.obstacles_xy.shape[1] == 2
    task = scene.planar_task()
    assert task.object.radius == OBJECT_RADIUS
    assert all(o.radius == OBSTACLE_RADIUS for o in task.obstacles)
    assert scene.motion in ("push", "pull")


def test_scene_files_hold_the_paper_numbers() -> None:
    s3 = load_scene(SCENES / "s3_trial1.yaml", layout=LAYOUT)
    np.testing.assert_allclose(s3.object_xy, [0.78, 0.28])
    np.testing.assert_allclose(s3.target_xy, [1.07, -0.03])
    np.testing.assert_allclose(s3.obstacles_xy, [[0.94, 0.16]])
    assert s3.rack[:2] == ("l_tool", "umbrella")
    s4 = load_scene(SCENES / "s4_obstacle.yaml", layout=LAYOUT)
    np.testing.assert_allclose(s4.object_xy, [0.55, 0.40])
    assert "umbrella" in s4.rack and "l_tool" not in s4.rack
    assert len(load_scene(SCENES / "s2_trial1.yaml", layout=LAYOUT).obstacles_xy) == 0


def test_default_motion_pulls_only_what_must_come_back() -> None:
    def motion(obj: list[float], target: list[float]) -> str:
        return default_motion(
            parse_scene(
                {**GOOD, "object": obj, "target": target, "obstacles": []}, layout=LAYOUT
            ).planar_task()
        )

    assert motion([0.9, -0.16], [0.76, -0.15]) == "pull"  # Table S2, trial 3
    assert motion([0.73, -0.17], [0.97, -0.28]) == "push"
    assert motion([0.85, 0.40], [0.86, 0.50]) == "push"  # sideways
    assert motion([0.9, 0.0], [0.8, 0.2]) == "push"  # more sideways than back
    assert load_scene(SCENES / "s3_trial2.yaml", layout=LAYOUT).motion == "pull"


def test_an_explicit_task_overrides_the_default() -> None:
    scene = parse_scene({**GOOD, "task": "pull"}, layout=LAYOUT)
    assert scene.task == "pull" and scene.motion == "pull"


def _error(data: dict[str, object]) -> str:
    with pytest.raises(ToolcogError) as info:
        parse_scene(data, "bad.yaml", layout=LAYOUT)
    message = str(info.value)
    assert "\n" not in message and message.startswith("bad.yaml: ")
    return message


@pytest.mark.parametrize(
    ("change", "field", "kind"),
    [
        ({"objekt": [0.8, 0.0]}, "objekt", ConfigError),
        ({"object": ["0.8", 0.0]}, "object.0", ConfigError),
        ({"object": [float("nan"), 0.0]}, "object.0", ConfigError),
        ({"target": [1.07, float("inf")]}, "target.1", ConfigError),
        ({"object": [1.34, 0.0]}, "object", ConfigError),
        ({"target": [0.2, 0.0]}, "target", ConfigError),
        ({"obstacles": [[0.94, 1.5]]}, "obstacles.0", ConfigError),
        ({"obstacles": [[0.94, 0.16], [0.95, 0.17]]}, "obstacles.1", GeometryError),
        ({"obstacles": [[0.79, 0.29]]}, "obstacle 0", GeometryError),
        ({"rack": ["l_tool", "umbrela"]}, "rack.1", ConfigError),
        ({"rack": []}, "rack", ConfigError),
        ({"task": "shove"}, "task", ConfigError),
        ({"seed": -1}, "seed", ConfigError),
        ({"seed": 1.5}, "seed", ConfigError),
    ],
)
def test_bad_scenes_give_one_line_naming_the_field(
    change: dict[str, object], field: str, kind: type[Exception]
) -> None:
    data = {**GOOD, **change}
    if "objekt" in change:
        del data["object"]
    with pytest.raises(kind):
        parse_scene(data, "bad.yaml", layout=LAYOUT)
    assert field in _error(data)


def test_unknown_rack_name_suggests_the_closest() -> None:
    assert "did you mean 'umbrella'" in _error({**GOOD, "rack": ["umbrela"]})


def test_missing_rack_and_top_level_list_are_refused(tmp_path: Path) -> None:
    assert "rack" in _error({k: v for k, v in GOOD.items() if k != "rack"})
    path = tmp_path / "list.yaml"
    path.write_text("- [0.8, 0.0]\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_scene(path, layout=LAYOUT)
