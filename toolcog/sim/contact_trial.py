"""One manipulation trial of the bare hand in SAPIEN, with contact sensing at a fixed rate.

The scene is kept small so that a trial takes a fraction of a second on one core: a static
table top (or none, for lifting in the air), one dynamic object, and the limb — the hand's
convex collision parts, welded into one *kinematic* body that follows the controller's
Cartesian path exactly (its pose is set as a kinematic target at every physics step, so
PhysX gives it the matching velocity and it pushes the object). The arm is not simulated
here: its only role in a trial is to carry the hand along that path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien

from toolcog.errors import ToolcogError
from toolcog.functionality.config import PhysicsConfig, steps_per_sample
from toolcog.functionality.limb import Limb
from toolcog.functionality.objects import ObjectSpec
from toolcog.functionality.trial import ContactSample, TrialResult
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.motion.task_controllers import TaskMotion
from toolcog.sim.assets import ensure_runtime_dir
from toolcog.sim.sapien_pose import sapien_from_se3, se3_from_sapien
from toolcog.sim.world import WorldLayout, upright_cylinder_pose
from toolcog.validation import require_at_least, require_non_negative


@dataclass(frozen=True)
class PhysicsParams:
    """Physics of a trial.

    Fields:
        timestep: physics step [s].
        contact_rate: rate at which contacts are recorded [Hz] (the paper's 100 Hz).
        contact_distance: contact points with a separation below this count as touching [m].
        friction: static and dynamic friction of every surface.
        solver_iterations: PhysX position iterations per step.
    """

    timestep: float = 0.002
    contact_rate: float = 100.0
    contact_distance: float = 0.001
    friction: float = 0.5
    solver_iterations: int = 10

    def __post_init__(self) -> None:
        steps_per_sample(self.timestep, self.contact_rate)  # a whole number of steps
        require_non_negative(
            "physics", contact_distance=self.contact_distance, friction=self.friction
        )
        require_at_least("physics", 1, solver_iterations=self.solver_iterations)

    @property
    def steps_per_sample(self) -> int:
        """Physics steps between two contact samples (1 / (contact_rate * timestep))."""
        return steps_per_sample(self.timestep, self.contact_rate)


class ContactTrialScene:
    """A fresh SAPIEN scene for one trial: table top (that of ``table``, or none), limb,
    one object (a :class:`~toolcog.functionality.trial.TrialScene`)."""

    def __init__(self, limb: Limb, physics: PhysicsParams, table: WorldLayout | None) -> None:
        ensure_runtime_dir()
        self.physics = physics
        self.scene = sapien.Scene()
        self.scene.set_timestep(physics.timestep)
        self.material = sapien.physx.PhysxMaterial(physics.friction, physics.friction, 0.0)
        if table is not None:
            half, center = table.table_top()
            builder = self.scene.create_actor_builder()
            builder.add_box_collision(half_size=half, material=self.material)
            builder.set_initial_pose(sapien.Pose(p=center))
            builder.build_static(name="table")
        self.limb_body = self._build_limb(limb)
        self.object_body: sapien.physx.PhysxRigidDynamicComponent | None = None

    def _build_limb(self, limb: Limb) -> sapien.physx.PhysxRigidDynamicComponent:
        body = sapien.physx.PhysxRigidDynamicComponent()
        for part in limb.parts:
            shape = sapien.physx.PhysxCollisionShapeConvexMesh(
                part.vertices.astype(np.float32), np.ones(3, dtype=np.float32), self.material
            )
            shape.set_rest_offset(0.0)
            shape.set_contact_offset(0.002)
            body.attach(shape)
        body.set_kinematic(True)
        entity = sapien.Entity()
        entity.set_name("limb")
        entity.add_component(body)
        self.scene.add_entity(entity)
        return body

    def add_object(self, spec: ObjectSpec, pose: SE3) -> sapien.physx.PhysxRigidDynamicComponent:
        """Put the (single) dynamic object at ``pose`` (its centre, world)."""
        if self.object_body is not None:
            raise ToolcogError("a contact trial scene holds one object; build a new scene")
        builder = self.scene.create_actor_builder()
        if spec.shape == "box":
            builder.add_box_collision(
                half_size=0.5 * np.asarray(spec.size), material=self.material, density=spec.density
            )
        else:
            builder.add_cylinder_collision(
                pose=upright_cylinder_pose(),
                radius=0.5 * spec.size[0],
                half_length=0.5 * spec.size[2],
                material=self.material,
                density=spec.density,
            )
        builder.set_initial_pose(sapien_from_se3(pose))
        entity = builder.build(name="object")
        body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        body.set_solver_position_iterations(self.physics.solver_iterations)
        self.object_body = body
        return body

    def object_pose(self) -> SE3:
        if self.object_body is None:
            raise ToolcogError("no object in the scene")
        return se3_from_sapien(self.object_body.entity_pose)

    def limb_pose(self) -> SE3:
        return se3_from_sapien(self.limb_body.entity_pose)

    def place_limb(self, T_world_limb: SE3) -> None:
        self.limb_body.entity_pose = sapien_from_se3(T_world_limb)

    def touching_points(self) -> FloatArray:
        """Current limb-object contact points (m, 3) in the limb frame [m]."""
        pts = []
        obj = self.object_body
        for contact in self.scene.get_contacts():
            a, b = contact.bodies
            if not ((a is self.limb_body and b is obj) or (a is obj and b is self.limb_body)):
                continue
            for point in contact.points:
                if point.separation < self.physics.contact_distance:
                    pts.append(point.position)
        if not pts:
            return np.zeros((0, 3))
        return self.limb_pose().inverse().apply(np.asarray(pts, dtype=float))

    def run(self, motion: TaskMotion, T_touch_limb: SE3) -> TrialResult:
        """Drive the limb along ``motion`` (of its touching frame) and record contacts.

        Contacts are recorded from the start of the move to the end of the settle time.
        """
        if self.object_body is None:
            raise ToolcogError("add an object before running a trial")
        dt = self.physics.timestep
        every = self.physics.steps_per_sample
        n_steps = int(np.ceil(motion.duration / dt))
        result = TrialResult()
        self.place_limb(motion.body_pose_at(0.0, T_touch_limb))
        hold_steps = round(motion.hold / dt)
        for step in range(n_steps):
            if step == hold_steps:
                result.object_start = self.object_pose()
                result.T_world_limb_start = self.limb_pose()
            t = (step + 1) * dt
            self.limb_body.set_kinematic_target(
                sapien_from_se3(motion.body_pose_at(t, T_touch_limb))
            )
            self.scene.step()
            if step >= hold_steps and (step - hold_steps) % every == every - 1:
                T_limb_object = self.limb_pose().inverse() @ self.object_pose()
                result.samples.append(ContactSample(self.touching_points(), T_limb_object))
        if hold_steps >= n_steps:
            result.object_start = self.object_pose()
            result.T_world_limb_start = self.limb_pose()
        result.object_end = self.object_pose()
        return result


def sapien_trial_scene(
    limb: Limb, table_z: float | None, physics: PhysicsConfig
) -> ContactTrialScene:
    """The :class:`~toolcog.functionality.trial.TrialScenes` of ``toolcog learn``: a fresh
    SAPIEN scene with the limb and the default world's table top at ``table_z`` (or none)."""
    table = None if table_z is None else WorldLayout(table_z=table_z)
    return ContactTrialScene(limb, PhysicsParams(**physics.model_dump()), table)
