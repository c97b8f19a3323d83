"""Tools as free rigid bodies in the SAPIEN world: hung on two pegs of the rack, or lying on
the table, held there by gravity, contact and friction alone.

The rack's pegs are static boxes standing out of the board's front face (+y) under the
tool; a tool hangs on them in its rack orientation (:data:`toolcog.sim.object_scene.
R_RACK_OBJECT`: lying plane parallel to the board, handle along x), and, dropped a few
millimetres above them, settles by itself. Pegs are known fixtures of the rack (like the
board and the shelf): a planner takes them as obstacles, and perception drops the points
on them. World frame as in :mod:`toolcog.sim.world` [m].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien
import trimesh

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.objects.convex_pieces import convex_pieces
from toolcog.objects.fixtures import Box
from toolcog.objects.library import ObjectModel
from toolcog.sim.object_scene import (
    R_RACK_OBJECT,
    TOOL_COLOUR,
    add_dynamic_mesh_object,
    board_front_y,
    table_pose,
)
from toolcog.sim.world import World, WorldLayout

#: Friction of the tool's surface (printed plastic on rubber pads grips well).
TOOL_FRICTION = 1.0
#: Density of a 3D-printed tool (partial infill) [kg/m^3].
TOOL_DENSITY = 500.0


@dataclass(frozen=True)
class PegParams:
    """The rack's two pegs.

    Fields:
        spacing: distance between the pegs along x [m], centred on the rack.
        height: height of the pegs' tops above the rack shelf [m].
        length: how far they stand out of the board [m].
        size: their width (x) and height (z) [m].
    """

    spacing: float = 0.22
    height: float = 0.38
    length: float = 0.065
    size: tuple[float, float] = (0.02, 0.02)


def peg_boxes(layout: WorldLayout, params: PegParams | None = None) -> tuple[Box, ...]:
    """The pegs as boxes, world frame."""
    p = params or PegParams()
    half = np.array([p.size[0] / 2, p.length / 2, p.size[1] / 2])
    y = board_front_y(layout) + half[1]
    z = layout.rack_z + p.height - half[2]
    x0 = layout.rack_center[0]
    return tuple(Box(half, np.array([x0 + s * p.spacing / 2, y, z])) for s in (-1, 1))


def add_pegs(world: World, params: PegParams | None = None) -> tuple[Box, ...]:
    """Build the rack's pegs as static boxes in ``world``; returns them."""
    boxes = peg_boxes(world.layout, params)
    for i, box in enumerate(boxes):
        builder = world.scene.create_actor_builder()
        builder.add_box_collision(half_size=box.half)
        builder.add_box_visual(
            half_size=box.half,
            material=sapien.render.RenderMaterial(base_color=(0.95, 0.95, 0.95, 1.0)),
        )
        builder.set_initial_pose(sapien.Pose(p=box.center))
        builder.build_static(name=f"rack_peg{i}")
    return boxes


def peg_pose(
    model: ObjectModel,
    layout: WorldLayout,
    rng: np.random.Generator,
    params: PegParams | None = None,
    gap: tuple[float, float] = (0.015, 0.03),
    shift: float = 0.03,
    max_turn: float = np.deg2rad(3.0),
    drop: float = 0.002,
    balanced: bool = False,
) -> SE3:
    """``T_world_object`` of ``model`` just above the pegs, in its rack orientation turned
    by U(±max_turn) [rad] about the board normal and about the vertical, shifted along the
    rack by U(±shift) [m], its back U(gap) [m] in front of the board, its lowest point over
    the pegs ``drop`` [m] above their tops. Centred on the rack: its bounding box, or with
    ``balanced`` where it rests level on both pegs with its centre of mass between them
    (:func:`balanced_middle`: a tool heavy at one end, such as an umbrella, would tip)."""
    p = params or PegParams()
    pegs = peg_boxes(layout, p)
    turn, yaw = rng.uniform(-max_turn, max_turn, size=2)
    c, s = np.cos(turn), np.sin(turn)
    R_turn = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    c, s = np.cos(yaw), np.sin(yaw)
    R_yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    R = R_yaw @ R_turn @ R_RACK_OBJECT
    # surface samples, not just corners: a box's vertices miss the part over a peg
    surface, _ = trimesh.sample.sample_surface(model.mesh, 4000, seed=0)
    v = np.vstack([model.mesh.vertices, surface]) @ R.T
    t = np.zeros(3)
    middle = 0.5 * (v[:, 0].min() + v[:, 0].max())
    if balanced:
        middle = balanced_middle(v, float(R[0] @ hull_mass_centre(model.mesh)), pegs)
    t[0] = layout.rack_center[0] + rng.uniform(-shift, shift) - middle
    t[1] = board_front_y(layout) + rng.uniform(*gap) - v[:, 1].min()
    over = np.zeros(len(v), dtype=bool)
    for peg in pegs:
        over |= np.abs(v[:, 0] + t[0] - peg.center[0]) <= peg.half[0] + 0.01
    if not np.any(over):
        raise ToolcogError(f"{model.name}: no part of it lies over the pegs")
    top = pegs[0].center[2] + pegs[0].half[2]
    # the lowest point over the pegs is on the tool's underside there
    t[2] = top + drop - v[over, 2].min()
    low = v[:, 2] + t[2]
    if low.min() < layout.rack_z + 0.01:
        raise ToolcogError(f"{model.name}: it would hang into the rack shelf")
    return SE3(R, t)


