"""The shape-template baseline of [30] (paper S5, Table S1b).

[30] finds where a tool matches a fixed hand-shape template and only pushes there. Our
definition of that template for planar pushing: the pushing hand is a flat face of bounded
size with free space on both sides, so a push point matches when it lies on an outline edge
whose length is within [face_min, face_max] and whose two end corners are both convex. Long
sides and faces inside a hook (next to a concave corner) do not match.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from toolcog.planar.tool2d import Tool2D


def convex_corners(outline: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(N,) True where vertex i of a counter-clockwise outline is a convex corner."""
    before = outline - np.roll(outline, 1, axis=0)
    after = np.roll(outline, -1, axis=0) - outline
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    return cross > 0


def template_push_mask(tool: Tool2D, face_min: float, face_max: float) -> NDArray[np.bool_]:
    """(P,) push candidates of ``tool`` where the hand-shape template matches."""
    outline = tool.outline
    lengths = np.linalg.norm(np.roll(outline, -1, axis=0) - outline, axis=1)
    convex = convex_corners(outline)
    edge_ok = (lengths >= face_min) & (lengths <= face_max) & convex & np.roll(convex, -1)
    return edge_ok[tool.push_segment]
