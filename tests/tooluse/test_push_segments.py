"""A long push done in pieces."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, rotation_z
from toolcog.tooluse.push_segments import split_push, split_pushes
from toolcog.tooluse.robot_solve import ToolPush


def _push(length: float) -> ToolPush:
    start, end = np.array([0.7, -0.1]), np.array([0.7 + length, -0.1])
    R = rotation_z(0.3)
    return ToolPush(
        object_from=start,
        object_to=end,
        T_world_plane_start=SE3(R, np.array([0.5, -0.2, 0.75])),
        T_world_plane_end=SE3(R, np.array([0.5 + length, -0.2, 0.75])),
        T_plane_touch=SE3.from_translation([0.1, 0.0, 0.005]),
        q_start=np.zeros(3),
        q_end=np.array([0.3, -0.6, 0.9]),
    )


def test_a_long_push_becomes_the_fewest_equal_pieces_end_to_end() -> None:
    push = _push(0.25)
    pieces = split_push(push, 0.12)
    assert len(pieces) == 3
    np.testing.assert_allclose(pieces[0].object_from, push.object_from)
    np.testing.assert_allclose(pieces[-1].object_to, push.object_to)
    np.testing.assert_allclose(pieces[-1].q_end, push.q_end)
    np.testing.assert_allclose(pieces[-1].T_world_plane_end.translation, [0.75, -0.2, 0.75])
    for a, b in itertools.pairwise(pieces):
        np.testing.assert_allclose(a.object_to, b.object_from)
        np.testing.assert_allclose(a.q_end, b.q_start)
        np.testing.assert_allclose(
            a.T_world_plane_end.translation, b.T_world_plane_start.translation
        )
    for piece in pieces:
        assert np.linalg.norm(piece.object_to - piece.object_from) == pytest.approx(0.25 / 3)
        np.testing.assert_allclose(piece.T_world_plane_start.rotation, rotation_z(0.3))
        assert piece.T_plane_touch is push.T_plane_touch


def test_a_short_push_and_no_limit_leave_the_plan_as_it_is() -> None:
    short = _push(0.12)
    assert split_push(short, 0.12) == [short]
    long = _push(0.3)
    assert split_pushes([short, long], None) == [(short, True), (long, True)]
    pieces = split_pushes([short, long], 0.12)
    assert [last for _, last in pieces] == [True, False, False, True]
    np.testing.assert_allclose(pieces[-1].push.object_to, long.object_to)
    with pytest.raises(ToolcogError, match="longer than 0 m"):
        split_push(long, 0.0)
