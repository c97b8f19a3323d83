"""The full-robot augmentation, mounted in an augmentation instance beside the planar solve.

Inputs (queryables, each request on a thread of its own, bounded as the planar ones):
- ``…/augmentation/robot/solve``: a RobotSolveRequest, answered with a RobotChoiceReply
  (the ToolChoice of :func:`~toolcog.tooluse.robot_solve.choose_tool`). Its tools go one
  at a time to the live instances as they come free (this one included), each searched
  with the request's method, nsim and seed, and are merged in tool order into the choice
  one instance gives.
- ``…/augmentation/robot/part/<instance>``: a RobotSolvePart (one tool) from a coordinator.
- ``…/augmentation/robot/hand``: a HandRequest, answered with a HandReply.
- ``…/augmentation/robot/replan``: a ReplanRequest, answered with a ReplanReply.

Every plan answered is also published as a RobotPlan on ``…/augmentation/plan``. A bad
input is answered with an ErrorReport (also on ``…/error/augmentation``) and the instance
keeps serving.

One robot search runs at a time in an instance (its own FairTurns with one worker, shared
after each MCTS simulation): a kept robot's Pinocchio data and IK solver serve one search
at a time, so more robot throughput comes from more instances, which the split uses.
"""

from __future__ import annotations

import functools
import importlib
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.messages import MessageError, decode, encode
from toolcog.messages.tooluse import (
    HandReply,
    HandRequest,
    ReplanReply,
    ReplanRequest,
    RobotChoiceReply,
    RobotPartReply,
    RobotPlan,
    RobotSolvePart,
    RobotSolveRequest,
    RobotToolResult,
)
from toolcog.messages.tree import from_tree, to_tree
from toolcog.planar.task import PlanarTask
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog_services.augmentation.robot_solver import (
    RobotCache,
    RobotWorld,
    parse_joints,
    parse_rack,
    parse_task,
    search_tool,
    world_of,
)
from toolcog_services.augmentation.work import Deadline, Rejected, Work, ask_peer, share_out
from toolcog_services.bus import Closeable, Query
from toolcog_services.fair_turns import FairTurns

if TYPE_CHECKING:  # the robot's modules need the sim and motion extras: imported on use
    from toolcog.tooluse.hand_check import HandPlan
    from toolcog.tooluse.robot_solve import ToolAugmentation
    from toolcog_services.augmentation.service import AugmentationService

#: What the full-robot augmentation imports beyond a planar worker's core install.
LIBRARY = ("toolcog.tooluse.robot_solve", "toolcog.tooluse.replan", "toolcog.tooluse.hand_check")


def missing_library() -> str | None:
    """None when this install can serve the robot keys, else why not (one line)."""
    for module in LIBRARY:
        try:
            importlib.import_module(module)
        except ImportError as error:
            return (
                f"the full-robot augmentation needs {error.name or module} (the sim and motion "
                "extras); this instance serves the planar keys only"
            )
    return None


P = TypeVar("P", RobotSolveRequest, RobotSolvePart, HandRequest, ReplanRequest)
T = TypeVar("T")


