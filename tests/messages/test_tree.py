"""Dataclasses on the wire: the tree of a value rebuilds it exactly, and a wrong tree is
refused with the path of what is wrong."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

import numpy as np
import pytest

from toolcog.kinematics.poses import SE3, rotation_z
from toolcog.messages.codec import MessageError
from toolcog.messages.tree import from_tree, to_tree
from toolcog.planar.task import Circle, PlanarTask


@dataclass(frozen=True)
class Inner:
    q: np.ndarray
    pose: SE3


@dataclass(frozen=True)
class Outer:
    name: str
    inner: tuple[Inner, ...]
    masks: dict[str, np.ndarray] = field(default_factory=dict)
    scores: dict[tuple[int, ...], float] = field(default_factory=dict)
    best: Inner | None = None
    count: int = 0


def sample() -> Outer:
    pose = SE3(rotation_z(0.3), np.array([0.1, -0.2, 0.3]))
    inner = Inner(np.arange(6, dtype=float).reshape(2, 3) / 7, pose)
    return Outer(
        "a",
        (inner, inner),
        {"push": np.array([True, False, True])},
        {(1, 2): 0.5, (3,): 0.25},
        None,
        3,
    )


def through_json(value: object) -> object:
    return json.loads(json.dumps(to_tree(value)))


def test_a_dataclass_comes_back_exactly() -> None:
    value = sample()
    back = from_tree(Outer, through_json(value))
    assert back.name == "a" and back.count == 3 and back.best is None
    assert len(back.inner) == 2 and isinstance(back.inner, tuple)
    assert np.array_equal(back.inner[0].q, value.inner[0].q)
    assert np.array_equal(back.inner[1].pose.as_matrix(), value.inner[1].pose.as_matrix())
    assert back.masks["push"].dtype == bool and back.masks["push"].tolist() == [True, False, True]
    assert back.scores == {(1, 2): 0.5, (3,): 0.25}


def test_a_planar_task_round_trips() -> None:
    task = PlanarTask("t", Circle(np.array([0.9, 0.1]), 0.04), np.array([0.5, 0.2]))
    back = from_tree(PlanarTask, through_json(task))
    assert np.array_equal(back.object.centre, task.object.centre)
    assert back.object.radius == 0.04 and back.obstacles == ()


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (lambda t: t.pop("name"), "needs field 'name'"),
        (lambda t: t.update(extra=1), "no field(s) ['extra']"),
        (lambda t: t.update(count="3"), "value.count: expected int"),
        (lambda t: t["inner"][0]["q"].update(shape=[5, 5]), "value.inner[0].q"),
        (lambda t: t["inner"][1]["pose"].update(__se3__=[0.0] * 16), "value.inner[1].pose"),
    ],
)
def test_a_wrong_tree_names_what_is_wrong(change, named: str) -> None:
    tree = through_json(sample())
    change(tree)
    with pytest.raises(MessageError, match=re.escape(named)):
        from_tree(Outer, tree)


def test_nan_in_an_array_is_refused() -> None:
    value = Inner(np.array([0.0, np.nan]), SE3.identity())
    with pytest.raises(MessageError, match="NaN"):
        from_tree(Inner, through_json(value))
