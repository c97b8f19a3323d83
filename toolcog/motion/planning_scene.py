"""The world a planner avoids, as collision primitives with poses in the world frame.

Pure data: boxes, cylinders and convex meshes, each named and placed by an SE3 pose
(world frame: origin on the floor under olivia's base, x towards the table, y left, z up;
metres). The caller describes the table, rack, objects and obstacles; :func:`tabletop_obstacles`
builds the table and rack from a world layout's numbers, :func:`pedestal` the box a robot
stands on. :func:`to_coal` turns a primitive into a Coal shape for
:class:`~toolcog.kinematics.collision.CollisionChecker`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import coal
import numpy as np

from toolcog.errors import GeometryError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.tool_geometry import convex_hull


@dataclass(frozen=True)
class Box:
    """A box of full extents ``size`` (3,) [m], centred on ``pose``'s origin, axes its axes."""

    name: str
    size: tuple[float, float, float]
    pose: SE3

    def __post_init__(self) -> None:
        if len(self.size) != 3 or not all(np.isfinite(self.size)) or min(self.size) <= 0:
            raise GeometryError(
                f"box {self.name!r}: size must be 3 positive numbers, got {self.size}"
            )


@dataclass(frozen=True)
class Cylinder:
    """A cylinder of ``radius`` and ``length`` [m] along ``pose``'s z, centred on its origin."""

    name: str
    radius: float
    length: float
    pose: SE3

    def __post_init__(self) -> None:
        if not (self.radius > 0 and self.length > 0):
            raise GeometryError(
                f"cylinder {self.name!r}: radius and length must be > 0, got "
                f"{self.radius}, {self.length}"
            )


@dataclass(frozen=True)
class ConvexMesh:
    """The convex hull of ``vertices`` (k, 3) [m], given in ``pose``'s frame."""

    name: str
    vertices: FloatArray
    pose: SE3

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or not np.all(np.isfinite(v)):
            raise GeometryError(
                f"convex mesh {self.name!r}: vertices must be (k >= 4, 3) finite, got {v.shape}"
            )
        object.__setattr__(self, "vertices", v)


Primitive = Box | Cylinder | ConvexMesh


@dataclass(frozen=True)
class PlanningScene:
    """The obstacles of a planning query (names unique)."""

    obstacles: tuple[Primitive, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        names = [o.name for o in self.obstacles]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise GeometryError(f"planning scene: obstacle names repeat: {', '.join(repeated)}")

    def with_obstacles(self, *more: Primitive) -> PlanningScene:
        """This scene plus ``more`` obstacles."""
        return PlanningScene((*self.obstacles, *more))

    @property
    def names(self) -> list[str]:
        return [o.name for o in self.obstacles]


def to_coal(primitive: Primitive) -> coal.CollisionGeometry:
    """The Coal shape of a primitive, in the primitive's own frame."""
    if isinstance(primitive, Box):
        return coal.Box(*map(float, primitive.size))
    if isinstance(primitive, Cylinder):
        return coal.Cylinder(float(primitive.radius), float(primitive.length))
    return convex_hull(primitive.vertices)


class TabletopLayout(Protocol):
    """The numbers of a table-and-rack world (``toolcog.sim.world.WorldLayout`` has them)."""

    @property
    def table_center(self) -> tuple[float, float]: ...
    @property
    def table_size(self) -> tuple[float, float]: ...
    @property
    def table_z(self) -> float: ...
    @property
    def table_thickness(self) -> float: ...
    @property
    def rack_center(self) -> tuple[float, float]: ...
    @property
    def rack_size(self) -> tuple[float, float]: ...
    @property
    def rack_z(self) -> float: ...


def tabletop_obstacles(layout: TabletopLayout, *, legs: bool = True) -> PlanningScene:
    """The floor (a 4 m x 4 m slab under z = 0), the table (top and legs) and the tool rack
    (shelf, back board on its -y edge, base), as the simulated world builds them."""
    tx, ty = layout.table_center
    depth, width = layout.table_size
    top_z = layout.table_z - layout.table_thickness / 2
    boxes = [
        Box("floor", (4.0, 4.0, 0.1), _at(0.0, 0.0, -0.05)),
        Box("table", (depth, width, layout.table_thickness), _at(tx, ty, top_z)),
    ]
    if legs:
        leg_height = layout.table_z - layout.table_thickness
        for i, (sx, sy) in enumerate(((-1, -1), (-1, 1), (1, -1), (1, 1))):
            x, y = tx + sx * (depth / 2 - 0.05), ty + sy * (width / 2 - 0.05)
            boxes.append(Box(f"table_leg_{i}", (0.05, 0.05, leg_height), _at(x, y, leg_height / 2)))
    rx, ry = layout.rack_center
    rdepth, rwidth = layout.rack_size
    boxes.append(Box("rack_shelf", (rdepth, rwidth, 0.02), _at(rx, ry, layout.rack_z - 0.01)))
    board_y = ry - rwidth / 2 - 0.01
    boxes.append(Box("rack_board", (rdepth, 0.02, 0.7), _at(rx, board_y, layout.rack_z + 0.35)))
    base_height = layout.rack_z - 0.02
    boxes.append(Box("rack_base", (rdepth, rwidth, base_height), _at(rx, ry, base_height / 2)))
    return PlanningScene(tuple(boxes))


def pedestal(T_world_base: SE3, size: tuple[float, float], name: str = "pedestal") -> Box:
    """The box (x, y) ``size`` [m] a robot stands on, from the floor up to its base."""
    height = float(T_world_base.translation[2])
    if height <= 0:
        raise GeometryError(f"a pedestal needs the base above the floor, got z = {height}")
    x, y = T_world_base.translation[:2]
    return Box(name, (size[0], size[1], height), _at(x, y, height / 2))


def _at(x: float, y: float, z: float) -> SE3:
    return SE3.from_translation([x, y, z])
