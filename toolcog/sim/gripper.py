"""The gripper in SAPIEN: its fingers coupled as one mechanism that squeezes a held object
with the configured grip force; rubber pads (PhysX friction) on the fingers.

Nothing welds, attaches or teleports a grasped object: it is held by the fingers' contact
forces and friction alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import sapien

from toolcog.errors import ToolcogError
from toolcog.kinematics.robot_config import GripperSpec
from toolcog.sim.world import World

#: Friction of the finger pads (rubber).
PAD_FRICTION = 1.2
#: Radius of the pads' contact patch for torsional friction [m] (PhysX models none at a
#: point contact; a rubber pad squeezed flat resists twisting).
PAD_PATCH_RADIUS = 0.005


@dataclass(frozen=True)
class GripperDrive:
    """The gripper as SAPIEN drives it: its fingers coupled as one mechanism that squeezes
    with a set force.

    Every physics step each finger's drive target is the fingers' mean position less
    ``force / stiffness``: a stiff spring keeps the fingers symmetric (as the one motor
    and its linkage of a parallel gripper do) and squeezes with ``force`` once they touch;
    ``damping`` sets the free closing speed to about ``force / damping``.

    Fields:
        joints: finger joint names.
        open: joint position of each finger when open [m].
        force: grip force [N].
        speed: free closing speed [m/s].
        stiffness: finger drive stiffness [N/m].
    """

    joints: tuple[str, ...]
    open: float
    force: float
    speed: float = 0.05
    stiffness: float = 1.0e5

    @property
    def damping(self) -> float:
        """Drive damping [N s/m] giving the closing speed."""
        return self.force / self.speed

    @staticmethod
    def from_spec(spec: GripperSpec) -> GripperDrive:
        """The drives of a configured gripper: its open width as joint positions, its grip
        force."""
        return GripperDrive(
            joints=spec.joints, open=spec.joint_per_width * spec.open_width, force=spec.force
        )


def prepare_gripper(world: World, gripper: GripperDrive, friction: float = PAD_FRICTION) -> None:
    """Force-capped drives on the finger joints and rubber pads on the finger links."""
    joints = {j.name: j for j in world.robot.get_active_joints()}
    missing = [n for n in gripper.joints if n not in joints]
    if missing:
        raise ToolcogError(f"the robot has no joint(s) {missing}; joints: {', '.join(joints)}")
    material = sapien.physx.PhysxMaterial(friction, friction, 0.0)
    for name in gripper.joints:
        joint = joints[name]
        # the cap leaves room for the centring spring on top of the squeeze
        joint.set_drive_property(
            gripper.stiffness, gripper.damping, force_limit=3.0 * gripper.force, mode="force"
        )
        for shape in joint.child_link.get_collision_shapes():
            shape.set_physical_material(material)
            shape.set_patch_radius(PAD_PATCH_RADIUS)
            shape.set_min_patch_radius(PAD_PATCH_RADIUS)
