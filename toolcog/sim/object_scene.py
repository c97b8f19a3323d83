"""Library objects (trimesh meshes) in the SAPIEN world, on the rack and on the table, seen
through the world's RGBD cameras as world-frame point clouds.

World frame as in :mod:`toolcog.sim.world` (metres). The rack's back board is a vertical
plane whose front face looks along +y; a tool "hangs" in front of it with its lying plane
(the object frame's xy plane, see :mod:`toolcog.objects.library`) parallel to the board,
a small gap in front of it and clear of the shelf, turned and leaned by a few degrees drawn
from the passed generator. Objects are kinematic (or static) actors, or dynamic ones: a
visual mesh and convex collision pieces (a bent part split so that its crook stays open,
:mod:`toolcog.objects.convex_pieces`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien
import trimesh

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray, rotation_x, rotation_y, rotation_z
from toolcog.layout import PlacedObject, WorldLayout, board_front_y
from toolcog.objects.convex_pieces import convex_pieces
from toolcog.objects.library import FunctionalRegion, ObjectModel
from toolcog.perception.camera_frames import (
    CameraFrame,
    ViewCloud,
    frame_cloud,
    with_depth_noise,
)
from toolcog.perception.regions import rack_camera_names, rack_region
from toolcog.sim.cameras import CameraSpec, look_at
from toolcog.sim.world import World

TOOL_COLOUR = (0.25, 0.45, 0.8, 1.0)
OBJECT_COLOUR = (1.0, 1.0, 0.0, 1.0)  # the table's object: yellow
GOAL_COLOUR = (1.0, 0.0, 0.0, 1.0)  # the goal marker: red


@dataclass(frozen=True)
class PlacedMesh:
    """A library object placed in the world: ``T_world_object`` and its world-frame regions."""

    model: ObjectModel
    T_world_object: SE3

    @property
    def center(self) -> FloatArray:
        """Centre (3,) of the placed mesh's world-axis bounding box [m]."""
        v = self.T_world_object.apply(np.asarray(self.model.mesh.vertices, dtype=float))
        return 0.5 * (v.min(axis=0) + v.max(axis=0))

    def regions(self) -> tuple[FunctionalRegion, ...]:
        """The object's true functional regions in the world frame."""
        T = self.T_world_object
        return tuple(r.transformed(T.rotation, T.translation) for r in self.model.regions)


def rack_cameras(
    layout: WorldLayout,
    width: int = 640,
    height: int = 480,
    fovy: float = np.deg2rad(45.0),
    views: int = 2,
) -> tuple[CameraSpec, ...]:
    """The cameras facing the rack, with their own image size [px] and vertical field of
    view [rad]: ``rack`` from the left and above the tools (the pose of
    :func:`toolcog.sim.world.default_cameras`) and, with ``views`` >= 2, ``rack-low`` from
    the right and below them, a second look such as a robot turning its head takes: a
    hook opening downwards is hidden from the first; with ``views`` = 3, ``rack-low-left``
    from the left and below as well: a hook opening downwards at a tool's right end faces
    left, away from ``rack-low``."""
    if views not in (1, 2, 3):
        raise ToolcogError(f"the rack has 1, 2 or 3 camera views, not {views}")
    rx, ry = layout.rack_center
    target = (rx, ry, layout.rack_z + 0.2)
    poses = [look_at((rx - 0.7, ry + 0.7, 1.6), target)]
    names = ["rack"]
    low_target = (rx, ry, layout.rack_z + 0.35)
    if views >= 2:
        poses.append(look_at((rx + 0.6, ry + 0.75, layout.rack_z + 0.15), low_target))
        names.append("rack-low")
    if views == 3:
        poses.append(look_at((rx - 0.6, ry + 0.75, layout.rack_z + 0.15), low_target))
        names.append("rack-low-left")
    return tuple(
        CameraSpec(name, width=width, height=height, fovy=fovy, pose=pose)
        for name, pose in zip(names, poses, strict=True)
    )


def table_cameras(
    layout: WorldLayout, width: int = 320, height: int = 240
) -> tuple[CameraSpec, ...]:
    """The camera above the table (pose of :func:`toolcog.sim.world.default_cameras`)."""
    tx, ty = layout.table_center
    pose = look_at((tx, ty, 2.2), (tx, ty, layout.table_z), up=(1, 0, 0))
    return (CameraSpec("table", width=width, height=height, pose=pose),)


