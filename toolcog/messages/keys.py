"""Key expressions of the toolcog bus, all under ``toolcog/<namespace>/…``.

Every key a service uses is built here, so no module spells a key by hand.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from toolcog.errors import ConfigError

ROOT = "toolcog"
DEFAULT_NAMESPACE = "default"
_CHUNK = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")


def check_chunk(value: str, what: str) -> str:
    """Return ``value`` if it is one plain key chunk (no ``/``, wildcards or ``$``)."""
    if not isinstance(value, str) or not _CHUNK.match(value):
        raise ConfigError(
            f"{what} {value!r} is not a valid key chunk: use letters, digits, '_', '-' or '.'"
        )
    return value


@dataclass(frozen=True)
class Keys:
    """The key expressions of one namespace (one running stack)."""

    namespace: str = DEFAULT_NAMESPACE

    def __post_init__(self) -> None:
        check_chunk(self.namespace, "namespace")

    @property
    def root(self) -> str:
        return f"{ROOT}/{self.namespace}"

    def alive(self, service: str, instance: str) -> str:
        """Liveliness token of one instance of ``service``."""
        return f"{self.root}/alive/{check_chunk(service, 'service')}/{check_chunk(instance, 'instance')}"

    def alive_pattern(self, service: str | None = None) -> str:
        """Pattern matching the tokens of every instance of ``service`` (or of every service)."""
        if service is None:
            return f"{self.root}/alive/*/*"
        return f"{self.root}/alive/{check_chunk(service, 'service')}/*"

    def parse_alive(self, key: str) -> tuple[str, str] | None:
        """``(service, instance)`` of a liveliness key of this namespace, else None."""
        prefix = f"{self.root}/alive/"
        if not key.startswith(prefix):
            return None
        parts = key[len(prefix) :].split("/")
        if len(parts) != 2:
            return None
        return parts[0], parts[1]

    def error(self, service: str) -> str:
        """Where ``service`` publishes the inputs it rejected, with the reason."""
        return f"{self.root}/error/{check_chunk(service, 'service')}"

    @property
    def augmentation_solve(self) -> str:
        """Queryable: a planar problem in, a plan out (answered by one live instance)."""
        return f"{self.root}/augmentation/solve"

    def augmentation_part(self, instance: str) -> str:
        """Queryable of one instance: its share of a request split across instances."""
        return f"{self.root}/augmentation/part/{check_chunk(instance, 'instance')}"

    @property
    def augmentation_plan(self) -> str:
        """Every plan the augmentation service answers is also published here."""
        return f"{self.root}/augmentation/plan"

    @property
    def augmentation_health(self) -> str:
        """Queryable answered by every live instance with its metadata."""
        return f"{self.root}/augmentation/health"

    def health(self, service: str) -> str:
        """Queryable answered by every live instance of ``service`` with its Health."""
        return f"{self.root}/{check_chunk(service, 'service')}/health"

    # -- the full-robot augmentation (beside the planar solve) ------------------------------
    @property
    def augmentation_robot_solve(self) -> str:
        """Queryable: perceived tools and a table task in, the tool choice out."""
        return f"{self.root}/augmentation/robot/solve"

    def augmentation_robot_part(self, instance: str) -> str:
        """Queryable of one instance: its share (one tool) of a robot solve."""
        return f"{self.root}/augmentation/robot/part/{check_chunk(instance, 'instance')}"

    @property
    def augmentation_robot_hand(self) -> str:
        """Queryable: the bare hand's plan of a table task."""
        return f"{self.root}/augmentation/robot/hand"

    @property
    def augmentation_robot_replan(self) -> str:
        """Queryable: a re-plan with the tool already in the hand."""
        return f"{self.root}/augmentation/robot/replan"

    # -- sim --------------------------------------------------------------------------------
    @property
    def sim_scene(self) -> str:
        """Queryable: load a scene (or, with an empty payload, describe the current one)."""
        return f"{self.root}/sim/scene"

    @property
    def sim_joint_states(self) -> str:
        """The robot's joint states, published at the configured rate."""
        return f"{self.root}/sim/joint_states"

    def sim_camera(self, camera: str) -> str:
        """One camera's RGBD frames."""
        return f"{self.root}/sim/camera/{check_chunk(camera, 'camera')}"

    @property
    def sim_camera_pattern(self) -> str:
        """Every camera's frames."""
        return f"{self.root}/sim/camera/*"

    def sim_robot(self, op: str) -> str:
        """Queryable of one robot operation (execute a trajectory, close the gripper, ...)."""
        return f"{self.root}/sim/robot/{check_chunk(op, 'operation')}"

    @property
    def sim_truth(self) -> str:
        """Queryable: the simulator's truth, for tests and reports only."""
        return f"{self.root}/sim/truth"

    # -- perception ---------------------------------------------------------------------------
    @property
    def perception_table(self) -> str:
        """Queryable: the object, target and obstacles as the table camera sees them."""
        return f"{self.root}/perception/table"

    @property
    def perception_object(self) -> str:
        """Queryable: the object's position as the table camera sees it now."""
        return f"{self.root}/perception/object"

    @property
    def perception_rack(self) -> str:
        """Queryable: every object on the rack, and the tools among them with candidates."""
        return f"{self.root}/perception/rack"

    @property
    def perception_found(self) -> str:
        """What perception found, published after each answer."""
        return f"{self.root}/perception/found"

    # -- executor ---------------------------------------------------------------------------
    @property
    def executor_do(self) -> str:
        """Queryable: one action of the task (by hand, grasp a tool, push with it)."""
        return f"{self.root}/executor/do"

    @property
    def executor_status(self) -> str:
        """The executor's progress and outcomes."""
        return f"{self.root}/executor/status"
