"""A 2D tool: its outline and its push and grasp candidates (paper Sec. 4.5, S1, S2, S5).

All coordinates are metres in the tool frame. Push candidates sit along each outline edge at
``push_spacing`` with the edge's outward normal; grasp candidates sit along the medial axis
at ``grasp_spacing``, except near the tool's ends and where the gripper's jaws do not fit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from toolcog.config import parse_model, read_yaml
from toolcog.limits import check_tool_outline
from toolcog.planar.geometry2d import points_in_polygons, validate_outline
from toolcog.planar.medial_axis import medial_axis_samples

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class GripperSpec:
    """The planar gripper, for deciding where it can hold a tool.

    max_opening: widest tool cross-section the jaws close on [m]; finger_width: extent of a
    finger along the tool axis [m]; finger_depth: thickness of a finger beyond the tool
    surface [m]; end_margin: no grasp closer than this to a tool end [m]; cover_radius: push
    candidates this close to the grasp point are under the hand and cannot push [m].
    """

    max_opening: float = 0.08
    finger_width: float = 0.02
    finger_depth: float = 0.012
    end_margin: float = 0.05
    cover_radius: float = 0.035


@dataclass(frozen=True)
class Tool2D:
    """A planar tool with its candidates, in the tool frame.

    outline: (N, 2) counter-clockwise vertices [m].
    push_points / push_normals: (P, 2) candidate contact points and outward unit normals.
    push_segment: (P,) index of the outline edge each push point lies on.
    grasp_points / grasp_axes: (G, 2) grasp positions on the medial axis and the unit axis
    direction there; the gripper closes across the axis.
    covered: (G, P) True where push point p lies under the hand when grasping at g.
    rejected_grasps: (R, 2) medial-axis samples rejected (near an end or the jaws don't fit).
    """

    name: str
    outline: FloatArray
    push_points: FloatArray
    push_normals: FloatArray
    push_segment: NDArray[np.int_]
    grasp_points: FloatArray
    grasp_axes: FloatArray
    covered: NDArray[np.bool_]
    rejected_grasps: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))

    @property
    def n_push(self) -> int:
        return len(self.push_points)

    @property
    def n_grasp(self) -> int:
        return len(self.grasp_points)

    @property
    def n_segments(self) -> int:
        return len(self.outline)

    @staticmethod
    def from_outline(
        outline: NDArray[np.float64] | list[list[float]],
        name: str,
        push_spacing: float = 0.02,
        grasp_spacing: float = 0.045,
        gripper: GripperSpec | None = None,
        source: str | None = None,
    ) -> Tool2D:
        """Build the candidates of a tool from its outline (N, 2) [m], tool frame."""
        gripper = gripper or GripperSpec()
        poly = validate_outline(outline, source or name)
        push_points, push_normals, push_segment = push_candidates(poly, push_spacing)
        grasp_points, grasp_axes, rejected = grasp_candidates(poly, grasp_spacing, gripper)
        covered = (
            np.linalg.norm(grasp_points[:, None, :] - push_points[None, :, :], axis=-1)
            < gripper.cover_radius
        )
        return Tool2D(
            name=name,
            outline=poly,
            push_points=push_points,
            push_normals=push_normals,
            push_segment=push_segment,
            grasp_points=grasp_points,
            grasp_axes=grasp_axes,
            covered=covered,
            rejected_grasps=rejected,
        )


def push_candidates(
    outline: FloatArray, spacing: float
) -> tuple[FloatArray, FloatArray, NDArray[np.int_]]:
    """Points every ``spacing`` [m] along each edge, centred on it, with outward normals.

    An edge of length L gets round(L / spacing) points (half up) at the centres of equal sub-intervals,
    so corners (where the normal is undefined) never carry a candidate.
    """
    start = outline
    end = np.roll(outline, -1, axis=0)
    points, normals, segments = [], [], []
    for index, (a, b) in enumerate(zip(start, end, strict=True)):
        edge = b - a
        length = float(np.linalg.norm(edge))
        # A tie (e.g. 4.5 spacings) rounds up, whatever the float noise.
        count = int(np.floor(length / spacing + 0.5 + 1e-6))
        if count == 0:
            continue
        direction = edge / length
        outward = np.array([direction[1], -direction[0]])  # right of the edge for CCW outlines
        t = (np.arange(count) + 0.5) / count
        points.append(a + t[:, None] * edge)
        normals.append(np.tile(outward, (count, 1)))
        segments.append(np.full(count, index))
    if not points:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, dtype=int)
    return np.vstack(points), np.vstack(normals), np.concatenate(segments)


def grasp_candidates(
    outline: FloatArray, spacing: float, gripper: GripperSpec
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Valid grasp points (G, 2) and axes (G, 2) on the medial axis, and rejected points (R, 2)."""
    samples = medial_axis_samples(outline, spacing)
    ok = np.array(
        [
            tip >= gripper.end_margin and jaws_fit(outline, p, t, gripper)
            for p, t, tip in zip(
                samples.points, samples.tangents, samples.tip_distance, strict=True
            )
        ],
        dtype=bool,
    ).reshape(-1)
    return samples.points[ok], samples.tangents[ok], samples.points[~ok]


def jaws_fit(
    outline: FloatArray, point: FloatArray, axis: FloatArray, gripper: GripperSpec
) -> bool:
    """Whether two fingers closing across ``axis`` at ``point`` hold the tool there.

    Along lines across the axis (at the finger's centre and both its edges) the tool must be
    one contiguous stretch through the point, no wider than the opening, with free space
    beyond it for the fingers.
    """
    reach = gripper.max_opening / 2 + gripper.finger_depth
    for offset in (-gripper.finger_width / 2, 0.0, gripper.finger_width / 2):
        s, inside, stretch = _stretch_across(outline, point + offset * axis, axis, reach)
        if stretch is None:
            return False
        lo, hi = stretch
        if inside[:lo].any() or inside[hi + 1 :].any():
            return False
        if lo == 0 or hi == len(s) - 1 or (s[hi] - s[lo]) > gripper.max_opening:
            return False
    return True


def chord_across(outline: FloatArray, point: FloatArray, axis: FloatArray, reach: float) -> float:
    """Width [m] of the tool (outline (N, 2)) across ``axis`` (2,) at ``point`` (2,): the
    contiguous stretch of it through the point along the normal, looked for within
    ``reach`` [m] either side (1 mm steps); 0 when the point is outside."""
    s, _, stretch = _stretch_across(outline, point, axis, reach)
    return 0.0 if stretch is None else float(s[stretch[1]] - s[stretch[0]])


def _stretch_across(
    outline: FloatArray, point: FloatArray, axis: FloatArray, reach: float
) -> tuple[FloatArray, NDArray[np.bool_], tuple[int, int] | None]:
    """The line across ``axis`` through ``point``, sampled every 1 mm within ``reach`` [m]
    either side: the offsets s (M,), which samples are inside the outline, and the index
    range (lo, hi) of the inside stretch through the point (None when it is outside)."""
    normal = np.array([-axis[1], axis[0]])
    s = np.linspace(-reach, reach, 2 * round(reach / 0.001) + 1)
    inside = points_in_polygons(point + s[:, None] * normal, outline)
    centre = len(s) // 2
    if not inside[centre]:
        return s, inside, None
    lo, hi = centre, centre
    while lo > 0 and inside[lo - 1]:
        lo -= 1
    while hi < len(s) - 1 and inside[hi + 1]:
        hi += 1
    return s, inside, (lo, hi)


class _ToolFile(BaseModel):
    """The planar tool YAML: ``outline`` plus optional spacings (README, "File formats")."""

    model_config = ConfigDict(extra="forbid")
    name: str | None = None
    outline: list[tuple[FiniteFloat, FiniteFloat]] = Field(min_length=3)
    push_spacing: FiniteFloat = Field(default=0.02, gt=0.0)
    grasp_spacing: FiniteFloat = Field(default=0.045, gt=0.0)


def check_tool_data(data: object, source: str = "<tool>") -> _ToolFile:
    """Validate a parsed tool mapping against its schema and ``toolcog.limits``, building
    nothing (for a client that sends the tool to a service)."""
    spec = parse_model(_ToolFile, data, source)
    check_tool_outline(spec.outline, spec.push_spacing, spec.grasp_spacing, source)
    return spec


def parse_tool(data: object, name: str, source: str = "<tool>") -> Tool2D:
    """Build a Tool2D from the parsed YAML mapping; ``name`` is used unless the file names it.

    The outline and spacings are checked against ``toolcog.limits`` before any candidate is
    built, so a 100 m outline or a 1e-7 m spacing is refused at once.
    """
    spec = check_tool_data(data, source)
    return Tool2D.from_outline(
        np.array(spec.outline, dtype=float),
        spec.name or name,
        push_spacing=spec.push_spacing,
        grasp_spacing=spec.grasp_spacing,
        source=source,
    )


def load_tool(path: str | Path) -> Tool2D:
    """Load a planar tool YAML file."""
    path = Path(path)
    return parse_tool(read_yaml(path), path.stem, str(path))