# object x -> world x (along the rack), object z (its lying plane's normal) -> world +y
# (towards the room), object y -> world -z
R_RACK_OBJECT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def rack_pose(
    model: ObjectModel,
    layout: WorldLayout,
    rng: np.random.Generator,
    gap: float = 0.03,
    max_turn: float = np.deg2rad(10.0),
    max_lean: float = np.deg2rad(5.0),
    shelf_clearance: float = 0.05,
) -> SE3:
    """``T_world_object`` of ``model`` hanging in front of the rack board: turned in the
    board plane by U(±max_turn) and leaned by U(±max_lean) [rad], its back ``gap`` [m] in
    front of the board, its lowest point at least ``shelf_clearance`` [m] above the shelf,
    its centre near the board's middle (±3 cm drawn)."""
    turn = float(rng.uniform(-max_turn, max_turn))
    lean = float(rng.uniform(-max_lean, max_lean))
    # turn about the board normal (world y), lean about the rack's long axis (world x)
    R = rotation_x(lean) @ rotation_y(turn) @ R_RACK_OBJECT
    v = np.asarray(model.mesh.vertices, dtype=float) @ R.T
    lo, hi = v.min(axis=0), v.max(axis=0)
    middle = np.array(
        [
            layout.rack_center[0] + rng.uniform(-0.03, 0.03),
            0.0,
            layout.rack_z + 0.35 + rng.uniform(-0.03, 0.03),
        ]
    )
    t = middle - 0.5 * (lo + hi)
    t[1] = board_front_y(layout) + gap - lo[1]
    t[2] = max(t[2], layout.rack_z + shelf_clearance - lo[2])
    return SE3(R, t)


def table_pose(
    model: ObjectModel, layout: WorldLayout, xy: tuple[float, float], yaw: float = 0.0
) -> SE3:
    """``T_world_object`` of ``model`` lying on the table at ``xy`` (its bounding-box centre,
    world [m]) turned by ``yaw`` [rad] about z."""
    R = rotation_z(yaw)
    v = np.asarray(model.mesh.vertices, dtype=float) @ R.T
    lo, hi = v.min(axis=0), v.max(axis=0)
    t = np.array([xy[0], xy[1], 0.0]) - 0.5 * (lo + hi)
    t[2] = layout.table_z + 1e-4 - lo[2]
    return SE3(R, t)


def mesh_visual(
    mesh: trimesh.Trimesh, colour: tuple[float, float, float, float]
) -> sapien.render.RenderBodyComponent:
    """``mesh``'s triangles (object frame [m]) as a render body of one ``colour``, flat
    shaded: each triangle its own corners, so sharp tool edges stay sharp."""
    vertices = np.asarray(mesh.vertices, dtype=np.float32)
    faces = np.asarray(mesh.faces, dtype=np.uint32)
    corners = vertices[faces].reshape(-1, 3)
    normals = np.repeat(np.asarray(mesh.face_normals, dtype=np.float32), 3, axis=0)
    visual = sapien.render.RenderBodyComponent()
    visual.attach(
        sapien.render.RenderShapeTriangleMesh(
            corners,
            np.arange(len(corners), dtype=np.uint32).reshape(-1, 3),
            normals,
            np.zeros((len(corners), 2), dtype=np.float32),
            sapien.render.RenderMaterial(base_color=colour),
        )
    )
    return visual


def attach_convex_pieces(
    body: sapien.physx.PhysxRigidBaseComponent,
    mesh: trimesh.Trimesh,
    material: sapien.physx.PhysxMaterial,
    density: float | None = None,
) -> None:
    """Attach ``mesh``'s convex pieces (:func:`toolcog.objects.convex_pieces.convex_pieces`:
    a crook stays open) to ``body`` as its collision shapes, of ``material`` and ``density``
    [kg/m^3] (SAPIEN's default when None)."""
    for piece in convex_pieces(mesh):
        shape = sapien.physx.PhysxCollisionShapeConvexMesh(
            piece.astype(np.float32), np.ones(3, dtype=np.float32), material
        )
        if density is not None:
            shape.set_density(density)
        body.attach(shape)


