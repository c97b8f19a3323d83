"""What the augmentation service's requests share, planar or full-robot: the reason an
input is refused, a request's deadline and worker budget, and the tools of one request
still to solve (taken by the instance itself and by the peers it feeds)."""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any, Generic, TypeVar

from toolcog.errors import ToolcogError
from toolcog.messages import decode
from toolcog_services.bus import Bus
from toolcog_services.fair_turns import FairTurns

R = TypeVar("R")


class Deadline:
    """When a request's asker gives up (``timeout_s`` after it reached this instance), and
    how long the request has held a worker (``held_s``), against its ``budget_s``."""

    def __init__(
        self, arrived: float, timeout_s: float | None, request_id: str, budget_s: float
    ) -> None:
        self.arrived = arrived
        self.timeout_s = timeout_s
        self.request_id = request_id
        self.budget_s = budget_s
        self.held_s = 0.0

    def remaining(self) -> float | None:
        """Seconds left [s] (<= 0 when expired), None without a deadline."""
        if self.timeout_s is None:
            return None
        return self.timeout_s - (time.monotonic() - self.arrived)

    def check(self) -> None:
        """Raise Rejected if the deadline has passed or the budget is spent."""
        left = self.remaining()
        if left is not None and left <= 0:
            raise Rejected(
                f"request expired: it reached this instance {time.monotonic() - self.arrived:.3g}"
                f" s ago, past its timeout_s of {self.timeout_s:g} s; not solved",
                self.request_id,
            )
        if self.held_s >= self.budget_s:
            raise Rejected(
                f"request over budget: it held a worker for {self.held_s:.3g} s, and one request "
                f"may hold one for {self.budget_s:g} s; not finished (ask with fewer tools or a "
                "smaller nsim)",
                self.request_id,
            )

    def in_turn(self, turns: FairTurns, work: Callable[[Callable[[int], None]], R]) -> R:
        """``work(checkpoint)`` in a turn at one of ``turns``' workers, its time counted
        against the budget; ``checkpoint`` (the solver's progress callback) shares the turn
        after each slice and raises Rejected once the asker gave up or the budget is spent."""
        held_before = self.held_s

        def checkpoint(simulations: int) -> None:
            turn.share()
            self.held_s = held_before + turn.held_s
            self.check()

        with turns.turn() as turn:
            try:
                self.check()
                return work(checkpoint)
            finally:
                self.held_s = held_before + turn.held_s


class Rejected(Exception):
    """An input that cannot be served; ``reason`` goes back to the asker."""

    def __init__(self, reason: str, request_id: str | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.request_id = request_id


class Work(Generic[R]):
    """The tools of one request still to solve, shared by the coordinator and its feeders."""

    def __init__(self, n_tools: int) -> None:
        self.n_tools = n_tools
        self._pending: queue.SimpleQueue[int] = queue.SimpleQueue()
        for index in range(n_tools):
            self._pending.put(index)
        self.solved: dict[int, R] = {}
        self.error: str | None = None

    def next(self) -> int | None:
        """The next tool to solve, or None when none is left or the request failed."""
        if self.error is not None:
            return None
        try:
            return self._pending.get_nowait()
        except queue.Empty:
            return None

    def give_back(self, index: int) -> None:
        self._pending.put(index)

    def fail(self, reason: str) -> None:
        self.error = reason

    def solve_each(self, solve: Callable[[int], R]) -> None:
        """Solve tools here with ``solve`` (index -> result) until none is left; a refusal
        (Rejected, or a ToolcogError) fails the request with its reason."""
        while (index := self.next()) is not None:
            try:
                self.solved[index] = solve(index)
            except Rejected as error:
                self.fail(error.reason)
                return
            except ToolcogError as error:
                self.fail(str(error))
                return

    def feed(self, ask: Callable[[int], R | None]) -> None:
        """Hand tools to a peer (``ask``: index -> result, None when the peer failed) until
        none is left; a tool the peer failed goes back, and the peer gets no more."""
        while (index := self.next()) is not None:
            result = ask(index)
            if result is None:
                self.give_back(index)
                return
            self.solved[index] = result


def share_out(
    work: Work[R],
    peers: Sequence[str],
    ask: Callable[[str, int], R | None],
    here: Callable[[int], R],
) -> None:
    """Solve ``work``'s tools here (``here``) and on ``peers`` (``ask(peer, index)``), each
    taking the next tool as it comes free; tools a failed peer handed back are solved here."""
    threads = [
        threading.Thread(target=work.feed, args=(lambda index, peer=peer: ask(peer, index),))
        for peer in peers[: work.n_tools - 1]
    ]
    for thread in threads:
        thread.start()
    work.solve_each(here)
    for thread in threads:
        thread.join()
    work.solve_each(here)


def ask_peer(
    bus: Bus,
    key: str,
    payload: bytes,
    reply_type: type[Any],
    index: int,
    timeout_s: float,
    log: Callable[[str], None],
    instance: str,
) -> Any | None:
    """The result of tool ``index`` from the part a peer answers on ``key`` (a
    ``reply_type`` message with ``results``), or None (logged) if that failed in any way."""
    try:
        replies = bus.query(key, payload, timeout_s=timeout_s)
        ok = [r for r in replies if r.ok]
        if not ok:
            reasons = [r.payload[:200] for r in replies] or "no answer"
            log(f"augmentation[{instance}]: part on {key} failed: {reasons}")
            return None
        reply = decode(ok[0].payload, reply_type)
    except Exception as error:  # any failure falls back to solving here
        log(f"augmentation[{instance}]: part on {key} failed: {error}")
        return None
    if [r.index for r in reply.results] != [index]:
        log(f"augmentation[{instance}]: {key} answered other tools")
        return None
    return reply.results[0]
