"""A long push of a tool plan done in shorter pieces, with a look between them.

A pushed cylinder drifts sideways along the tool's face, by a few per cent of the way it
is pushed. The closed loop looks after each push and aims the next from where the object
is seen (:mod:`toolcog.tooluse.pipeline`), so the drift that is left at the end is the
last piece's: cutting a push into pieces no longer than ``max_length`` bounds it. Between
the pieces of one push the next piece corrects what the last one left (no re-plan).

World frame [m]; joints in the planning joints' units.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.tooluse.robot_solve import ToolPush


def split_push(push: ToolPush, max_length: float) -> list[ToolPush]:
    """``push`` as the fewest equal pieces of at most ``max_length`` [m] along its straight
    path: each piece's object, tool plane and joints interpolated between the push's ends
    (the plane turns not along a push; the joints, on one IK branch, serve as IK seeds)."""
    if not max_length > 0:
        raise ToolcogError(f"a push piece must be longer than 0 m, got {max_length}")
    start, end = np.asarray(push.object_from, float), np.asarray(push.object_to, float)
    n = max(1, math.ceil(float(np.linalg.norm(end - start)) / max_length - 1e-9))
    if n == 1:
        return [push]
    a, b = push.T_world_plane_start, push.T_world_plane_end

    def plane(s: float) -> SE3:
        return SE3(a.rotation, (1 - s) * a.translation + s * b.translation)

    pieces = []
    for k in range(n):
        s0, s1 = k / n, (k + 1) / n
        pieces.append(
            ToolPush(
                object_from=(1 - s0) * start + s0 * end,
                object_to=(1 - s1) * start + s1 * end,
                T_world_plane_start=plane(s0),
                T_world_plane_end=plane(s1),
                T_plane_touch=push.T_plane_touch,
                q_start=(1 - s0) * push.q_start + s0 * push.q_end,
                q_end=(1 - s1) * push.q_start + s1 * push.q_end,
            )
        )
    return pieces


class Piece(NamedTuple):
    """One piece of a planned push, and whether it ends that push."""

    push: ToolPush
    last: bool


def split_pushes(pushes: Sequence[ToolPush], max_length: float | None) -> list[Piece]:
    """Every push of ``pushes`` split by :func:`split_push` (None: each whole), in order."""
    pieces = []
    for push in pushes:
        split = [push] if max_length is None else split_push(push, max_length)
        pieces += [Piece(p, k == len(split) - 1) for k, p in enumerate(split)]
    return pieces