def add_mesh_object(
    world: World,
    name: str,
    mesh: trimesh.Trimesh,
    T_world_object: SE3,
    colour: tuple[float, float, float, float] = TOOL_COLOUR,
    kinematic: bool = True,
) -> sapien.Entity:
    """Add ``mesh`` (object frame [m]) to ``world`` at ``T_world_object`` as a kinematic
    (or, with ``kinematic=False``, static) actor: its triangles as the visual, its convex
    pieces as the collision shapes."""
    _check_new_mesh(world, name, mesh)
    material = sapien.physx.PhysxMaterial(0.5, 0.5, 0.0)
    body: sapien.physx.PhysxRigidBaseComponent
    if kinematic:
        dynamic = sapien.physx.PhysxRigidDynamicComponent()
        dynamic.set_kinematic(True)
        body = dynamic
    else:
        body = sapien.physx.PhysxRigidStaticComponent()
    attach_convex_pieces(body, mesh, material)
    return world.add_entity(name, body, mesh_visual(mesh, colour), T_world_object)


def _check_new_mesh(world: World, name: str, mesh: trimesh.Trimesh) -> None:
    if name in world.objects:
        raise ToolcogError(f"an object named {name!r} is already in the scene")
    if len(mesh.faces) == 0 or not np.all(np.isfinite(np.asarray(mesh.vertices))):
        raise ToolcogError(f"object {name!r}: the mesh has no faces or non-finite vertices")


def add_dynamic_mesh_object(
    world: World,
    name: str,
    mesh: trimesh.Trimesh,
    T_world_object: SE3,
    colour: tuple[float, float, float, float],
    material: sapien.physx.PhysxMaterial,
    density: float,
) -> sapien.physx.PhysxRigidDynamicComponent:
    """Add ``mesh`` to ``world`` as a dynamic rigid body (gravity on): its triangles as the
    visual, its convex pieces of ``material`` and ``density`` [kg/m^3] as the collision
    shapes; returns its body."""
    _check_new_mesh(world, name, mesh)
    body = sapien.physx.PhysxRigidDynamicComponent()
    attach_convex_pieces(body, mesh, material, density)
    world.add_entity(name, body, mesh_visual(mesh, colour), T_world_object)
    return body


def capture_frame(
    world: World, camera: str, rng: np.random.Generator, depth_noise: float = 0.001
) -> CameraFrame:
    """Render ``camera`` as the depth sensor delivers it: Gaussian noise of ``depth_noise``
    [m] on each seen pixel's depth (:func:`~toolcog.perception.camera_frames.with_depth_noise`)."""
    return with_depth_noise(world.capture(camera), rng, depth_noise)


def render_cloud(
    world: World, camera: str, rng: np.random.Generator, depth_noise: float = 0.001
) -> ViewCloud:
    """Render ``camera`` (:func:`capture_frame`) and back-project its depth into the world."""
    return frame_cloud(capture_frame(world, camera, rng, depth_noise))


def rack_scene(
    model: ObjectModel,
    rng: np.random.Generator,
    layout: WorldLayout | None = None,
    cameras: tuple[CameraSpec, ...] | None = None,
) -> tuple[World, PlacedMesh]:
    """A world with ``model`` hanging in front of the rack (seeded by ``rng``)."""
    layout = layout or WorldLayout()
    world = World(layout, cameras if cameras is not None else rack_cameras(layout))
    return world, hang_on_rack(world, model, rng)


def hang_on_rack(world: World, model: ObjectModel, rng: np.random.Generator) -> PlacedMesh:
    """Add ``model`` to ``world`` in front of the rack board (see :func:`rack_pose`)."""
    placed = PlacedMesh(model, rack_pose(model, world.layout, rng))
    add_mesh_object(world, model.name, model.mesh, placed.T_world_object)
    return placed


def capture_rack_frames(
    world: World, rng: np.random.Generator, depth_noise: float = 0.001
) -> list[CameraFrame]:
    """Every rack camera's frame (``rack``, ``rack-low``, ...; see :func:`rack_cameras`),
    in the world's camera order (:func:`capture_frame`)."""
    names = rack_camera_names(list(world.cameras))
    if not names:
        raise ToolcogError("the world has no rack camera")
    return [capture_frame(world, n, rng, depth_noise) for n in names]


