"""The augmentation service's event loop, over any bus.

Inputs (all queryables):
- ``…/augmentation/solve``: a SolveRequest; answered with a Plan, also published on
  ``…/augmentation/plan``. The instance that receives it hands the tools one at a time to
  the live instances as they come free (itself included) and merges the results into
  the plan one instance would give.
- ``…/augmentation/part/<instance>``: a SolvePart (one tool) from a coordinating instance.
- ``…/augmentation/health``: empty or a HealthRequest; answered with Health by every instance.
- ``…/augmentation/robot/…``: the full-robot augmentation of the tool-use pipeline
  (``toolcog_services.augmentation.robot_service``), split across instances the same way.

A bad input is answered with an ErrorReport, published on ``…/error/augmentation``, and the
loop goes on. Work is bounded (``RequestBounds``): a request has at most ``max_tools`` tools,
holds a worker at most ``budget_s`` in all, and at most ``max_pending`` requests are taken in
at once (more are refused as busy). Requests take turns at the workers, one tool at a time,
and a long tool gives its worker up after each slice while others wait
(``toolcog_services.fair_turns``): a large request slows a small one down, it does not hold it up.
A request whose ``timeout_s`` has passed since it reached this instance (its asker has given
up) is rejected instead of solved, and so is a tool left over when it passes mid-request.
"""

from __future__ import annotations

import functools
import os
import socket
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass

from toolcog import __version__
from toolcog.errors import ToolcogError
from toolcog.messages import Keys, MessageError, decode, encode
from toolcog.messages.augmentation import (
    PartReply,
    SolvePart,
    SolveRequest,
    ToolResult,
    ToolSpec,
)
from toolcog.messages.common import ErrorReport, Health, HealthRequest
from toolcog.planar.solve import METHODS
from toolcog.planar.task import PlanarTask
from toolcog_services.augmentation.merge import merge
from toolcog_services.augmentation.robot_service import RobotAugmentation, missing_library
from toolcog_services.augmentation.solver import ToolCache, parse_request_task, solve_tool
from toolcog_services.augmentation.work import Deadline, Rejected, Work, ask_peer, share_out
from toolcog_services.bus import Bus, Closeable, Query, QueryHandler
from toolcog_services.fair_turns import FairTurns

SERVICE = "augmentation"
NAME_FREE_WAIT_S = 3.0  # a restarted instance's old token can take a moment to vanish
STOP_WAIT_S = 5.0


@dataclass(frozen=True)
class RequestBounds:
    """How much one request may ask of an instance.

    The defaults let the largest request the messages allow (``MAX_NSIM``) run a few tools,
    and cut off one that would hold the worker for minutes (20 tools at nsim 200000 take
    about 75 s).
    """

    max_tools: int = 16  # tools in one request (or part)
    budget_s: float = 60.0  # worker time one request may hold in all [s]
    max_pending: int = 32  # requests taken in at once, running or waiting for a turn
    workers: int = 1  # tools solved at the same time

    def __post_init__(self) -> None:
        if self.max_tools < 1 or self.max_pending < 1 or self.workers < 1:
            raise ValueError(f"request bounds must be >= 1: {self}")
        if not self.budget_s > 0:
            raise ValueError(f"the request budget must be > 0 s, got {self.budget_s}")


class DuplicateInstance(ToolcogError):
    """Another live instance already uses this instance name."""


