"""The world of the paper's Sec. 4.6 task in SAPIEN: the robot, the table with the object,
the target disc and obstacles, and the rack holding several library objects.

On the table: the object, a yellow cylinder (diameter 0.08 m, height 0.10 m, dynamic, with
the friction of the acquisition trials so that a tool can push it); the target, a red disc
(diameter 0.05 m, seen but not felt); obstacles (diameter 0.04 m, height 0.15 m,
kinematic: they do not move).

The rack: every library tool (category ``tool``: the flat tools, sticks, the umbrella,
dustpans, the pan ...) hangs on its own pair of pegs, one row per tool, rows from the top
of the board down in the rack list's order (peg tops at most ROW_TOP_Z, at least
ROW_BOTTOM_Z, a tool's lowest point ROW_GAP above the next tool's top); the others
(distractors: mug, bottle, box, ball) stand on the shelf in front of the board, spread
along it left (-x) to right in the list's order. Each is a free rigid body and settles by
physics. Tools longer than the 0.6 m board (the umbrella, the cane) overhang it.

What the set-up knows (where it put everything, the settled poses) is the ``truth``
record, for tests and reports only; the robot's perception reads the cameras
(:mod:`toolcog.sim.rack_views`). The rack's pegs are known fixtures (like the board and
the shelf), handed out as ``fixtures``. World frame as in :mod:`toolcog.sim.world` [m].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import sapien
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3, FloatArray, rotation_z
from toolcog.layout import PlacedObject
from toolcog.motion.planning_scene import Box as PlanningBox
from toolcog.motion.planning_scene import Primitive
from toolcog.objects.fixtures import Box
from toolcog.objects.library import OBJECT_NAMES, ObjectModel, make_object
from toolcog.sim.contact_trial import PhysicsParams
from toolcog.sim.object_scene import (
    GOAL_COLOUR,
    OBJECT_COLOUR,
    board_front_y,
    rack_cameras,
    table_cameras,
)
from toolcog.sim.tool_rack import (
    PegParams,
    add_free_tool,
    add_pegs,
    peg_boxes,
    peg_pose,
    settle,
)
from toolcog.sim.world import World, WorldLayout

#: The task's object: a yellow cylinder, 8 cm across, 10 cm high, 0.2 kg.
OBJECT = ObjectSpec("cylinder", (0.08, 0.08, 0.10), density=400.0)
#: An obstacle: 4 cm across, 15 cm high.
OBSTACLE = ObjectSpec("cylinder", (0.04, 0.04, 0.15), density=400.0)
#: The target disc's radius [m] (5 cm across).
TARGET_RADIUS = 0.025
OBSTACLE_COLOUR = (0.45, 0.45, 0.5, 1.0)
#: Highest and lowest peg tops of the rack's rows [m] (the arm's reach on the rack).
ROW_TOP_Z, ROW_BOTTOM_Z = 1.40, 0.95
#: Clearance between a hanging tool and the next one below it [m] (a tool settling on
#: its pegs may swing a few centimetres lower than it was put; three rows of an L tool,
#: an umbrella and a hockey stick fit with 6 cm).
ROW_GAP = 0.06
#: Clearance between the lowest hanging tool and the shelf's objects [m].
SHELF_CLEARANCE = 0.04
#: A hanging tool's top stays this far below the board's top edge [m].
BOARD_MARGIN = 0.02
#: Clearance of a shelf object's back from the board [m].
SHELF_GAP = 0.03
#: A hung tool's back starts this close to the board [m] (a round one rolls back against
#: it instead of forwards off the pegs).
HANG_GAP = (0.003, 0.01)
#: A tool deeper than this (out of its lying plane) [m] stands on the shelf instead:
#: the pegs stand 6.5 cm out of the board.
MAX_HANG_DEPTH = 0.1

Place = Literal["peg", "shelf"]


@dataclass(frozen=True)
class RackSlot:
    """Where the set-up put one rack object (truth, for tests and reports).

    Fields:
        name: the library name (also the object's name in the world).
        place: ``peg`` (hung on a row of pegs) or ``shelf`` (standing on the shelf).
        index: the peg row (0 the top one) or the position along the shelf (0 the leftmost).
        T_world_object: its settled pose.
        centre: the centre (3,) of its settled mesh's bounding box [m].
    """

    name: str
    place: Place
    index: int
    T_world_object: SE3
    centre: FloatArray


@dataclass(frozen=True)
class TooluseTruth:
    """Where the set-up put things, world frame [m]: the object's, the target's and the
    obstacles' centres on the table (2,), (2,), (K, 2), and the rack's objects in the
    rack list's order."""

    object_xy: FloatArray
    target_xy: FloatArray
    obstacles_xy: FloatArray
    rack: tuple[RackSlot, ...]

    def nearest_slot(self, point: ArrayLike) -> RackSlot:
        """The rack object whose bounding-box centre lies nearest ``point`` (3,) [m]."""
        if not self.rack:
            raise ToolcogError("the rack holds nothing")
        p = np.asarray(point, dtype=float)
        return min(self.rack, key=lambda s: float(np.linalg.norm(s.centre - p)))


@dataclass
class TooluseWorld:
    """The Sec. 4.6 world: the SAPIEN ``world`` (rack and table cameras), the rack's known
    ``fixtures`` (its pegs), the library ``models`` of the rack objects (by name), and the
    set-up's ``truth``."""

    world: World
    fixtures: tuple[Box, ...]
    models: dict[str, ObjectModel]
    truth: TooluseTruth


def tooluse_world(
    object_xy: ArrayLike,
    target_xy: ArrayLike,
    obstacles_xy: ArrayLike,
    rack_names: Sequence[str],
    rng: np.random.Generator,
    robot: str = "olivia",
    layout: WorldLayout | None = None,
    camera_size: tuple[int, int] = (640, 480),
    rack_views: int = 3,
) -> TooluseWorld:
    """Build the world (see the module docstring): the table's object at ``object_xy``,
    the target at ``target_xy``, obstacles at ``obstacles_xy`` (K, 2) [m], the rack
    holding the library objects ``rack_names`` (each at most once; hung or stood, placed
    with seeded small turns and shifts from ``rng``), the robot ``robot`` at home; ``rack_views`` rack cameras
    (:func:`~toolcog.sim.object_scene.rack_cameras`: the tools hang in rows from 0.95 to
    1.45 m, and an L's hook at its right end opens down and to the left) and the table
    camera, of ``camera_size`` (width, height) [px]. Raises ToolcogError for an
    unknown or repeated name, a point off the table, or more tools than the rack's rows
    hold."""
    layout = layout or WorldLayout()
    obstacles = np.asarray(obstacles_xy, dtype=float).reshape(-1, 2)
    object_at, target_at = (
        _on_table(object_xy, layout, "object"),
        _on_table(target_xy, layout, "target"),
    )
    for i, xy in enumerate(obstacles):
        _on_table(xy, layout, f"obstacle {i}")
    models = _rack_models(rack_names)
    plan = plan_rack(list(models.values()), layout)
    width, height = camera_size
    cameras = rack_cameras(layout, width, height, views=rack_views)
    cameras += table_cameras(layout, width, height)
    world = World(layout, cameras, robot=robot)
    _add_table_things(world, object_at, target_at, obstacles)
    fixtures, slots = _fill_rack(world, plan, rng)
    slots = tuple(sorted(slots, key=lambda s: list(models).index(s.name)))
    truth = TooluseTruth(object_at, target_at, obstacles, slots)
    return TooluseWorld(world, fixtures, models, truth)


def _on_table(xy: ArrayLike, layout: WorldLayout, what: str) -> FloatArray:
    p = np.asarray(xy, dtype=float).reshape(-1)
    half, centre = layout.table_top()
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ToolcogError(f"{what}: need a finite [x, y] [m], got {xy!r}")
    if np.any(np.abs(p - centre[:2]) > half[:2] - 0.02):
        raise ToolcogError(
            f"{what} at {p.tolist()} is off the table (x, y within {half[:2]} of {centre[:2]})"
        )
    return p


def _rack_models(names: Sequence[str]) -> dict[str, ObjectModel]:
    unknown = [n for n in names if n not in OBJECT_NAMES]
    if unknown:
        raise ToolcogError(f"rack: unknown object(s) {unknown}; known: {', '.join(OBJECT_NAMES)}")
    repeated = sorted({n for n in names if list(names).count(n) > 1})
    if repeated:
        raise ToolcogError(f"rack: each object at most once, {repeated} repeated")
    return {n: make_object(n) for n in names}


def _add_table_things(
    world: World, object_xy: FloatArray, target_xy: FloatArray, obstacles: FloatArray
) -> None:
    """The object (dynamic, the acquisition trials' friction), the target disc and the
    obstacles (kinematic) on the table."""
    z = world.layout.table_z
    lift = 1e-4
    pose = SE3.from_translation([*object_xy, z + OBJECT.size[2] / 2 + lift])
    entity = world.add_object(PlacedObject("object", OBJECT, pose, OBJECT_COLOUR))
    friction = PhysicsParams().friction
    material = sapien.physx.PhysxMaterial(friction, friction, 0.0)
    body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    for shape in body.get_collision_shapes():
        shape.set_physical_material(material)
    world.add_marker("target", np.array([*target_xy, z]), TARGET_RADIUS, GOAL_COLOUR)
    for i, xy in enumerate(obstacles):
        pose = SE3.from_translation([*xy, z + OBSTACLE.size[2] / 2 + lift])
        world.add_object(PlacedObject(f"obstacle{i}", OBSTACLE, pose, OBSTACLE_COLOUR), True)
    settle(world, "object", max_time=0.5)


def hang_extent(model: ObjectModel, layout: WorldLayout) -> tuple[float, float]:
    """How far ``model`` reaches above and below the tops of the pegs it rests on [m], hung
    untilted and balanced (as :func:`~toolcog.sim.tool_rack.peg_pose` puts it)."""
    pose = peg_pose(
        model,
        layout,
        np.random.default_rng(0),
        gap=HANG_GAP,
        shift=0.0,
        max_turn=0.0,
        drop=0.0,
        balanced=True,
    )
    z = pose.apply(np.asarray(model.mesh.vertices, dtype=float))[:, 2]
    top = layout.rack_z + PegParams().height
    return float(z.max() - top), float(top - z.min())


def row_heights(tools: Sequence[ObjectModel], layout: WorldLayout, shelf_top: float) -> list[float]:
    """The peg tops' heights [m] of one row per tool, from the top: as high as the board
    (and ROW_TOP_Z) allows, each next one ROW_GAP below the tool above; every tool's lowest
    point SHELF_CLEARANCE above ``shelf_top`` (the tallest shelf object's top). Raises ToolcogError
    when they do not fit between ROW_TOP_Z and ROW_BOTTOM_Z."""
    board_top = layout.rack_z + 0.7
    heights: list[float] = []
    low = np.inf
    for model in tools:
        above, below = hang_extent(model, layout)
        z = min(ROW_TOP_Z, board_top - BOARD_MARGIN - above, low - ROW_GAP - above)
        if z < ROW_BOTTOM_Z or z - below < shelf_top + SHELF_CLEARANCE:
            names = ", ".join(m.name for m in tools)
            raise ToolcogError(
                f"rack: {names} do not fit on the board: {model.name} would hang at "
                f"{z:.2f} m (rows between {ROW_BOTTOM_Z} and {ROW_TOP_Z} m, above the shelf's "
                f"objects up to {shelf_top:.2f} m); hang fewer tools"
            )
        heights.append(z)
        low = z - below
    return heights


@dataclass(frozen=True)
class RackPlan:
    """Where the rack's objects go: the ``tools`` to hang, one row each at peg tops
    ``rows`` [m], and the objects ``standing`` on the shelf, left to right."""

    tools: tuple[ObjectModel, ...]
    rows: tuple[float, ...]
    standing: tuple[ObjectModel, ...]

    def peg_params(self, layout: WorldLayout) -> tuple[PegParams, ...]:
        """The pegs of each row, top row first."""
        return tuple(PegParams(height=z - layout.rack_z) for z in self.rows)

    def pegs(self, layout: WorldLayout) -> tuple[Box, ...]:
        """Every row's pegs as boxes (world frame), as :func:`tooluse_world` builds them."""
        return tuple(box for params in self.peg_params(layout) for box in peg_boxes(layout, params))


def plan_rack(models: Sequence[ObjectModel], layout: WorldLayout) -> RackPlan:
    """Sort ``models`` into hanging tools (their rows: :func:`row_heights`) and shelf
    objects, keeping their order; raises ToolcogError when the tools do not fit."""
    tools = tuple(m for m in models if hangs(m))
    standing = tuple(m for m in models if not hangs(m))
    shelf_top = layout.rack_z + max((m.mesh.extents[2] for m in standing), default=0.0)
    return RackPlan(tools, tuple(row_heights(tools, layout, shelf_top)), standing)


def _fill_rack(
    world: World, plan: RackPlan, rng: np.random.Generator
) -> tuple[tuple[Box, ...], tuple[RackSlot, ...]]:
    """Hang the tools on rows of pegs and stand the rest on the shelf, all settled; the
    slots in the order of the plan's tools, then its standing objects."""
    layout = world.layout
    tools, standing = plan.tools, plan.standing
    models = [*tools, *standing]
    fixtures: list[Box] = []
    placed: dict[str, tuple[Place, int]] = {}
    for row, (model, params) in enumerate(zip(tools, plan.peg_params(layout), strict=True)):
        fixtures += add_pegs(world, params)
        pose = peg_pose(model, layout, rng, params, HANG_GAP, balanced=True)
        add_free_tool(world, model, pose, mesh_visual=True)
        placed[model.name] = ("peg", row)
    for k, model in enumerate(standing):
        pose = shelf_pose(model, layout, k, len(standing), rng)
        add_free_tool(world, model, pose, mesh_visual=True)
        placed[model.name] = ("shelf", k)
    for model in models:
        settle(world, model.name)
    slots = []
    for model in models:
        T = world.object_pose(model.name)
        v = T.apply(np.asarray(model.mesh.vertices, dtype=float))
        place, index = placed[model.name]
        slots.append(RackSlot(model.name, place, index, T, 0.5 * (v.min(axis=0) + v.max(axis=0))))
    return tuple(fixtures), tuple(slots)


def peg_primitives(pegs: Sequence[Box]) -> list[Primitive]:
    """The rack's pegs (world frame) as the planning scene's boxes, ``peg0``, ``peg1``, ..."""
    return [
        PlanningBox(f"peg{i}", tuple(2.0 * b.half), SE3.from_translation(b.center))  # type: ignore[arg-type]
        for i, b in enumerate(pegs)
    ]


def hangs(model: ObjectModel) -> bool:
    """Whether ``model`` hangs on the rack's pegs: a tool at most MAX_HANG_DEPTH thick."""
    return model.category == "tool" and float(model.mesh.extents[2]) <= MAX_HANG_DEPTH


def shelf_pose(
    model: ObjectModel, layout: WorldLayout, k: int, n: int, rng: np.random.Generator
) -> SE3:
    """``T_world_object`` of ``model`` standing upright (its z up) on the rack's shelf, the
    ``k``-th of ``n`` spread evenly along it (left, -x, first), turned by U(±0.3) rad about
    the vertical, its back SHELF_GAP in front of the board, 1 mm above the shelf."""
    R = rotation_z(float(rng.uniform(-0.3, 0.3)))
    v = np.asarray(model.mesh.vertices, dtype=float) @ R.T
    lo, hi = v.min(axis=0), v.max(axis=0)
    width = layout.rack_size[0]
    x = layout.rack_center[0] - width / 2 + (k + 0.5) * width / n
    t = np.array(
        [
            x - 0.5 * (lo[0] + hi[0]),
            board_front_y(layout) + SHELF_GAP - lo[1],
            layout.rack_z + 1e-3 - lo[2],
        ]
    )
    return SE3(R, t)
