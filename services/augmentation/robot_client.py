"""The pipeline's planner answered by the augmentation service (the bare-hand check, the
tool choice, the re-plan with the held tool): the methods of
:class:`~toolcog.tooluse.planner.TaskPlanner` as queries on ``…/augmentation/robot/…``.

The requests name the robot and carry the world it stands in (layout, the rack's fixture
boxes), so the service plans with the same robot as the in-process
:class:`~toolcog.tooluse.planner.LocalPlanner`. A refusal, no answer or a bad answer
raises ToolcogError with a one-line reason; an infeasible plan is an answer, not an error.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, TypeVar

import pydantic

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.layout import WorldLayout
from toolcog.messages import Keys, MessageError, encode
from toolcog.messages.codec import M, Message, describe_errors
from toolcog.messages.sim import fixture_messages
from toolcog.messages.tooluse import (
    HandReply,
    HandRequest,
    ReplanReply,
    ReplanRequest,
    RobotChoiceReply,
    RobotSolveRequest,
)
from toolcog.messages.tree import from_tree, to_tree
from toolcog.motion.planning_scene import Box
from toolcog.planar.task import PlanarTask
from toolcog.tooluse.perceived_tool import Motion, PerceivedTool
from toolcog_services.augmentation.client import ask
from toolcog_services.bus import Bus

if TYPE_CHECKING:  # the answers' classes need the sim and motion extras: imported on use
    from toolcog.tooluse.hand_check import HandPlan
    from toolcog.tooluse.rack_bodies import RackBody
    from toolcog.tooluse.robot_solve import ToolAugmentation, ToolChoice

T = TypeVar("T")


class ServicePlanner:
    """by_hand / choose / replan of the TaskPlanner over ``bus``.

    Args:
        robot_name: the robot, ``config/robots/<robot_name>.yaml``.
        fixtures: the rack's fixed boxes (``SapienTaskWorld.fixtures()``), axis-aligned.
        timeout_s: how long each query waits for its answer [s].
        layout: the table and rack (the default WorldLayout otherwise).
        split: whether a choice's tools may be split across the live instances.
    """

    def __init__(
        self,
        bus: Bus,
        keys: Keys,
        robot_name: str,
        fixtures: Sequence[Box],
        timeout_s: float,
        *,
        layout: WorldLayout | None = None,
        split: bool = True,
    ) -> None:
        if not timeout_s > 0:
            raise ToolcogError(f"timeout_s must be > 0, got {timeout_s}")
        self.bus, self.keys, self.timeout_s, self.split = bus, keys, timeout_s, split
        self._world: dict[str, Any] = {
            "robot": robot_name,
            "layout": None if layout is None else to_tree(layout),
            "fixtures": fixture_messages(fixtures),
            "timeout_s": timeout_s,
        }
        self.last_choice: RobotChoiceReply | None = None  # timings and who searched what

    def by_hand(self, task: PlanarTask, motion: Motion) -> HandPlan:
        request = self._request(HandRequest, task=to_tree(task), motion=motion)
        reply = self._ask(self.keys.augmentation_robot_hand, request, HandReply)
        from toolcog.tooluse.hand_check import HandPlan

        return self._read(HandPlan, reply.plan)

    def choose(
        self,
        task: PlanarTask,
        tools: Sequence[PerceivedTool],
        motion: Motion,
        nsim: int,
        seed: int,
        rack: Sequence[RackBody] = (),
    ) -> ToolChoice:
        request = self._request(
            RobotSolveRequest,
            task=to_tree(task),
            tools=[to_tree(t) for t in tools],
            motion=motion,
            nsim=nsim,
            seed=seed,
            split=self.split,
            rack=[to_tree(b) for b in rack],
        )
        reply = self._ask(self.keys.augmentation_robot_solve, request, RobotChoiceReply)
        self.last_choice = reply
        from toolcog.tooluse.robot_solve import ToolChoice

        return self._read(ToolChoice, reply.choice)

    def replan(
        self,
        task: PlanarTask,
        tool: PerceivedTool,
        motion: Motion,
        grasp: int,
        orientation: int,
        T_tcp_plane: SE3,
        q_grasp: FloatArray,
        nsim: int,
        seed: int,
    ) -> ToolAugmentation:
        request = self._request(
            ReplanRequest,
            task=to_tree(task),
            tool=to_tree(tool),
            motion=motion,
            grasp=grasp,
            orientation=orientation,
            T_tcp_plane=to_tree(T_tcp_plane),
            q_grasp=to_tree(q_grasp),
            nsim=nsim,
            seed=seed,
        )
        reply = self._ask(self.keys.augmentation_robot_replan, request, ReplanReply)
        from toolcog.tooluse.robot_solve import ToolAugmentation

        return self._read(ToolAugmentation, reply.augmentation)

    # -- helpers ---------------------------------------------------------------------------

    def _request(self, cls: type[M], **fields: Any) -> M:
        try:
            return cls(**self._world, **fields)
        except pydantic.ValidationError as error:
            raise ToolcogError(f"bad {cls.MESSAGE_TYPE}: {describe_errors(error)}") from error

    def _ask(self, key: str, request: Message, reply_type: type[M]) -> M:
        return ask(self.bus, key, encode(request), reply_type, timeout_s=self.timeout_s)

    @staticmethod
    def _read(cls: type[T], tree: dict[str, Any]) -> T:
        try:
            value: T = from_tree(cls, tree, cls.__name__)
            return value
        except MessageError as error:
            raise ToolcogError(f"unreadable answer from augmentation: {error}") from error
