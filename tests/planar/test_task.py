"""Planar task files, desired poses (eq. 21), via points (eq. 22) and bad input."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely

from toolcog.errors import ConfigError, GeometryError
from toolcog.planar.params import PlanarParams
from toolcog.planar.routes import Leg, plan_routes, via_points
from toolcog.planar.task import PlanarTask, load_task, parse_task

CONFIG = Path(__file__).resolve().parents[2] / "config" / "planar"


def test_the_three_tasks_load_as_the_paper_gives_them(tasks: dict[str, PlanarTask]) -> None:
    t1, t2, t3 = tasks["task1"], tasks["task2"], tasks["task3"]
    for task in (t1, t2, t3):
        assert task.object.radius == pytest.approx(0.04)  # object diameter 0.08 m
    np.testing.assert_allclose(t1.object.centre, [0.8, -0.2])
    np.testing.assert_allclose(t1.target, [0.5, 0.0])
    assert not t1.obstacles and len(t1.walls) == 0
    np.testing.assert_allclose(t2.object.centre, [0.6, -0.4])
    np.testing.assert_allclose(t2.target, [0.5, 0.0])
    assert len(t2.obstacles) == 1 and t2.obstacles[0].radius == pytest.approx(0.05)
    # The obstacle blocks the straight path (Sec. 4.5).
    straight = shapely.LineString([t2.object.centre, t2.target])
    assert straight.distance(shapely.Point(t2.obstacles[0].centre)) < 0.05 + 0.04
    np.testing.assert_allclose(t3.object.centre, [0.5, 0.0])
    np.testing.assert_allclose(t3.target, [0.65, 0.0])
    # A channel 0.096 m wide around the target.
    walls = t3.walls
    assert walls.shape == (2, 4)
    ys = sorted(walls[:, 1])
    assert ys[1] - ys[0] == pytest.approx(0.096)
    np.testing.assert_allclose(walls[:, 1], walls[:, 3])  # along x
    assert np.all(np.minimum(walls[:, 0], walls[:, 2]) < 0.65)
    assert np.all(np.maximum(walls[:, 0], walls[:, 2]) > 0.65)


def test_params_file_holds_the_documented_defaults() -> None:
    from toolcog.planar.params import load_params

    assert load_params(CONFIG / "params.yaml") == PlanarParams()


def test_desired_contacts_of_task_1_follow_eq_21(tasks: dict[str, PlanarTask]) -> None:
    task = tasks["task1"]
    # Eq. 21 by hand: e = (0.5, 0) - (0.8, -0.2) = (-0.3, 0.2), |e| = sqrt(0.13).
    e_hat = np.array([-0.3, 0.2]) / np.sqrt(0.13)
    p_task = np.array([0.8, -0.2]) - 0.04 * e_hat
    np.testing.assert_allclose(p_task, [0.8332820118, -0.2221880078], atol=1e-9)
    leg = Leg(task.object.centre, task.target)
    np.testing.assert_allclose(leg.direction, e_hat, atol=1e-12)
    assert np.arctan2(leg.direction[1], leg.direction[0]) == pytest.approx(np.arctan2(0.2, -0.3))
    contacts = leg.desired_contacts(task.object.radius, 5)
    np.testing.assert_allclose(contacts[0], p_task, atol=1e-12)
    np.testing.assert_allclose(contacts[-1], np.array([0.5, 0.0]) - 0.04 * e_hat, atol=1e-12)
    # Evenly spaced along e, all a radius behind the object's centre.
    np.testing.assert_allclose(
        np.diff(contacts, axis=0), np.tile([-0.3, 0.2], (4, 1)) / 4, atol=1e-12
    )


def test_via_points_of_task_2_follow_eq_22(tasks: dict[str, PlanarTask]) -> None:
    task = tasks["task2"]
    d = PlanarParams().via_distance
    vias = via_points(task, 0, d)
    assert vias.shape == (2, 2)
    obstacle = task.obstacles[0]
    e = task.target - task.object.centre
    np.testing.assert_allclose(vias.mean(axis=0), obstacle.centre, atol=1e-12)  # symmetric
    np.testing.assert_allclose((vias - obstacle.centre) @ e, 0.0, atol=1e-12)  # perpendicular to e
    np.testing.assert_allclose(
        np.linalg.norm(vias - obstacle.centre, axis=1),
        d * (task.object.radius + obstacle.radius),
        atol=1e-12,
    )
    # sgn(j - 1.5): j = 1 on one side, j = 2 on the other.
    cross = e[0] * (vias - obstacle.centre)[:, 1] - e[1] * (vias - obstacle.centre)[:, 0]
    assert cross[0] * cross[1] < 0


def test_the_routes_of_task_2_go_round_the_obstacle(tasks: dict[str, PlanarTask]) -> None:
    task = tasks["task2"]
    legs, routes = plan_routes(task, PlanarParams().via_distance)
    assert len(routes) == 2
    obstacle = task.obstacles[0]
    clearance = task.object.radius + obstacle.radius
    seen_vias = []
    for route in routes:
        assert route.via is not None and len(route.legs) == 2
        first, second = (legs[i] for i in route.legs)
        np.testing.assert_allclose(first.start, task.object.centre)
        np.testing.assert_allclose(first.end, route.via)
        np.testing.assert_allclose(second.start, route.via)
        np.testing.assert_allclose(second.end, task.target)
        for leg in (first, second):
            gap = shapely.LineString([leg.start, leg.end]).distance(shapely.Point(obstacle.centre))
            assert gap >= clearance
        seen_vias.append(route.via)
    np.testing.assert_allclose(
        np.sort(np.array(seen_vias), axis=0), np.sort(via_points(task, 0, 1.3), axis=0)
    )


def test_direct_tasks_have_one_direct_route(tasks: dict[str, PlanarTask]) -> None:
    for name in ("task1", "task3"):
        legs, routes = plan_routes(tasks[name], 1.3)
        assert len(legs) == 1 and len(routes) == 1 and routes[0].via is None
        np.testing.assert_allclose(legs[0].start, tasks[name].object.centre)
        np.testing.assert_allclose(legs[0].end, tasks[name].target)


def test_a_farther_via_pair_is_used_only_when_the_nearest_leaves_no_route() -> None:
    # random_17_32 as perceived: a 14 cm path with the obstacle 2 cm off its middle; the
    # legs through the pair at 1.3 (r_obj + r_obs) pass within the clearance of it.
    data = {
        "object": {"position": [0.903, -0.362], "radius": 0.04},
        "target": [1.014, -0.451],
        "obstacles": [{"position": [0.937, -0.420], "radius": 0.02}],
    }
    task = parse_task(data)
    assert plan_routes(task, 1.3)[1] == []
    legs, routes = plan_routes(task, 1.3, (1.6, 2.0))
    assert len(routes) == 1 and routes[0].via is not None
    np.testing.assert_allclose(routes[0].via, via_points(task, 0, 1.6)[1], atol=1e-9)
    obstacle = task.obstacles[0]
    for i in routes[0].legs:
        gap = shapely.LineString([legs[i].start, legs[i].end]).distance(
            shapely.Point(obstacle.centre)
        )
        assert gap >= task.object.radius + obstacle.radius
    # where the nearest pair gives routes, the farther ones are not used
    task2 = parse_task(GOOD)
    assert [r.via.tolist() for r in plan_routes(task2, 1.3, (1.6, 2.0))[1]] == [
        r.via.tolist() for r in plan_routes(task2, 1.3)[1]
    ]


# --- bad input ---------------------------------------------------------------------------

GOOD: dict[str, Any] = {
    "object": {"position": [0.6, -0.4], "radius": 0.04},
    "target": [0.5, 0.0],
    "obstacles": [{"position": [0.55, -0.2], "radius": 0.05}],
}


def with_changes(**changes: Any) -> dict[str, Any]:
    data = {key: value for key, value in GOOD.items() if key not in changes}
    data.update({key: value for key, value in changes.items() if value is not None})
    return data


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "task.yaml"
    path.write_text(text)
    return path


def test_good_task_parses() -> None:
    task = parse_task(GOOD, "good")
    assert task.name == "good" and len(task.obstacles) == 1


def test_malformed_yaml_is_a_config_error(tmp_path: Path) -> None:
    path = write(tmp_path, "object: {position: [0.6, -0.4], radius: 0.04\ntarget: [0.5, 0.0]\n")
    with pytest.raises(ConfigError, match=r"task\.yaml: malformed YAML"):
        load_task(path)


def test_missing_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_task(tmp_path / "absent.yaml")


def test_a_list_at_the_top_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="mapping"):
        load_task(write(tmp_path, "- 1\n- 2\n"))


def test_missing_target_is_named(tmp_path: Path) -> None:
    path = write(tmp_path, "object: {position: [0.6, -0.4], radius: 0.04}\n")
    with pytest.raises(ConfigError, match=r"task\.yaml: missing field 'target'"):
        load_task(path)


@pytest.mark.parametrize(
    ("data", "unknown", "suggestion"),
    [
        (with_changes(obstacles=None, obstacle=[]), "obstacle", "obstacles"),
        (with_changes(chanel={"walls": [[0, 0, 1, 0]]}), "chanel", "channel"),
        (
            with_changes(object={"position": [0.6, -0.4], "radius": 0.04, "radious": 0.1}),
            "object.radious",
            "radius",
        ),
    ],
)
def test_unknown_field_names_the_closest_valid_key(
    data: dict[str, Any], unknown: str, suggestion: str
) -> None:
    with pytest.raises(ConfigError) as error:
        parse_task(data, "t", "t.yaml")
    message = str(error.value)
    assert f"unknown field '{unknown}'" in message
    assert f"did you mean '{suggestion}'" in message


def test_misspelled_required_key_is_named_with_a_suggestion() -> None:
    data = with_changes(target=None, targt=[0.5, 0.0])
    with pytest.raises(ConfigError, match=r"unknown field 'targt'; did you mean 'target'"):
        parse_task(data, "t", "t.yaml")


def test_nan_in_yaml_is_named(tmp_path: Path) -> None:
    path = write(tmp_path, "object: {position: [.nan, -0.4], radius: 0.04}\ntarget: [0.5, 0.0]\n")
    with pytest.raises(ConfigError, match=r"task\.yaml: field 'object\.position\.0'.*finite"):
        load_task(path)
    path = write(tmp_path, "object: {position: [0.6, -0.4], radius: 0.04}\ntarget: [0.5, .inf]\n")
    with pytest.raises(ConfigError, match=r"field 'target\.1'"):
        load_task(path)


@pytest.mark.parametrize("radius", [-0.04, 0.0])
def test_non_positive_radius_is_named(radius: float) -> None:
    with pytest.raises(ConfigError, match=r"field 'object\.radius'.*greater than 0"):
        parse_task(with_changes(object={"position": [0.6, -0.4], "radius": radius}), "t", "t.yaml")
    obstacle = [{"position": [0.55, -0.2], "radius": radius}]
    with pytest.raises(ConfigError, match=r"field 'obstacles\.0\.radius'"):
        parse_task(with_changes(obstacles=obstacle), "t", "t.yaml")


def test_wrong_arity_is_named() -> None:
    with pytest.raises(ConfigError, match="target"):
        parse_task(with_changes(target=[0.5, 0.0, 0.1]), "t", "t.yaml")


def test_object_inside_an_obstacle_is_a_geometry_error() -> None:
    data = with_changes(obstacles=[{"position": [0.62, -0.41], "radius": 0.05}])
    with pytest.raises(GeometryError, match=r"t\.yaml: the object overlaps obstacle 0"):
        parse_task(data, "t", "t.yaml")


def test_target_inside_an_obstacle_is_a_geometry_error() -> None:
    data = with_changes(
        obstacles=[
            {"position": [0.55, -0.2], "radius": 0.05},
            {"position": [0.5, 0.02], "radius": 0.05},
        ]
    )
    with pytest.raises(GeometryError, match=r"target is inside obstacle 1"):
        parse_task(data, "t", "t.yaml")


def test_object_already_at_the_target_or_on_a_wall_is_a_geometry_error() -> None:
    with pytest.raises(GeometryError, match="already at the target"):
        parse_task(with_changes(target=[0.6, -0.4], obstacles=None), "t", "t.yaml")
    channel = {"walls": [[0.4, -0.38, 0.8, -0.38]]}
    with pytest.raises(GeometryError, match="object overlaps channel wall 0"):
        parse_task(with_changes(channel=channel, obstacles=None), "t", "t.yaml")
    channel = {"walls": [[0.5, 0.0, 0.5, 0.0]]}
    with pytest.raises(GeometryError, match="channel wall 0 has zero length"):
        parse_task(with_changes(channel=channel, obstacles=None), "t", "t.yaml")


def test_two_obstacles_on_the_straight_path_are_refused() -> None:
    data = with_changes(
        obstacles=[
            {"position": [0.55, -0.2], "radius": 0.05},
            {"position": [0.52, -0.08], "radius": 0.02},
        ]
    )
    task = parse_task(data, "two", "two.yaml")
    with pytest.raises(GeometryError, match="2 obstacles block the straight path"):
        plan_routes(task, PlanarParams().via_distance)
