"""Known static fixtures of the world (the rack's pegs) as boxes: pure data that perception
(drop the points on them) and planning (obstacles) share. World axes, metres."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: half extents (3,) and centre (3,) [m]."""

    half: FloatArray
    center: FloatArray

    def contains(self, points: ArrayLike, margin: float = 0.0) -> NDArray[np.bool_]:
        """Which points (N, 3) lie inside the box grown by ``margin`` [m]."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        return np.all(np.abs(p - self.center) <= self.half + margin, axis=1)


def outside_boxes(
    points: ArrayLike, boxes: Sequence[Box], margin: float = 0.003
) -> NDArray[np.bool_]:
    """Which points (N, 3) lie outside every box grown by ``margin`` [m]."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    inside = np.zeros(len(p), dtype=bool)
    for box in boxes:
        inside |= box.contains(p, margin)
    return ~inside
