"""The robot of a :class:`~toolcog.sim.world.World` as a :class:`~toolcog.motion.joint_drive.JointDrive`.

Each control period is a whole number of physics steps. The joints' PD drives (the World's
stiffness and damping) get a position and a velocity target, so the damping term pulls the
joint velocity towards the commanded one instead of braking it. Contacts are read from
PhysX after every physics step of the period.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray
from toolcog.motion.joint_drive import Contact
from toolcog.sim.world import World


class WorldJointDrive:
    """Joint drives of ``world.robot`` advanced ``control_period`` at a time.

    Args:
        world: the simulated world.
        control_period: [s], a whole number of the world's physics steps (default one).
        contact_distance: contact points closer than this count as touching [m].
    """

    def __init__(
        self, world: World, control_period: float | None = None, contact_distance: float = 1e-3
    ) -> None:
        if control_period is None:
            control_period = world.layout.timestep
        steps = control_period / world.layout.timestep
        if not (control_period > 0 and abs(steps - round(steps)) < 1e-6):
            raise ToolcogError(
                f"control period {control_period} s must be a whole number of physics steps "
                f"({world.layout.timestep} s)"
            )
        self.world = world
        self.steps = round(steps)
        self.contact_distance = contact_distance
        self._joints = list(world.robot.get_active_joints())
        self._index = {name: i for i, name in enumerate(world.joint_names)}
        self._links = {link.name for link in world.robot.get_links()}
        self._touching: dict[tuple[str, str], float] = {}

    @property
    def control_period(self) -> float:
        return self.steps * self.world.layout.timestep

    def _indices(self, names: Sequence[str]) -> list[int]:
        unknown = [n for n in names if n not in self._index]
        if unknown:
            raise ToolcogError(f"no joint(s) {unknown}; joints: {', '.join(self._index)}")
        return [self._index[n] for n in names]

    def joint_positions(self, names: Sequence[str]) -> FloatArray:
        return self.world.joint_positions()[self._indices(names)]

    def joint_velocities(self, names: Sequence[str]) -> FloatArray:
        return np.asarray(self.world.robot.get_qvel(), dtype=float)[self._indices(names)]

    def set_targets(self, names: Sequence[str], q: FloatArray, qd: FloatArray) -> None:
        for i, position, velocity in zip(self._indices(names), q, qd, strict=True):
            self._joints[i].set_drive_target(float(position))
            self._joints[i].set_drive_velocity_target(float(velocity))

    def advance(self) -> None:
        self._touching = {}
        for _ in range(self.steps):
            self.world.step()
            self._record_contacts()

    def _record_contacts(self) -> None:
        for contact in self.world.scene.get_contacts():
            a, b = (body.entity.name for body in contact.bodies)
            robot_a, robot_b = a in self._links, b in self._links
            if robot_a == robot_b:  # neither is the robot (or both: not simulated)
                continue
            touching = [p for p in contact.points if p.separation <= self.contact_distance]
            if not touching:
                continue
            impulse = float(np.linalg.norm(np.sum([p.impulse for p in touching], axis=0)))
            key = (a, b) if robot_a else (b, a)
            self._touching[key] = self._touching.get(key, 0.0) + impulse

    def contacts(self, allowed: Collection[str]) -> list[Contact]:
        return [
            Contact(link, other, impulse)
            for (link, other), impulse in self._touching.items()
            if other not in allowed
        ]