class RobotAugmentation:
    """The robot keys of one augmentation instance (``service``: its bus, keys, bounds,
    admission and rejection)."""

    def __init__(self, service: AugmentationService, cache: RobotCache | None = None) -> None:
        self.service = service
        self.keys = service.keys
        self.cache = cache or RobotCache()
        self._turns = FairTurns(1)

    @property
    def answers(self) -> list[str]:
        keys = self.keys
        return [
            keys.augmentation_robot_solve,
            keys.augmentation_robot_part(self.service.instance),
            keys.augmentation_robot_hand,
            keys.augmentation_robot_replan,
        ]

    def declare(self) -> list[Closeable]:
        """Declare the robot queryables on the service's bus."""
        handlers = [self._solve, self._part, self._hand, self._replan]
        bus, admit = self.service.bus, self.service.admit
        return [
            bus.answer(key, admit(work), complete=True)
            for key, work in zip(self.answers, handlers, strict=True)
        ]

    # -- reading requests ------------------------------------------------------------------

    def _begin(self, query: Query, cls: type[P], arrived: float) -> _Asked[P]:
        """The request of ``query`` as a ``cls``, its deadline (checked), its task and world;
        Rejected with the reason when any of them is bad."""
        try:
            request = decode(query.payload, cls)
        except MessageError as error:
            raise Rejected(str(error)) from error
        bounds = self.service.bounds
        rid = request.request_id
        n_tools = len(getattr(request, "tools", ()))
        if n_tools > bounds.max_tools:
            raise Rejected(
                f"{n_tools} tools in one request; this instance takes at most "
                f"{bounds.max_tools} (send them in several requests)",
                rid,
            )
        deadline = Deadline(arrived, request.timeout_s, rid, bounds.budget_s)
        deadline.check()
        task = self._parsed(rid, lambda: parse_task(request.task))
        world = self._parsed(rid, lambda: world_of(request.robot, request.layout, request.fixtures))
        return _Asked(request, deadline, task, world, time.perf_counter())

    @staticmethod
    def _parsed(request_id: str, parse: Callable[[], T]) -> T:
        """``parse()``, a ToolcogError (a bad tree or value) rejected with its reason."""
        try:
            return parse()
        except ToolcogError as error:
            raise Rejected(str(error), request_id) from error

    def _publish(
        self,
        asked: _Asked[Any],
        kind: str,
        feasible: bool,
        reason: str,
        tool: str | None,
        plan: Any,
    ) -> None:
        message = RobotPlan(
            request_id=asked.request.request_id,
            kind=kind,  # type: ignore[arg-type]
            instance=self.service.instance,
            feasible=feasible,
            reason=reason,
            tool=tool,
            plan=None if plan is None else to_tree(plan),
            elapsed_s=asked.elapsed_s(),
        )
        self.service.bus.publish(self.keys.augmentation_plan, encode(message))

    # -- the answers -----------------------------------------------------------------------

    def _search(
        self, asked: _Asked[RobotSolveRequest] | _Asked[RobotSolvePart], index: int
    ) -> RobotToolResult:
        """Tool ``index`` of the request searched here, in a turn shared after each
        simulation and counted against the request's budget."""
        request = asked.request
        position = request.indices.index(index) if isinstance(request, RobotSolvePart) else index

        def search(checkpoint: Callable[[int], None]) -> RobotToolResult:
            tool = self.cache.tool(request.tools[position], f"tools[{position}]")
            rack = parse_rack(request.rack)
            return search_tool(
                asked.task,
                index,
                tool,
                self.cache.among(asked.world, asked.task),
                motion=request.motion,
                method=request.method,
                nsim=request.nsim,
                seed=request.seed,
                instance=self.service.instance,
                progress=checkpoint,
                rack=rack,
            )

        return asked.deadline.in_turn(self._turns, search)

    def _solve(self, query: Query, arrived: float) -> bytes:
        """A RobotSolveRequest: its tools go one at a time to whichever instance is free (a
        peer that fails hands its tool back), merged in tool order."""
        asked = self._begin(query, RobotSolveRequest, arrived)
        request, rid = asked.request, asked.request.request_id
        n_tools = len(request.tools)
        peers = self.service.live_instances()[1:] if request.split and n_tools > 1 else []
        work: Work[RobotToolResult] = Work(n_tools)
        share_out(
            work,
            peers,
            lambda peer, index: self._ask_part(asked, peer, index),
            lambda index: self._search(asked, index),
        )
        if work.error is not None:
            raise Rejected(work.error, rid)
        results = [work.solved[i] for i in range(n_tools)]
        from toolcog.tooluse.robot_solve import ToolAugmentation, choice_of

        searches: list[ToolAugmentation] = self._parsed(
            rid,
            lambda: [
                from_tree(ToolAugmentation, r.augmentation, f"results[{r.index}]") for r in results
            ],
        )
        choice = choice_of(searches)
        reply = RobotChoiceReply(
            request_id=rid,
            choice=to_tree(choice),
            solved_by=[r.instance for r in results],
            solve_s=[r.solve_s for r in results],
            coordinator=self.service.instance,
            elapsed_s=asked.elapsed_s(),
        )
        best = choice.best
        tool, plan = (None, None) if best is None else (best.tool, best.plan)
        self._publish(asked, "choice", best is not None, choice.reason, tool, plan)
        return encode(reply)

    def _ask_part(
        self, asked: _Asked[RobotSolveRequest], peer: str, index: int
    ) -> RobotToolResult | None:
        """Tool ``index`` of the request searched by ``peer``, or None if that failed."""
        left = asked.deadline.remaining()
        if left is not None and left <= 0:
            return None  # searched here: that rejects it as expired
        request = asked.request
        fields = request.model_dump(exclude={"tools", "split", "timeout_s"})
        part = RobotSolvePart(
            **fields, tools=[request.tools[index]], indices=[index], timeout_s=left
        )
        part_timeout = self.service.part_timeout_s
        timeout_s = part_timeout if left is None else min(part_timeout, left)
        key = self.keys.augmentation_robot_part(peer)
        log, instance = self.service.log, self.service.instance
        result: RobotToolResult | None = ask_peer(
            self.service.bus, key, encode(part), RobotPartReply, index, timeout_s, log, instance
        )
        return result

    def _part(self, query: Query, arrived: float) -> bytes:
        asked = self._begin(query, RobotSolvePart, arrived)
        rid = asked.request.request_id
        results = [
            self._parsed(rid, functools.partial(self._search, asked, index))
            for index in asked.request.indices
        ]
        reply = RobotPartReply(
            request_id=rid,
            instance=self.service.instance,
            results=results,
            elapsed_s=asked.elapsed_s(),
        )
        return encode(reply)

    def _hand(self, query: Query, arrived: float) -> bytes:
        asked = self._begin(query, HandRequest, arrived)
        request, rid = asked.request, asked.request.request_id

        from toolcog.tooluse.hand_check import plan_by_hand

        def check(checkpoint: Callable[[int], None]) -> HandPlan:
            config = self._parsed(rid, lambda: self.cache.config(asked.world.robot))
            return plan_by_hand(asked.task, config, request.motion, asked.world.layout)

        plan = asked.deadline.in_turn(self._turns, check)
        reply = HandReply(
            request_id=rid,
            plan=to_tree(plan),
            instance=self.service.instance,
            elapsed_s=asked.elapsed_s(),
        )
        self._publish(asked, "hand", plan.feasible, plan.reason, None, plan)
        return encode(reply)

    def _replan(self, query: Query, arrived: float) -> bytes:
        asked = self._begin(query, ReplanRequest, arrived)
        request, rid = asked.request, asked.request.request_id
        T_tcp_plane: SE3 = self._parsed(
            rid, lambda: from_tree(SE3, request.T_tcp_plane, "T_tcp_plane")
        )

        from toolcog.tooluse.replan import replan_held

        def replan(checkpoint: Callable[[int], None]) -> ToolAugmentation:
            tool: PerceivedTool = self._parsed(rid, lambda: self.cache.tool(request.tool))
            if request.grasp >= tool.tool2d.n_grasp:
                raise Rejected(
                    f"grasp {request.grasp} is not a grasp candidate of {tool.label!r} "
                    f"(it has {tool.tool2d.n_grasp})",
                    rid,
                )
            robot = self._parsed(rid, lambda: self.cache.among(asked.world, asked.task))
            q_grasp = self._parsed(rid, lambda: parse_joints(request.q_grasp, robot.n))
            return replan_held(
                asked.task,
                tool,
                robot,
                request.motion,
                request.grasp,
                request.orientation,
                T_tcp_plane,
                q_grasp,
                nsim=request.nsim,
                seed=request.seed,
            )

        found = asked.deadline.in_turn(self._turns, replan)
        reply = ReplanReply(
            request_id=rid,
            augmentation=to_tree(found),
            instance=self.service.instance,
            elapsed_s=asked.elapsed_s(),
        )
        self._publish(asked, "replan", found.feasible, found.reason, found.tool, found.plan)
        return encode(reply)


@dataclass(frozen=True)
class _Asked(Generic[P]):
    """A request being answered: the message, its deadline, its task and robot world, and
    when it was read (``time.perf_counter()`` [s])."""

    request: P
    deadline: Deadline
    task: PlanarTask
    world: RobotWorld
    start: float

    def elapsed_s(self) -> float:
        return time.perf_counter() - self.start