def balanced_middle(
    v: FloatArray, mass_x: float, pegs: tuple[Box, ...], step: float = 0.005
) -> float:
    """The x of a tool's points ``v`` (N, 3) (in its rack orientation, tool's origin) to put
    at the middle between the ``pegs``: of the places (every ``step`` [m]) where its centre
    of mass ``mass_x`` lies between the pegs (2 cm in), the one where the tool's underside
    is most level over both pegs, each 1 cm wider on either side (its lowest points at
    their middles and edges differ least: it rests on both); each cm away from its bounding
    box's middle counts as 0.1 mm more (the middle wins a tie). The bounding box's middle
    when there is no such place."""
    x0 = 0.5 * (pegs[0].center[0] + pegs[-1].center[0])
    samples = np.concatenate(
        [peg.center[0] - x0 + np.array([-1.0, 0.0, 1.0]) * (peg.half[0] + 0.01) for peg in pegs]
    )
    offsets = [peg.center[0] - x0 for peg in pegs]
    mid = 0.5 * (v[:, 0].min() + v[:, 0].max())
    best, best_score = mid, np.inf
    for m in np.arange(v[:, 0].min(), v[:, 0].max() + step, step):
        lows = [v[np.abs(v[:, 0] - (m + x)) <= 0.003, 2] for x in samples]
        inside = min(offsets) + 0.02 < mass_x - m < max(offsets) - 0.02
        if not inside or any(len(z) == 0 for z in lows):
            continue
        score = float(np.ptp([z.min() for z in lows])) + 0.01 * abs(m - mid)
        if score < best_score:
            best, best_score = float(m), score
    return best


def hull_mass_centre(mesh: trimesh.Trimesh) -> FloatArray:
    """Centre of mass (3,) [m] of the body :func:`add_free_tool` builds from ``mesh``: its
    convex pieces, of uniform density."""
    hulls = [trimesh.convex.convex_hull(piece) for piece in convex_pieces(mesh)]
    volumes = np.array([h.volume for h in hulls])
    return np.asarray(volumes @ np.array([h.center_mass for h in hulls]) / volumes.sum())


def add_free_tool(
    world: World,
    model: ObjectModel,
    T_world_object: SE3,
    friction: float = TOOL_FRICTION,
    density: float = TOOL_DENSITY,
    mesh_visual: bool = False,
) -> sapien.physx.PhysxRigidDynamicComponent:
    """Add ``model`` as a dynamic rigid body (gravity on): its convex pieces as the
    collision shapes, with ``friction`` (static and dynamic) and no restitution; returns
    its body. Seen as its pieces' hulls, or with ``mesh_visual`` as its own mesh (a crook
    seen open; the pick trial of :mod:`toolcog.sim.pick_trial` is tuned on the hulls)."""
    material = sapien.physx.PhysxMaterial(friction, friction, 0.0)
    if mesh_visual:
        body = add_dynamic_mesh_object(
            world, model.name, model.mesh, T_world_object, TOOL_COLOUR, material, density
        )
    else:
        entity = world.add_convex_object(
            model.name, convex_pieces(model.mesh), T_world_object, TOOL_COLOUR, density
        )
        body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        for shape in body.get_collision_shapes():
            shape.set_physical_material(material)
    body.set_solver_position_iterations(20)
    body.set_solver_velocity_iterations(4)
    return body


def settle(world: World, name: str, max_time: float = 2.0, speed: float = 1e-3) -> float:
    """Step until object ``name`` is still (linear speed < ``speed`` [m/s] over 0.1 s) or
    ``max_time`` [s] passed; returns the time taken [s]."""
    body = world.objects[name].find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    still, t = 0.0, 0.0
    dt = world.layout.timestep
    while t < max_time and still < 0.1:
        world.step()
        t += dt
        moving = np.linalg.norm(body.linear_velocity) > speed
        still = 0.0 if moving else still + dt
    return t


def hang_on_pegs(
    world: World,
    model: ObjectModel,
    rng: np.random.Generator,
    params: PegParams | None = None,
) -> tuple[Box, ...]:
    """Pegs on ``world``'s rack and ``model`` hung on them, settled; returns the pegs."""
    pegs = add_pegs(world, params)
    add_free_tool(world, model, peg_pose(model, world.layout, rng, params))
    settle(world, model.name)
    return pegs


def lay_on_table(
    world: World, model: ObjectModel, xy: tuple[float, float], yaw: float = 0.0
) -> None:
    """``model`` lying flat on ``world``'s table at ``xy`` (bounding-box centre) [m], turned
    by ``yaw`` [rad], settled."""
    add_free_tool(world, model, table_pose(model, world.layout, xy, yaw))
    settle(world, model.name)
