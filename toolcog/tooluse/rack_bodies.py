"""The objects on the rack beside the tool being taken: what the pick must not touch.

A tool hangs among others (the L above the umbrella, a bottle on the shelf below). Taking
one, the hand goes in beside its neighbours, and lifts it towards the one above. The
augmentation checks every pick against the other seen rack objects, as grown voxel cells
of their clouds (the same pieces the executor's planner avoids). World frame [m].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.tool_geometry import convex_hull, grown_cells
from toolcog.perception.rack import SeenObject
from toolcog.tooluse.tooluse_robot import Shapes

#: Fewest points of a rack body's cloud (as grown_cells needs for one cell).
MIN_BODY_POINTS = 10


@dataclass(frozen=True)
class RackBody:
    """One object seen on the rack: its ``label`` (as its PerceivedTool's, ``rack0``...)
    and its segmented cloud ``points`` (N, 3), world frame [m]."""

    label: str
    points: FloatArray

    def __post_init__(self) -> None:
        p = np.asarray(self.points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ToolcogError(f"rack body {self.label}: points must be (N, 3), got {p.shape}")
        if len(p) < MIN_BODY_POINTS:
            raise ToolcogError(
                f"rack body {self.label}: needs >= {MIN_BODY_POINTS} points, got {len(p)}"
            )
        if not np.all(np.isfinite(p)):
            raise ToolcogError(f"rack body {self.label}: points must be finite")


def rack_bodies(seen: Sequence[SeenObject]) -> tuple[RackBody, ...]:
    """The rack bodies of what the rack cameras saw (its normals and viewpoint dropped)."""
    return tuple(RackBody(s.label, np.asarray(s.points, dtype=float)) for s in seen)


def neighbour_shapes(bodies: Sequence[RackBody], taken: str) -> Shapes:
    """Every rack body but the one labelled ``taken``, as convex hulls of the grown voxel
    cells of its cloud (:func:`toolcog.kinematics.tool_geometry.grown_cells`), world frame."""
    hulls = [
        (convex_hull(cell), SE3.identity())
        for body in bodies
        if body.label != taken
        for cell in grown_cells(body.points)
    ]
    return Shapes.at_poses(hulls)