class AugmentationService:
    """One instance: declares its keys on ``bus`` and serves until ``stop``."""

    def __init__(
        self,
        bus: Bus,
        keys: Keys,
        instance: str,
        *,
        part_timeout_s: float = 600.0,
        alive_timeout_s: float = 1.0,
        name_free_wait_s: float = NAME_FREE_WAIT_S,
        check_name: bool = True,
        bounds: RequestBounds | None = None,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.bus = bus
        self.keys = keys
        self.instance = instance
        self.part_timeout_s = part_timeout_s
        self.alive_timeout_s = alive_timeout_s
        self.name_free_wait_s = name_free_wait_s
        self.check_name = check_name
        self.bounds = bounds or RequestBounds()
        self._log = log or (lambda text: print(text, file=sys.stderr, flush=True))
        self._started = time.monotonic()
        self._handled = 0
        self._rejected = 0
        self._counter_lock = threading.Lock()
        self._pending: set[threading.Thread] = set()
        self._stopping = False
        self._turns = FairTurns(self.bounds.workers)
        self._declared: list[Closeable] = []
        self._tools = ToolCache()
        missing = missing_library()
        self.robot = RobotAugmentation(self) if missing is None else None
        if missing is not None:
            self._log(f"augmentation[{instance}]: {missing}")

    def log(self, text: str) -> None:
        """One line to this instance's log."""
        self._log(text)

    # -- lifecycle -------------------------------------------------------------------------

    def start(self) -> None:
        """Declare the queryables, then the liveliness token (so 'alive' means 'serving').

        Raises DuplicateInstance if a live token already uses this instance name (a stale
        process, or one on another machine): two instances of one name would share a part key.
        ``check_name`` False skips that look: a supervisor that starts the instance decides by
        its own record, so a token someone else declared cannot lock its instance out.
        """
        if self.check_name:
            self._check_name_free()
        self._declared += [
            self.bus.answer(self.keys.augmentation_solve, self.admit(self._solve), complete=True),
            self.bus.answer(
                self.keys.augmentation_part(self.instance), self.admit(self._part), complete=True
            ),
            self.bus.answer(self.keys.augmentation_health, self._on_health),
            *(self.robot.declare() if self.robot else []),
        ]
        self._declared.append(self.bus.declare_alive(self.keys.alive(SERVICE, self.instance)))

    def _check_name_free(self) -> None:
        key = self.keys.alive(SERVICE, self.instance)
        deadline = time.monotonic() + self.name_free_wait_s
        while key in self.bus.alive(key, timeout_s=self.alive_timeout_s):
            if time.monotonic() >= deadline:
                raise DuplicateInstance(
                    f"instance name {self.instance!r} is already live on the bus ({key}): "
                    "another process (stale, or on another machine) uses it; pick another "
                    "--instance (augmentation and augmentation-N are the supervisor's)"
                )
            time.sleep(0.2)

    def stop(self) -> None:
        """Withdraw the token and queryables; wait a moment for the requests in progress."""
        with self._counter_lock:
            self._stopping = True
        for declared in reversed(self._declared):
            declared.close()
        self._declared.clear()
        deadline = time.monotonic() + STOP_WAIT_S
        with self._counter_lock:
            running = list(self._pending)
        for thread in running:
            thread.join(timeout=max(0.0, deadline - time.monotonic()))

    # -- answers ---------------------------------------------------------------------------

    def health(self) -> Health:
        with self._counter_lock:
            handled, rejected = self._handled, self._rejected
        return Health(
            service=SERVICE,
            instance=self.instance,
            pid=os.getpid(),
            host=socket.gethostname(),
            version=__version__,
            uptime_s=time.monotonic() - self._started,
            handled=handled,
            rejected=rejected,
            answers=[
                self.keys.augmentation_solve,
                self.keys.augmentation_part(self.instance),
                self.keys.augmentation_health,
                *(self.robot.answers if self.robot else []),
            ],
            publishes=[self.keys.augmentation_plan, self.keys.error(SERVICE)],
            methods=list(METHODS),
        )

    def _on_health(self, query: Query) -> None:
        self._serve(query, self._health_answer, counted=False)

    def _health_answer(self, query: Query) -> bytes:
        if query.payload:
            try:
                decode(query.payload, HealthRequest)
            except MessageError as error:
                raise Rejected(str(error)) from error
        return encode(self.health())

    def _reject(self, query: Query, reason: str, request_id: str | None = None) -> None:
        report = ErrorReport(
            service=SERVICE,
            instance=self.instance,
            key=query.key,
            reason=reason,
            request_id=request_id,
            stamp_s=time.time(),
        )
        payload = encode(report)
        with self._counter_lock:
            self._rejected += 1
        self._log(f"augmentation[{self.instance}]: rejected input on {query.key}: {reason}")
        query.reply_error(payload)
        self.bus.publish(self.keys.error(SERVICE), payload)

    def _serve(self, query: Query, work: Callable[[Query], bytes], *, counted: bool = True) -> None:
        """Answer ``query`` with ``work``'s bytes, or with the reason it was rejected.

        ``counted``: an answer counts as a handled request (health answers do not).
        """
        try:
            answer = work(query)
        except Rejected as error:
            self._reject(query, error.reason, error.request_id)
            return
        except Exception as error:  # a bug must not kill the service: answer and log it
            self._log(traceback.format_exc())
            self._reject(query, f"internal error: {type(error).__name__}: {error}")
            return
        if counted:
            with self._counter_lock:
                self._handled += 1
        query.reply(answer)

    def admit(self, work: Callable[..., bytes]) -> QueryHandler:
        """A handler that serves each query with ``work`` on a thread of its own, or refuses
        it as busy when ``max_pending`` requests are already in."""

        def on_query(query: Query) -> None:
            arrived = time.monotonic()
            thread = threading.Thread(
                target=self._serve_admitted,
                args=(query, functools.partial(work, arrived=arrived)),
                name=f"augmentation-{query.key.rsplit('/', 1)[-1]}",
                daemon=True,
            )
            with self._counter_lock:
                busy = len(self._pending) >= self.bounds.max_pending
                stopping = self._stopping
                if not busy and not stopping:
                    self._pending.add(thread)
            if busy:
                self._reject(
                    query,
                    f"busy: {self.bounds.max_pending} requests are already in progress on this "
                    "instance; ask again later",
                )
            elif stopping:
                self._reject(query, "this instance is stopping; ask again")
            else:
                thread.start()

        return on_query

    def _serve_admitted(self, query: Query, work: Callable[[Query], bytes]) -> None:
        try:
            self._serve(query, work)
        finally:
            with self._counter_lock:
                self._pending.discard(threading.current_thread())

    def _deadline(self, arrived: float, problem: SolveRequest | SolvePart) -> Deadline:
        """The request's deadline and budget; rejects one with more tools than allowed."""
        deadline = Deadline(arrived, problem.timeout_s, problem.request_id, self.bounds.budget_s)
        if len(problem.tools) > self.bounds.max_tools:
            raise Rejected(
                f"{len(problem.tools)} tools in one request; this instance takes at most "
                f"{self.bounds.max_tools} (send them in several requests)",
                problem.request_id,
            )
        return deadline

    # -- work ------------------------------------------------------------------------------

    def _solve_one(
        self,
        problem: SolveRequest | SolvePart,
        task: PlanarTask,
        index: int,
        spec: ToolSpec,
        deadline: Deadline,
    ) -> ToolResult:
        """Tool ``spec`` (at ``index`` in the request) with the problem's method, nsim, seed,
        in a turn at a worker, shared after each slice and counted against the budget."""
        return deadline.in_turn(
            self._turns,
            lambda checkpoint: solve_tool(
                task,
                index,
                spec.name,
                self._tools.parse(spec),
                method=problem.method,
                nsim=problem.nsim,
                seed=problem.seed,
                instance=self.instance,
                progress=checkpoint,
            ),
        )

    def _part(self, query: Query, arrived: float) -> bytes:
        start = time.perf_counter()
        try:
            part = decode(query.payload, SolvePart)
        except MessageError as error:
            raise Rejected(str(error)) from error
        deadline = self._deadline(arrived, part)
        try:
            task = parse_request_task(part.task)
            with self._turns.turn():  # every tool parsed before any is solved
                for spec in part.tools:
                    self._tools.parse(spec)
        except ToolcogError as error:
            raise Rejected(str(error), part.request_id) from error
        results = []
        for index, spec in zip(part.indices, part.tools, strict=True):
            results.append(self._solve_one(part, task, index, spec, deadline))
        reply = PartReply(
            request_id=part.request_id,
            instance=self.instance,
            results=results,
            elapsed_s=time.perf_counter() - start,
        )
        return encode(reply)

    def live_instances(self) -> list[str]:
        """This instance first, then the other live instances in name order."""
        found = self.bus.alive(self.keys.alive_pattern(SERVICE), timeout_s=self.alive_timeout_s)
        others = sorted(
            parsed[1]
            for key in found
            if (parsed := self.keys.parse_alive(key)) is not None and parsed[1] != self.instance
        )
        return [self.instance, *others]

    def _solve(self, query: Query, arrived: float) -> bytes:
        """Answer a SolveRequest; its tools go one at a time to whichever instance is free.

        Every tool is solved with the same method, nsim and seed wherever it runs, so the
        plan does not depend on who solved what; a peer that fails (or rejects a tool) hands
        the tool back, and it is solved, or rejected with its reason, here.
        """
        start = time.perf_counter()
        try:
            request = decode(query.payload, SolveRequest)
        except MessageError as error:
            raise Rejected(str(error)) from error
        deadline = self._deadline(arrived, request)
        deadline.check()
        try:
            task = parse_request_task(request.task)
        except ToolcogError as error:
            raise Rejected(str(error), request.request_id) from error
        n_tools = len(request.tools)
        peers = self.live_instances()[1:] if request.split and n_tools > 1 else []
        work: Work[ToolResult] = Work(n_tools)
        share_out(
            work,
            peers,
            lambda peer, index: self._ask_part(request, peer, index, deadline),
            lambda index: self._solve_here(request, task, index, deadline),
        )
        if work.error is not None:
            raise Rejected(work.error, request.request_id)
        results = [work.solved[i] for i in range(n_tools)]
        took_part = {r.instance for r in results}
        plan = merge(
            request.request_id,
            results,
            n_tools=n_tools,
            instances=[i for i in [self.instance, *peers] if i in took_part],
            coordinator=self.instance,
            elapsed_s=time.perf_counter() - start,
        )
        payload = encode(plan)
        self.bus.publish(self.keys.augmentation_plan, payload)
        return payload

    def _solve_here(
        self, request: SolveRequest, task: PlanarTask, index: int, deadline: Deadline
    ) -> ToolResult:
        deadline.check()
        return self._solve_one(request, task, index, request.tools[index], deadline)

    def _ask_part(
        self, request: SolveRequest, peer: str, index: int, deadline: Deadline
    ) -> ToolResult | None:
        """Tool ``index`` of ``request`` solved by ``peer``, or None if that failed."""
        left = deadline.remaining()
        if left is not None and left <= 0:
            return None  # solved here: that rejects it as expired
        part = SolvePart(
            request_id=request.request_id,
            task=request.task,
            tools=[request.tools[index]],
            indices=[index],
            method=request.method,
            nsim=request.nsim,
            seed=request.seed,
            timeout_s=left,
        )
        timeout_s = self.part_timeout_s if left is None else min(self.part_timeout_s, left)
        key = self.keys.augmentation_part(peer)
        return ask_peer(
            self.bus, key, encode(part), PartReply, index, timeout_s, self._log, self.instance
        )
