"""What an acquisition trial asks of the world it runs in (paper Sec. 4.1).

Acquisition (:mod:`toolcog.functionality.learn`) draws each trial, plans the controller's
path and judges the outcome. Running the trial is the job of a :class:`TrialScene`: put
the object down, carry the limb along the path, sense where the limb touches the object
and where the object ends up. :class:`TrialScenes` makes a fresh one for each trial.

``toolcog learn`` runs trials in SAPIEN
(:func:`toolcog.sim.contact_trial.sapien_trial_scene`). Another simulator, or a real robot
that senses contacts and tracks the object, can run them by providing these two
interfaces; nothing here depends on the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from toolcog.functionality.config import PhysicsConfig
from toolcog.functionality.limb import Limb
from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.motion.task_controllers import TaskMotion


@dataclass(frozen=True)
class ContactSample:
    """One contact sample (taken at ``PhysicsConfig.contact_rate``).

    Fields:
        points: (m, 3) limb-object contact points, limb frame [m].
        T_limb_object: the object's pose in the limb frame at that instant.
    """

    points: FloatArray
    T_limb_object: SE3

    @property
    def touching(self) -> bool:
        return bool(len(self.points))


@dataclass
class TrialResult:
    """What one trial recorded.

    Fields:
        samples: contact samples from the start of the move to the end of the settle time.
        object_start: object pose in the world when the move started.
        object_end: object pose in the world after the motion settled.
        T_world_limb_start: the limb's pose when the move started.
    """

    samples: list[ContactSample] = field(default_factory=list)
    object_start: SE3 = field(default_factory=SE3.identity)
    object_end: SE3 = field(default_factory=SE3.identity)
    T_world_limb_start: SE3 = field(default_factory=SE3.identity)


class TrialScene(Protocol):
    """One trial's world: the limb, one object, and a table top or none."""

    def add_object(self, spec: ObjectSpec, pose: SE3) -> object:
        """Put the trial's one object at rest at ``pose`` (its centre, world)."""
        ...

    def run(self, motion: TaskMotion, T_touch_limb: SE3) -> TrialResult:
        """Place the limb at the start of ``motion`` (a path of the limb's touching frame,
        ``T_touch_limb`` its offset to the limb frame), move it along the path, and record
        the contacts at the contact rate and the object's pose when the move starts and
        after it settles."""
        ...


class TrialScenes(Protocol):
    """Makes the fresh :class:`TrialScene` of one trial."""

    def __call__(self, limb: Limb, table_z: float | None, physics: PhysicsConfig) -> TrialScene:
        """A scene with ``limb``, the table top at height ``table_z`` [m] (None: no table,
        the trial happens in the air) and the acquisition's ``physics`` (the contact rate,
        contact distance and friction; a real robot ignores the simulator's step)."""
        ...