def render_rack_views(
    world: World, rng: np.random.Generator, depth_noise: float = 0.001
) -> list[ViewCloud]:
    """Every rack camera's view (:func:`capture_rack_frames`) cut to the rack's volume,
    world frame."""
    frames = capture_rack_frames(world, rng, depth_noise)
    return [rack_region(frame_cloud(f), world.layout) for f in frames]


def render_rack_object(
    model: ObjectModel,
    rng: np.random.Generator,
    depth_noise: float = 0.001,
    layout: WorldLayout | None = None,
    cameras: tuple[CameraSpec, ...] | None = None,
) -> tuple[list[ViewCloud], PlacedMesh]:
    """``model`` hung on the rack and seen by the rack cameras: each view's cloud of the
    rack region (world frame) and where the object was placed."""
    layout = layout or WorldLayout()
    world, placed = rack_scene(model, rng, layout, cameras)
    return render_rack_views(world, rng, depth_noise), placed


@dataclass(frozen=True)
class TableTruth:
    """Where the table scene's things were put (world [m]): the object's and obstacles'
    bounding-box centres at table height, the goal marker's centre."""

    object: FloatArray
    goal: FloatArray
    obstacles: tuple[FloatArray, ...]


def table_scene(
    world: World,
    rng: np.random.Generator,
    object_model: ObjectModel | None = None,
    obstacle_models: tuple[ObjectModel, ...] = (),
    goal_radius: float = 0.04,
    min_separation: float = 0.15,
    clearance: float = 0.03,
) -> TableTruth:
    """Put on ``world``'s table: the object (yellow; ``object_model`` or a 5 cm cube), a
    red goal disc and the obstacles, at seeded positions on the table's central part, their
    centres at least ``min_separation`` [m] apart and their footprints (the circles round
    their bounding boxes) ``clearance`` [m] apart."""
    from toolcog.functionality.objects import ObjectSpec

    layout = world.layout
    radii = [_footprint_radius(object_model) if object_model else 0.025 * np.sqrt(2), goal_radius]
    radii += [_footprint_radius(m) for m in obstacle_models]
    spots: list[FloatArray] = []
    for _ in range(1000):
        if len(spots) == len(radii):
            break
        xy = np.array(layout.table_center) + rng.uniform([-0.3, -0.5], [0.3, 0.5])
        r = radii[len(spots)]
        if all(
            np.linalg.norm(xy - s) >= max(min_separation, r + r_s + clearance)
            for s, r_s in zip(spots, radii, strict=False)
        ):
            spots.append(xy)
    if len(spots) < len(radii):
        raise ToolcogError(
            f"cannot place {len(radii)} things {min_separation} m apart on the table"
        )
    z = layout.table_z
    if object_model is None:
        cube = PlacedObject(
            "object",
            ObjectSpec("box", (0.05, 0.05, 0.05)),
            SE3.from_translation([*spots[0], z + 0.025 + 1e-4]),
            OBJECT_COLOUR,
        )
        world.add_object(cube, kinematic=True)
        object_centre = np.array([*spots[0], z])
    else:
        pose = table_pose(object_model, layout, (float(spots[0][0]), float(spots[0][1])))
        add_mesh_object(world, "object", object_model.mesh, pose, OBJECT_COLOUR)
        object_centre = np.array([*spots[0], z])
    world.add_marker("goal", np.array([*spots[1], z]), goal_radius, GOAL_COLOUR)
    obstacles = []
    for i, model in enumerate(obstacle_models):
        spot = (float(spots[2 + i][0]), float(spots[2 + i][1]))
        yaw = float(rng.uniform(-np.pi, np.pi))
        add_mesh_object(
            world, f"obstacle{i}", model.mesh, table_pose(model, layout, spot, yaw), TOOL_COLOUR
        )
        obstacles.append(np.array([*spot, z]))
    return TableTruth(object_centre, np.array([*spots[1], z]), tuple(obstacles))


def _footprint_radius(model: ObjectModel) -> float:
    """Radius [m] of the circle round the xy bounding box of ``model``'s mesh (any yaw)."""
    lo, hi = model.mesh.bounds
    return 0.5 * float(np.hypot(hi[0] - lo[0], hi[1] - lo[1]))
