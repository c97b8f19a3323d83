"""The simulated world of Sec. 4.6, headless: the robot, a 2 m x 1 m table, a tool rack
beside the robot, objects, and RGBD cameras (head, above the table, facing the rack).

The robot is the ``olivia`` articulation with stiff joint PD drives and gravity switched off
on its links, so it tracks joint targets closely (a position-controlled robot); its links
do not collide with each other (self-collision is the planner's job), only with the world. World frame:
origin on the floor under the robot, x towards the table, y left, z up; metres, seconds.
Where the table and rack stand is a :class:`~toolcog.layout.WorldLayout` (plain data);
scenes to start from are made in :mod:`toolcog.sim.scenes`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sapien
from scipy.spatial import ConvexHull

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.layout import PlacedObject, WorldLayout
from toolcog.sim.assets import ensure_runtime_dir, sapien_urdf
from toolcog.sim.cameras import CameraFrame, CameraSpec, capture, look_at
from toolcog.sim.sapien_pose import sapien_from_se3, se3_from_sapien

# Shapes sharing a bit of collision group 2 (and group 3) never collide (SAPIEN's filter).
_ROBOT_SELF_BIT = 1 << 31

_STATIC_COLOURS = {
    "table": (0.55, 0.45, 0.35, 1.0),
    "table_leg": (0.3, 0.3, 0.3, 1.0),
    "rack_shelf": (0.4, 0.4, 0.45, 1.0),
    "rack_board": (0.95, 0.95, 0.95, 1.0),
    "rack_base": (0.3, 0.3, 0.35, 1.0),
}

#: Home configuration of olivia (12 joints, see robots/olivia/olivia.urdf).
OLIVIA_HOME = np.array([0.1, 0.0, 0.0, 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.0, 0.0])


def upright_cylinder_pose() -> sapien.Pose:
    """Local pose of a SAPIEN cylinder shape standing along z (SAPIEN's lie along x)."""
    return sapien.Pose(q=[np.sqrt(0.5), 0.0, -np.sqrt(0.5), 0.0])


def default_cameras(layout: WorldLayout) -> tuple[CameraSpec, ...]:
    """The three cameras of Sec. 4.6: on the head, above the table, facing the rack."""
    tx, ty = layout.table_center
    rx, ry = layout.rack_center
    return (
        CameraSpec("head", mount_link="head_camera"),
        CameraSpec("table", pose=look_at((tx, ty, 2.2), (tx, ty, layout.table_z), up=(1, 0, 0))),
        CameraSpec("rack", pose=look_at((rx - 0.7, ry + 0.7, 1.6), (rx, ry, layout.rack_z + 0.2))),
    )


@dataclass
class WorldState:
    """Everything that changes: time, robot joints and drive targets, object poses/velocities."""

    time: float
    qpos: FloatArray
    qvel: FloatArray
    targets: FloatArray
    object_poses: dict[str, FloatArray] = field(default_factory=dict)  # (7,) p, q(wxyz)
    object_velocities: dict[str, FloatArray] = field(default_factory=dict)  # (6,) v, w


class World:
    """A SAPIEN scene holding the robot, the table, the rack, objects and cameras.

    ``robot`` names a robot configuration (``config/robots/<name>.yaml``, see
    :mod:`toolcog.kinematics.robot_config`): its URDF, base pose (and pedestal), home and
    camera frames; ``robot_config`` keeps it.
    """

    def __init__(
        self,
        layout: WorldLayout | None = None,
        cameras: tuple[CameraSpec, ...] | None = None,
        robot: str = "olivia",
    ) -> None:
        ensure_runtime_dir()
        self.layout = layout or WorldLayout()
        self.scene = sapien.Scene()
        self.scene.set_timestep(self.layout.timestep)
        self.scene.set_ambient_light([0.45, 0.45, 0.45])
        self.scene.add_directional_light([0.3, 0.2, -1.0], [0.8, 0.8, 0.8])
        self.time = 0.0
        for box in self.layout.static_boxes():
            self._box(box.name, box.half, box.centre, _STATIC_COLOURS[box.name])
        self.robot_config = load_robot_config(robot)
        self.robot = self._load_robot(self.robot_config)
        self.joint_names = [j.name for j in self.robot.get_active_joints()]
        self.objects: dict[str, sapien.Entity] = {}
        self.cameras = {}
        if cameras is None:
            mounts = set(self.robot_config.cameras.values())
            cameras = tuple(
                c for c in default_cameras(self.layout) if c.mount_link in mounts | {None}
            )
        for spec in cameras:
            self.cameras[spec.name] = self._add_camera(spec)
        names = self.robot_config.robot.joint_names
        self.home = np.array([self.robot_config.home[names.index(n)] for n in self.joint_names])
        self.set_joint_positions(self.home)

    # -- building -----------------------------------------------------------------------
    def _box(
        self, name: str, half: FloatArray, center: FloatArray, color: tuple[float, ...]
    ) -> None:
        builder = self.scene.create_actor_builder()
        builder.add_box_collision(half_size=half)
        builder.add_box_visual(
            half_size=half, material=sapien.render.RenderMaterial(base_color=color)
        )
        builder.set_initial_pose(sapien.Pose(p=center))
        builder.build_static(name=name)

    def _load_robot(self, config: RobotConfig) -> sapien.physx.PhysxArticulation:
        loader = self.scene.create_urdf_loader()
        loader.fix_root_link = True
        robot = loader.load(str(sapien_urdf(config.robot.urdf_path)))
        robot.set_root_pose(sapien_from_se3(config.T_world_base))
        if config.pedestal_size is not None:
            base = config.T_world_base.translation
            half = np.array([*config.pedestal_size, base[2]]) / 2
            self._box("pedestal", half, np.array([base[0], base[1], half[2]]), (0.3, 0.3, 0.3, 1))
        for link in robot.get_links():
            link.disable_gravity = True
            # No self-collision in simulation: the planner checks it (Coal, with the SRDF's
            # pairs); SAPIEN's loader would only honour the SRDF's "Default" pairs.
            for shape in link.get_collision_shapes():
                groups = shape.get_collision_groups()
                groups[2] |= _ROBOT_SELF_BIT
                shape.set_collision_groups(groups)
        for joint in robot.get_active_joints():
            joint.set_drive_property(self.layout.stiffness, self.layout.damping, force_limit=1e6)
        return robot

    def _add_camera(self, spec: CameraSpec) -> sapien.render.RenderCameraComponent:
        if spec.mount_link is not None:
            link = self.link(spec.mount_link)
            return self.scene.add_mounted_camera(
                spec.name,
                link.entity,
                sapien.Pose(),
                spec.width,
                spec.height,
                spec.fovy,
                spec.near,
                spec.far,
            )
        cam = self.scene.add_camera(
            spec.name, spec.width, spec.height, spec.fovy, spec.near, spec.far
        )
        if spec.pose is not None:
            cam.entity.set_pose(sapien_from_se3(spec.pose))
        return cam

    # -- robot --------------------------------------------------------------------------
    def link(self, name: str) -> sapien.physx.PhysxArticulationLinkComponent:
        for link in self.robot.get_links():
            if link.name == name:
                return link
        names = ", ".join(lk.name for lk in self.robot.get_links())
        raise ToolcogError(f"the robot has no link {name!r}; links: {names}")

    def link_pose(self, name: str) -> SE3:
        """``T_world_link`` of a robot link or named frame."""
        return se3_from_sapien(self.link(name).entity_pose)

    def joint_positions(self) -> FloatArray:
        return np.asarray(self.robot.get_qpos(), dtype=float)

    def _check_q(self, q: np.ndarray) -> FloatArray:
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.robot.dof,) or not np.all(np.isfinite(arr)):
            raise ToolcogError(
                f"joint vector must be {self.robot.dof} finite values, got {arr.shape}"
            )
        return arr

    def set_joint_positions(self, q: np.ndarray) -> None:
        """Teleport the robot to ``q`` (and hold it there: the drive targets follow)."""
        arr = self._check_q(q)
        self.robot.set_qpos(arr.astype(np.float32))
        self.robot.set_qvel(np.zeros(self.robot.dof, dtype=np.float32))
        self.set_joint_targets(arr)

    def set_joint_targets(self, q: np.ndarray) -> None:
        """PD drive targets of every joint (nq,) [rad or m]."""
        arr = self._check_q(q)
        for joint, value in zip(self.robot.get_active_joints(), arr, strict=True):
            joint.set_drive_target(float(value))

    def joint_targets(self) -> FloatArray:
        return np.array([float(j.drive_target[0]) for j in self.robot.get_active_joints()])

    # -- objects ------------------------------------------------------------------------
    def add_object(self, obj: PlacedObject, kinematic: bool = False) -> sapien.Entity:
        """Add a dynamic (or kinematic) box or cylinder at ``obj.pose``."""
        if obj.name in self.objects:
            raise ToolcogError(f"an object named {obj.name!r} is already in the scene")
        builder = self.scene.create_actor_builder()
        material = sapien.render.RenderMaterial(base_color=obj.color)
        s = obj.spec
        if s.shape == "box":
            half = 0.5 * np.asarray(s.size)
            builder.add_box_collision(half_size=half, density=s.density)
            builder.add_box_visual(half_size=half, material=material)
        else:
            upright = upright_cylinder_pose()
            builder.add_cylinder_collision(
                upright, 0.5 * s.size[0], 0.5 * s.size[2], density=s.density
            )
            builder.add_cylinder_visual(
                upright, 0.5 * s.size[0], 0.5 * s.size[2], material=material
            )
        builder.set_initial_pose(sapien_from_se3(obj.pose))
        entity = (
            builder.build_kinematic(name=obj.name) if kinematic else builder.build(name=obj.name)
        )
        self.objects[obj.name] = entity
        return entity

    def object_pose(self, name: str) -> SE3:
        if name not in self.objects:
            raise ToolcogError(f"no object {name!r}; objects: {', '.join(self.objects) or 'none'}")
        return se3_from_sapien(self.objects[name].pose)

    def add_convex_object(
        self,
        name: str,
        parts: list[FloatArray],
        pose: SE3,
        color: tuple[float, float, float, float] = (0.3, 0.6, 0.9, 1.0),
        density: float = 500.0,
        kinematic: bool = False,
    ) -> sapien.Entity:
        """Add an object made of convex parts (e.g. a tool: an L is two boxes).

        Args:
            name: object name.
            parts: vertex arrays (k_i, 3) in the object frame [m], one convex hull each.
            pose: ``T_world_object``.
            color: RGBA.
            density: [kg/m^3].
            kinematic: a kinematic body (moved by ``set_object_pose``) instead of a dynamic one.
        """
        if name in self.objects:
            raise ToolcogError(f"an object named {name!r} is already in the scene")
        if not parts:
            raise ToolcogError(f"object {name!r} needs at least one convex part")
        material = sapien.physx.PhysxMaterial(0.5, 0.5, 0.0)
        body = sapien.physx.PhysxRigidDynamicComponent()
        visual = sapien.render.RenderBodyComponent()
        look = sapien.render.RenderMaterial(base_color=color)
        for i, part in enumerate(parts):
            verts = np.asarray(part, dtype=float).reshape(-1, 3)
            if len(verts) < 4 or not np.all(np.isfinite(verts)):
                raise ToolcogError(f"object {name!r}: part {i} needs >= 4 finite vertices")
            shape = sapien.physx.PhysxCollisionShapeConvexMesh(
                verts.astype(np.float32), np.ones(3, dtype=np.float32), material
            )
            shape.set_density(density)
            body.attach(shape)
            hull = ConvexHull(verts)
            tri = hull.simplices.astype(np.uint32)
            # Flat shading: each triangle gets its own three vertices and its normal.
            corners = verts[tri].reshape(-1, 3)
            normals = np.repeat(hull.equations[:, :3], 3, axis=0)
            mesh = sapien.render.RenderShapeTriangleMesh(
                corners.astype(np.float32),
                np.arange(len(corners), dtype=np.uint32).reshape(-1, 3),
                normals.astype(np.float32),
                np.zeros((len(corners), 2), dtype=np.float32),
                look,
            )
            visual.attach(mesh)
        body.set_kinematic(kinematic)
        return self.add_entity(name, body, visual, pose)

    def add_entity(
        self,
        name: str,
        body: sapien.physx.PhysxRigidBodyComponent,
        visual: sapien.render.RenderBodyComponent,
        pose: SE3,
    ) -> sapien.Entity:
        """Put a body with its visual at ``pose`` (world frame) and track it as object ``name``."""
        entity = sapien.Entity()
        entity.set_name(name)
        entity.add_component(body)
        entity.add_component(visual)
        entity.set_pose(sapien_from_se3(pose))
        self.scene.add_entity(entity)
        self.objects[name] = entity
        return entity

    def add_marker(
        self,
        name: str,
        position: FloatArray,
        radius: float,
        color: tuple[float, float, float, float] = (0.9, 0.1, 0.1, 1.0),
        thickness: float = 0.002,
    ) -> sapien.Entity:
        """A flat disc seen by the cameras but not felt by anything (e.g. the goal marker).

        Args:
            position: centre of the disc's bottom face (world) [m].
            radius: disc radius [m].
        """
        if name in self.objects:
            raise ToolcogError(f"an object named {name!r} is already in the scene")
        if not radius > 0:
            raise ToolcogError(f"marker radius must be positive, got {radius}")
        builder = self.scene.create_actor_builder()
        upright = upright_cylinder_pose()
        builder.add_cylinder_visual(
            upright, radius, thickness / 2, material=sapien.render.RenderMaterial(base_color=color)
        )
        p = np.asarray(position, dtype=float) + np.array([0.0, 0.0, thickness / 2])
        builder.set_initial_pose(sapien.Pose(p=p))
        entity = builder.build_kinematic(name=name)
        self.objects[name] = entity
        return entity

    def set_object_pose(self, name: str, pose: SE3) -> None:
        """Teleport an object (world pose) and stop it."""
        self.object_pose(name)
        self.objects[name].set_pose(sapien_from_se3(pose))
        body = self._body(name)
        if isinstance(body, sapien.physx.PhysxRigidDynamicComponent) and not body.kinematic:
            body.set_linear_velocity(np.zeros(3))
            body.set_angular_velocity(np.zeros(3))

    def remove_object(self, name: str) -> None:
        self.object_pose(name)
        self.scene.remove_entity(self.objects.pop(name))

    def clear(self) -> None:
        """Robot home, clock at 0, and no objects."""
        for name in list(self.objects):
            self.remove_object(name)
        self.time = 0.0
        self.set_joint_positions(self.home)

    def _body(self, name: str) -> sapien.physx.PhysxRigidBodyComponent:
        return self.objects[name].find_component_by_type(sapien.physx.PhysxRigidBodyComponent)

    # -- stepping, state ------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.scene.step()
            self.time += self.layout.timestep

    def get_state(self) -> WorldState:
        poses, vels = {}, {}
        for name, entity in self.objects.items():
            pose = entity.pose
            poses[name] = np.concatenate([pose.p, pose.q]).astype(float)
            body = self._body(name)
            if isinstance(body, sapien.physx.PhysxRigidDynamicComponent):
                vels[name] = np.concatenate([body.linear_velocity, body.angular_velocity]).astype(
                    float
                )
        return WorldState(
            self.time,
            self.joint_positions(),
            np.asarray(self.robot.get_qvel(), dtype=float),
            self.joint_targets(),
            poses,
            vels,
        )

    def set_state(self, state: WorldState) -> None:
        """Restore a state taken by :meth:`get_state` (objects must be the same)."""
        if set(state.object_poses) != set(self.objects):
            raise ToolcogError(
                f"state objects {sorted(state.object_poses)} differ from the scene's {sorted(self.objects)}"
            )
        self.time = state.time
        self.robot.set_qpos(np.asarray(state.qpos, dtype=np.float32))
        self.robot.set_qvel(np.asarray(state.qvel, dtype=np.float32))
        self.set_joint_targets(state.targets)
        for name, pose in state.object_poses.items():
            self.objects[name].set_pose(sapien.Pose(p=pose[:3], q=pose[3:]))
            body = self._body(name)
            if name in state.object_velocities and isinstance(
                body, sapien.physx.PhysxRigidDynamicComponent
            ):
                body.set_linear_velocity(state.object_velocities[name][:3])
                body.set_angular_velocity(state.object_velocities[name][3:])

    # -- cameras --------------------------------------------------------------------------
    def capture(self, name: str) -> CameraFrame:
        """Render camera ``name``: RGB, depth, intrinsics and pose."""
        if name not in self.cameras:
            raise ToolcogError(f"no camera {name!r}; cameras: {', '.join(self.cameras)}")
        self.scene.update_render()
        return capture(self.cameras[name])
